//! Sparse Jacobians: a fixed CSC [`Pattern`], the SUNDIALS sparse matrix it is written into, and a
//! custom SUNDIALS direct linear solver whose content is faer's sparse LU.
//!
//! The symbolic LU (fill-reducing column ordering and elimination structure) depends only on the
//! pattern, so it is computed once, at the first setup; every setup after that recomputes only the
//! numeric factors, reusing the storage of the previous ones, and solves reuse one preallocated
//! workspace (they do not allocate).
//!
//! SUNDIALS zeroes the Jacobian with `SUNMatZero` before each evaluation, and for a sparse matrix
//! that clears the column pointers and row indices as well as the values (SUNMatZero_Sparse sets
//! `indexptrs` and `indexvals` to 0). [`SparseMut`] therefore writes the whole pattern back every
//! time it is handed to a Jacobian callback, and the solver's setup checks that the matrix it is
//! given still has exactly the pattern its symbolic factorisation was made for.
//!
//! The code: `pattern.rs` holds [`Pattern`], `lu.rs` the LU on slices (safe), this file the C
//! shells: the matrix and the Jacobian sink over SUNDIALS' storage, and the solver's operations.

// Every unsafe operation sits in its own block with the reason it is sound, unsafe fns included.
#![deny(unsafe_op_in_unsafe_fn)]

mod lu;
mod pattern;

pub use pattern::Pattern;

use super::context::Context;
use super::error::{to_c, to_len, Error};
use super::linear::MatrixSink;
use lu::FaerLu;
use std::ffi::c_int;
use std::panic::{catch_unwind, AssertUnwindSafe};
use std::sync::Arc;
use sundials_sys::{sunindextype, N_Vector, SUNLinearSolver, SUNMatrix};

/// Allocate an n x n CSC SUNDIALS matrix with room for the pattern, its pattern written and its
/// values zero.
pub(crate) fn new_matrix(ctx: &Context, pattern: &Pattern) -> Result<SUNMatrix, Error> {
    let n: sunindextype = to_c("SUNSparseMatrix", "the pattern's size", pattern.n)?;
    // A pattern without entries still gets one slot (malloc(0) may return NULL).
    let capacity: sunindextype = to_c("SUNSparseMatrix", "the pattern's entries", pattern.nnz().max(1))?;
    // SAFETY: SUNSparseMatrix only allocates, in a live context; NULL is checked before use.
    let matrix = unsafe { sundials_sys::SUNSparseMatrix(n, n, capacity, sundials_sys::CSC_MAT as c_int, ctx.raw()) };
    if matrix.is_null() {
        return Err(Error::Null { function: "SUNSparseMatrix" });
    }
    // SAFETY: the matrix was just created with the pattern's size and capacity and is not shared.
    if unsafe { SparseMut::new(matrix, pattern) }.is_none() {
        // SAFETY: created above, referenced nowhere else, destroyed once.
        unsafe { sundials_sys::SUNMatDestroy(matrix) };
        return Err(Error::Null { function: "SUNSparseMatrix" });
    }
    Ok(matrix)
}

/// A SUNDIALS CSC matrix whose index arrays equal the pattern's, and its values.
///
/// # Safety
/// `m` must be a live SUNDIALS matrix that nothing writes during the borrow.
unsafe fn matrix_values<'a>(m: SUNMatrix, pattern: &Pattern) -> Option<&'a [f64]> {
    // SAFETY: `m` is live (the caller's contract).
    let (ptrs, rows, data) = unsafe { raw_parts(m, pattern) }?;
    let nnz = pattern.nnz();
    // SAFETY: `raw_parts` checked that `m` is CSC with n + 1 column pointers and room for at least
    // nnz row indices and values, all non-NULL; nothing writes them during the borrow.
    let (ptrs, rows) =
        unsafe { (std::slice::from_raw_parts(ptrs, pattern.n + 1), std::slice::from_raw_parts(rows, nnz)) };
    let same_ptrs = ptrs.iter().zip(&pattern.col_ptrs).all(|(&a, &b)| to_len(a) == Some(b));
    let same_rows = rows.iter().zip(&pattern.row_indices).all(|(&a, &b)| to_len(a) == Some(b));
    // SAFETY: as above, for the nnz values.
    (same_ptrs && same_rows).then(|| unsafe { std::slice::from_raw_parts(data, nnz) })
}

/// The index pointers, index values and data of `m`, if it is an n x n CSC sparse matrix with room
/// for the pattern's entries.
///
/// # Safety
/// `m` must be a live SUNDIALS matrix.
unsafe fn raw_parts(m: SUNMatrix, pattern: &Pattern) -> Option<(*mut sunindextype, *mut sunindextype, *mut f64)> {
    // SAFETY: `m` is a live matrix (the caller's contract); SUNMatGetID only reads its ops table.
    if m.is_null() || unsafe { sundials_sys::SUNMatGetID(m) } != sundials_sys::SUNMatrix_ID_SUNMATRIX_SPARSE {
        return None;
    }
    // Sizes that do not fit SUNDIALS' index type cannot be this matrix's.
    let n = sunindextype::try_from(pattern.n).ok()?;
    let nnz = sunindextype::try_from(pattern.nnz()).ok()?;
    // SAFETY: `m` is a live sparse matrix, so the SUNSparseMatrix getters read its content.
    unsafe {
        let shape_ok = sundials_sys::SUNSparseMatrix_SparseType(m) == sundials_sys::CSC_MAT as c_int
            && sundials_sys::SUNSparseMatrix_Rows(m) == n
            && sundials_sys::SUNSparseMatrix_Columns(m) == n
            && sundials_sys::SUNSparseMatrix_NP(m) == n
            && sundials_sys::SUNSparseMatrix_NNZ(m) >= nnz;
        let ptrs = sundials_sys::SUNSparseMatrix_IndexPointers(m);
        let rows = sundials_sys::SUNSparseMatrix_IndexValues(m);
        let data = sundials_sys::SUNSparseMatrix_Data(m);
        (shape_ok && !ptrs.is_null() && !rows.is_null() && !data.is_null()).then_some((ptrs, rows, data))
    }
}

/// A SUNDIALS CSC matrix handed to a Jacobian callback, as a safe writer restricted to a pattern.
pub(crate) struct SparseMut<'a> {
    pattern: &'a Pattern,
    values: &'a mut [f64],
}

impl<'a> SparseMut<'a> {
    /// Write the pattern into `m`'s column pointers and row indices and zero its values; `None` if
    /// `m` is not an n x n CSC sparse matrix with room for the pattern (never the case for matrices
    /// made by [`new_matrix`] from the same pattern).
    ///
    /// # Safety
    /// `m` must be a live SUNDIALS matrix that nothing else accesses during the borrow.
    pub(crate) unsafe fn new(m: SUNMatrix, pattern: &'a Pattern) -> Option<Self> {
        // SAFETY: `m` is live (the caller's contract).
        let (ptrs, rows, data) = unsafe { raw_parts(m, pattern) }?;
        let nnz = pattern.nnz();
        // SAFETY: `raw_parts` checked that `m` is CSC with n + 1 column pointers and room for at
        // least nnz row indices and values, all non-NULL and in three separate allocations; nothing
        // else accesses them during the borrow.
        let (ptrs, rows, values) = unsafe {
            (
                std::slice::from_raw_parts_mut(ptrs, pattern.n + 1),
                std::slice::from_raw_parts_mut(rows, nnz),
                std::slice::from_raw_parts_mut(data, nnz),
            )
        };
        // The casts are exact: `raw_parts` checked that n and nnz fit, and every column pointer is at
        // most nnz, every row index below n.
        for (dst, &src) in ptrs.iter_mut().zip(&pattern.col_ptrs) {
            *dst = src as sunindextype;
        }
        for (dst, &src) in rows.iter_mut().zip(&pattern.row_indices) {
            *dst = src as sunindextype;
        }
        values.fill(0.0);
        Some(Self { pattern, values })
    }
}

impl MatrixSink for SparseMut<'_> {
    fn set(&mut self, row: usize, col: usize, value: f64) {
        match self.pattern.position(row, col) {
            Some(k) => self.values[k] = value,
            None => panic!("entry ({row}, {col}) outside the sparse Jacobian pattern"),
        }
    }
}

const SUCCESS: c_int = sundials_sys::SUNLS_SUCCESS as c_int;
/// A singular matrix or a non-finite solution: the integrator may retry with a smaller step.
const RECOVERABLE: c_int = sundials_sys::SUNLS_PACKAGE_FAIL_REC as c_int;
const UNRECOVERABLE: c_int = sundials_sys::SUNLS_PACKAGE_FAIL_UNREC;
const ILL_INPUT: c_int = sundials_sys::SUNLS_ILL_INPUT;

impl FaerLu {
    /// Set up with SUNDIALS' matrix `a`: its values, if it still has the pattern, factored.
    fn setup(&mut self, a: SUNMatrix) -> c_int {
        self.factored = false;
        // SAFETY: SUNDIALS passes the live matrix attached to this solver and does not touch it
        // during setup; the values are only read while this call lasts.
        let Some(values) = (unsafe { matrix_values(a, &self.pattern) }) else {
            return ILL_INPUT;
        };
        self.factor(values)
    }

    /// x = A^{-1} b with the factors of the last setup.
    ///
    /// # Safety
    /// `x` and `b` must be live serial N_Vectors that nothing else accesses during the call.
    unsafe fn solve(&mut self, x: N_Vector, b: N_Vector) -> c_int {
        if !self.has_factors() {
            return UNRECOVERABLE;
        }
        let n = self.pattern.n;
        if x.is_null() || b.is_null() {
            return ILL_INPUT;
        }
        // SAFETY: both vectors are live (the caller's contract); these calls only read them.
        let (xp, bp, lengths) = unsafe {
            let lengths = [sundials_sys::N_VGetLength(x), sundials_sys::N_VGetLength(b)];
            (sundials_sys::N_VGetArrayPointer(x), sundials_sys::N_VGetArrayPointer(b), lengths)
        };
        if xp.is_null() || bp.is_null() || lengths.map(to_len) != [Some(n); 2] {
            return ILL_INPUT;
        }
        // SAFETY: both arrays hold n doubles (checked above) that nothing else accesses meanwhile;
        // `copy` allows overlap, and x and b may be the same vector, in which case b is already in
        // place and only the one mutable slice over it is made.
        let rhs = unsafe {
            if xp != bp {
                std::ptr::copy(bp, xp, n);
            }
            std::slice::from_raw_parts_mut(xp, n)
        };
        self.solve_in_place(rhs)
    }
}

/// Create the custom linear solver for matrices of `pattern`, its ops filled and content owned.
pub(crate) fn new_solver(ctx: &Context, pattern: Arc<Pattern>) -> Result<SUNLinearSolver, Error> {
    // SAFETY: SUNLinSolNewEmpty allocates a solver with a zeroed ops table and NULL content in a live
    // context; NULL is checked before use.
    let solver = unsafe { sundials_sys::SUNLinSolNewEmpty(ctx.raw()) };
    if solver.is_null() {
        return Err(Error::Null { function: "SUNLinSolNewEmpty" });
    }
    let content = Box::new(FaerLu::new(pattern));
    // SAFETY: `solver` and its ops table were allocated by SUNLinSolNewEmpty and are ours alone; the
    // content pointer comes from Box::into_raw and is reclaimed exactly once, by `lu_free`, the free
    // op installed here that SUNLinSolFree calls.
    unsafe {
        let ops = &mut *(*solver).ops;
        ops.gettype = Some(lu_gettype);
        ops.getid = Some(lu_getid);
        ops.initialize = Some(lu_initialize);
        ops.setup = Some(lu_setup);
        ops.solve = Some(lu_solve);
        ops.lastflag = Some(lu_lastflag);
        ops.free = Some(lu_free);
        (*solver).content = Box::into_raw(content).cast();
    }
    Ok(solver)
}

/// Run an op body, turning a panic into `on_panic` so that it never unwinds into C.
fn catch<R>(on_panic: R, body: impl FnOnce() -> R) -> R {
    catch_unwind(AssertUnwindSafe(body)).unwrap_or(on_panic)
}

/// The solver's content, if `s` is one of ours and still has it.
///
/// # Safety
/// `s` must be NULL or a solver made by [`new_solver`] and not yet freed, whose content nothing
/// else borrows during the returned borrow.
unsafe fn content<'a>(s: SUNLinearSolver) -> Option<&'a mut FaerLu> {
    if s.is_null() {
        return None;
    }
    // SAFETY: a live solver made by `new_solver` has NULL or a `FaerLu` from Box::into_raw as its
    // content, borrowed by nobody else (the caller's contract).
    unsafe { ((*s).content as *mut FaerLu).as_mut() }
}

unsafe extern "C" fn lu_gettype(_s: SUNLinearSolver) -> sundials_sys::SUNLinearSolver_Type {
    sundials_sys::SUNLinearSolver_Type_SUNLINEARSOLVER_DIRECT
}

unsafe extern "C" fn lu_getid(_s: SUNLinearSolver) -> sundials_sys::SUNLinearSolver_ID {
    sundials_sys::SUNLinearSolver_ID_SUNLINEARSOLVER_CUSTOM
}

unsafe extern "C" fn lu_initialize(s: SUNLinearSolver) -> c_int {
    catch(UNRECOVERABLE, || {
        // SAFETY: SUNDIALS calls the op with the solver it belongs to, made by `new_solver`.
        let Some(lu) = (unsafe { content(s) }) else {
            return ILL_INPUT;
        };
        // The symbolic part depends only on the fixed pattern and is kept; the factors are stale.
        lu.factored = false;
        lu.last_flag = SUCCESS as sunindextype;
        SUCCESS
    })
}

unsafe extern "C" fn lu_setup(s: SUNLinearSolver, a: SUNMatrix) -> c_int {
    catch(UNRECOVERABLE, || {
        // SAFETY: as in `lu_initialize`.
        let Some(lu) = (unsafe { content(s) }) else {
            return ILL_INPUT;
        };
        let flag = lu.setup(a);
        lu.last_flag = flag as sunindextype;
        flag
    })
}

unsafe extern "C" fn lu_solve(s: SUNLinearSolver, _a: SUNMatrix, x: N_Vector, b: N_Vector, _tol: f64) -> c_int {
    catch(UNRECOVERABLE, || {
        // SAFETY: as in `lu_initialize`; SUNDIALS passes live serial vectors of the problem's size
        // (x and b may be the same vector, which `solve` allows) and does not touch them meanwhile.
        let Some(lu) = (unsafe { content(s) }) else {
            return ILL_INPUT;
        };
        // SAFETY: see above.
        let flag = unsafe { lu.solve(x, b) };
        lu.last_flag = flag as sunindextype;
        flag
    })
}

unsafe extern "C" fn lu_lastflag(s: SUNLinearSolver) -> sunindextype {
    catch(UNRECOVERABLE as sunindextype, || {
        // SAFETY: as in `lu_initialize`.
        unsafe { content(s) }.map_or(ILL_INPUT as sunindextype, |lu| lu.last_flag)
    })
}

unsafe extern "C" fn lu_free(s: SUNLinearSolver) -> c_int {
    if s.is_null() {
        return SUCCESS;
    }
    // SAFETY: `s` was made by `new_solver`; its content, if still set, is the Box leaked there.
    // Clearing the pointer before dropping makes a second free a no-op for the content, and
    // SUNLinSolFreeEmpty then frees the ops table and the solver, which SUNDIALS no longer uses.
    unsafe {
        let content = std::mem::replace(&mut (*s).content, std::ptr::null_mut()) as *mut FaerLu;
        if !content.is_null() {
            let boxed = Box::from_raw(content);
            // Dropping faer's buffers does not panic; if it ever did, leak rather than unwind.
            let _ = catch_unwind(AssertUnwindSafe(move || drop(boxed)));
        }
        sundials_sys::SUNLinSolFreeEmpty(s);
    }
    SUCCESS
}

#[cfg(test)]
mod tests;
