//! The Rust vector's operations on slices: safe code without pointers, one kernel per operation (or
//! per element-wise expression), which the C shells of [`super::ops`] call once they have turned
//! their `N_Vector` arguments into slices.
//!
//! Aliasing reaches the kernels resolved: [`Unary`] and [`Binary`] say which output array is also an
//! input (the shells compare data pointers, see the parent module's comment), so that each array is
//! viewed once, mutably if it is written, and no mutable slice is ever aliased.

use super::Real;

/// Lanes of the max/min reductions (exact in any order): 8 doubles are four SSE2 registers.
pub(super) const LANES: usize = 8;

/// SUNDIALS' `SUN_BIG_REAL`, returned by `N_VMinQuotient` when no denominator is non-zero.
pub(super) const BIG_REAL: Real = f64::MAX;

/// The arrays of z = f(x): one mutable view when z is x, else a shared one of x and a mutable one of z.
pub(super) enum Unary<'a> {
    InPlace(&'a mut [Real]),
    Distinct { x: &'a [Real], z: &'a mut [Real] },
}

impl Unary<'_> {
    /// z_i = f(x_i) over the common length.
    #[inline(always)]
    pub(super) fn map(self, f: impl Fn(Real) -> Real) {
        match self {
            Unary::InPlace(z) => z.iter_mut().for_each(|zi| *zi = f(*zi)),
            Unary::Distinct { x, z } => z.iter_mut().zip(x).for_each(|(zi, &xi)| *zi = f(xi)),
        }
    }
}

/// The arrays of z = f(x, y): z is x, y, both or neither (then x and y may be one array, seen
/// through two shared views).
pub(super) enum Binary<'a> {
    Both(&'a mut [Real]),
    IsX { z: &'a mut [Real], y: &'a [Real] },
    IsY { x: &'a [Real], z: &'a mut [Real] },
    Distinct { x: &'a [Real], y: &'a [Real], z: &'a mut [Real] },
}

impl Binary<'_> {
    /// z_i = f(x_i, y_i) over the common length.
    #[inline(always)]
    pub(super) fn map(self, f: impl Fn(Real, Real) -> Real) {
        match self {
            Binary::Both(z) => z.iter_mut().for_each(|zi| *zi = f(*zi, *zi)),
            Binary::IsX { z, y } => z.iter_mut().zip(y).for_each(|(zi, &yi)| *zi = f(*zi, yi)),
            Binary::IsY { x, z } => z.iter_mut().zip(x).for_each(|(zi, &xi)| *zi = f(xi, *zi)),
            Binary::Distinct { x, y, z } => z.iter_mut().zip(x).zip(y).for_each(|((zi, &xi), &yi)| *zi = f(xi, yi)),
        }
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
/// the block at offset i of width w. With the parent module's `load` and `store` a block is read
/// whole into registers before it is written back, which is sound for any aliasing of the arrays
/// involved and lets the compiler vectorise the block.
#[inline(always)]
pub(super) fn blockwise(n: usize, mut f: impl FnMut(usize, usize)) {
    // One call site, so that `f` is inlined; `load` and `store` branch on the width.
    let mut i = 0;
    while i < n {
        let w = LANES.min(n - i);
        f(i, w);
        i += w;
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
// Standard operations
// ---------------------------------------------------------------------------------------------

/// z = a x + b y with the serial vector's case analysis, so that each element is the same
/// expression: the aliased axpy cases there (z = y with b = 1, z = x with a = 1) compute the same
/// values as the unaliased ones here, since 1 * v = v and -1 * v = -v exactly.
#[inline(always)]
pub(super) fn linear_sum(a: Real, b: Real, v: Binary) {
    if a == 1.0 && b == 1.0 {
        v.map(|x, y| x + y)
    } else if a == 1.0 && b == -1.0 {
        v.map(|x, y| x - y)
    } else if a == -1.0 && b == 1.0 {
        v.map(|x, y| y - x)
    } else if a == 1.0 {
        v.map(|x, y| b * y + x)
    } else if b == 1.0 {
        v.map(|x, y| a * x + y)
    } else if a == -1.0 {
        v.map(|x, y| b * y - x)
    } else if b == -1.0 {
        v.map(|x, y| a * x - y)
    } else if a == b {
        v.map(|x, y| a * (x + y))
    } else if a == -b {
        v.map(|x, y| a * (x - y))
    } else {
        v.map(|x, y| a * x + b * y)
    }
}

#[inline(always)]
pub(super) fn constant(c: Real, z: &mut [Real]) {
    z.fill(c);
}

#[inline(always)]
pub(super) fn prod(v: Binary) {
    v.map(|x, y| x * y)
}

#[inline(always)]
pub(super) fn div(v: Binary) {
    v.map(|x, y| x / y)
}

/// z = c x: c = 1 is a copy and c = -1 a negation in the serial vector, the same values as c x.
#[inline(always)]
pub(super) fn scale(c: Real, v: Unary) {
    if c == 1.0 {
        if let Unary::Distinct { x, z } = v {
            let n = z.len().min(x.len());
            if let (Some(z), Some(x)) = (z.get_mut(..n), x.get(..n)) {
                z.copy_from_slice(x);
            }
        }
    } else {
        v.map(|x| c * x)
    }
}

#[inline(always)]
pub(super) fn abs(v: Unary) {
    v.map(Real::abs)
}

#[inline(always)]
pub(super) fn inv(v: Unary) {
    v.map(|x| 1.0 / x)
}

#[inline(always)]
pub(super) fn add_const(b: Real, v: Unary) {
    v.map(|x| x + b)
}

#[inline(always)]
pub(super) fn dot_prod(x: &[Real], y: &[Real]) -> Real {
    sum2(x, y, |x, y| x * y)
}

/// max |x_i|, 0 for an empty vector (as the serial vector).
#[inline(always)]
pub(super) fn max_norm(x: &[Real]) -> Real {
    extreme(x, 0.0, Real::abs, |v, m| v > m)
}

/// sum (x_i w_i)^2.
#[inline(always)]
pub(super) fn wsqr_sum(x: &[Real], w: &[Real]) -> Real {
    sum2(x, w, |x, w| sq(x * w))
}

/// sum over id_i > 0 of (x_i w_i)^2 (a masked term adds 0, as exact as skipping it).
#[inline(always)]
pub(super) fn wsqr_sum_mask(x: &[Real], w: &[Real], id: &[Real]) -> Real {
    sum3(x, w, id, |x, w, id| if id > 0.0 { sq(x * w) } else { 0.0 })
}

/// sqrt(sum (x_i w_i)^2 / n), n the length of x.
#[inline(always)]
pub(super) fn wrms_norm(x: &[Real], w: &[Real]) -> Real {
    rsqrt(wsqr_sum(x, w) / x.len() as Real)
}

#[inline(always)]
pub(super) fn wrms_norm_mask(x: &[Real], w: &[Real], id: &[Real]) -> Real {
    rsqrt(wsqr_sum_mask(x, w, id) / x.len() as Real)
}

/// min x_i. The serial vector reads x_0 even when empty; here an empty vector gives BIG_REAL.
#[inline(always)]
pub(super) fn min(x: &[Real]) -> Real {
    match x.split_first() {
        Some((&first, rest)) => extreme(rest, first, |v| v, |v, m| v < m),
        None => BIG_REAL,
    }
}

#[inline(always)]
pub(super) fn wl2_norm(x: &[Real], w: &[Real]) -> Real {
    rsqrt(wsqr_sum(x, w))
}

#[inline(always)]
pub(super) fn l1_norm(x: &[Real]) -> Real {
    sum1(x, Real::abs)
}

#[inline(always)]
pub(super) fn compare(c: Real, v: Unary) {
    v.map(|x| if x.abs() >= c { 1.0 } else { 0.0 })
}

/// z_i = 1 / x_i where x_i != 0 (z_i untouched elsewhere); false if some x_i = 0.
#[inline(always)]
pub(super) fn inv_test(v: Unary) -> bool {
    let mut no_zero = true;
    match v {
        Unary::InPlace(z) => {
            for zi in z {
                if *zi == 0.0 {
                    no_zero = false;
                } else {
                    *zi = 1.0 / *zi;
                }
            }
        }
        Unary::Distinct { x, z } => {
            for (zi, &xi) in z.iter_mut().zip(x) {
                if xi == 0.0 {
                    no_zero = false;
                } else {
                    *zi = 1.0 / xi;
                }
            }
        }
    }
    no_zero
}

/// Which x_i of a block violate their constraint c_i (|c| = 2: x > 0, |c| = 1: x >= 0, sign of c);
/// branch-free. A lane with c = 0 (the padding of a partial block) is never violated.
#[inline(always)]
pub(super) fn violations(c: &[Real; LANES], x: &[Real; LANES]) -> [bool; LANES] {
    let mut bad = [false; LANES];
    for ((b, &c), &x) in bad.iter_mut().zip(c).zip(x) {
        let (strict, loose, p) = (c.abs() > 1.5, c.abs() > 0.5, x * c);
        *b = (c != 0.0) & ((strict & (p <= 0.0)) | (loose & (p < 0.0)));
    }
    bad
}

/// min over denom_i != 0 of num_i / denom_i, BIG_REAL if there is none; sequential, with the serial
/// vector's `SUNMIN(min, q)` (which, unlike `N_VMin`, lets a NaN quotient through).
#[inline(always)]
pub(super) fn min_quotient(num: &[Real], denom: &[Real]) -> Real {
    let mut min: Option<Real> = None;
    for (&n, &d) in num.iter().zip(denom) {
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
// The element-wise passes of the fused operations
// ---------------------------------------------------------------------------------------------

/// z = c0 x + c1 y, the first two terms of a linear combination in one pass.
#[inline(always)]
pub(super) fn combine(c0: Real, c1: Real, v: Binary) {
    v.map(|a, b| c0 * a + c1 * b)
}

/// z = z + c x, the axpy of the generic layer's fallback loop (x, y = z).
#[inline(always)]
pub(super) fn add_scaled(c: Real, v: Binary) {
    v.map(|x, z| z + c * x)
}
