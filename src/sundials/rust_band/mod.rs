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
//!
//! The code: `factor.rs` holds the factorisations and substitutions (safe, on slices), this file
//! the solver's C shells, which check SUNDIALS' matrix and vectors and hand them over as slices.

mod factor;

use std::ffi::c_int;
use std::panic::{catch_unwind, AssertUnwindSafe};
use std::ptr;

use sundials_sys::{N_Vector, SUNContext, SUNLinearSolver, SUNMatrix};

use super::error::to_len;
use super::linear::BandStorage;
#[cfg(test)]
use factor::Factors;
use factor::{BandView, Content};

type Index = sundials_sys::sunindextype;

// SUNDIALS 6's linear solver return codes, by value (SUNDIALS 7 keeps the positive, recoverable ones
// and replaces the negative ones; IDA and CVODE only look at the sign of these).
const SUCCESS: c_int = 0;
/// Recoverable: a zero pivot.
const LUFACT_FAIL: c_int = 808;
const MEM_NULL: c_int = -801;
const ILL_INPUT: c_int = -802;
const PACKAGE_FAIL_UNREC: c_int = -809;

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
    (*s).content = Box::into_raw(Box::new(Content::new(n))).cast();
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
    let (reals, integers) = c.space();
    if !lrw.is_null() {
        *lrw = reals as std::ffi::c_long;
    }
    if !liw.is_null() {
        *liw = integers as std::ffi::c_long;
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

#[cfg(test)]
mod tests;
