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
mod tests {
    //! Every operation against SUNDIALS' serial vector on the same random data, through SUNDIALS'
    //! generic `N_V*` entry points (as the integrators call them), including aliased arguments.

    use super::super::context::Context;
    use super::*;
    use sundials_sys as s;

    const LENGTHS: [usize; 7] = [0, 1, 7, 8, 9, 17, 1000];

    use crate::sundials::test_rng::Lcg;

    /// Mostly uniform in (-2, 2), with exact 0, +-1, +-0.5 and +-2 mixed in for the special cases.
    fn value(rng: &mut Lcg) -> f64 {
        let special = [0.0, 1.0, -1.0, 0.5, -0.5, 2.0, -2.0];
        if rng.next() < 0.15 {
            special[rng.below(special.len())]
        } else {
            4.0 * rng.next() - 2.0
        }
    }

    /// The same data in a serial and a Rust vector.
    struct Pair {
        serial: N_Vector,
        rust: N_Vector,
    }

    /// Run `op` on the serial vectors, then on the Rust ones: `op` gets the accessor of one kind.
    fn on_both(mut op: impl FnMut(&dyn Fn(&Pair) -> N_Vector)) {
        op(&|p| p.serial);
        op(&|p| p.rust);
    }

    impl Pair {
        fn new(ctx: &Context, values: &[f64]) -> Self {
            // SAFETY: live context; the data is written through the array pointers, of this length.
            unsafe {
                let serial = s::N_VNew_Serial(values.len() as _, ctx.raw());
                let rust = new(ctx.raw(), values.len());
                assert!(!serial.is_null() && !rust.is_null());
                let p = Self { serial, rust };
                if !values.is_empty() {
                    std::slice::from_raw_parts_mut(s::N_VGetArrayPointer(serial), values.len()).copy_from_slice(values);
                    std::slice::from_raw_parts_mut(s::N_VGetArrayPointer(rust), values.len()).copy_from_slice(values);
                }
                p
            }
        }

        fn random(ctx: &Context, rng: &mut Lcg, n: usize) -> Self {
            Self::new(ctx, &(0..n).map(|_| value(rng)).collect::<Vec<_>>())
        }

        fn values(v: N_Vector) -> Vec<f64> {
            // SAFETY: a live vector of either kind; the serial vector of length 0 has no array.
            unsafe {
                let n = s::N_VGetLength(v) as usize;
                let p = s::N_VGetArrayPointer(v);
                if n == 0 || p.is_null() {
                    Vec::new()
                } else {
                    std::slice::from_raw_parts(p, n).to_vec()
                }
            }
        }

        /// Both vectors hold bitwise the same values.
        fn assert_same(&self, what: &str) {
            let (a, b) = (Self::values(self.serial), Self::values(self.rust));
            assert_eq!(a.len(), b.len(), "{what}: lengths");
            for (i, (x, y)) in a.iter().zip(&b).enumerate() {
                assert!(x.to_bits() == y.to_bits(), "{what}: element {i} of {}: serial {x:e}, rust {y:e}", a.len());
            }
        }
    }

    impl Drop for Pair {
        fn drop(&mut self) {
            // SAFETY: both were created in `new` and are destroyed once.
            unsafe {
                s::N_VDestroy(self.serial);
                s::N_VDestroy(self.rust);
            }
        }
    }

    /// Equal to round-off: relative 1e-14 of the scale.
    fn assert_close(serial: f64, rust: f64, scale: f64, what: &str) {
        let ok =
            (serial.is_nan() && rust.is_nan()) || (serial - rust).abs() <= 1e-14 * scale.abs().max(f64::MIN_POSITIVE);
        assert!(ok, "{what}: serial {serial:e}, rust {rust:e}");
    }

    fn exact(serial: f64, rust: f64, what: &str) {
        assert!(serial.to_bits() == rust.to_bits(), "{what}: serial {serial:e}, rust {rust:e}");
    }

    pub(super) const COEFFICIENTS: [(f64, f64); 14] = [
        (1.0, 1.0),
        (1.0, -1.0),
        (-1.0, 1.0),
        (-1.0, -1.0),
        (1.0, 0.3),
        (0.3, 1.0),
        (-1.0, 0.3),
        (0.3, -1.0),
        (0.7, 0.7),
        (0.7, -0.7),
        (0.3, 2.5),
        (0.0, 2.5),
        (2.5, 0.0),
        (0.0, 0.0),
    ];

    #[test]
    #[cfg_attr(miri, ignore = "calls SUNDIALS (C), which Miri cannot run; see the miri module")]
    fn the_vector_is_custom_and_clones_keep_its_kind() {
        let ctx = Context::new().unwrap();
        // SAFETY: live context and vectors, destroyed once.
        unsafe {
            let v = new(ctx.raw(), 5);
            assert_eq!(s::N_VGetVectorID(v), s::N_Vector_ID_SUNDIALS_NVEC_CUSTOM);
            assert_eq!(s::N_VGetLength(v), 5);
            let (mut lrw, mut liw) = (0, 0);
            s::N_VSpace(v, &mut lrw, &mut liw);
            assert_eq!((lrw, liw), (5, 1));
            let w = s::N_VClone(v);
            assert_eq!(s::N_VGetVectorID(w), s::N_Vector_ID_SUNDIALS_NVEC_CUSTOM);
            assert_eq!(Pair::values(w), vec![0.0; 5]);
            assert_ne!(s::N_VGetArrayPointer(w), s::N_VGetArrayPointer(v));
            let e = s::N_VCloneEmpty(v);
            assert!(s::N_VGetArrayPointer(e).is_null());
            assert_eq!(s::N_VGetLength(e), 5);
            // Operations on it see no data (rather than reading a null array)...
            s::N_VConst(1.0, e);
            assert_eq!(s::N_VMaxNorm(e), 0.0);
            // ...and a clone of it has data of its length.
            let f = s::N_VClone(e);
            assert_eq!(Pair::values(f), vec![0.0; 5]);
            s::N_VDestroy(f);
            // An empty clone given an array reads and writes it, and does not free it.
            let mut borrowed = [1.0, -2.0, 3.0, -4.0, 5.0];
            s::N_VSetArrayPointer(borrowed.as_mut_ptr(), e);
            assert_eq!(s::N_VMaxNorm(e), 5.0);
            s::N_VScale(2.0, e, e);
            s::N_VDestroy(e);
            assert_eq!(borrowed, [2.0, -4.0, 6.0, -8.0, 10.0]);
            // Zero-length vectors work too.
            let z = new(ctx.raw(), 0);
            let z2 = s::N_VClone(z);
            s::N_VConst(1.0, z2);
            assert_eq!(s::N_VMaxNorm(z2), 0.0);
            assert_eq!(s::N_VMin(z2), BIG_REAL);
            for x in [v, w, z, z2] {
                s::N_VDestroy(x);
            }
        }
    }

    #[test]
    #[cfg_attr(miri, ignore = "calls SUNDIALS (C), which Miri cannot run; see the miri module")]
    fn element_wise_operations_match_the_serial_vector_exactly() {
        let ctx = Context::new().unwrap();
        let mut rng = Lcg(20240607);
        for n in LENGTHS {
            // SAFETY: live vectors of equal length, of one kind per call.
            unsafe {
                for (a, b) in COEFFICIENTS {
                    let (x, y, z) = (
                        Pair::random(&ctx, &mut rng, n),
                        Pair::random(&ctx, &mut rng, n),
                        Pair::new(&ctx, &vec![9.0; n]),
                    );
                    on_both(|v| s::N_VLinearSum(a, v(&x), b, v(&y), v(&z)));
                    z.assert_same(&format!("linear sum a={a} b={b} n={n}"));
                    // Aliased: z = x, z = y, and x = y = z.
                    on_both(|v| s::N_VLinearSum(a, v(&x), b, v(&y), v(&x)));
                    x.assert_same(&format!("linear sum into x a={a} b={b} n={n}"));
                    on_both(|v| s::N_VLinearSum(a, v(&x), b, v(&y), v(&y)));
                    y.assert_same(&format!("linear sum into y a={a} b={b} n={n}"));
                    on_both(|v| s::N_VLinearSum(a, v(&y), b, v(&y), v(&y)));
                    y.assert_same(&format!("linear sum y, y into y a={a} b={b} n={n}"));
                    on_both(|v| s::N_VLinearSum(a, v(&x), b, v(&x), v(&z)));
                    z.assert_same(&format!("linear sum x, x into z a={a} b={b} n={n}"));
                }
                for c in [1.0, -1.0, 0.0, 0.3, -2.5] {
                    let (x, z) = (Pair::random(&ctx, &mut rng, n), Pair::new(&ctx, &vec![9.0; n]));
                    on_both(|v| s::N_VScale(c, v(&x), v(&z)));
                    z.assert_same(&format!("scale c={c} n={n}"));
                    on_both(|v| s::N_VScale(c, v(&x), v(&x)));
                    x.assert_same(&format!("scale in place c={c} n={n}"));
                    on_both(|v| s::N_VConst(c, v(&z)));
                    z.assert_same(&format!("const c={c} n={n}"));
                    let x = Pair::random(&ctx, &mut rng, n);
                    on_both(|v| s::N_VAddConst(v(&x), c, v(&z)));
                    z.assert_same(&format!("add const c={c} n={n}"));
                    on_both(|v| s::N_VAddConst(v(&x), c, v(&x)));
                    x.assert_same(&format!("add const in place c={c} n={n}"));
                    let x = Pair::random(&ctx, &mut rng, n);
                    on_both(|v| s::N_VCompare(c.abs(), v(&x), v(&z)));
                    z.assert_same(&format!("compare c={c} n={n}"));
                    on_both(|v| s::N_VCompare(c.abs(), v(&x), v(&x)));
                    x.assert_same(&format!("compare in place c={c} n={n}"));
                }
                type Binary = unsafe extern "C" fn(N_Vector, N_Vector, N_Vector);
                for (name, op) in [("prod", s::N_VProd as Binary), ("div", s::N_VDiv as Binary)] {
                    let (x, y, z) = (
                        Pair::random(&ctx, &mut rng, n),
                        Pair::random(&ctx, &mut rng, n),
                        Pair::new(&ctx, &vec![9.0; n]),
                    );
                    // No zero divisors: Inf and NaN patterns are not what is being compared here.
                    on_both(|v| s::N_VAbs(v(&y), v(&y)));
                    on_both(|v| s::N_VAddConst(v(&y), 0.25, v(&y)));
                    on_both(|v| op(v(&x), v(&y), v(&z)));
                    z.assert_same(&format!("{name} n={n}"));
                    on_both(|v| op(v(&x), v(&y), v(&x)));
                    x.assert_same(&format!("{name} into x n={n}"));
                    on_both(|v| op(v(&x), v(&y), v(&y)));
                    y.assert_same(&format!("{name} into y n={n}"));
                    on_both(|v| op(v(&y), v(&y), v(&y)));
                    y.assert_same(&format!("{name} y, y into y n={n}"));
                }
                type Unary = unsafe extern "C" fn(N_Vector, N_Vector);
                for (name, op) in [("abs", s::N_VAbs as Unary), ("inv", s::N_VInv as Unary)] {
                    let (x, z) = (Pair::random(&ctx, &mut rng, n), Pair::new(&ctx, &vec![9.0; n]));
                    on_both(|v| op(v(&x), v(&z)));
                    z.assert_same(&format!("{name} n={n}"));
                    on_both(|v| op(v(&x), v(&x)));
                    x.assert_same(&format!("{name} in place n={n}"));
                }
                // InvTest leaves z untouched where x = 0 (the data has exact zeros).
                let (x, z) = (Pair::random(&ctx, &mut rng, n), Pair::new(&ctx, &vec![9.0; n]));
                assert_eq!(s::N_VInvTest(x.serial, z.serial), s::N_VInvTest(x.rust, z.rust), "inv test n={n}");
                z.assert_same(&format!("inv test n={n}"));
                assert_eq!(s::N_VInvTest(x.serial, x.serial), s::N_VInvTest(x.rust, x.rust), "inv test in place n={n}");
                x.assert_same(&format!("inv test in place n={n}"));
                let ones = Pair::new(&ctx, &vec![1.0; n]);
                assert_eq!(s::N_VInvTest(ones.serial, z.serial), s::N_VInvTest(ones.rust, z.rust));
                // Constraints c in {0, +-0.5 -> none, +-1, +-2} against x of both signs and zeros.
                let c: Vec<f64> = (0..n).map(|i| [0.0, 1.0, -1.0, 2.0, -2.0][i % 5]).collect();
                let (c, x, m) = (Pair::new(&ctx, &c), Pair::random(&ctx, &mut rng, n), Pair::new(&ctx, &vec![9.0; n]));
                assert_eq!(s::N_VConstrMask(c.serial, x.serial, m.serial), s::N_VConstrMask(c.rust, x.rust, m.rust));
                m.assert_same(&format!("constraint mask n={n}"));
                let positive = Pair::new(&ctx, &vec![1.0; n]);
                assert_eq!(
                    s::N_VConstrMask(c.serial, positive.serial, m.serial),
                    s::N_VConstrMask(c.rust, positive.rust, m.rust)
                );
                m.assert_same(&format!("constraint mask, satisfied, n={n}"));
            }
        }
    }

    /// gamma_k = k u / (1 - k u), u = 2^-53 (Higham, *Accuracy and Stability of Numerical
    /// Algorithms*, section 3.1).
    fn gamma(k: usize) -> f64 {
        let ku = k as f64 * f64::EPSILON / 2.0;
        ku / (1.0 - ku)
    }

    /// Two sums of the same n computed terms t_i in different orders: each lies within
    /// gamma_{n-1} sum |t_i| of the exact sum of the t_i (recursive summation, Higham (4.4); the
    /// lane sum's own bound, gamma_{n/8 + 6}, is smaller), so they differ by at most
    /// 2 gamma_{n-1} sum |t_i|, i.e. relatively by 2 gamma_{n-1} kappa with kappa = sum |t_i| / |sum t_i|
    /// the sum's condition number.
    fn sums_agree(serial: f64, rust: f64, terms: impl Iterator<Item = f64>, what: &str) {
        let (n, abs_sum) = terms.fold((0, 0.0), |(n, s), t: f64| (n + 1, s + t.abs()));
        let bound = 2.0 * gamma(n.max(1)) * abs_sum * (1.0 + gamma(n.max(1)));
        assert!((serial - rust).abs() <= bound, "{what}: serial {serial:e}, rust {rust:e}, bound {bound:e}");
    }

    /// Norms sqrt(S / n) (or sqrt S) of sums S of n non-negative terms: the sums agree relatively to
    /// 2 gamma_{n-1} (condition 1), which the square root halves, plus a rounding each of the
    /// division and the root in either: relatively (gamma_n + 4u).
    fn norms_agree(serial: f64, rust: f64, n: usize, what: &str) {
        let bound = (gamma(n.max(1)) + 2.0 * f64::EPSILON) * serial.max(rust);
        // (An empty vector's norm is 0 / 0 in both.)
        let ok = (serial - rust).abs() <= bound || (n == 0 && serial.is_nan() && rust.is_nan());
        assert!(ok, "{what}: serial {serial:e}, rust {rust:e}, bound {bound:e}");
    }

    #[test]
    #[cfg_attr(miri, ignore = "calls SUNDIALS (C), which Miri cannot run; see the miri module")]
    fn reductions_agree_with_the_serial_vector_to_their_rounding_bound() {
        let ctx = Context::new().unwrap();
        let mut rng = Lcg(7);
        for n in LENGTHS {
            // SAFETY: live vectors of equal length, of one kind per call.
            unsafe {
                let (x, y, w) =
                    (Pair::random(&ctx, &mut rng, n), Pair::random(&ctx, &mut rng, n), Pair::random(&ctx, &mut rng, n));
                let id = Pair::new(&ctx, &(0..n).map(|i| [1.0, 0.0, -1.0, 1.0][i % 4]).collect::<Vec<_>>());
                let (xv, yv, wv, idv) =
                    (Pair::values(x.serial), Pair::values(y.serial), Pair::values(w.serial), Pair::values(id.serial));
                let products = || xv.iter().zip(&yv).map(|(a, b)| a * b);
                let squares = || xv.iter().zip(&wv).map(|(a, b)| (a * b) * (a * b));
                let masked = || squares().zip(&idv).map(|(t, &m)| if m > 0.0 { t } else { 0.0 });
                let what = |op: &str| format!("{op} n={n}");
                sums_agree(s::N_VDotProd(x.serial, y.serial), s::N_VDotProd(x.rust, y.rust), products(), &what("dot"));
                let sq = s::N_VWSqrSumLocal(x.serial, w.serial);
                sums_agree(sq, s::N_VWSqrSumLocal(x.rust, w.rust), squares(), &what("weighted square sum"));
                let sqm = s::N_VWSqrSumMaskLocal(x.serial, w.serial, id.serial);
                sums_agree(sqm, s::N_VWSqrSumMaskLocal(x.rust, w.rust, id.rust), masked(), &what("masked square sum"));
                let norm = s::N_VWrmsNorm(x.serial, w.serial);
                norms_agree(norm, s::N_VWrmsNorm(x.rust, w.rust), n, &what("wrms norm"));
                let masked_norm = s::N_VWrmsNormMask(x.serial, w.serial, id.serial);
                norms_agree(masked_norm, s::N_VWrmsNormMask(x.rust, w.rust, id.rust), n, &what("masked wrms norm"));
                let l2 = s::N_VWL2Norm(x.serial, w.serial);
                norms_agree(l2, s::N_VWL2Norm(x.rust, w.rust), n, &what("wl2 norm"));
                let l1 = s::N_VL1Norm(x.serial);
                sums_agree(l1, s::N_VL1Norm(x.rust), xv.iter().copied(), &what("l1 norm"));
                // Extremes are exact.
                exact(s::N_VMaxNorm(x.serial), s::N_VMaxNorm(x.rust), &what("max norm"));
                if n > 0 {
                    // (The serial vector reads x[0] even when empty.)
                    exact(s::N_VMin(x.serial), s::N_VMin(x.rust), &what("min"));
                    exact(s::N_VMinLocal(x.serial), s::N_VMinLocal(x.rust), &what("min local"));
                }
                exact(s::N_VMinQuotient(x.serial, y.serial), s::N_VMinQuotient(x.rust, y.rust), &what("min quotient"));
                let zeros = Pair::new(&ctx, &vec![0.0; n]);
                exact(
                    s::N_VMinQuotient(x.serial, zeros.serial),
                    s::N_VMinQuotient(x.rust, zeros.rust),
                    &what("min quotient, no denominator"),
                );
                // Aliased reductions.
                let xx = s::N_VDotProd(x.serial, x.serial);
                sums_agree(xx, s::N_VDotProd(x.rust, x.rust), xv.iter().map(|a| a * a), &what("dot x x"));
                let nx = s::N_VWrmsNorm(x.serial, x.serial);
                norms_agree(nx, s::N_VWrmsNorm(x.rust, x.rust), n, &what("wrms norm x x"));
                // The local versions are the global ones.
                exact(s::N_VDotProdLocal(x.rust, y.rust), s::N_VDotProd(x.rust, y.rust), &what("dot local"));
                exact(s::N_VMaxNormLocal(x.serial), s::N_VMaxNormLocal(x.rust), &what("max norm local"));
                exact(s::N_VL1NormLocal(x.rust), s::N_VL1Norm(x.rust), &what("l1 local"));
            }
        }
    }

    /// The serial vector's fused operations enabled (otherwise SUNDIALS' generic fallback runs).
    fn fused(p: &Pair) -> &Pair {
        // SAFETY: a live serial vector.
        assert_eq!(unsafe { s::N_VEnableFusedOps_Serial(p.serial, 1) }, 0);
        p
    }

    #[test]
    #[cfg_attr(miri, ignore = "calls SUNDIALS (C), which Miri cannot run; see the miri module")]
    fn fused_and_array_operations_match_the_serial_vector() {
        let ctx = Context::new().unwrap();
        let mut rng = Lcg(99);
        for n in LENGTHS {
            for nvec in 1..=6 {
                for fused_serial in [false, true] {
                    // SAFETY: live vectors of equal length; arrays of nvec handles and coefficients.
                    unsafe {
                        let mk = |rng: &mut Lcg| {
                            let p = Pair::random(&ctx, rng, n);
                            if fused_serial {
                                fused(&p);
                            }
                            p
                        };
                        let xs: Vec<Pair> = (0..nvec).map(|_| mk(&mut rng)).collect();
                        let ys: Vec<Pair> = (0..nvec).map(|_| mk(&mut rng)).collect();
                        let zs: Vec<Pair> = (0..nvec).map(|_| mk(&mut rng)).collect();
                        let handles = |v: &[Pair], serial: bool| -> Vec<N_Vector> {
                            v.iter().map(|p| if serial { p.serial } else { p.rust }).collect()
                        };
                        let mut c: Vec<f64> = (0..nvec).map(|i| [1.0, -1.0, 0.3, 0.7, 0.7, -2.5][i]).collect();
                        let z = mk(&mut rng);
                        let what = |op: &str| format!("{op} nvec={nvec} n={n} serial fused={fused_serial}");
                        // With fused ops the serial vector computes a (x + y) for two equal
                        // coefficients where the fallback (and we) compute a x + a y.
                        let same_as_fallback = !fused_serial || nvec != 2;
                        let check = |p: &Pair, op: &str| {
                            if same_as_fallback {
                                p.assert_same(&what(op));
                            } else {
                                for (a, b) in Pair::values(p.serial).iter().zip(Pair::values(p.rust)) {
                                    assert_close(*a, b, a.abs().max(1.0) * 4.0, &what(op));
                                }
                            }
                        };
                        let (mut xs_s, mut xs_r) = (handles(&xs, true), handles(&xs, false));
                        assert_eq!(
                            s::N_VLinearCombination(nvec as c_int, c.as_mut_ptr(), xs_s.as_mut_ptr(), z.serial),
                            0
                        );
                        assert_eq!(
                            s::N_VLinearCombination(nvec as c_int, c.as_mut_ptr(), xs_r.as_mut_ptr(), z.rust),
                            0
                        );
                        check(&z, "linear combination");
                        // z = X[0] (and z = X[1]) aliased. With X[1] = z the fallback's second
                        // term reads z = c0 X0 (it overwrote z first), the serial vector's fused
                        // nvec = 2 case (N_VLinearSum) the original z: not comparable.
                        for alias in [0, 1].into_iter().filter(|&k| k < nvec && (k == 0 || same_as_fallback)) {
                            let (mut a_s, mut a_r) = (xs_s.clone(), xs_r.clone());
                            a_s[alias] = z.serial;
                            a_r[alias] = z.rust;
                            s::N_VLinearCombination(nvec as c_int, c.as_mut_ptr(), a_s.as_mut_ptr(), z.serial);
                            s::N_VLinearCombination(nvec as c_int, c.as_mut_ptr(), a_r.as_mut_ptr(), z.rust);
                            check(&z, &format!("linear combination with X[{alias}] = z"));
                        }
                        // Z_i = c_i x + Y_i, and Y_i += c_i x (Z = Y).
                        let (mut ys_s, mut ys_r, mut zs_s, mut zs_r) =
                            (handles(&ys, true), handles(&ys, false), handles(&zs, true), handles(&zs, false));
                        let x = &xs[0];
                        s::N_VScaleAddMulti(
                            nvec as c_int,
                            c.as_mut_ptr(),
                            x.serial,
                            ys_s.as_mut_ptr(),
                            zs_s.as_mut_ptr(),
                        );
                        s::N_VScaleAddMulti(
                            nvec as c_int,
                            c.as_mut_ptr(),
                            x.rust,
                            ys_r.as_mut_ptr(),
                            zs_r.as_mut_ptr(),
                        );
                        zs.iter().for_each(|p| p.assert_same(&what("scale add multi")));
                        s::N_VScaleAddMulti(
                            nvec as c_int,
                            c.as_mut_ptr(),
                            x.serial,
                            ys_s.as_mut_ptr(),
                            ys_s.as_mut_ptr(),
                        );
                        s::N_VScaleAddMulti(
                            nvec as c_int,
                            c.as_mut_ptr(),
                            x.rust,
                            ys_r.as_mut_ptr(),
                            ys_r.as_mut_ptr(),
                        );
                        ys.iter().for_each(|p| p.assert_same(&what("scale add multi, Z = Y")));
                        // Dot products and norms of many vectors.
                        let (mut d_s, mut d_r) = (vec![0.0; nvec], vec![0.0; nvec]);
                        s::N_VDotProdMulti(nvec as c_int, x.serial, ys_s.as_mut_ptr(), d_s.as_mut_ptr());
                        s::N_VDotProdMulti(nvec as c_int, x.rust, ys_r.as_mut_ptr(), d_r.as_mut_ptr());
                        let xv = Pair::values(x.serial);
                        for (i, (a, b)) in d_s.iter().zip(&d_r).enumerate() {
                            let terms = xv.iter().zip(Pair::values(ys_s[i])).map(|(a, b)| a * b).collect::<Vec<_>>();
                            sums_agree(*a, *b, terms.into_iter(), &what(&format!("dot prod multi {i}")));
                        }
                        let id = Pair::new(&ctx, &(0..n).map(|i| [1.0, 0.0][i % 2]).collect::<Vec<_>>());
                        s::N_VWrmsNormVectorArray(
                            nvec as c_int,
                            xs_s.as_mut_ptr(),
                            ys_s.as_mut_ptr(),
                            d_s.as_mut_ptr(),
                        );
                        s::N_VWrmsNormVectorArray(
                            nvec as c_int,
                            xs_r.as_mut_ptr(),
                            ys_r.as_mut_ptr(),
                            d_r.as_mut_ptr(),
                        );
                        d_s.iter().zip(&d_r).for_each(|(a, b)| norms_agree(*a, *b, n, &what("wrms norm array")));
                        s::N_VWrmsNormMaskVectorArray(
                            nvec as c_int,
                            xs_s.as_mut_ptr(),
                            ys_s.as_mut_ptr(),
                            id.serial,
                            d_s.as_mut_ptr(),
                        );
                        s::N_VWrmsNormMaskVectorArray(
                            nvec as c_int,
                            xs_r.as_mut_ptr(),
                            ys_r.as_mut_ptr(),
                            id.rust,
                            d_r.as_mut_ptr(),
                        );
                        d_s.iter().zip(&d_r).for_each(|(a, b)| norms_agree(*a, *b, n, &what("masked wrms norm array")));
                        // Array versions of linear sum, scale and const, with Z = Y and Z = X.
                        for (a, b) in COEFFICIENTS {
                            s::N_VLinearSumVectorArray(
                                nvec as c_int,
                                a,
                                xs_s.as_mut_ptr(),
                                b,
                                ys_s.as_mut_ptr(),
                                zs_s.as_mut_ptr(),
                            );
                            s::N_VLinearSumVectorArray(
                                nvec as c_int,
                                a,
                                xs_r.as_mut_ptr(),
                                b,
                                ys_r.as_mut_ptr(),
                                zs_r.as_mut_ptr(),
                            );
                            zs.iter().for_each(|p| p.assert_same(&what(&format!("linear sum array a={a} b={b}"))));
                            s::N_VLinearSumVectorArray(
                                nvec as c_int,
                                a,
                                xs_s.as_mut_ptr(),
                                b,
                                zs_s.as_mut_ptr(),
                                zs_s.as_mut_ptr(),
                            );
                            s::N_VLinearSumVectorArray(
                                nvec as c_int,
                                a,
                                xs_r.as_mut_ptr(),
                                b,
                                zs_r.as_mut_ptr(),
                                zs_r.as_mut_ptr(),
                            );
                            zs.iter()
                                .for_each(|p| p.assert_same(&what(&format!("linear sum array, Z = Y, a={a} b={b}"))));
                        }
                        s::N_VScaleVectorArray(nvec as c_int, c.as_mut_ptr(), xs_s.as_mut_ptr(), zs_s.as_mut_ptr());
                        s::N_VScaleVectorArray(nvec as c_int, c.as_mut_ptr(), xs_r.as_mut_ptr(), zs_r.as_mut_ptr());
                        zs.iter().for_each(|p| p.assert_same(&what("scale array")));
                        s::N_VScaleVectorArray(nvec as c_int, c.as_mut_ptr(), zs_s.as_mut_ptr(), zs_s.as_mut_ptr());
                        s::N_VScaleVectorArray(nvec as c_int, c.as_mut_ptr(), zs_r.as_mut_ptr(), zs_r.as_mut_ptr());
                        zs.iter().for_each(|p| p.assert_same(&what("scale array in place")));
                        s::N_VConstVectorArray(nvec as c_int, 0.3, zs_s.as_mut_ptr());
                        s::N_VConstVectorArray(nvec as c_int, 0.3, zs_r.as_mut_ptr());
                        zs.iter().for_each(|p| p.assert_same(&what("const array")));
                    }
                }
            }
        }
    }

    #[test]
    #[cfg_attr(miri, ignore = "calls SUNDIALS (C), which Miri cannot run; see the miri module")]
    fn array_operations_reject_an_empty_array() {
        // SAFETY: null arrays with nvec = 0 are never dereferenced.
        unsafe {
            assert_eq!(linear_combination(0, ptr::null_mut(), ptr::null_mut(), ptr::null_mut()), -1);
            assert_eq!(const_vector_array(0, 1.0, ptr::null_mut()), -1);
            assert_eq!(dot_prod_multi(0, ptr::null_mut(), ptr::null_mut(), ptr::null_mut()), -1);
        }
    }
}

#[cfg(test)]
mod miri {
    //! The operations on vectors whose shell and ops table are Rust allocations too, so that Miri
    //! (which cannot call C) runs them and checks every raw access and aliased argument for
    //! undefined behaviour: `cargo +nightly miri test --lib sundials::rust_vector::miri`. Results are
    //! checked against plain loops over `Vec`s (the serial-vector comparison is in `tests`).

    use super::*;
    use sundials_sys::{_generic_N_Vector, _generic_N_Vector_Ops};

    /// Lengths around the 8 lanes of the max/min reductions.
    const LENGTHS: [usize; 4] = [0, 1, 9, 17];

    /// A Rust vector made without SUNDIALS: shell and ops table from `Box::into_raw`.
    struct Shell(N_Vector);

    impl Shell {
        fn new(values: &[f64]) -> Self {
            // SAFETY: both structs are plain C data for which all-zero is valid (NULL pointers, None
            // function pointers); the shell points at the leaked ops table and a fresh content.
            unsafe {
                let ops: *mut _generic_N_Vector_Ops = Box::into_raw(Box::new(std::mem::zeroed()));
                install_ops(&mut *ops);
                let v: *mut _generic_N_Vector = Box::into_raw(Box::new(std::mem::zeroed()));
                (*v).ops = ops;
                (*v).content = Box::into_raw(Box::new(owned_content(values.len()))).cast();
                data_mut(v).copy_from_slice(values);
                Self(v)
            }
        }

        /// A shell without data (as `N_VCloneEmpty` makes) of length `len`.
        fn empty(len: usize) -> Self {
            let s = Self::new(&[]);
            // SAFETY: the shell's own content, replaced by one without data.
            unsafe {
                free_content(s.0);
                (*s.0).content = Box::into_raw(Box::new(Content { data: ptr::null_mut(), len, owned: false })).cast();
            }
            s
        }

        fn values(&self) -> Vec<f64> {
            // SAFETY: a live Rust vector, not written during the copy.
            unsafe { data(self.0).to_vec() }
        }
    }

    impl Drop for Shell {
        fn drop(&mut self) {
            // SAFETY: made in `new`, freed once: content, then the two boxes.
            unsafe {
                free_content(self.0);
                drop(Box::from_raw((*self.0).ops));
                drop(Box::from_raw(self.0));
            }
        }
    }

    fn random(rng: &mut crate::sundials::test_rng::Lcg, n: usize) -> Vec<f64> {
        (0..n).map(|i| if i % 5 == 3 { 0.0 } else { 4.0 * rng.next() - 2.0 }).collect()
    }

    fn close(a: &[f64], b: &[f64], what: &str) {
        assert_eq!(a.len(), b.len(), "{what}: lengths");
        for (i, (x, y)) in a.iter().zip(b).enumerate() {
            assert!((x - y).abs() <= 1e-14 * (1.0 + y.abs()), "{what}: element {i}: {x} vs {y}");
        }
    }

    #[test]
    fn element_wise_operations_with_every_aliasing() {
        let mut rng = crate::sundials::test_rng::Lcg(5);
        for n in LENGTHS {
            let (xv, yv) = (random(&mut rng, n), random(&mut rng, n));
            for (a, b) in super::tests::COEFFICIENTS {
                let expected: Vec<f64> = xv.iter().zip(&yv).map(|(x, y)| a * x + b * y).collect();
                let (x, y, z) = (Shell::new(&xv), Shell::new(&yv), Shell::new(&vec![9.0; n]));
                // SAFETY: live Rust vectors of length n, aliased as SUNDIALS may alias them.
                unsafe {
                    linear_sum(a, x.0, b, y.0, z.0);
                    close(&z.values(), &expected, "z = a x + b y");
                    linear_sum(a, x.0, b, y.0, x.0);
                    close(&x.values(), &expected, "x = a x + b y");
                    let x = Shell::new(&xv);
                    linear_sum(a, x.0, b, y.0, y.0);
                    close(&y.values(), &expected, "y = a x + b y");
                    let doubled: Vec<f64> = xv.iter().map(|x| (a + b) * x).collect();
                    linear_sum(a, x.0, b, x.0, x.0);
                    close(&x.values(), &doubled, "x = a x + b x");
                }
            }
            let (x, y, z) = (Shell::new(&xv), Shell::new(&yv), Shell::new(&vec![0.0; n]));
            let map = |f: fn(f64, f64) -> f64| xv.iter().zip(&yv).map(|(&x, &y)| f(x, y)).collect::<Vec<_>>();
            // SAFETY: as above.
            unsafe {
                prod(x.0, y.0, z.0);
                close(&z.values(), &map(|x, y| x * y), "prod");
                div(x.0, x.0, z.0);
                let ratio: Vec<f64> = z.values();
                assert!(ratio.iter().zip(&xv).all(|(r, x)| if *x == 0.0 { r.is_nan() } else { *r == 1.0 }), "x / x");
                for c in [1.0, -1.0, 2.5] {
                    scale(c, x.0, z.0);
                    close(&z.values(), &map(|x, _| x).iter().map(|x| c * x).collect::<Vec<_>>(), "scale");
                }
                scale(1.0, z.0, z.0);
                abs(x.0, z.0);
                close(&z.values(), &map(|x, _| x.abs()), "abs");
                add_const(z.0, 1.0, z.0);
                inv(z.0, z.0);
                close(&z.values(), &map(|x, _| 1.0 / (x.abs() + 1.0)), "inv in place");
                compare(0.5, x.0, z.0);
                close(&z.values(), &map(|x, _| (x.abs() >= 0.5) as u8 as f64), "compare");
                constant(3.0, z.0);
                assert_eq!(inv_test(x.0, z.0) != 0, !xv.contains(&0.0));
                let copy = Shell::new(&xv);
                inv_test(copy.0, copy.0);
                close(&copy.values(), &map(|x, _| if x == 0.0 { 0.0 } else { 1.0 / x }), "inv test in place");
                let c = Shell::new(&(0..n).map(|i| [0.0, 1.0, -1.0, 2.0, -2.0][i % 5]).collect::<Vec<_>>());
                constr_mask(c.0, x.0, x.0);
                let m = x.values();
                assert!(m.iter().all(|&v| v == 0.0 || v == 1.0), "mask {m:?}");
            }
        }
    }

    #[test]
    fn reductions() {
        let mut rng = crate::sundials::test_rng::Lcg(6);
        for n in LENGTHS {
            let (xv, wv) = (random(&mut rng, n), random(&mut rng, n));
            let (x, w) = (Shell::new(&xv), Shell::new(&wv));
            let id = Shell::new(&(0..n).map(|i| (i % 2) as f64).collect::<Vec<_>>());
            let sum_sq: f64 = xv.iter().zip(&wv).map(|(x, w)| (x * w) * (x * w)).sum();
            let masked: f64 =
                xv.iter().zip(&wv).enumerate().filter(|(i, _)| i % 2 == 1).map(|(_, (x, w))| (x * w) * (x * w)).sum();
            let within = |a: f64, b: f64, what: &str| {
                assert!((a - b).abs() <= 1e-14 * (1.0 + b.abs()), "{what} n={n}: {a} vs {b}")
            };
            // SAFETY: live Rust vectors of length n.
            unsafe {
                within(dot_prod(x.0, w.0), xv.iter().zip(&wv).map(|(x, w)| x * w).sum(), "dot");
                within(dot_prod(x.0, x.0), xv.iter().map(|x| x * x).sum(), "dot x x");
                within(max_norm(x.0), xv.iter().fold(0.0, |m: f64, x| m.max(x.abs())), "max norm");
                within(wl2_norm(x.0, w.0), sum_sq.sqrt(), "wl2");
                within(l1_norm(x.0), xv.iter().map(|x| x.abs()).sum(), "l1");
                within(wsqr_sum_mask(x.0, w.0, id.0), masked, "masked square sum");
                if n > 0 {
                    within(wrms_norm(x.0, w.0), (sum_sq / n as f64).sqrt(), "wrms");
                    within(wrms_norm_mask(x.0, w.0, id.0), (masked / n as f64).sqrt(), "masked wrms");
                    within(min(x.0), xv.iter().fold(f64::INFINITY, |m, &x| m.min(x)), "min");
                } else {
                    assert_eq!(min(x.0), BIG_REAL);
                }
                let q = xv.iter().zip(&wv).filter(|(_, &d)| d != 0.0).map(|(n, d)| n / d).fold(BIG_REAL, f64::min);
                within(min_quotient(x.0, w.0), q, "min quotient");
            }
        }
    }

    #[test]
    fn fused_and_array_operations_with_aliasing() {
        let mut rng = crate::sundials::test_rng::Lcg(7);
        for n in [1, 9] {
            for nvec in 1..=3 {
                let xs: Vec<Vec<f64>> = (0..nvec).map(|_| random(&mut rng, n)).collect();
                let ys: Vec<Vec<f64>> = (0..nvec).map(|_| random(&mut rng, n)).collect();
                let mut c: Vec<f64> = [0.5, -1.0, 2.0][..nvec].to_vec();
                let combination: Vec<f64> = (0..n).map(|i| (0..nvec).map(|k| c[k] * xs[k][i]).sum()).collect();
                let x_shells: Vec<Shell> = xs.iter().map(|v| Shell::new(v)).collect();
                let y_shells: Vec<Shell> = ys.iter().map(|v| Shell::new(v)).collect();
                let z_shells: Vec<Shell> = (0..nvec).map(|_| Shell::new(&vec![0.0; n])).collect();
                let mut xh: Vec<N_Vector> = x_shells.iter().map(|s| s.0).collect();
                let mut yh: Vec<N_Vector> = y_shells.iter().map(|s| s.0).collect();
                let mut zh: Vec<N_Vector> = z_shells.iter().map(|s| s.0).collect();
                let z = Shell::new(&vec![0.0; n]);
                let k = nvec as c_int;
                // SAFETY: arrays of nvec live Rust vectors of length n and nvec coefficients.
                unsafe {
                    assert_eq!(linear_combination(k, c.as_mut_ptr(), xh.as_mut_ptr(), z.0), 0);
                    close(&z.values(), &combination, "linear combination");
                    // z among the terms: X[0] = z, and X[1] = z, which must see z = c0 X0 first.
                    let zv = z.values();
                    let mut aliased = xh.clone();
                    aliased[0] = z.0;
                    linear_combination(k, c.as_mut_ptr(), aliased.as_mut_ptr(), z.0);
                    let expected: Vec<f64> =
                        (0..n).map(|i| c[0] * zv[i] + (1..nvec).map(|k| c[k] * xs[k][i]).sum::<f64>()).collect();
                    close(&z.values(), &expected, "linear combination, X[0] = z");
                    if nvec > 1 {
                        let mut aliased = xh.clone();
                        aliased[1] = z.0;
                        linear_combination(k, c.as_mut_ptr(), aliased.as_mut_ptr(), z.0);
                        let expected: Vec<f64> = (0..n)
                            .map(|i| c[0] * xs[0][i] * (1.0 + c[1]) + (2..nvec).map(|k| c[k] * xs[k][i]).sum::<f64>())
                            .collect();
                        close(&z.values(), &expected, "linear combination, X[1] = z");
                    }
                    assert_eq!(scale_add_multi(k, c.as_mut_ptr(), xh[0], yh.as_mut_ptr(), zh.as_mut_ptr()), 0);
                    for (j, s) in z_shells.iter().enumerate() {
                        let expected: Vec<f64> = (0..n).map(|i| c[j] * xs[0][i] + ys[j][i]).collect();
                        close(&s.values(), &expected, "scale add multi");
                    }
                    // Z = Y, with x = Y[0] (later terms see it updated, as SUNDIALS' fallback does).
                    scale_add_multi(k, c.as_mut_ptr(), yh[0], yh.as_mut_ptr(), yh.as_mut_ptr());
                    let mut dots = vec![0.0; nvec];
                    assert_eq!(dot_prod_multi(k, xh[0], xh.as_mut_ptr(), dots.as_mut_ptr()), 0);
                    for (j, d) in dots.iter().enumerate() {
                        let expected: f64 = (0..n).map(|i| xs[0][i] * xs[j][i]).sum();
                        assert!((d - expected).abs() <= 1e-14 * (1.0 + expected.abs()), "dot multi {j}");
                    }
                    linear_sum_vector_array(k, 0.3, xh.as_mut_ptr(), -1.0, zh.as_mut_ptr(), zh.as_mut_ptr());
                    scale_vector_array(k, c.as_mut_ptr(), zh.as_mut_ptr(), zh.as_mut_ptr());
                    wrms_norm_vector_array(k, xh.as_mut_ptr(), xh.as_mut_ptr(), dots.as_mut_ptr());
                    for (j, d) in dots.iter().enumerate() {
                        let expected = (xs[j].iter().map(|x| (x * x) * (x * x)).sum::<f64>() / n as f64).sqrt();
                        assert!((d - expected).abs() <= 1e-14 * (1.0 + expected), "wrms array {j}");
                    }
                    wrms_norm_mask_vector_array(k, xh.as_mut_ptr(), yh.as_mut_ptr(), x_shells[0].0, dots.as_mut_ptr());
                    assert_eq!(const_vector_array(k, 0.25, zh.as_mut_ptr()), 0);
                    z_shells.iter().for_each(|s| assert!(s.values().iter().all(|&v| v == 0.25)));
                }
            }
        }
    }

    #[test]
    fn empty_shells_read_as_empty_and_borrow_arrays_they_do_not_free() {
        let e = Shell::empty(4);
        let mut borrowed = vec![1.0, -2.0, 3.0, -4.0];
        // SAFETY: a live Rust vector without data, then pointing at `borrowed` (4 doubles, alive and
        // not otherwise used until the shell is dropped).
        unsafe {
            assert_eq!(get_length(e.0), 4);
            assert!(get_array_pointer(e.0).is_null());
            constant(1.0, e.0);
            assert_eq!(max_norm(e.0), 0.0);
            let (mut lrw, mut liw) = (0, 0);
            space(e.0, &mut lrw, &mut liw);
            assert_eq!((lrw, liw), (4, 1));
            set_array_pointer(borrowed.as_mut_ptr(), e.0);
            assert_eq!(max_norm(e.0), 4.0);
            scale(2.0, e.0, e.0);
        }
        drop(e);
        assert_eq!(borrowed, [2.0, -4.0, 6.0, -8.0]);
        // An owned vector given an array frees its own data first (Miri reports a leak otherwise).
        let owned = Shell::new(&[1.0, 2.0]);
        let mut other = [5.0, 6.0];
        // SAFETY: as above.
        unsafe { set_array_pointer(other.as_mut_ptr(), owned.0) };
        assert_eq!(owned.values(), [5.0, 6.0]);
    }
}
