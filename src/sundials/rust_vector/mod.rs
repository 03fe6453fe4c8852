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
//!   the bound stated at `kernels::sum3`; the tests check it against SUNDIALS' sums), and the
//!   integrators' step sequences differ from `kernels = "sundials"` as round-off moves them.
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
//!
//! The code: `kernels.rs` holds the operations on slices (safe, one kernel per operation),
//! `ops.rs` the `extern "C"` shells of the arithmetic operations that resolve their arguments'
//! aliasing into slices and call the kernels, and this file the vector's memory (content, clone,
//! destroy, array pointer) and the raw accessors the shells share.

mod kernels;
mod ops;

use std::panic::{catch_unwind, AssertUnwindSafe};
use std::ptr::{self, NonNull};

use sundials_sys::{N_Vector, N_Vector_ID, SUNContext};

#[cfg(test)]
use kernels::BIG_REAL;
use kernels::{Binary, Unary, LANES};
use ops::*;
#[cfg(test)]
use std::ffi::c_int;

type Real = sundials_sys::sunrealtype;
type Index = sundials_sys::sunindextype;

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

/// The arrays of z = f(x), `z` possibly `x`: one mutable view of a single array, or a shared view
/// of x and a mutable one of z, which do not overlap (module comment).
///
/// # Safety
/// Live Rust vectors whose data nothing else accesses while the views live.
#[inline(always)]
unsafe fn unary<'a>(x: N_Vector, z: N_Vector) -> Unary<'a> {
    if same(x, z) {
        // SAFETY: one mutable view of the single array involved.
        Unary::InPlace(data_mut(z))
    } else {
        // SAFETY: x and z do not overlap (module comment): one shared, one mutable view.
        Unary::Distinct { x: data(x), z: data_mut(z) }
    }
}

/// The arrays of z = f(x, y); `z` may be `x`, `y` or both, and `x` may be `y`: one mutable view of
/// z's array and shared views only of arrays it does not write.
///
/// # Safety
/// Live Rust vectors (see the module comment on aliasing).
#[inline(always)]
unsafe fn binary<'a>(x: N_Vector, y: N_Vector, z: N_Vector) -> Binary<'a> {
    match (same(x, z), same(y, z)) {
        (true, true) => Binary::Both(data_mut(z)),
        (true, false) => Binary::IsX { z: data_mut(z), y: data(y) },
        (false, true) => Binary::IsY { x: data(x), z: data_mut(z) },
        // x and y may share their array: two shared views are fine.
        (false, false) => Binary::Distinct { x: data(x), y: data(y), z: data_mut(z) },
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

#[cfg(test)]
mod tests;

#[cfg(test)]
mod miri;
