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

// Every unsafe operation sits in its own block with the reason it is sound, unsafe fns included.
#![deny(unsafe_op_in_unsafe_fn)]

use super::context::Context;
use super::error::{to_c, to_len, Error};
use super::linear::MatrixSink;
use faer::dyn_stack::{MemBuffer, MemStack};
use faer::sparse::linalg::lu::{factorize_symbolic_lu, LuRef, NumericLu, SymbolicLu};
use faer::sparse::linalg::LuError;
use faer::sparse::{SparseColMatRef, SymbolicSparseColMatRef};
use faer::{Conj, MatMut, Par};
use std::ffi::c_int;
use std::panic::{catch_unwind, AssertUnwindSafe};
use std::sync::Arc;
use sundials_sys::{sunindextype, N_Vector, SUNLinearSolver, SUNMatrix};

/// The positions of the structurally nonzero entries of an n x n matrix, column by column (CSC).
///
/// Invariants, established by the constructors and relied on by [`SparseMut`] and the solver:
/// - `col_ptrs.len() == n + 1`, `col_ptrs[0] == 0`, `col_ptrs` is non-decreasing and
///   `col_ptrs[n] == row_indices.len()`;
/// - the rows of column j are `row_indices[col_ptrs[j]..col_ptrs[j + 1]]`, each `< n`, strictly
///   increasing (sorted, no duplicates).
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct Pattern {
    n: usize,
    col_ptrs: Vec<usize>,
    row_indices: Vec<usize>,
}

impl Pattern {
    /// The pattern holding the given (row, col) entries; duplicates are merged, order is free.
    ///
    /// # Panics
    /// If an entry lies outside the n x n matrix.
    pub fn from_entries(n: usize, entries: impl IntoIterator<Item = (usize, usize)>) -> Self {
        let mut by_column: Vec<(usize, usize)> = entries
            .into_iter()
            .map(|(row, col)| {
                assert!(row < n && col < n, "entry ({row}, {col}) outside the {n} x {n} matrix");
                (col, row)
            })
            .collect();
        by_column.sort_unstable();
        by_column.dedup();
        let mut col_ptrs = vec![0; n + 1];
        for &(col, _) in &by_column {
            col_ptrs[col + 1] += 1;
        }
        for j in 0..n {
            col_ptrs[j + 1] += col_ptrs[j];
        }
        let row_indices = by_column.into_iter().map(|(_, row)| row).collect();
        Self { n, col_ptrs, row_indices }
    }

    /// Every entry (i, j) with `j <= i + upper` and `i <= j + lower`: a band matrix's pattern.
    pub fn banded(n: usize, upper: usize, lower: usize) -> Self {
        let mut col_ptrs = Vec::with_capacity(n + 1);
        let mut row_indices = Vec::new();
        col_ptrs.push(0);
        for j in 0..n {
            row_indices.extend(j.saturating_sub(upper)..n.min(j.saturating_add(lower).saturating_add(1)));
            col_ptrs.push(row_indices.len());
        }
        Self { n, col_ptrs, row_indices }
    }

    /// The matrix is n x n.
    pub fn n(&self) -> usize {
        self.n
    }

    /// The number of structurally nonzero entries.
    pub fn nnz(&self) -> usize {
        self.row_indices.len()
    }

    pub fn col_ptrs(&self) -> &[usize] {
        &self.col_ptrs
    }

    pub fn row_indices(&self) -> &[usize] {
        &self.row_indices
    }

    /// The (row, col) entries, column by column, rows increasing within a column.
    pub fn entries(&self) -> impl Iterator<Item = (usize, usize)> + '_ {
        (0..self.n)
            .flat_map(move |j| self.row_indices[self.col_ptrs[j]..self.col_ptrs[j + 1]].iter().map(move |&i| (i, j)))
    }

    /// Where entry (row, col) is stored among the `nnz()` values, if it is in the pattern.
    pub fn position(&self, row: usize, col: usize) -> Option<usize> {
        if col >= self.n {
            return None;
        }
        let start = self.col_ptrs[col];
        let rows = &self.row_indices[start..self.col_ptrs[col + 1]];
        rows.binary_search(&row).ok().map(|k| start + k)
    }

    /// The pattern as faer's symbolic CSC matrix.
    fn symbolic(&self) -> SymbolicSparseColMatRef<'_, usize> {
        SymbolicSparseColMatRef::new_checked(self.n, self.n, &self.col_ptrs, None, &self.row_indices)
    }
}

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

/// The symbolic factorisation and the workspace sized for both numeric factorisation and solves.
struct Symbolic {
    lu: SymbolicLu<usize>,
    workspace: MemBuffer,
}

/// The content of the custom SUNLinearSolver.
struct FaerLu {
    pattern: Arc<Pattern>,
    /// Made at the first setup from the pattern, kept for the life of the solver.
    symbolic: Option<Symbolic>,
    numeric: NumericLu<usize, f64>,
    /// The numeric factors belong to the last matrix set up successfully.
    factored: bool,
    last_flag: sunindextype,
}

const SUCCESS: c_int = sundials_sys::SUNLS_SUCCESS as c_int;
/// A singular matrix or a non-finite solution: the integrator may retry with a smaller step.
const RECOVERABLE: c_int = sundials_sys::SUNLS_PACKAGE_FAIL_REC as c_int;
const UNRECOVERABLE: c_int = sundials_sys::SUNLS_PACKAGE_FAIL_UNREC;
const ILL_INPUT: c_int = sundials_sys::SUNLS_ILL_INPUT;

impl FaerLu {
    fn setup(&mut self, a: SUNMatrix) -> c_int {
        self.factored = false;
        // SAFETY: SUNDIALS passes the live matrix attached to this solver and does not touch it
        // during setup; the values are only read while this call lasts.
        let Some(values) = (unsafe { matrix_values(a, &self.pattern) }) else {
            return ILL_INPUT;
        };
        if !values.iter().all(|v| v.is_finite()) {
            return RECOVERABLE;
        }
        if self.symbolic.is_none() {
            let Ok(lu) = factorize_symbolic_lu(self.pattern.symbolic(), Default::default()) else {
                return UNRECOVERABLE;
            };
            let req = lu
                .factorize_numeric_lu_scratch::<f64>(Par::Seq, Default::default())
                .or(lu.solve_in_place_scratch::<f64>(1, Par::Seq));
            let Ok(workspace) = MemBuffer::try_new(req) else {
                return UNRECOVERABLE;
            };
            self.symbolic = Some(Symbolic { lu, workspace });
        }
        let symbolic = self.symbolic.as_mut().expect("made above");
        let matrix = SparseColMatRef::new(self.pattern.symbolic(), values);
        let stack = MemStack::new(&mut symbolic.workspace);
        match symbolic.lu.factorize_numeric_lu(&mut self.numeric, matrix, Par::Seq, stack, Default::default()) {
            Ok(_) => {
                self.factored = true;
                SUCCESS
            }
            // No pivot at all in some column: structurally singular.
            Err(LuError::SymbolicSingular { .. }) => RECOVERABLE,
            Err(LuError::Generic(_)) => UNRECOVERABLE,
        }
    }

    /// x = A^{-1} b with the factors of the last setup.
    ///
    /// # Safety
    /// `x` and `b` must be live serial N_Vectors that nothing else accesses during the call.
    unsafe fn solve(&mut self, x: N_Vector, b: N_Vector) -> c_int {
        let (true, Some(symbolic)) = (self.factored, self.symbolic.as_mut()) else {
            return UNRECOVERABLE;
        };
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
        // Faer's numeric LU only fails on a column without any candidate pivot; an exactly zero
        // pivot leaves an infinite or NaN entry in the factors, which reaches the solution.
        let lu = LuRef::new_unchecked(&symbolic.lu, &self.numeric);
        let stack = MemStack::new(&mut symbolic.workspace);
        lu.solve_in_place_with_conj(Conj::No, MatMut::from_column_major_slice_mut(&mut *rhs, n, 1), Par::Seq, stack);
        if rhs.iter().all(|v| v.is_finite()) {
            SUCCESS
        } else {
            RECOVERABLE
        }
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
    let content = Box::new(FaerLu {
        pattern,
        symbolic: None,
        numeric: NumericLu::new(),
        factored: false,
        last_flag: SUCCESS as sunindextype,
    });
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
mod tests {
    use super::*;
    use crate::sundials::vector::NVector;

    use crate::sundials::test_rng::Lcg;

    /// Tridiagonal plus a few far-off entries (so that LU has fill-in and pivoting choices).
    fn test_pattern(n: usize, rng: &mut Lcg) -> Pattern {
        let mut entries: Vec<(usize, usize)> = Pattern::banded(n, 1, 1).entries().collect();
        for _ in 0..2 * n {
            entries.push((rng.below(n), rng.below(n)));
        }
        Pattern::from_entries(n, entries)
    }

    /// Random values, the diagonal made dominant by its row's off-diagonal sum.
    fn fill(pattern: &Pattern, rng: &mut Lcg, sink: &mut dyn MatrixSink, dense: &mut [f64]) {
        let n = pattern.n();
        let mut row_sums = vec![0.0; n];
        for (row, col) in pattern.entries() {
            if row != col {
                let v = 2.0 * rng.next() - 1.0;
                sink.set(row, col, v);
                dense[col * n + row] = v;
                row_sums[row] += v.abs();
            }
        }
        for (i, sum) in row_sums.iter().enumerate() {
            let v = if i % 2 == 0 { 1.0 + sum } else { -1.0 - sum };
            sink.set(i, i, v);
            dense[i * n + i] = v;
        }
    }

    /// Both sides of a comparison: our sparse matrix and solver, and SUNDIALS' dense LU.
    struct Pair {
        sparse: SUNMatrix,
        ours: SUNLinearSolver,
        dense: SUNMatrix,
        reference: SUNLinearSolver,
        pattern: Arc<Pattern>,
        x: NVector,
        b: NVector,
        _ctx: std::rc::Rc<Context>,
    }

    impl Pair {
        fn new(pattern: Pattern) -> Self {
            let ctx = Context::new().unwrap();
            let n = pattern.n();
            let pattern = Arc::new(pattern);
            // SUNDIALS' dense solver, the reference, accepts only its own serial vectors.
            let x = NVector::new(&ctx, &vec![0.0; n], crate::sundials::Kernels::Sundials).unwrap();
            let b = NVector::new(&ctx, &vec![0.0; n], crate::sundials::Kernels::Sundials).unwrap();
            let sparse = new_matrix(&ctx, &pattern).unwrap();
            let ours = new_solver(&ctx, pattern.clone()).unwrap();
            // SAFETY: live context and vector of size n; NULLs are checked by the asserts.
            let (dense, reference) = unsafe {
                let dense = sundials_sys::SUNDenseMatrix(n as _, n as _, ctx.raw());
                assert!(!dense.is_null());
                let reference = sundials_sys::SUNLinSol_Dense(x.raw(), dense, ctx.raw());
                assert!(!reference.is_null());
                (dense, reference)
            };
            // SAFETY: both solvers are live.
            unsafe {
                assert_eq!(sundials_sys::SUNLinSolInitialize(ours), SUCCESS);
                assert_eq!(sundials_sys::SUNLinSolInitialize(reference), SUCCESS);
            }
            Self { sparse, ours, dense, reference, pattern, x, b, _ctx: ctx }
        }

        /// Fill both matrices with the same random values, as SUNDIALS would (zero, then the
        /// Jacobian callback writes through the sink), and set both solvers up.
        fn set_up(&mut self, rng: &mut Lcg) -> (c_int, c_int) {
            let n = self.pattern.n();
            // SAFETY: the matrices are live and not otherwise borrowed during these calls.
            unsafe {
                assert_eq!(sundials_sys::SUNMatZero(self.sparse), 0);
                assert_eq!(sundials_sys::SUNMatZero(self.dense), 0);
                let dense = std::slice::from_raw_parts_mut(sundials_sys::SUNDenseMatrix_Data(self.dense), n * n);
                let mut sink = SparseMut::new(self.sparse, &self.pattern).unwrap();
                fill(&self.pattern, rng, &mut sink, dense);
                (
                    sundials_sys::SUNLinSolSetup(self.ours, self.sparse),
                    sundials_sys::SUNLinSolSetup(self.reference, self.dense),
                )
            }
        }

        /// Solve with our solver into x, in place (x = b on entry) when asked.
        fn solve_ours(&mut self, rhs: &[f64], in_place: bool) -> (c_int, Vec<f64>) {
            self.b.as_mut_slice().copy_from_slice(rhs);
            self.x.as_mut_slice().fill(0.0);
            // SAFETY: live solver, matrix and vectors of size n.
            let flag = unsafe {
                if in_place {
                    sundials_sys::SUNLinSolSolve(self.ours, self.sparse, self.b.raw(), self.b.raw(), 0.0)
                } else {
                    sundials_sys::SUNLinSolSolve(self.ours, self.sparse, self.x.raw(), self.b.raw(), 0.0)
                }
            };
            let out = if in_place { self.b.as_slice() } else { self.x.as_slice() };
            (flag, out.to_vec())
        }

        fn solve_reference(&mut self, rhs: &[f64]) -> Vec<f64> {
            self.b.as_mut_slice().copy_from_slice(rhs);
            // SAFETY: live solver, matrix and vectors of size n.
            let flag =
                unsafe { sundials_sys::SUNLinSolSolve(self.reference, self.dense, self.x.raw(), self.b.raw(), 0.0) };
            assert_eq!(flag, SUCCESS);
            self.x.as_slice().to_vec()
        }
    }

    impl Drop for Pair {
        fn drop(&mut self) {
            // SAFETY: each object was created in `new` and is freed once, before the context.
            unsafe {
                sundials_sys::SUNLinSolFree(self.ours);
                sundials_sys::SUNLinSolFree(self.reference);
                sundials_sys::SUNMatDestroy(self.sparse);
                sundials_sys::SUNMatDestroy(self.dense);
            }
        }
    }

    fn max_relative_difference(a: &[f64], b: &[f64]) -> f64 {
        let scale = b.iter().fold(0.0f64, |m, v| m.max(v.abs()));
        a.iter().zip(b).fold(0.0f64, |m, (x, y)| m.max((x - y).abs())) / scale
    }

    /// y' = -A y with A = [[2, 1], [1, 2]] as a DAE on IDA, with the given Jacobian writer.
    fn decay(jacobian: fn(f64, &mut dyn MatrixSink)) -> crate::sundials::Ida<impl crate::sundials::DaeEquations> {
        use crate::sundials::{Ida, LinearSolverKind};
        let tolerances = crate::sundials::test_tolerances();
        let residual = Box::new(|_t: f64, y: &[f64], yp: &[f64], r: &mut [f64]| {
            r[0] = yp[0] + 2.0 * y[0] + y[1];
            r[1] = yp[1] + y[0] + 2.0 * y[1];
            Ok(())
        });
        let jacobian = Box::new(move |_t: f64, cj: f64, _y: &[f64], _yp: &[f64], jac: &mut dyn MatrixSink| {
            jacobian(cj, jac);
            Ok(())
        });
        let kind = LinearSolverKind::Sparse(Arc::new(Pattern::banded(2, 1, 1)));
        let mut ida = Ida::new(
            &[true, true],
            crate::sundials::DaeClosures(residual, jacobian),
            kind,
            &tolerances,
            crate::sundials::Kernels::Rust,
        )
        .unwrap();
        ida.reinit(0.0, &[1.0, 0.0], &[-2.0, -1.0]).unwrap();
        ida.set_stop_time(1.0).unwrap();
        ida
    }

    #[test]
    fn ida_integrates_with_the_sparse_solver() {
        let mut ida = decay(|cj, jac| {
            jac.set(0, 0, 2.0 + cj);
            jac.set(0, 1, 1.0);
            jac.set(1, 0, 1.0);
            jac.set(1, 1, 2.0 + cj);
        });
        while !ida.step(1.0).unwrap().reached_stop {}
        // Eigenvalues 1 and 3 with eigenvectors (1, -1) and (1, 1).
        let (slow, fast) = ((-1.0f64).exp() / 2.0, (-3.0f64).exp() / 2.0);
        let (y0, y1) = (ida.y()[0], ida.y()[1]);
        assert!((y0 - (fast + slow)).abs() < 1e-8 && (y1 - (fast - slow)).abs() < 1e-8, "y = ({y0}, {y1})");
        let stats = ida.statistics().unwrap();
        assert!(stats.jac_evals > 0 && stats.lin_setups > 0, "{stats:?}");
    }

    #[test]
    fn a_jacobian_entry_outside_the_pattern_is_reported_not_unwound() {
        let mut ida = decay(|cj, jac| {
            jac.set(0, 0, 2.0 + cj);
            jac.set(5, 0, 1.0);
        });
        let e = loop {
            match ida.step(1.0) {
                Ok(step) => assert!(!step.reached_stop, "the Jacobian was never evaluated"),
                Err(e) => break e,
            }
        };
        assert!(
            matches!(&e, Error::Panic { callback: "jacobian", message } if message.contains("entry (5, 0) outside")),
            "{e}"
        );
    }

    /// Counts each thread's allocations, so a test can check that a call does not allocate.
    struct Counting;

    thread_local! {
        static ALLOCATIONS: std::cell::Cell<usize> = const { std::cell::Cell::new(0) };
    }

    fn allocations() -> usize {
        ALLOCATIONS.with(|c| c.get())
    }

    // SAFETY: every request is forwarded unchanged to the system allocator; counting touches only a
    // const-initialised thread-local without destructor, which never allocates.
    unsafe impl std::alloc::GlobalAlloc for Counting {
        unsafe fn alloc(&self, layout: std::alloc::Layout) -> *mut u8 {
            let _ = ALLOCATIONS.try_with(|c| c.set(c.get() + 1));
            // SAFETY: forwarded with the caller's guarantees.
            unsafe { std::alloc::GlobalAlloc::alloc(&std::alloc::System, layout) }
        }

        unsafe fn dealloc(&self, ptr: *mut u8, layout: std::alloc::Layout) {
            // SAFETY: forwarded with the caller's guarantees.
            unsafe { std::alloc::GlobalAlloc::dealloc(&std::alloc::System, ptr, layout) }
        }

        unsafe fn realloc(&self, ptr: *mut u8, layout: std::alloc::Layout, new_size: usize) -> *mut u8 {
            let _ = ALLOCATIONS.try_with(|c| c.set(c.get() + 1));
            // SAFETY: forwarded with the caller's guarantees.
            unsafe { std::alloc::GlobalAlloc::realloc(&std::alloc::System, ptr, layout, new_size) }
        }
    }

    #[global_allocator]
    static ALLOCATOR: Counting = Counting;

    #[test]
    fn solves_and_refactorisations_reuse_their_storage() {
        let mut rng = Lcg(7);
        let n = 300;
        // Heavy fill (faer may pick its supernodal LU, whose numeric factorisation allocates), and
        // the tridiagonal structure of the model's Jacobians (simplicial LU).
        for (pattern, check_refactor) in [(test_pattern(n, &mut rng), false), (Pattern::banded(n, 1, 1), true)] {
            let mut pair = Pair::new(pattern);
            assert_eq!(pair.set_up(&mut rng), (SUCCESS, SUCCESS));
            pair.b.as_mut_slice().fill(1.0);
            // SAFETY: live solver, matrix and vectors of size n, used by nothing else meanwhile.
            let solve = |pair: &Pair| unsafe {
                sundials_sys::SUNLinSolSolve(pair.ours, pair.sparse, pair.x.raw(), pair.b.raw(), 0.0)
            };
            let before = allocations();
            for _ in 0..10 {
                assert_eq!(solve(&pair), SUCCESS);
            }
            assert_eq!(allocations() - before, 0, "solves allocated");
            if check_refactor {
                // The same values again: same pivots, same fill, so the factors fit their storage.
                let before = allocations();
                // SAFETY: live solver and matrix.
                assert_eq!(unsafe { sundials_sys::SUNLinSolSetup(pair.ours, pair.sparse) }, SUCCESS);
                assert_eq!(allocations() - before, 0, "refactorisation allocated");
                assert_eq!(solve(&pair), SUCCESS);
            }
        }
    }

    #[test]
    fn patterns_are_sorted_deduplicated_csc() {
        let p = Pattern::from_entries(4, [(3, 0), (0, 0), (1, 2), (3, 0), (2, 2), (0, 3)]);
        assert_eq!(p.col_ptrs(), &[0, 2, 2, 4, 5]);
        assert_eq!(p.row_indices(), &[0, 3, 1, 2, 0]);
        assert_eq!(p.nnz(), 5);
        assert_eq!(p.position(3, 0), Some(1));
        assert_eq!(p.position(2, 2), Some(3));
        assert_eq!(p.position(1, 1), None);
        assert_eq!(p.position(0, 4), None);

        let band = Pattern::banded(5, 2, 1);
        let expected: Vec<(usize, usize)> =
            (0..5).flat_map(|j| (0..5).map(move |i| (i, j))).filter(|&(i, j)| j <= i + 2 && i <= j + 1).collect();
        assert_eq!(band, Pattern::from_entries(5, expected.iter().copied()));
        assert_eq!(band.nnz(), expected.len());
        assert_eq!(Pattern::banded(3, 0, 0).row_indices(), &[0, 1, 2]);
    }

    #[test]
    #[should_panic(expected = "outside the 3 x 3 matrix")]
    fn entries_outside_the_matrix_are_refused() {
        Pattern::from_entries(3, [(0, 3)]);
    }

    /// The reason the sink rewrites the pattern: SUNMatZero on a sparse matrix clears its indices.
    #[test]
    fn sun_mat_zero_clears_the_pattern_and_the_sink_writes_it_back() {
        let ctx = Context::new().unwrap();
        let pattern = Pattern::banded(6, 1, 1);
        let m = new_matrix(&ctx, &pattern).unwrap();
        // SAFETY: `m` is live and only used by this test; it is destroyed once at the end.
        unsafe {
            let ptrs = |m| std::slice::from_raw_parts(sundials_sys::SUNSparseMatrix_IndexPointers(m), 7).to_vec();
            assert_eq!(ptrs(m), [0, 2, 5, 8, 11, 14, 16]);
            assert!(matrix_values(m, &pattern).is_some());
            assert_eq!(sundials_sys::SUNMatZero(m), 0);
            assert_eq!(ptrs(m), [0; 7]);
            assert!(matrix_values(m, &pattern).is_none());
            let mut sink = SparseMut::new(m, &pattern).unwrap();
            sink.set(4, 5, 2.5);
            assert_eq!(ptrs(m), [0, 2, 5, 8, 11, 14, 16]);
            let values = matrix_values(m, &pattern).unwrap();
            assert_eq!(values[pattern.position(4, 5).unwrap()], 2.5);
            assert_eq!(values.iter().filter(|&&v| v != 0.0).count(), 1);
            sundials_sys::SUNMatDestroy(m);
        }
    }

    #[test]
    #[should_panic(expected = "entry (0, 2) outside the sparse Jacobian pattern")]
    fn setting_an_entry_outside_the_pattern_panics() {
        let ctx = Context::new().unwrap();
        let pattern = Pattern::banded(4, 1, 1);
        let m = new_matrix(&ctx, &pattern).unwrap();
        // SAFETY: `m` is live and only used here (leaked by the panic, which is fine in a test).
        let mut sink = unsafe { SparseMut::new(m, &pattern) }.unwrap();
        sink.set(0, 2, 1.0);
    }

    #[test]
    fn sparse_lu_matches_sundials_dense_lu_across_refactorisations() {
        let mut rng = Lcg(20240607);
        let n = 60;
        let pattern = test_pattern(n, &mut rng);
        assert!(pattern.nnz() > 3 * n - 2, "the extra entries add off-band structure");
        let mut pair = Pair::new(pattern);
        for round in 0..3 {
            assert_eq!(pair.set_up(&mut rng), (SUCCESS, SUCCESS), "setup {round}");
            for _ in 0..2 {
                let rhs: Vec<f64> = (0..n).map(|_| 4.0 * rng.next() - 2.0).collect();
                let expected = pair.solve_reference(&rhs);
                for in_place in [false, true] {
                    let (flag, x) = pair.solve_ours(&rhs, in_place);
                    assert_eq!(flag, SUCCESS);
                    let diff = max_relative_difference(&x, &expected);
                    assert!(diff < 1e-12, "round {round}, in place {in_place}: relative difference {diff:e}");
                }
            }
            // SAFETY: live solver.
            assert_eq!(unsafe { sundials_sys::SUNLinSolLastFlag(pair.ours) }, SUCCESS as sunindextype);
        }
        // The symbolic factorisation was made once and reused by the later setups.
        // SAFETY: the solver is live and not in use.
        let lu = unsafe { content(pair.ours) }.unwrap();
        assert!(lu.symbolic.is_some() && lu.factored);
        // SAFETY: live solver.
        unsafe {
            assert_eq!(
                sundials_sys::SUNLinSolGetType(pair.ours),
                sundials_sys::SUNLinearSolver_Type_SUNLINEARSOLVER_DIRECT
            );
            assert_eq!(
                sundials_sys::SUNLinSolGetID(pair.ours),
                sundials_sys::SUNLinearSolver_ID_SUNLINEARSOLVER_CUSTOM
            );
        }
    }

    #[test]
    fn a_zero_pivot_is_a_recoverable_failure() {
        let n = 5;
        let mut pair = Pair::new(Pattern::banded(n, 1, 1));
        // Rows 1 and 2 equal: numerically singular though structurally fine.
        let rows = [[2.0, 1.0, 0.0, 0.0, 0.0], [0.0, 1.0, 1.0, 0.0, 0.0], [0.0, 1.0, 1.0, 0.0, 0.0]];
        // SAFETY: the matrix is live and only written here.
        let mut sink = unsafe { SparseMut::new(pair.sparse, &pair.pattern) }.unwrap();
        for (i, row) in rows.iter().enumerate() {
            for (j, &v) in row.iter().enumerate() {
                if pair.pattern.position(i, j).is_some() {
                    sink.set(i, j, v);
                }
            }
        }
        sink.set(3, 3, 1.0);
        sink.set(4, 4, 1.0);
        // SAFETY: live solver and matrix.
        let setup = unsafe { sundials_sys::SUNLinSolSetup(pair.ours, pair.sparse) };
        let solve = if setup == SUCCESS { pair.solve_ours(&[1.0; 5], false).0 } else { setup };
        assert_eq!(solve, RECOVERABLE);
        // SAFETY: live solver.
        assert_eq!(unsafe { sundials_sys::SUNLinSolLastFlag(pair.ours) }, RECOVERABLE as sunindextype);
    }

    #[test]
    fn a_structurally_singular_pattern_is_a_recoverable_setup_failure() {
        // Column 1 is empty.
        let mut pair = Pair::new(Pattern::from_entries(3, [(0, 0), (1, 0), (2, 2)]));
        // SAFETY: live solver and matrix (its values are zero, the pattern written at creation).
        let flag = unsafe { sundials_sys::SUNLinSolSetup(pair.ours, pair.sparse) };
        assert_eq!(flag, RECOVERABLE);
        assert_eq!(pair.solve_ours(&[1.0; 3], false).0, UNRECOVERABLE, "no factors to solve with");
    }

    #[test]
    fn a_matrix_without_the_pattern_is_refused() {
        let pair = Pair::new(Pattern::banded(4, 1, 1));
        // SAFETY: live solver and matrix; SUNMatZero clears the pattern and nothing writes it back.
        unsafe {
            assert_eq!(sundials_sys::SUNMatZero(pair.sparse), 0);
            assert_eq!(sundials_sys::SUNLinSolSetup(pair.ours, pair.sparse), ILL_INPUT);
            // Nor any other kind of matrix.
            assert_eq!(sundials_sys::SUNLinSolSetup(pair.ours, pair.dense), ILL_INPUT);
        }
    }
}
