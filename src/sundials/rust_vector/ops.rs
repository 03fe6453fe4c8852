//! The C shells of the arithmetic operations: each `extern "C"` function turns its `N_Vector`
//! arguments into slices (resolving their aliasing, see the parent module's comment) and calls its
//! safe kernel in [`super::kernels`]; the fused and vector-array operations check their counts and
//! arrays and run one pass per vector, as SUNDIALS' generic layer does without fused operations.
//!
//! SAFETY (all operations below): SUNDIALS calls them with live vectors of this implementation (it
//! only mixes vectors of one kind); aliasing is handled by `unary`/`binary` as the module comment
//! of the parent says.

use std::ffi::c_int;

use sundials_sys::N_Vector;

use super::kernels::{self, blockwise, LANES};
use super::{binary, data, data_mut, load, parts, same, store, unary, Real};

// ---------------------------------------------------------------------------------------------
// Standard operations
// ---------------------------------------------------------------------------------------------

/// z = a x + b y ([`kernels::linear_sum`]).
pub(super) unsafe extern "C" fn linear_sum(a: Real, x: N_Vector, b: Real, y: N_Vector, z: N_Vector) {
    kernels::linear_sum(a, b, binary(x, y, z))
}

pub(super) unsafe extern "C" fn constant(c: Real, z: N_Vector) {
    kernels::constant(c, data_mut(z))
}

pub(super) unsafe extern "C" fn prod(x: N_Vector, y: N_Vector, z: N_Vector) {
    kernels::prod(binary(x, y, z))
}

pub(super) unsafe extern "C" fn div(x: N_Vector, y: N_Vector, z: N_Vector) {
    kernels::div(binary(x, y, z))
}

/// z = c x ([`kernels::scale`]).
pub(super) unsafe extern "C" fn scale(c: Real, x: N_Vector, z: N_Vector) {
    kernels::scale(c, unary(x, z))
}

pub(super) unsafe extern "C" fn abs(x: N_Vector, z: N_Vector) {
    kernels::abs(unary(x, z))
}

pub(super) unsafe extern "C" fn inv(x: N_Vector, z: N_Vector) {
    kernels::inv(unary(x, z))
}

pub(super) unsafe extern "C" fn add_const(x: N_Vector, b: Real, z: N_Vector) {
    kernels::add_const(b, unary(x, z))
}

pub(super) unsafe extern "C" fn dot_prod(x: N_Vector, y: N_Vector) -> Real {
    kernels::dot_prod(data(x), data(y))
}

/// max |x_i|, 0 for an empty vector (as the serial vector).
pub(super) unsafe extern "C" fn max_norm(x: N_Vector) -> Real {
    kernels::max_norm(data(x))
}

/// sum (x_i w_i)^2.
pub(super) unsafe extern "C" fn wsqr_sum(x: N_Vector, w: N_Vector) -> Real {
    kernels::wsqr_sum(data(x), data(w))
}

/// sum over id_i > 0 of (x_i w_i)^2.
pub(super) unsafe extern "C" fn wsqr_sum_mask(x: N_Vector, w: N_Vector, id: N_Vector) -> Real {
    kernels::wsqr_sum_mask(data(x), data(w), data(id))
}

pub(super) unsafe extern "C" fn wrms_norm(x: N_Vector, w: N_Vector) -> Real {
    kernels::wrms_norm(data(x), data(w))
}

pub(super) unsafe extern "C" fn wrms_norm_mask(x: N_Vector, w: N_Vector, id: N_Vector) -> Real {
    kernels::wrms_norm_mask(data(x), data(w), data(id))
}

/// min x_i; an empty vector gives BIG_REAL ([`kernels::min`]).
pub(super) unsafe extern "C" fn min(x: N_Vector) -> Real {
    kernels::min(data(x))
}

pub(super) unsafe extern "C" fn wl2_norm(x: N_Vector, w: N_Vector) -> Real {
    kernels::wl2_norm(data(x), data(w))
}

pub(super) unsafe extern "C" fn l1_norm(x: N_Vector) -> Real {
    kernels::l1_norm(data(x))
}

pub(super) unsafe extern "C" fn compare(c: Real, x: N_Vector, z: N_Vector) {
    kernels::compare(c, unary(x, z))
}

/// z_i = 1 / x_i where x_i != 0 (z_i untouched elsewhere); false if some x_i = 0.
pub(super) unsafe extern "C" fn inv_test(x: N_Vector, z: N_Vector) -> c_int {
    kernels::inv_test(unary(x, z)) as c_int
}

/// m_i = 1 where x_i violates constraint c_i ([`kernels::violations`]), else 0. IDA and CVODE call
/// it after every Newton solve when constraints are set; in blocks (sound for any aliasing of c, x
/// and m: [`blockwise`]).
pub(super) unsafe extern "C" fn constr_mask(c: N_Vector, x: N_Vector, m: N_Vector) -> c_int {
    let ((cp, cn), (xp, xn), (mp, mn)) = (parts(c), parts(x), parts(m));
    let mut violated = false;
    blockwise(cn.min(xn).min(mn), |i, w| {
        // SAFETY: the block lies within all three arrays.
        let (cb, xb) = (load(cp, i, w), load(xp, i, w));
        let bad: [bool; LANES] = kernels::violations(&cb, &xb);
        // Padding lanes have c = 0: never violated.
        violated |= bad.iter().fold(false, |a, &b| a | b);
        // SAFETY: as above; no reference to m's data is alive.
        store(mp, i, w, bad.map(|b| b as u8 as Real));
    });
    (!violated) as c_int
}

/// min over denom_i != 0 of num_i / denom_i ([`kernels::min_quotient`]).
pub(super) unsafe extern "C" fn min_quotient(num: N_Vector, denom: N_Vector) -> Real {
    kernels::min_quotient(data(num), data(denom))
}

// ---------------------------------------------------------------------------------------------
// Fused and vector-array operations: the generic layer's fallback loops (see the parent module's
// comment), each pass a vectorised kernel.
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
pub(super) unsafe extern "C" fn linear_combination(nvec: c_int, c: *mut Real, x: *mut N_Vector, z: N_Vector) -> c_int {
    let (Some(c), Some(x)) = (reals(nvec, c), vectors(nvec, x)) else {
        return -1;
    };
    let mut terms = c.iter().copied().zip(x.iter().copied()).peekable();
    let Some((c0, x0)) = terms.next() else {
        return -1;
    };
    match terms.peek() {
        Some(&(c1, x1)) if !same(x1, z) => {
            kernels::combine(c0, c1, binary(x0, x1, z));
            terms.next();
        }
        _ => scale(c0, x0, z),
    }
    for (ci, xi) in terms {
        kernels::add_scaled(ci, binary(xi, z, z));
    }
    0
}

/// Z_i = a_i x + Y_i, one pass per i (x may be some Z_j, which later passes then see updated, as in
/// the fallback loop).
pub(super) unsafe extern "C" fn scale_add_multi(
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

pub(super) unsafe extern "C" fn dot_prod_multi(nvec: c_int, x: N_Vector, y: *mut N_Vector, dots: *mut Real) -> c_int {
    let (Some(y), Some(dots)) = (vectors(nvec, y), reals_mut(nvec, dots)) else {
        return -1;
    };
    for (d, &yi) in dots.iter_mut().zip(y) {
        *d = dot_prod(x, yi);
    }
    0
}

pub(super) unsafe extern "C" fn linear_sum_vector_array(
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

pub(super) unsafe extern "C" fn scale_vector_array(
    nvec: c_int,
    c: *mut Real,
    x: *mut N_Vector,
    z: *mut N_Vector,
) -> c_int {
    let (Some(c), Some(x), Some(z)) = (reals(nvec, c), vectors(nvec, x), vectors(nvec, z)) else {
        return -1;
    };
    for ((&ci, &xi), &zi) in c.iter().zip(x).zip(z) {
        scale(ci, xi, zi);
    }
    0
}

pub(super) unsafe extern "C" fn const_vector_array(nvec: c_int, c: Real, z: *mut N_Vector) -> c_int {
    let Some(z) = vectors(nvec, z) else {
        return -1;
    };
    for &zi in z {
        constant(c, zi);
    }
    0
}

pub(super) unsafe extern "C" fn wrms_norm_vector_array(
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

pub(super) unsafe extern "C" fn wrms_norm_mask_vector_array(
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
