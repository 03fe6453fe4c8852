//! A direct linear solver for SUNDIALS' band matrix, written in Rust: IDA and CVODE still fill and
//! scale a `SUNBandMatrix`, and this `SUNLinearSolver` factors it into Rust-owned storage at setup and
//! substitutes at solve, replacing `SUNLinSol_Band` (whose band LU, like the rest of Debian's
//! SUNDIALS, is compiled without optimisation).
//!
//! Factorisations, all with SUNDIALS' partial pivoting (the first entry of largest magnitude on or
//! below the diagonal):
//!
//! - Tridiagonal matrices (mu = ml = 1), the Jacobians of this crate, by the Thomas algorithm (LU
//!   without row exchanges) when partial pivoting exchanges no rows, i.e. |u_kk| >= |a_{k+1,k}| at
//!   every step. This is checked during the elimination: a matrix diagonally dominant by columns
//!   always passes, and the check is the weaker condition under which the unpivoted factors are the
//!   partially pivoted ones, so nothing is lost in stability. CVODE's Jacobians pass.
//! - Otherwise tridiagonal matrices by the same elimination with row exchanges, which fills at most
//!   one extra superdiagonal (as LAPACK's `dgttrf`). IDA's Jacobians need it: the algebraic boundary
//!   row has ds'/dphi ~ 1 where the cell below has ~1e4, so row 0 is exchanged.
//! - Any other bandwidth by a general band LU with partial pivoting.
//!
//! The tridiagonal factors live in vectors and their substitutions keep the running values in
//! registers (iterators, no bounds checks); the general LU uses SUNDIALS' column band layout.
//!
//! The factorisations evaluate the expressions of SUNDIALS' `bandGBTRF` in the same order
//! (multipliers a_ik * (-1 / u_kk)), so the factors are bitwise `SUNLinSol_Band`'s, and the general
//! LU's substitutions are `bandGBTRS`'s. The tridiagonal back substitution multiplies by reciprocal
//! pivots stored at factor time, x_k = y_k r_k - x_{k+1} w1_k (- x_{k+2} w2_k) with w = u r, where
//! `bandGBTRS` divides by u_kk: its dependency chain from row to row is a multiply and a subtract
//! instead of a division, and the solutions agree with SUNDIALS' to round-off (the tests bound the
//! difference by the condition number and the length). The tridiagonal substitutions also flush
//! subnormal results to zero ([`flush_subnormal`]), which changes an entry by less than the smallest
//! normal number.
//!
//! A zero pivot is reported as SUNDIALS' band solver reports it: setup returns the recoverable
//! `SUNLS_LUFACT_FAIL` and the last flag is the 1-based column of the zero pivot, so the integrator
//! retries with a smaller step.
//!
//! Panics: setup and solve run under `catch_unwind` and return `SUNLS_PACKAGE_FAIL_UNREC` if Rust
//! code panics (the general LU indexes slices); the other operations cannot panic.

use std::ffi::c_int;
use std::panic::{catch_unwind, AssertUnwindSafe};
use std::ptr;

use sundials_sys::{N_Vector, SUNContext, SUNLinearSolver, SUNMatrix};

use super::error::to_len;
use super::linear::BandStorage;

type Index = sundials_sys::sunindextype;

// SUNDIALS 6's linear solver return codes, by value (SUNDIALS 7 keeps the positive, recoverable ones
// and replaces the negative ones; IDA and CVODE only look at the sign of these).
const SUCCESS: c_int = 0;
/// Recoverable: a zero pivot.
const LUFACT_FAIL: c_int = 808;
const MEM_NULL: c_int = -801;
const ILL_INPUT: c_int = -802;
const PACKAGE_FAIL_UNREC: c_int = -809;

/// The factorisation the last setup made.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub(crate) enum Factors {
    /// No successful setup yet (or the last one hit a zero pivot).
    None,
    /// Tridiagonal, no row exchanges.
    Thomas,
    /// Tridiagonal with row exchanges.
    TridiagonalPivoting,
    /// General band LU.
    Band,
}

/// The solver's content (a `Box<Content>` behind `content`).
pub(crate) struct Content {
    n: usize,
    last_flag: Index,
    pub(crate) factors: Factors,
    // Tridiagonal factors: U's diagonal d, superdiagonals u1 and u2 (the fill, zero without
    // exchanges), the multipliers l_k = a_{k+1,k} (-1 / d_k) and whether rows k, k + 1 were exchanged;
    // for the back substitution the reciprocal pivots r_k = 1 / d_k and the scaled rows w1_k =
    // u1_k r_k, w2_k = u2_k r_k, so that x_k = y_k r_k - x_{k+1} w1_k - x_{k+2} w2_k has no division.
    d: Vec<f64>,
    l: Vec<f64>,
    u1: Vec<f64>,
    u2: Vec<f64>,
    swap: Vec<bool>,
    r: Vec<f64>,
    w1: Vec<f64>,
    w2: Vec<f64>,
    // General factors in SUNDIALS' layout: column j at band[j * ldim..], entry (i, j) at row
    // smu + i - j, smu = min(n - 1, mu + ml) leaving room for fill-in; pivot row of each column.
    ml: usize,
    smu: usize,
    ldim: usize,
    band: Vec<f64>,
    pivots: Vec<usize>,
}

/// A Rust band solver for n x n matrices, or NULL if SUNDIALS could not allocate the shell.
///
/// # Safety
/// `ctx` must be a live SUNDIALS context.
pub(crate) unsafe fn new(ctx: SUNContext, n: usize) -> SUNLinearSolver {
    let s = sundials_sys::SUNLinSolNewEmpty(ctx);
    if s.is_null() {
        return ptr::null_mut();
    }
    let ops = &mut *(*s).ops;
    ops.gettype = Some(get_type);
    ops.getid = Some(get_id);
    ops.initialize = Some(initialize);
    ops.setup = Some(setup);
    ops.solve = Some(solve);
    ops.lastflag = Some(last_flag);
    ops.space = Some(space);
    ops.free = Some(free);
    let content = Content {
        n,
        last_flag: 0,
        factors: Factors::None,
        d: Vec::new(),
        l: Vec::new(),
        u1: Vec::new(),
        u2: Vec::new(),
        swap: Vec::new(),
        r: Vec::new(),
        w1: Vec::new(),
        w2: Vec::new(),
        ml: 0,
        smu: 0,
        ldim: 0,
        band: Vec::new(),
        pivots: vec![0; n],
    };
    (*s).content = Box::into_raw(Box::new(content)).cast();
    s
}

/// The content of one of our solvers.
///
/// # Safety
/// `s` must be a live solver made by [`new`], not otherwise borrowed during the call.
pub(crate) unsafe fn content<'a>(s: SUNLinearSolver) -> Option<&'a mut Content> {
    if s.is_null() {
        None
    } else {
        ((*s).content as *mut Content).as_mut()
    }
}

unsafe extern "C" fn get_type(_s: SUNLinearSolver) -> sundials_sys::SUNLinearSolver_Type {
    sundials_sys::SUNLinearSolver_Type_SUNLINEARSOLVER_DIRECT
}

unsafe extern "C" fn get_id(_s: SUNLinearSolver) -> sundials_sys::SUNLinearSolver_ID {
    sundials_sys::SUNLinearSolver_ID_SUNLINEARSOLVER_CUSTOM
}

unsafe extern "C" fn initialize(s: SUNLinearSolver) -> c_int {
    // SAFETY: SUNDIALS passes the solver it was given, alive until `free`.
    match content(s) {
        Some(c) => {
            c.last_flag = 0;
            SUCCESS
        }
        None => MEM_NULL,
    }
}

unsafe extern "C" fn last_flag(s: SUNLinearSolver) -> Index {
    // SAFETY: as in `initialize`.
    content(s).map_or(MEM_NULL as Index, |c| c.last_flag)
}

unsafe extern "C" fn space(s: SUNLinearSolver, lrw: *mut std::ffi::c_long, liw: *mut std::ffi::c_long) -> c_int {
    // SAFETY: as in `initialize`; the out-pointers are checked for NULL.
    let Some(c) = content(s) else { return MEM_NULL };
    if !lrw.is_null() {
        let reals = [&c.d, &c.l, &c.u1, &c.u2, &c.r, &c.w1, &c.w2, &c.band].iter().map(|v| v.capacity()).sum::<usize>();
        *lrw = reals as std::ffi::c_long;
    }
    if !liw.is_null() {
        *liw = (c.pivots.capacity() + c.swap.capacity() + 2) as std::ffi::c_long;
    }
    SUCCESS
}

unsafe extern "C" fn free(s: SUNLinearSolver) -> c_int {
    if s.is_null() {
        return SUCCESS;
    }
    let c = (*s).content as *mut Content;
    if !c.is_null() {
        // SAFETY: made by Box::into_raw in `new`, freed once.
        drop(Box::from_raw(c));
        (*s).content = ptr::null_mut();
    }
    // SAFETY: frees the ops table and shell from SUNLinSolNewEmpty.
    sundials_sys::SUNLinSolFreeEmpty(s);
    SUCCESS
}

/// The band matrix A as SUNDIALS stores it: A(i, j) = data[j * ldim + smu + i - j].
struct BandView<'a> {
    data: &'a [f64],
    n: usize,
    mu: usize,
    ml: usize,
    smu: usize,
    ldim: usize,
}

impl BandView<'_> {
    /// A(i, j) for i in [j - mu, j + ml].
    fn get(&self, i: usize, j: usize) -> f64 {
        self.data[j * self.ldim + self.smu + i - j]
    }
}

unsafe extern "C" fn setup(s: SUNLinearSolver, a: SUNMatrix) -> c_int {
    // SAFETY: SUNDIALS passes our solver and the live band matrix it just filled, which nothing
    // writes during setup; the view covers exactly the matrix's ldim * columns doubles.
    let Some(c) = content(s) else { return MEM_NULL };
    let Some(b) = BandStorage::of(a) else { return ILL_INPUT };
    let n = b.columns;
    if n != c.n || b.rows != n {
        return ILL_INPUT;
    }
    let view = BandView { data: b.slice(), n, mu: b.upper, ml: b.lower, smu: b.stored_upper, ldim: b.ldim };
    catch_unwind(AssertUnwindSafe(|| c.factor(&view))).unwrap_or(PACKAGE_FAIL_UNREC)
}

unsafe extern "C" fn solve(s: SUNLinearSolver, _a: SUNMatrix, x: N_Vector, b: N_Vector, _tol: f64) -> c_int {
    // SAFETY: SUNDIALS passes our solver and two live vectors of length n with array data (serial or
    // Rust vectors), either the same vector or not overlapping; `ptr::copy` allows overlap anyway.
    let Some(c) = content(s) else { return MEM_NULL };
    let n = c.n;
    if x.is_null()
        || b.is_null()
        || to_len(sundials_sys::N_VGetLength(x)) != Some(n)
        || to_len(sundials_sys::N_VGetLength(b)) != Some(n)
    {
        return ILL_INPUT;
    }
    let (xp, bp) = (sundials_sys::N_VGetArrayPointer(x), sundials_sys::N_VGetArrayPointer(b));
    if n == 0 {
        c.last_flag = 0;
        return SUCCESS;
    }
    if xp.is_null() || bp.is_null() {
        return MEM_NULL;
    }
    if xp != bp {
        ptr::copy(bp, xp, n);
    }
    let xs = std::slice::from_raw_parts_mut(xp, n);
    let flag = catch_unwind(AssertUnwindSafe(|| c.solve(xs))).unwrap_or(PACKAGE_FAIL_UNREC);
    if flag == SUCCESS {
        c.last_flag = 0;
    }
    flag
}

/// A subnormal x (0 < |x| < 2.2e-308) as a zero of its sign, anything else as it is. Ahead of a
/// loading front the Newton corrections decay geometrically from cell to cell into the subnormal
/// range, where every multiply and divide of the substitution chain costs a microcode assist (about
/// a hundred cycles): flushing them made a 25,600-cell FIB run a third faster. The change to the
/// solution is below 2.2e-308 per entry, far under any tolerance.
#[inline(always)]
fn flush_subnormal(x: f64) -> f64 {
    if x.is_subnormal() {
        0.0f64.copysign(x)
    } else {
        x
    }
}

impl Content {
    /// Factor A, recording which factors were made; SUNDIALS' return conventions. (Not inlined into
    /// the `catch_unwind` closure, so that profiles name it.)
    #[inline(never)]
    fn factor(&mut self, a: &BandView) -> c_int {
        let flag = if a.mu == 1 && a.ml == 1 { self.tridiagonal(a) } else { self.general(a) };
        self.last_flag = flag as Index;
        if flag > 0 {
            self.factors = Factors::None;
            LUFACT_FAIL
        } else {
            SUCCESS
        }
    }

    /// `bandGBTRF` for mu = ml = 1: at step k only rows k and k + 1 compete for the pivot, and an
    /// exchange moves u1_{k+1} into the fill position u2_k. Returns the zero-pivot flag (0, or the
    /// 1-based column of a zero pivot); the factors are Thomas's if no rows were exchanged.
    fn tridiagonal(&mut self, a: &BandView) -> usize {
        let n = a.n;
        let (d, l, u1, u2, swap) = (&mut self.d, &mut self.l, &mut self.u1, &mut self.u2, &mut self.swap);
        d.clear();
        d.extend((0..n).map(|k| a.get(k, k)));
        l.clear();
        l.extend((1..n).map(|k| a.get(k, k - 1)));
        u1.clear();
        u1.extend((1..n).map(|k| a.get(k - 1, k)));
        u2.clear();
        u2.resize(n.saturating_sub(2), 0.0);
        swap.clear();
        swap.resize(n.saturating_sub(1), false);
        self.factors = Factors::None;
        let mut exchanged = false;
        for k in 0..n.saturating_sub(1) {
            if l[k].abs() > d[k].abs() {
                // Row k + 1 is the pivot row: exchange rows k and k + 1 in columns k, k + 1, k + 2.
                exchanged = true;
                swap[k] = true;
                std::mem::swap(&mut d[k], &mut l[k]);
                std::mem::swap(&mut u1[k], &mut d[k + 1]);
                if k + 2 < n {
                    std::mem::swap(&mut u2[k], &mut u1[k + 1]);
                }
            }
            if d[k] == 0.0 {
                return k + 1; // a zero column: bandGBTRF's zero pivot
            }
            // bandGBTRF's multiplier -1 / d_k, exactly (negation is exact).
            let lk = l[k] * -(1.0 / d[k]);
            l[k] = lk;
            if u1[k] != 0.0 {
                d[k + 1] += u1[k] * lk;
            }
            if k + 2 < n && u2[k] != 0.0 {
                u1[k + 1] += u2[k] * lk;
            }
        }
        if n > 0 && d[n - 1] == 0.0 {
            return n;
        }
        self.r.clear();
        self.r.extend(d.iter().map(|&d| 1.0 / d));
        self.w1.clear();
        self.w1.extend(u1.iter().zip(&self.r).map(|(u, r)| u * r));
        self.w2.clear();
        self.w2.extend(u2.iter().zip(&self.r).map(|(u, r)| u * r));
        self.factors = if exchanged { Factors::TridiagonalPivoting } else { Factors::Thomas };
        0
    }

    /// Band LU with partial pivoting: `bandGBTRF` on a copy of A in SUNDIALS' layout.
    fn general(&mut self, a: &BandView) -> usize {
        let (n, mu, ml) = (a.n, a.mu, a.ml);
        self.factors = Factors::None;
        if n == 0 {
            self.factors = Factors::Band;
            return 0;
        }
        let smu = (n - 1).min(mu + ml);
        let ldim = smu + ml + 1;
        self.band.clear();
        self.band.resize(n * ldim, 0.0);
        for j in 0..n {
            for i in j.saturating_sub(mu)..=(n - 1).min(j + ml) {
                self.band[j * ldim + smu + i - j] = a.get(i, j);
            }
        }
        (self.ml, self.smu, self.ldim) = (ml, smu, ldim);
        self.pivots.resize(n, 0);
        let (band, p) = (&mut self.band, &mut self.pivots);
        for k in 0..n - 1 {
            let ck = k * ldim + smu; // (k, k); (i, k) at ck + i - k
            let last_row = (n - 1).min(k + ml);
            let mut l = k;
            let mut max = band[ck].abs();
            for i in k + 1..=last_row {
                if band[ck + i - k].abs() > max {
                    l = i;
                    max = band[ck + i - k].abs();
                }
            }
            p[k] = l;
            if band[ck + l - k] == 0.0 {
                return k + 1;
            }
            let swap = l != k;
            if swap {
                band.swap(ck + l - k, ck);
            }
            let mult = -1.0 / band[ck];
            for i in k + 1..=last_row {
                band[ck + i - k] *= mult;
            }
            for j in k + 1..=(n - 1).min(k + smu) {
                let cj = j * ldim + smu; // (j, j); (i, j) at cj + i - j, with i >= j - smu
                let (sl, sk) = (cj + l - j, cj + k - j);
                let a_kj = band[sl];
                if swap {
                    band[sl] = band[sk];
                    band[sk] = a_kj;
                }
                if a_kj != 0.0 {
                    for i in k + 1..=last_row {
                        band[cj + i - j] += a_kj * band[ck + i - k];
                    }
                }
            }
        }
        p[n - 1] = n - 1;
        if band[(n - 1) * ldim + smu] == 0.0 {
            return n;
        }
        self.factors = Factors::Band;
        0
    }

    /// x = A^-1 x with the last factors (not inlined, as `factor`).
    #[inline(never)]
    fn solve(&self, x: &mut [f64]) -> c_int {
        match self.factors {
            Factors::Thomas => self.thomas_solve(x),
            Factors::TridiagonalPivoting => self.tridiagonal_solve(x),
            Factors::Band => self.general_solve(x),
            Factors::None => return ILL_INPUT,
        }
        SUCCESS
    }

    /// Without exchanges: y_{k+1} = x_{k+1} + y_k l_k forwards, then x_k = y_k r_k - x_{k+1} w1_k
    /// backwards. The back substitution's chain from x_{k+1} to x_k is one multiply and one subtract
    /// (`bandGBTRS` divides by d_k there); it rounds differently, by a few units of round-off per row.
    fn thomas_solve(&self, x: &mut [f64]) {
        if let Some((first, rest)) = x.split_first_mut() {
            let mut prev = *first;
            for (xi, &l) in rest.iter_mut().zip(&self.l) {
                *xi = flush_subnormal(*xi + prev * l);
                prev = *xi;
            }
        }
        if let (Some((last, head)), Some((&r_last, r))) = (x.split_last_mut(), self.r.split_last()) {
            *last = flush_subnormal(*last * r_last);
            let mut next = *last;
            for ((xi, &r), &w1) in head.iter_mut().rev().zip(r.iter().rev()).zip(self.w1.iter().rev()) {
                *xi = flush_subnormal(*xi * r - next * w1);
                next = *xi;
            }
        }
    }

    /// With exchanges: forwards, exchange x_k and x_{k+1} where the rows were, then x_{k+1} += x_k l_k;
    /// backwards x_k = (y_k r_k - x_{k+2} w2_k) - x_{k+1} w1_k, the x_{k+1} term last so that the
    /// chain from x_{k+1} to x_k is one multiply and one subtract.
    fn tridiagonal_solve(&self, x: &mut [f64]) {
        let mut rows = x.iter_mut();
        if let Some(mut prev) = rows.next() {
            for ((xi, &l), &swap) in rows.zip(&self.l).zip(&self.swap) {
                if swap {
                    std::mem::swap(prev, xi);
                }
                *xi = flush_subnormal(*xi + *prev * l);
                prev = xi;
            }
        }
        self.tridiagonal_back(x);
    }

    /// The back substitution of [`Self::tridiagonal_solve`].
    fn tridiagonal_back(&self, x: &mut [f64]) {
        let Some((last, head)) = x.split_last_mut() else { return };
        let Some((&r_last, r)) = self.r.split_last() else { return };
        *last = flush_subnormal(*last * r_last);
        let (mut next, mut next2) = (*last, 0.0); // x_{k+1}, x_{k+2}
                                                  // Row n - 2 has no fill term; rows 0..n - 2 have w2.
        let mut rows = head.iter_mut().rev().zip(r.iter().rev()).zip(self.w1.iter().rev());
        if let Some(((xi, &r), &w1)) = rows.next() {
            *xi = flush_subnormal(*xi * r - next * w1);
            (next2, next) = (next, *xi);
        }
        for (((xi, &r), &w1), &w2) in rows.zip(self.w2.iter().rev()) {
            *xi = flush_subnormal((*xi * r - next2 * w2) - next * w1);
            (next2, next) = (next, *xi);
        }
    }

    /// `bandGBTRS`: forward substitution with the row exchanges, then back substitution.
    fn general_solve(&self, b: &mut [f64]) {
        let (n, ml, smu, ldim, a) = (b.len(), self.ml, self.smu, self.ldim, &self.band);
        if n == 0 {
            return;
        }
        for k in 0..n - 1 {
            let l = self.pivots[k];
            let mult = b[l];
            if l != k {
                b[l] = b[k];
                b[k] = mult;
            }
            let ck = k * ldim + smu;
            for i in k + 1..=(n - 1).min(k + ml) {
                b[i] += mult * a[ck + i - k];
            }
        }
        for k in (0..n).rev() {
            let ck = k * ldim + smu;
            b[k] /= a[ck];
            let mult = -b[k];
            for i in k.saturating_sub(smu)..k {
                b[i] += mult * a[ck + i - k];
            }
        }
    }
}

#[cfg(test)]
mod tests {
    //! The Rust band solver against `SUNLinSol_Band` on the same matrices and right-hand sides.

    use super::super::context::Context;
    use super::*;
    use sundials_sys as s;

    use crate::sundials::test_rng::Lcg;

    /// How to draw a matrix.
    #[derive(Debug, Clone, Copy, PartialEq)]
    enum Kind {
        /// Diagonally dominant by columns: no row exchanges.
        Dominant,
        /// Uniform entries: exchanges here and there.
        Random,
        /// Subdiagonal entries 4 times the rest: exchanges at most steps (larger factors shrink the
        /// pivots geometrically until they underflow to zero, for both solvers alike).
        Exchanges,
        /// Dominant but for a small a_00 over a large a_10, like IDA's algebraic boundary row:
        /// one exchange, at k = 0.
        BoundaryRow,
        /// Dominant but |a_10| = |a_00|: SUNDIALS keeps the first of equal candidates.
        Tie,
    }

    /// A dense copy of a band matrix, for residuals.
    struct Dense {
        n: usize,
        a: Vec<f64>,
    }

    impl Dense {
        fn residual(&self, x: &[f64], b: &[f64]) -> f64 {
            (0..self.n)
                .map(|i| ((0..self.n).map(|j| self.a[i * self.n + j] * x[j]).sum::<f64>() - b[i]).abs())
                .fold(0.0, f64::max)
        }
    }

    /// Two identical band matrices (one for each solver: SUNLinSol_Band factors in place).
    unsafe fn matrices(
        ctx: &Context,
        n: usize,
        mu: usize,
        ml: usize,
        kind: Kind,
        rng: &mut Lcg,
    ) -> (SUNMatrix, SUNMatrix, Dense) {
        let (a, b) = (
            s::SUNBandMatrix(n as _, mu as _, ml as _, ctx.raw()),
            s::SUNBandMatrix(n as _, mu as _, ml as _, ctx.raw()),
        );
        assert!(!a.is_null() && !b.is_null());
        let mut dense = Dense { n, a: vec![0.0; n * n] };
        let ldim = s::SUNBandMatrix_LDim(a) as usize;
        let smu = s::SUNBandMatrix_StoredUpperBandwidth(a) as usize;
        let (da, db) = (s::SUNBandMatrix_Data(a), s::SUNBandMatrix_Data(b));
        for j in 0..n {
            let mut column = 0.0;
            for i in j.saturating_sub(mu)..=(n - 1).min(j + ml) {
                let mut v = rng.symmetric();
                if kind == Kind::Exchanges && i == j + 1 {
                    v = 4.0 * v.signum();
                }
                if i != j {
                    column += v.abs();
                }
                dense.a[i * n + j] = v;
            }
            if matches!(kind, Kind::Dominant | Kind::BoundaryRow | Kind::Tie) {
                dense.a[j * n + j] = (column + 0.5) * if rng.symmetric() < 0.0 { -1.0 } else { 1.0 };
            }
            if kind == Kind::BoundaryRow && j == 0 && n > 1 && ml > 0 {
                dense.a[0] = 1.0;
                dense.a[n] = 2.7e4;
            }
            if kind == Kind::Tie && j == 0 && n > 1 && ml > 0 {
                dense.a[n] = -dense.a[0];
            }
            for i in j.saturating_sub(mu)..=(n - 1).min(j + ml) {
                *da.add(j * ldim + smu + i - j) = dense.a[i * n + j];
                *db.add(j * ldim + smu + i - j) = dense.a[i * n + j];
            }
        }
        (a, b, dense)
    }

    unsafe fn serial(ctx: &Context, values: &[f64]) -> N_Vector {
        let v = s::N_VNew_Serial(values.len() as _, ctx.raw());
        if !values.is_empty() {
            std::slice::from_raw_parts_mut(s::N_VGetArrayPointer(v), values.len()).copy_from_slice(values);
        }
        v
    }

    unsafe fn values(v: N_Vector) -> Vec<f64> {
        let n = s::N_VGetLength(v) as usize;
        if n == 0 {
            return Vec::new();
        }
        std::slice::from_raw_parts(s::N_VGetArrayPointer(v), n).to_vec()
    }

    /// kappa_inf(A) = ||A||_inf ||A^-1||_inf, A^-1 column by column from SUNDIALS' band solver
    /// (factored already).
    unsafe fn condition(ctx: &Context, reference: SUNLinearSolver, am: SUNMatrix, dense: &Dense) -> f64 {
        let n = dense.n;
        let mut row_sums = vec![0.0; n];
        let (e, col) = (serial(ctx, &vec![0.0; n]), serial(ctx, &vec![0.0; n]));
        for j in 0..n {
            let mut unit = vec![0.0; n];
            unit[j] = 1.0;
            std::slice::from_raw_parts_mut(s::N_VGetArrayPointer(e), n).copy_from_slice(&unit);
            assert_eq!(s::SUNLinSolSolve(reference, am, col, e, 0.0), 0);
            row_sums.iter_mut().zip(values(col)).for_each(|(r, v)| *r += v.abs());
        }
        s::N_VDestroy(e);
        s::N_VDestroy(col);
        let inverse = row_sums.iter().fold(0.0, |m: f64, &v| m.max(v));
        let a = (0..n).map(|i| dense.a[i * n..(i + 1) * n].iter().map(|v| v.abs()).sum::<f64>()).fold(0.0, f64::max);
        a * inverse
    }

    /// gamma_k = k u / (1 - k u), u = 2^-53.
    fn gamma(k: usize) -> f64 {
        let ku = k as f64 * f64::EPSILON / 2.0;
        ku / (1.0 - ku)
    }

    /// How far two backward-stable solutions of A x = b may lie apart, relative to ||x||_inf: LU with
    /// partial pivoting gives the exact solution of (A + dA) x = b with ||dA||_inf <= gamma_3n rho
    /// ||A||_inf, rho <= 2 the growth factor of a tridiagonal matrix (Higham, *Accuracy and
    /// Stability of Numerical Algorithms*, theorems 9.5 and 9.14), so each solution lies within
    /// 2 gamma_3n kappa_inf(A) of x to first order, and the two within twice that. (The Rust solver
    /// and `bandGBTRS` differ only in the back substitution: reciprocal pivots and scaled rows.)
    fn tridiagonal_bound(n: usize, kappa: f64) -> f64 {
        4.0 * gamma(3 * n.max(1)) * kappa
    }

    /// Factor and solve with both solvers; the Rust solution's factors, the largest difference from
    /// SUNDIALS' relative to the largest entry, and kappa_inf(A).
    unsafe fn compare(n: usize, mu: usize, ml: usize, kind: Kind, rng: &mut Lcg) -> (Factors, f64, f64) {
        let ctx = Context::new().unwrap();
        let (am, bm, dense) = matrices(&ctx, n, mu, ml, kind, rng);
        let rhs: Vec<f64> = (0..n).map(|_| rng.symmetric()).collect();
        let (b, x_ref, x_rust) = (serial(&ctx, &rhs), serial(&ctx, &vec![0.0; n]), serial(&ctx, &vec![0.0; n]));
        let reference = s::SUNLinSol_Band(b, am, ctx.raw());
        let rust = new(ctx.raw(), n);
        assert_eq!(s::SUNLinSolGetType(rust), s::SUNLinSolGetType(reference));
        assert_eq!(s::SUNLinSolGetID(rust), s::SUNLinearSolver_ID_SUNLINEARSOLVER_CUSTOM);
        assert_eq!(s::SUNLinSolInitialize(reference), 0);
        assert_eq!(s::SUNLinSolInitialize(rust), 0);
        let flags = (s::SUNLinSolSetup(reference, am), s::SUNLinSolSetup(rust, bm));
        let what = format!("n={n} mu={mu} ml={ml} {kind:?}");
        assert_eq!(flags, (0, 0), "{what}: setup flags");
        assert_eq!(s::SUNLinSolSolve(reference, am, x_ref, b, 0.0), 0);
        assert_eq!(s::SUNLinSolSolve(rust, bm, x_rust, b, 0.0), 0);
        let (xr, xs) = (values(x_ref), values(x_rust));
        let scale = xr.iter().fold(0.0, |m: f64, v| m.max(v.abs()));
        let diff = xr.iter().zip(&xs).fold(0.0, |m: f64, (a, b)| m.max((a - b).abs())) / scale.max(f64::MIN_POSITIVE);
        let kappa = condition(&ctx, reference, am, &dense);
        // Independently of SUNDIALS: the residual is at round-off.
        let residual = dense.residual(&xs, &rhs);
        let a_max = dense.a.iter().fold(0.0, |m: f64, v| m.max(v.abs()));
        assert!(residual <= 1e-10 * a_max * scale.max(1.0), "{what}: residual {residual:e}");
        // Solving in place (x = b) gives the same.
        let inplace = serial(&ctx, &rhs);
        assert_eq!(s::SUNLinSolSolve(rust, bm, inplace, inplace, 0.0), 0);
        assert_eq!(values(inplace), xs, "{what}: in place");
        let factors = content(rust).unwrap().factors;
        for v in [b, x_ref, x_rust, inplace] {
            s::N_VDestroy(v);
        }
        s::SUNLinSolFree(reference);
        s::SUNLinSolFree(rust);
        s::SUNMatDestroy(am);
        s::SUNMatDestroy(bm);
        (factors, diff, kappa)
    }

    #[test]
    fn tridiagonal_solutions_agree_with_sundials_band_solver_to_the_rounding_bound() {
        let mut rng = Lcg(1);
        let mut seen = Vec::new();
        for n in [1, 2, 3, 4, 7, 50, 401] {
            for kind in [Kind::Dominant, Kind::Random, Kind::Exchanges, Kind::BoundaryRow, Kind::Tie] {
                for _ in 0..5 {
                    // SAFETY: the helpers create, use and free their SUNDIALS objects.
                    let (factors, diff, kappa) = unsafe { compare(n, 1, 1, kind, &mut rng) };
                    let bound = tridiagonal_bound(n, kappa);
                    assert!(diff <= bound, "n={n} {kind:?}: relative difference {diff:e}, bound {bound:e}");
                    if kind == Kind::Dominant {
                        assert_eq!(factors, Factors::Thomas, "n={n}: a dominant matrix needs no exchanges");
                    }
                    if (kind == Kind::Exchanges || kind == Kind::BoundaryRow) && n > 1 {
                        assert_eq!(factors, Factors::TridiagonalPivoting, "n={n} {kind:?}");
                    }
                    seen.push(factors);
                }
            }
        }
        assert!(seen.contains(&Factors::Thomas) && seen.contains(&Factors::TridiagonalPivoting));
    }

    #[test]
    fn wider_bands_solve_as_sundials_band_solver_does() {
        let mut rng = Lcg(2);
        for n in [1, 2, 3, 6, 40, 200] {
            for (mu, ml) in [(0, 0), (0, 1), (1, 0), (2, 1), (1, 2), (3, 2), (2, 4)] {
                for kind in [Kind::Dominant, Kind::Random, Kind::Exchanges, Kind::BoundaryRow, Kind::Tie] {
                    // SAFETY: as above.
                    let (factors, diff, _) = unsafe { compare(n, mu, ml, kind, &mut rng) };
                    assert_eq!(factors, Factors::Band);
                    // The general LU evaluates `bandGBTRF`/`bandGBTRS`'s expressions: bitwise equal.
                    assert_eq!(diff, 0.0, "n={n} mu={mu} ml={ml} {kind:?}");
                }
            }
        }
    }

    /// A zero pivot gives SUNLinSol_Band's recoverable failure and last flag.
    #[test]
    fn zero_pivots_are_recoverable_failures_with_sundials_flag() {
        // (n, mu, ml, entries (i, j, value)), each singular at a different column.
        type Entries = Vec<(usize, usize, f64)>;
        let cases: Vec<(usize, usize, usize, Entries)> = vec![
            // Column 0 all zero.
            (4, 1, 1, vec![(0, 1, 1.0), (1, 1, 2.0), (2, 2, 3.0), (3, 3, 4.0), (2, 1, 1.0)]),
            // [[1, 1], [1, 1]] block: the second pivot cancels to zero.
            (3, 1, 1, vec![(0, 0, 1.0), (0, 1, 1.0), (1, 0, 1.0), (1, 1, 1.0), (2, 2, 5.0)]),
            // The last diagonal zero.
            (3, 1, 1, vec![(0, 0, 2.0), (1, 1, 2.0), (0, 1, 0.5)]),
            // Wider band, zero pivot after an exchange.
            (5, 2, 2, vec![(0, 0, 1.0), (1, 0, 2.0), (0, 1, 2.0), (1, 1, 4.0), (2, 2, 1.0), (3, 3, 1.0), (4, 4, 1.0)]),
        ];
        let ctx = Context::new().unwrap();
        for (n, mu, ml, entries) in cases {
            // SAFETY: matrices of the stated shape, entries inside the band; objects freed below.
            unsafe {
                let (a, b) = (
                    s::SUNBandMatrix(n as _, mu as _, ml as _, ctx.raw()),
                    s::SUNBandMatrix(n as _, mu as _, ml as _, ctx.raw()),
                );
                for &(i, j, v) in &entries {
                    *s::SUNBandMatrix_Column(a, j as _).offset(i as isize - j as isize) = v;
                    *s::SUNBandMatrix_Column(b, j as _).offset(i as isize - j as isize) = v;
                }
                let template = serial(&ctx, &vec![0.0; n]);
                let reference = s::SUNLinSol_Band(template, a, ctx.raw());
                let rust = new(ctx.raw(), n);
                let flag = s::SUNLinSolSetup(reference, a);
                assert_eq!(flag, s::SUNLS_LUFACT_FAIL as c_int, "SUNDIALS on {entries:?}");
                assert_eq!(s::SUNLinSolSetup(rust, b), flag, "{entries:?}");
                assert!(s::SUNLinSolLastFlag(reference) > 0);
                assert_eq!(s::SUNLinSolLastFlag(rust), s::SUNLinSolLastFlag(reference), "{entries:?}");
                // No factors to solve with: an error, not a wrong answer.
                assert_eq!(s::SUNLinSolSolve(rust, b, template, template, 0.0), ILL_INPUT);
                s::N_VDestroy(template);
                s::SUNLinSolFree(reference);
                s::SUNLinSolFree(rust);
                s::SUNMatDestroy(a);
                s::SUNMatDestroy(b);
            }
        }
    }

    /// Solutions that decay from row to row into the subnormal range (as Newton corrections do ahead
    /// of a loading front): SUNDIALS carries subnormals, the Rust substitutions flush them to zero of
    /// the same sign. Every entry agrees with SUNDIALS' to the rounding bound plus the flushed amount
    /// (less than the smallest normal number).
    #[test]
    fn subnormal_entries_are_flushed_and_the_rest_agrees_with_sundials() {
        let ctx = Context::new().unwrap();
        let n = 160;
        // Rows with IDA's boundary row (one exchange) and without: both tridiagonal paths.
        for (boundary_row, expected) in [(false, Factors::Thomas), (true, Factors::TridiagonalPivoting)] {
            // SAFETY: objects made here, used on this thread and freed at the end.
            unsafe {
                let (am, bm) = (s::SUNBandMatrix(n, 1, 1, ctx.raw()), s::SUNBandMatrix(n, 1, 1, ctx.raw()));
                for m in [am, bm] {
                    for j in 0..n as usize {
                        let column = s::SUNBandMatrix_Column(m, j as _);
                        *column = if boundary_row && j == 0 { 1e-3 } else { 1.0 };
                        if j + 1 < n as usize {
                            *column.add(1) = if boundary_row && j == 0 { 1.0 } else { -1e-3 };
                            // (j + 1, j)
                        }
                        if j > 0 {
                            *column.sub(1) = -1e-3; // (j - 1, j)
                        }
                    }
                }
                let mut rhs = vec![0.0; n as usize];
                rhs[0] = 1.0;
                rhs[1] = -0.5;
                let (b, x_ref, x_rust) = (serial(&ctx, &rhs), serial(&ctx, &rhs), serial(&ctx, &rhs));
                let (reference, rust) = (s::SUNLinSol_Band(b, am, ctx.raw()), new(ctx.raw(), n as usize));
                assert_eq!((s::SUNLinSolSetup(reference, am), s::SUNLinSolSetup(rust, bm)), (0, 0));
                assert_eq!(content(rust).unwrap().factors, expected);
                assert_eq!(s::SUNLinSolSolve(reference, am, x_ref, b, 0.0), 0);
                assert_eq!(s::SUNLinSolSolve(rust, bm, x_rust, b, 0.0), 0);
                let (xr, xs) = (values(x_ref), values(x_rust));
                assert!(xr.iter().any(|v| v.is_subnormal()), "the case reaches the subnormal range");
                assert!(!xs.iter().any(|v| v.is_subnormal()), "no subnormal survives");
                // The matrices are diagonally dominant (|a_jj| >= 1, off-diagonal 1e-3 but for the
                // boundary row), kappa_inf below 2.1e3 either way; the bound with kappa = 1e4.
                let scale = xr.iter().fold(0.0, |m: f64, v| m.max(v.abs()));
                let bound = tridiagonal_bound(n as usize, 1e4) * scale + f64::MIN_POSITIVE;
                for (i, (a, b)) in xr.iter().zip(&xs).enumerate() {
                    assert!((a - b).abs() <= bound, "row {i}: {a:e} vs {b:e}");
                }
                for v in [b, x_ref, x_rust] {
                    s::N_VDestroy(v);
                }
                s::SUNLinSolFree(reference);
                s::SUNLinSolFree(rust);
                s::SUNMatDestroy(am);
                s::SUNMatDestroy(bm);
            }
        }
    }

    #[test]
    fn solves_with_rust_vectors_too() {
        let ctx = Context::new().unwrap();
        let mut rng = Lcg(3);
        // SAFETY: a live matrix, solver and vectors of matching size, freed below.
        unsafe {
            let n = 30;
            let (a, b, dense) = matrices(&ctx, n, 1, 1, Kind::Exchanges, &mut rng);
            let rhs: Vec<f64> = (0..n).map(|_| rng.symmetric()).collect();
            let (x, r) = (super::super::rust_vector::new(ctx.raw(), n), super::super::rust_vector::new(ctx.raw(), n));
            std::slice::from_raw_parts_mut(s::N_VGetArrayPointer(r), n).copy_from_slice(&rhs);
            let solver = new(ctx.raw(), n);
            assert_eq!(s::SUNLinSolSetup(solver, a), 0);
            assert_eq!(s::SUNLinSolSolve(solver, a, x, r, 0.0), 0);
            let xs = values(x);
            let scale = xs.iter().fold(1.0, |m: f64, v| m.max(v.abs()));
            assert!(dense.residual(&xs, &rhs) < 1e-13 * scale, "residual {:e}", dense.residual(&xs, &rhs));
            // A matrix of another size is refused, not read out of bounds.
            let small = s::SUNBandMatrix(5, 1, 1, ctx.raw());
            assert_eq!(s::SUNLinSolSetup(solver, small), ILL_INPUT);
            s::N_VDestroy(x);
            s::N_VDestroy(r);
            s::SUNLinSolFree(solver);
            s::SUNMatDestroy(a);
            s::SUNMatDestroy(b);
            s::SUNMatDestroy(small);
        }
    }
}
