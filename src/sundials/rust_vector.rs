//! An `N_Vector` whose data is a Rust-owned `Box<[f64]>` and whose operations are Rust functions,
//! compiled with optimisation (Debian's SUNDIALS is built without it, and its serial vector's WRMS
//! norm was a quarter of the run time).
//!
//! Semantics follow SUNDIALS' serial vector (`nvector_serial.c`) operation by operation:
//!
//! - Element-wise operations evaluate the same floating-point expression per element as the serial
//!   vector, including `N_VLinearSum`'s special cases (a = b gives a (x + y), a = -b gives
//!   a (x - y)), so their results are bitwise identical.
//! - The fused and vector-array operations reproduce what SUNDIALS' generic layer computes when a
//!   vector has no fused operations, which is the serial vector's default: e.g. `N_VLinearCombination`
//!   is `z = c0 X0`, then `z = z + ci Xi` per term. They are bitwise identical to the serial vector as
//!   IDA and CVODE use it.
//! - Sums (dot products, norms) are accumulated in [`LANES`] interleaved partial sums, which
//!   vectorise, so they differ from the serial vector's left-to-right sums at round-off (within
//!   the bound stated at [`sum3`]; the tests check it against SUNDIALS' sums), and the integrators'
//!   step sequences differ from `kernels = "sundials"` as round-off moves them.
//!   Maxima and minima are exact in any order and are taken in [`LANES`] lanes.
//!
//! Aliasing: SUNDIALS passes one vector as several arguments (`N_VLinearSum(a, x, b, y, x)`,
//! `N_VAbs(x, x)`). Every vector owns its data (or, after `N_VSetArrayPointer`, borrows an array that
//! its caller keeps disjoint from other vectors, as SUNDIALS does), so two arguments either share the
//! same data pointer or do not overlap at all. Each operation compares the data pointers and builds
//! exactly one `&mut [f64]` per distinct output array and `&[f64]` views only of arrays it does not
//! write, so no mutable slice is ever aliased.
//!
//! Panics: every operation called through the ops table is panic-free by construction: no indexing
//! (iterators, `zip`, `as_chunks`, `get`), no integer arithmetic that can overflow, and arrays of
//! mismatched lengths are truncated to the shortest rather than indexed. The two operations that
//! allocate (`clone`, `cloneempty`) also run under `catch_unwind`, returning NULL if anything panics.

use std::ffi::c_int;
use std::panic::{catch_unwind, AssertUnwindSafe};
use std::ptr::{self, NonNull};

use sundials_sys::{N_Vector, N_Vector_ID, SUNContext};

type Real = sundials_sys::sunrealtype;
type Index = sundials_sys::sunindextype;

/// Lanes of the max/min reductions (exact in any order): 8 doubles are four SSE2 registers.
const LANES: usize = 8;

/// SUNDIALS' `SUN_BIG_REAL`, returned by `N_VMinQuotient` when no denominator is non-zero.
const BIG_REAL: Real = f64::MAX;

/// What `content` of a Rust vector points to (a `Box<Content>`).
struct Content {
    /// The data: from `Box::<[f64]>::into_raw` of length `len` when `owned`, else an array handed to
    /// `N_VSetArrayPointer` (or null for an empty clone).
    data: *mut Real,
    len: usize,
    owned: bool,
}

/// A new Rust vector of `len` zeros in `ctx`, or NULL if SUNDIALS could not allocate the shell.
///
/// # Safety
/// `ctx` must be a live SUNDIALS context.
pub(crate) unsafe fn new(ctx: SUNContext, len: usize) -> N_Vector {
    let v = sundials_sys::N_VNewEmpty(ctx);
    if v.is_null() {
        return ptr::null_mut();
    }
    install_ops(&mut *(*v).ops);
    (*v).content = Box::into_raw(Box::new(owned_content(len))).cast();
    v
}

fn owned_content(len: usize) -> Content {
    let data: Box<[Real]> = vec![0.0; len].into_boxed_slice();
    Content { data: Box::into_raw(data).cast(), len, owned: true }
}

fn install_ops(ops: &mut sundials_sys::_generic_N_Vector_Ops) {
    ops.nvgetvectorid = Some(get_vector_id);
    ops.nvclone = Some(clone);
    ops.nvcloneempty = Some(clone_empty);
    ops.nvdestroy = Some(destroy);
    ops.nvspace = Some(space);
    ops.nvgetarraypointer = Some(get_array_pointer);
    ops.nvsetarraypointer = Some(set_array_pointer);
    ops.nvgetlength = Some(get_length);
    ops.nvgetlocallength = Some(get_length);

    ops.nvlinearsum = Some(linear_sum);
    ops.nvconst = Some(constant);
    ops.nvprod = Some(prod);
    ops.nvdiv = Some(div);
    ops.nvscale = Some(scale);
    ops.nvabs = Some(abs);
    ops.nvinv = Some(inv);
    ops.nvaddconst = Some(add_const);
    ops.nvdotprod = Some(dot_prod);
    ops.nvmaxnorm = Some(max_norm);
    ops.nvwrmsnorm = Some(wrms_norm);
    ops.nvwrmsnormmask = Some(wrms_norm_mask);
    ops.nvmin = Some(min);
    ops.nvwl2norm = Some(wl2_norm);
    ops.nvl1norm = Some(l1_norm);
    ops.nvcompare = Some(compare);
    ops.nvinvtest = Some(inv_test);
    ops.nvconstrmask = Some(constr_mask);
    ops.nvminquotient = Some(min_quotient);

    ops.nvlinearcombination = Some(linear_combination);
    ops.nvscaleaddmulti = Some(scale_add_multi);
    ops.nvdotprodmulti = Some(dot_prod_multi);
    ops.nvlinearsumvectorarray = Some(linear_sum_vector_array);
    ops.nvscalevectorarray = Some(scale_vector_array);
    ops.nvconstvectorarray = Some(const_vector_array);
    ops.nvwrmsnormvectorarray = Some(wrms_norm_vector_array);
    ops.nvwrmsnormmaskvectorarray = Some(wrms_norm_mask_vector_array);

    // Serial: the local reductions are the global ones.
    ops.nvdotprodlocal = Some(dot_prod);
    ops.nvmaxnormlocal = Some(max_norm);
    ops.nvminlocal = Some(min);
    ops.nvl1normlocal = Some(l1_norm);
    ops.nvinvtestlocal = Some(inv_test);
    ops.nvconstrmasklocal = Some(constr_mask);
    ops.nvminquotientlocal = Some(min_quotient);
    ops.nvwsqrsumlocal = Some(wsqr_sum);
    ops.nvwsqrsummasklocal = Some(wsqr_sum_mask);
    ops.nvdotprodmultilocal = Some(dot_prod_multi);
}

// ---------------------------------------------------------------------------------------------
// Access to the data
// ---------------------------------------------------------------------------------------------

/// The data pointer and length of `v`; an empty clone (null data) reads as length 0 at a dangling,
/// aligned, non-null address, so the slices below are always valid.
///
/// # Safety
/// `v` must be a live Rust vector.
#[inline(always)]
unsafe fn parts(v: N_Vector) -> (*mut Real, usize) {
    let c = (*v).content as *const Content;
    if c.is_null() || (*c).data.is_null() {
        (NonNull::dangling().as_ptr(), 0)
    } else {
        ((*c).data, (*c).len)
    }
}

/// # Safety
/// `v` must be a live Rust vector whose data nothing writes while the slice lives.
#[inline(always)]
unsafe fn data<'a>(v: N_Vector) -> &'a [Real] {
    let (p, n) = parts(v);
    std::slice::from_raw_parts(p, n)
}

/// # Safety
/// `v` must be a live Rust vector whose data no other reference reaches while the slice lives.
#[inline(always)]
unsafe fn data_mut<'a>(v: N_Vector) -> &'a mut [Real] {
    let (p, n) = parts(v);
    std::slice::from_raw_parts_mut(p, n)
}

/// The length of `v`, also for an empty clone without data.
///
/// # Safety
/// `v` must be a live Rust vector.
unsafe fn length(v: N_Vector) -> usize {
    let c = (*v).content as *const Content;
    if c.is_null() {
        0
    } else {
        (*c).len
    }
}

#[inline(always)]
unsafe fn same(a: N_Vector, b: N_Vector) -> bool {
    parts(a).0 == parts(b).0
}

/// z_i = f(x_i); `z` may be `x`.
///
/// # Safety
/// Live Rust vectors (see the module comment on aliasing).
#[inline(always)]
unsafe fn map1(x: N_Vector, z: N_Vector, f: impl Fn(Real) -> Real) {
    if same(x, z) {
        // SAFETY: one mutable view of the single array involved.
        data_mut(z).iter_mut().for_each(|zi| *zi = f(*zi));
    } else {
        // SAFETY: x and z do not overlap (module comment): one shared, one mutable view.
        data_mut(z).iter_mut().zip(data(x)).for_each(|(zi, &xi)| *zi = f(xi));
    }
}

/// z_i = f(x_i, y_i); `z` may be `x`, `y` or both, and `x` may be `y`.
///
/// # Safety
/// Live Rust vectors (see the module comment on aliasing).
#[inline(always)]
unsafe fn map2(x: N_Vector, y: N_Vector, z: N_Vector, f: impl Fn(Real, Real) -> Real) {
    match (same(x, z), same(y, z)) {
        (true, true) => data_mut(z).iter_mut().for_each(|zi| *zi = f(*zi, *zi)),
        (true, false) => data_mut(z).iter_mut().zip(data(y)).for_each(|(zi, &yi)| *zi = f(*zi, yi)),
        (false, true) => data_mut(z).iter_mut().zip(data(x)).for_each(|(zi, &xi)| *zi = f(xi, *zi)),
        // x and y may share their array: two shared views are fine.
        (false, false) => data_mut(z).iter_mut().zip(data(x)).zip(data(y)).for_each(|((zi, &xi), &yi)| *zi = f(xi, yi)),
    }
}

/// sum_i f(x_i, y_i, z_i) over the common length, in [`LANES`] interleaved partial sums (term i in
/// lane i mod LANES) added pairwise, then the tail left to right. Each term is the serial vector's;
/// only the order of the additions differs, and its error bound, (n / LANES + 2 log2 LANES) u
/// sum |terms| (u = 2^-53), is below the serial loop's (n - 1) u sum |terms|.
#[inline(always)]
fn sum3(x: &[Real], y: &[Real], z: &[Real], f: impl Fn(Real, Real, Real) -> Real) -> Real {
    let n = x.len().min(y.len()).min(z.len());
    let (Some(x), Some(y), Some(z)) = (x.get(..n), y.get(..n), z.get(..n)) else { return 0.0 };
    let ((xc, xt), (yc, yt), (zc, zt)) = (x.as_chunks::<LANES>(), y.as_chunks::<LANES>(), z.as_chunks::<LANES>());
    let mut acc = [0.0; LANES];
    for ((a, b), c) in xc.iter().zip(yc).zip(zc) {
        for (((s, &a), &b), &c) in acc.iter_mut().zip(a).zip(b).zip(c) {
            *s += f(a, b, c);
        }
    }
    let mut width = LANES;
    while width > 1 {
        width /= 2;
        let (low, high) = acc.split_at_mut(width);
        low.iter_mut().zip(high.iter()).for_each(|(l, &h)| *l += h);
    }
    xt.iter().zip(yt).zip(zt).fold(acc[0], |s, ((&a, &b), &c)| s + f(a, b, c))
}

/// sum_i f(x_i) (see [`sum3`]).
#[inline(always)]
fn sum1(x: &[Real], f: impl Fn(Real) -> Real) -> Real {
    sum3(x, x, x, |a, _, _| f(a))
}

/// sum_i f(x_i, y_i) over the common length (see [`sum3`]).
#[inline(always)]
fn sum2(x: &[Real], y: &[Real], f: impl Fn(Real, Real) -> Real) -> Real {
    sum3(x, y, y, |a, b, _| f(a, b))
}

/// Element-wise work over `n` elements in blocks of [`LANES`] (the last one partial): `f(i, w)` for
/// the block at offset i of width w. With [`load`] and [`store`] a block is read whole into
/// registers before it is written back, which is sound for any aliasing of the arrays involved and
/// lets the compiler vectorise the block.
#[inline(always)]
fn blockwise(n: usize, mut f: impl FnMut(usize, usize)) {
    // One call site, so that `f` is inlined; `load` and `store` branch on the width.
    let mut i = 0;
    while i < n {
        let w = LANES.min(n - i);
        f(i, w);
        i += w;
    }
}

/// The w <= LANES elements at p + i, zero-padded.
///
/// # Safety
/// p + i .. p + i + w must be readable.
#[inline(always)]
unsafe fn load(p: *const Real, i: usize, w: usize) -> [Real; LANES] {
    let mut block = [0.0; LANES];
    if w == LANES {
        block = p.add(i).cast::<[Real; LANES]>().read_unaligned();
    } else {
        ptr::copy_nonoverlapping(p.add(i), block.as_mut_ptr(), w.min(LANES));
    }
    block
}

/// Write the first w <= LANES elements of `block` to p + i.
///
/// # Safety
/// p + i .. p + i + w must be writable, and no reference to them may be alive.
#[inline(always)]
unsafe fn store(p: *mut Real, i: usize, w: usize, block: [Real; LANES]) {
    if w == LANES {
        p.add(i).cast::<[Real; LANES]>().write_unaligned(block);
    } else {
        ptr::copy_nonoverlapping(block.as_ptr(), p.add(i), w.min(LANES));
    }
}

/// `better(f(x_i), current)` folded over x from `start`, lane-wise then across lanes. For the
/// comparisons used (`>` for max, `<` for min) the result is the serial vector's exactly: picking
/// is exact and, like the serial loop, never picks a NaN candidate.
#[inline(always)]
fn extreme(x: &[Real], start: Real, f: impl Fn(Real) -> Real, better: impl Fn(Real, Real) -> bool) -> Real {
    let pick = |m: Real, v: Real| if better(v, m) { v } else { m };
    let (chunks, tail) = x.as_chunks::<LANES>();
    let mut acc = [start; LANES];
    for c in chunks {
        acc.iter_mut().zip(c).for_each(|(m, &a)| *m = pick(*m, f(a)));
    }
    let m = acc.iter().fold(start, |m, &v| pick(m, v));
    tail.iter().fold(m, |m, &a| pick(m, f(a)))
}

/// SUNDIALS' `SUNRsqrt`: 0 for arguments <= 0 (NaN stays NaN).
#[inline(always)]
fn rsqrt(v: Real) -> Real {
    if v <= 0.0 {
        0.0
    } else {
        v.sqrt()
    }
}

#[inline(always)]
fn sq(v: Real) -> Real {
    v * v
}

// ---------------------------------------------------------------------------------------------
// Constructors, destructor, utilities
// ---------------------------------------------------------------------------------------------

unsafe extern "C" fn get_vector_id(_v: N_Vector) -> N_Vector_ID {
    sundials_sys::N_Vector_ID_SUNDIALS_NVEC_CUSTOM
}

/// A vector of the same length and operations as `w`, with data only if `with_data`.
///
/// # Safety
/// `w` must be a live Rust vector.
unsafe fn clone_with(w: N_Vector, with_data: bool) -> N_Vector {
    let result = catch_unwind(AssertUnwindSafe(|| {
        // SAFETY: w is live, so is its context; the new vector's ops table is filled from w's and
        // its content is a fresh Box. NULL returns are checked.
        let v = sundials_sys::N_VNewEmpty((*w).sunctx);
        if v.is_null() {
            return ptr::null_mut();
        }
        if sundials_sys::N_VCopyOps(w, v) != 0 {
            sundials_sys::N_VFreeEmpty(v);
            return ptr::null_mut();
        }
        let len = length(w);
        let content = if with_data { owned_content(len) } else { Content { data: ptr::null_mut(), len, owned: false } };
        (*v).content = Box::into_raw(Box::new(content)).cast();
        v
    }));
    result.unwrap_or(ptr::null_mut())
}

unsafe extern "C" fn clone(w: N_Vector) -> N_Vector {
    clone_with(w, true)
}

unsafe extern "C" fn clone_empty(w: N_Vector) -> N_Vector {
    clone_with(w, false)
}

unsafe extern "C" fn destroy(v: N_Vector) {
    if v.is_null() {
        return;
    }
    free_content(v);
    // SAFETY: frees the ops table and the shell N_VNewEmpty allocated.
    sundials_sys::N_VFreeEmpty(v);
}

/// Free the content of a live Rust vector `v` (and its data if owned), leaving `content` NULL.
///
/// # Safety
/// `v` must be a live Rust vector.
unsafe fn free_content(v: N_Vector) {
    let c = (*v).content as *mut Content;
    if !c.is_null() {
        // SAFETY: content was made by Box::into_raw in `new`/`clone_with` and is freed once here;
        // owned data came from Box::<[f64]>::into_raw with this length.
        let c = Box::from_raw(c);
        if c.owned && !c.data.is_null() {
            drop(Box::from_raw(ptr::slice_from_raw_parts_mut(c.data, c.len)));
        }
        (*v).content = ptr::null_mut();
    }
}

unsafe extern "C" fn space(v: N_Vector, lrw: *mut Index, liw: *mut Index) {
    if !lrw.is_null() {
        *lrw = length(v) as Index;
    }
    if !liw.is_null() {
        *liw = 1;
    }
}

unsafe extern "C" fn get_array_pointer(v: N_Vector) -> *mut Real {
    let c = (*v).content as *const Content;
    if c.is_null() {
        ptr::null_mut()
    } else {
        (*c).data
    }
}

/// Point `v` at a caller-owned array of its length (SUNDIALS' dense difference-quotient Jacobian
/// does this with matrix columns); owned data is freed first, and the array is never freed by us.
unsafe extern "C" fn set_array_pointer(data: *mut Real, v: N_Vector) {
    let c = (*v).content as *mut Content;
    if c.is_null() || (*c).len == 0 {
        return;
    }
    if (*c).owned && !(*c).data.is_null() {
        // SAFETY: as in `destroy`.
        drop(Box::from_raw(ptr::slice_from_raw_parts_mut((*c).data, (*c).len)));
    }
    (*c).data = data;
    (*c).owned = false;
}

unsafe extern "C" fn get_length(v: N_Vector) -> Index {
    length(v) as Index
}

// ---------------------------------------------------------------------------------------------
// Standard operations
// ---------------------------------------------------------------------------------------------
//
// SAFETY (all operations below): SUNDIALS calls them with live vectors of this implementation (it
// only mixes vectors of one kind); aliasing is handled by `map1`/`map2` as the module comment says.

/// z = a x + b y with the serial vector's case analysis, so that each element is the same
/// expression: the aliased axpy cases there (z = y with b = 1, z = x with a = 1) compute the same
/// values as the unaliased ones here, since 1 * v = v and -1 * v = -v exactly.
unsafe extern "C" fn linear_sum(a: Real, x: N_Vector, b: Real, y: N_Vector, z: N_Vector) {
    if a == 1.0 && b == 1.0 {
        map2(x, y, z, |x, y| x + y)
    } else if a == 1.0 && b == -1.0 {
        map2(x, y, z, |x, y| x - y)
    } else if a == -1.0 && b == 1.0 {
        map2(x, y, z, |x, y| y - x)
    } else if a == 1.0 {
        map2(x, y, z, |x, y| b * y + x)
    } else if b == 1.0 {
        map2(x, y, z, |x, y| a * x + y)
    } else if a == -1.0 {
        map2(x, y, z, |x, y| b * y - x)
    } else if b == -1.0 {
        map2(x, y, z, |x, y| a * x - y)
    } else if a == b {
        map2(x, y, z, |x, y| a * (x + y))
    } else if a == -b {
        map2(x, y, z, |x, y| a * (x - y))
    } else {
        map2(x, y, z, |x, y| a * x + b * y)
    }
}

unsafe extern "C" fn constant(c: Real, z: N_Vector) {
    data_mut(z).fill(c);
}

unsafe extern "C" fn prod(x: N_Vector, y: N_Vector, z: N_Vector) {
    map2(x, y, z, |x, y| x * y)
}

unsafe extern "C" fn div(x: N_Vector, y: N_Vector, z: N_Vector) {
    map2(x, y, z, |x, y| x / y)
}

/// z = c x: c = 1 is a copy and c = -1 a negation in the serial vector, the same values as c x.
unsafe extern "C" fn scale(c: Real, x: N_Vector, z: N_Vector) {
    if c == 1.0 {
        if !same(x, z) {
            let (zs, xs) = (data_mut(z), data(x));
            let n = zs.len().min(xs.len());
            if let (Some(zs), Some(xs)) = (zs.get_mut(..n), xs.get(..n)) {
                zs.copy_from_slice(xs);
            }
        }
    } else {
        map1(x, z, |x| c * x)
    }
}

unsafe extern "C" fn abs(x: N_Vector, z: N_Vector) {
    map1(x, z, Real::abs)
}

unsafe extern "C" fn inv(x: N_Vector, z: N_Vector) {
    map1(x, z, |x| 1.0 / x)
}

unsafe extern "C" fn add_const(x: N_Vector, b: Real, z: N_Vector) {
    map1(x, z, |x| x + b)
}

unsafe extern "C" fn dot_prod(x: N_Vector, y: N_Vector) -> Real {
    sum2(data(x), data(y), |x, y| x * y)
}

/// max |x_i|, 0 for an empty vector (as the serial vector).
unsafe extern "C" fn max_norm(x: N_Vector) -> Real {
    extreme(data(x), 0.0, Real::abs, |v, m| v > m)
}

/// sum (x_i w_i)^2.
unsafe extern "C" fn wsqr_sum(x: N_Vector, w: N_Vector) -> Real {
    sum2(data(x), data(w), |x, w| sq(x * w))
}

/// sum over id_i > 0 of (x_i w_i)^2 (a masked term adds 0, as exact as skipping it).
unsafe extern "C" fn wsqr_sum_mask(x: N_Vector, w: N_Vector, id: N_Vector) -> Real {
    sum3(data(x), data(w), data(id), |x, w, id| if id > 0.0 { sq(x * w) } else { 0.0 })
}

unsafe extern "C" fn wrms_norm(x: N_Vector, w: N_Vector) -> Real {
    rsqrt(wsqr_sum(x, w) / parts(x).1 as Real)
}

unsafe extern "C" fn wrms_norm_mask(x: N_Vector, w: N_Vector, id: N_Vector) -> Real {
    rsqrt(wsqr_sum_mask(x, w, id) / parts(x).1 as Real)
}

/// min x_i. The serial vector reads x_0 even when empty; here an empty vector gives BIG_REAL.
unsafe extern "C" fn min(x: N_Vector) -> Real {
    match data(x).split_first() {
        Some((&first, rest)) => extreme(rest, first, |v| v, |v, m| v < m),
        None => BIG_REAL,
    }
}

unsafe extern "C" fn wl2_norm(x: N_Vector, w: N_Vector) -> Real {
    rsqrt(wsqr_sum(x, w))
}

unsafe extern "C" fn l1_norm(x: N_Vector) -> Real {
    sum1(data(x), Real::abs)
}

unsafe extern "C" fn compare(c: Real, x: N_Vector, z: N_Vector) {
    map1(x, z, |x| if x.abs() >= c { 1.0 } else { 0.0 })
}

/// z_i = 1 / x_i where x_i != 0 (z_i untouched elsewhere); false if some x_i = 0.
unsafe extern "C" fn inv_test(x: N_Vector, z: N_Vector) -> c_int {
    let mut no_zero = true;
    if same(x, z) {
        for zi in data_mut(z) {
            if *zi == 0.0 {
                no_zero = false;
            } else {
                *zi = 1.0 / *zi;
            }
        }
    } else {
        for (zi, &xi) in data_mut(z).iter_mut().zip(data(x)) {
            if xi == 0.0 {
                no_zero = false;
            } else {
                *zi = 1.0 / xi;
            }
        }
    }
    no_zero as c_int
}

/// m_i = 1 where x_i violates constraint c_i (|c| = 2: x > 0, |c| = 1: x >= 0, sign of c), else 0.
/// IDA and CVODE call it after every Newton solve when constraints are set; branch-free, in blocks
/// (sound for any aliasing of c, x and m: [`blockwise`]).
unsafe extern "C" fn constr_mask(c: N_Vector, x: N_Vector, m: N_Vector) -> c_int {
    let ((cp, cn), (xp, xn), (mp, mn)) = (parts(c), parts(x), parts(m));
    let mut violated = false;
    blockwise(cn.min(xn).min(mn), |i, w| {
        // SAFETY: the block lies within all three arrays.
        let (cb, xb) = (load(cp, i, w), load(xp, i, w));
        let mut bad = [false; LANES];
        for ((b, &c), &x) in bad.iter_mut().zip(&cb).zip(&xb) {
            let (strict, loose, p) = (c.abs() > 1.5, c.abs() > 0.5, x * c);
            *b = (c != 0.0) & ((strict & (p <= 0.0)) | (loose & (p < 0.0)));
        }
        // Padding lanes have c = 0: never violated.
        violated |= bad.iter().fold(false, |a, &b| a | b);
        // SAFETY: as above; no reference to m's data is alive.
        store(mp, i, w, bad.map(|b| b as u8 as Real));
    });
    (!violated) as c_int
}

/// min over denom_i != 0 of num_i / denom_i, BIG_REAL if there is none; sequential, with the serial
/// vector's `SUNMIN(min, q)` (which, unlike `N_VMin`, lets a NaN quotient through).
unsafe extern "C" fn min_quotient(num: N_Vector, denom: N_Vector) -> Real {
    let mut min: Option<Real> = None;
    for (&n, &d) in data(num).iter().zip(data(denom)) {
        if d != 0.0 {
            let q = n / d;
            min = Some(match min {
                Some(m) if m < q => m,
                _ => q,
            });
        }
    }
    min.unwrap_or(BIG_REAL)
}

// ---------------------------------------------------------------------------------------------
// Fused and vector-array operations: the generic layer's fallback loops (see the module comment),
// each pass a vectorised kernel above.
// ---------------------------------------------------------------------------------------------

/// `n` as a length if it is at least 1 and `v` is not null (a checked conversion, no cast).
#[inline(always)]
fn count<T>(n: c_int, v: *mut T) -> Option<usize> {
    usize::try_from(n).ok().filter(|&n| n >= 1 && !v.is_null())
}

/// The `n` vectors at `v`, or None for a null array or n < 1 (SUNDIALS' -1 return).
///
/// # Safety
/// A non-null `v` must point to at least `n` vectors.
#[inline(always)]
unsafe fn vectors<'a>(n: c_int, v: *mut N_Vector) -> Option<&'a [N_Vector]> {
    count(n, v).map(|n| std::slice::from_raw_parts(v, n))
}

#[inline(always)]
unsafe fn reals<'a>(n: c_int, v: *mut Real) -> Option<&'a [Real]> {
    count(n, v).map(|n| std::slice::from_raw_parts(v, n))
}

#[inline(always)]
unsafe fn reals_mut<'a>(n: c_int, v: *mut Real) -> Option<&'a mut [Real]> {
    count(n, v).map(|n| std::slice::from_raw_parts_mut(v, n))
}

/// z = sum c_i X_i as z = c_0 X_0, then z = z + c_i X_i for i = 1, 2, ... (the axpy of the
/// fallback loop). The first two terms go in one pass, (c_0 x_0) + (c_1 x_1) being the same rounding,
/// unless X_1 is z, which must see z = c_0 X_0 first.
unsafe extern "C" fn linear_combination(nvec: c_int, c: *mut Real, x: *mut N_Vector, z: N_Vector) -> c_int {
    let (Some(c), Some(x)) = (reals(nvec, c), vectors(nvec, x)) else {
        return -1;
    };
    let mut terms = c.iter().copied().zip(x.iter().copied()).peekable();
    let Some((c0, x0)) = terms.next() else {
        return -1;
    };
    match terms.peek() {
        Some(&(c1, x1)) if !same(x1, z) => {
            map2(x0, x1, z, |a, b| c0 * a + c1 * b);
            terms.next();
        }
        _ => scale(c0, x0, z),
    }
    for (ci, xi) in terms {
        map2(xi, z, z, |x, z| z + ci * x);
    }
    0
}

/// Z_i = a_i x + Y_i, one pass per i (x may be some Z_j, which later passes then see updated, as in
/// the fallback loop).
unsafe extern "C" fn scale_add_multi(
    nvec: c_int,
    a: *mut Real,
    x: N_Vector,
    y: *mut N_Vector,
    z: *mut N_Vector,
) -> c_int {
    let (Some(a), Some(y), Some(z)) = (reals(nvec, a), vectors(nvec, y), vectors(nvec, z)) else {
        return -1;
    };
    for ((&ai, &yi), &zi) in a.iter().zip(y).zip(z) {
        linear_sum(ai, x, 1.0, yi, zi);
    }
    0
}

unsafe extern "C" fn dot_prod_multi(nvec: c_int, x: N_Vector, y: *mut N_Vector, dots: *mut Real) -> c_int {
    let (Some(y), Some(dots)) = (vectors(nvec, y), reals_mut(nvec, dots)) else {
        return -1;
    };
    for (d, &yi) in dots.iter_mut().zip(y) {
        *d = dot_prod(x, yi);
    }
    0
}

unsafe extern "C" fn linear_sum_vector_array(
    nvec: c_int,
    a: Real,
    x: *mut N_Vector,
    b: Real,
    y: *mut N_Vector,
    z: *mut N_Vector,
) -> c_int {
    let (Some(x), Some(y), Some(z)) = (vectors(nvec, x), vectors(nvec, y), vectors(nvec, z)) else {
        return -1;
    };
    for ((&xi, &yi), &zi) in x.iter().zip(y).zip(z) {
        linear_sum(a, xi, b, yi, zi);
    }
    0
}

unsafe extern "C" fn scale_vector_array(nvec: c_int, c: *mut Real, x: *mut N_Vector, z: *mut N_Vector) -> c_int {
    let (Some(c), Some(x), Some(z)) = (reals(nvec, c), vectors(nvec, x), vectors(nvec, z)) else {
        return -1;
    };
    for ((&ci, &xi), &zi) in c.iter().zip(x).zip(z) {
        scale(ci, xi, zi);
    }
    0
}

unsafe extern "C" fn const_vector_array(nvec: c_int, c: Real, z: *mut N_Vector) -> c_int {
    let Some(z) = vectors(nvec, z) else {
        return -1;
    };
    for &zi in z {
        constant(c, zi);
    }
    0
}

unsafe extern "C" fn wrms_norm_vector_array(
    nvec: c_int,
    x: *mut N_Vector,
    w: *mut N_Vector,
    norms: *mut Real,
) -> c_int {
    let (Some(x), Some(w), Some(norms)) = (vectors(nvec, x), vectors(nvec, w), reals_mut(nvec, norms)) else {
        return -1;
    };
    for ((n, &xi), &wi) in norms.iter_mut().zip(x).zip(w) {
        *n = wrms_norm(xi, wi);
    }
    0
}

unsafe extern "C" fn wrms_norm_mask_vector_array(
    nvec: c_int,
    x: *mut N_Vector,
    w: *mut N_Vector,
    id: N_Vector,
    norms: *mut Real,
) -> c_int {
    let (Some(x), Some(w), Some(norms)) = (vectors(nvec, x), vectors(nvec, w), reals_mut(nvec, norms)) else {
        return -1;
    };
    for ((n, &xi), &wi) in norms.iter_mut().zip(x).zip(w) {
        *n = wrms_norm_mask(xi, wi, id);
    }
    0
}

#[cfg(test)]
mod tests;

#[cfg(test)]
mod miri;
