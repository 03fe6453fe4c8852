//! Jacobian matrices and the direct linear solvers that factor them.

use super::context::Context;
use super::error::{to_c, to_len, Error};
use super::sparse::{self, Pattern, SparseMut};
use super::vector::NVector;
use super::{rust_band, rust_band_matrix, Kernels};
use std::ffi::c_int;
use std::sync::Arc;
use sundials_sys::{SUNLinearSolver, SUNMatrix};

/// Where a Jacobian callback writes its entries. Rows are equations, columns unknowns.
pub trait MatrixSink {
    /// Set entry (row, col). Entries never set are zero.
    fn set(&mut self, row: usize, col: usize, value: f64);
}

/// The shape of the Jacobian and how to factor it.
#[derive(Debug, Clone, PartialEq, Eq)]
pub enum LinearSolverKind {
    /// SUNDIALS' band matrix and band LU, with `upper` and `lower` bandwidths (with `Kernels::Rust`,
    /// the matrix's per-element operations and the LU are Rust's).
    Band {
        /// The upper bandwidth.
        upper: usize,
        /// The lower bandwidth.
        lower: usize,
    },
    /// SUNDIALS' CSC sparse matrix with this fixed pattern, factored by faer's sparse LU. For CVODE
    /// the pattern must hold the diagonal (SUNMatScaleAddI would otherwise change it).
    Sparse(Arc<Pattern>),
}

/// An owned matrix and the linear solver attached to it, freed together.
pub(crate) struct DirectSolver {
    pub(crate) matrix: SUNMatrix,
    pub(crate) solver: SUNLinearSolver,
}

impl DirectSolver {
    pub(crate) fn new(
        ctx: &Context,
        kind: &LinearSolverKind,
        template: &NVector,
        n: usize,
        kernels: Kernels,
    ) -> Result<Self, Error> {
        match kind {
            &LinearSolverKind::Band { upper, lower } => {
                let size = |what, v| to_c::<sundials_sys::sunindextype, usize>("SUNBandMatrix", what, v);
                let (n_c, upper_c, lower_c) = (size("n", n)?, size("upper", upper)?, size("lower", lower)?);
                // SAFETY: both allocate an n x n band matrix (its stored upper bandwidth leaves room
                // for LU fill-in) in the live context; NULL is checked before use.
                let matrix = unsafe {
                    match kernels {
                        Kernels::Sundials => sundials_sys::SUNBandMatrix(n_c, upper_c, lower_c, ctx.raw()),
                        Kernels::Rust => rust_band_matrix::new(ctx.raw(), n_c, upper_c, lower_c),
                    }
                };
                if matrix.is_null() {
                    return Err(Error::Null { function: "SUNBandMatrix" });
                }
                // SAFETY: the template vector and matrix are live and of matching size; the Rust
                // solver only needs the live context.
                let (solver, function) = unsafe {
                    match kernels {
                        Kernels::Sundials => {
                            (sundials_sys::SUNLinSol_Band(template.raw(), matrix, ctx.raw()), "SUNLinSol_Band")
                        }
                        Kernels::Rust => (rust_band::new(ctx.raw(), n), "SUNLinSolNewEmpty"),
                    }
                };
                if solver.is_null() {
                    // SAFETY: the matrix was created above and is not referenced elsewhere.
                    unsafe { sundials_sys::SUNMatDestroy(matrix) };
                    return Err(Error::Null { function });
                }
                Ok(Self { matrix, solver })
            }
            LinearSolverKind::Sparse(pattern) => {
                if pattern.n() != n {
                    return Err(Error::Argument {
                        function: "SUNSparseMatrix",
                        message: format!("a sparse pattern of size {} for {n} unknowns", pattern.n()),
                    });
                }
                let matrix = sparse::new_matrix(ctx, pattern)?;
                match sparse::new_solver(ctx, pattern.clone()) {
                    Ok(solver) => Ok(Self { matrix, solver }),
                    Err(e) => {
                        // SAFETY: the matrix was created above and is not referenced elsewhere.
                        unsafe { sundials_sys::SUNMatDestroy(matrix) };
                        Err(e)
                    }
                }
            }
        }
    }
}

impl Drop for DirectSolver {
    fn drop(&mut self) {
        // SAFETY: both objects were created in `new` and are freed once, after the integrator that
        // used them (the integrators free their memory in their own Drop before their fields drop).
        unsafe {
            sundials_sys::SUNLinSolFree(self.solver);
            sundials_sys::SUNMatDestroy(self.matrix);
        }
    }
}

/// Hand the Jacobian matrix SUNDIALS passes to a callback to `fill` as a [`MatrixSink`].
///
/// # Safety
/// `m` must be the live matrix of `kind` that was attached to the integrator, not accessed elsewhere
/// during the call.
pub(crate) unsafe fn with_sink(
    kind: &LinearSolverKind,
    m: SUNMatrix,
    fill: impl FnOnce(&mut dyn MatrixSink) -> c_int,
) -> c_int {
    match kind {
        LinearSolverKind::Band { .. } => match BandMut::new(m) {
            Some(mut sink) => fill(&mut sink),
            None => -1,
        },
        // The sink rewrites the pattern that SUNMatZero cleared; it only refuses a matrix that is
        // not the CSC matrix of this pattern, which `m` is by the contract above.
        LinearSolverKind::Sparse(pattern) => match SparseMut::new(m, pattern) {
            Some(mut sink) => fill(&mut sink),
            None => -1,
        },
    }
}

/// The shape and storage of a SUNDIALS band matrix, read through its getters with every integer
/// checked (negative values, or a storage size that overflows, give None instead of a bad slice).
pub(crate) struct BandStorage {
    pub(crate) rows: usize,
    pub(crate) columns: usize,
    pub(crate) upper: usize,
    pub(crate) lower: usize,
    pub(crate) stored_upper: usize,
    pub(crate) ldim: usize,
    /// The column-major data, `len = ldim * columns` doubles, non-null unless `len` is 0.
    pub(crate) data: *mut f64,
    pub(crate) len: usize,
}

impl BandStorage {
    /// # Safety
    /// `m` must be NULL or a live SUNMatrix.
    pub(crate) unsafe fn of(m: SUNMatrix) -> Option<Self> {
        // SAFETY: `m` is live (the caller's contract); the ID getter reads its ops table and the band
        // getters, called only on a band matrix, read its content.
        unsafe {
            if m.is_null() || sundials_sys::SUNMatGetID(m) != sundials_sys::SUNMatrix_ID_SUNMATRIX_BAND {
                return None;
            }
            let columns = to_len(sundials_sys::SUNBandMatrix_Columns(m))?;
            let ldim = to_len(sundials_sys::SUNBandMatrix_LDim(m))?;
            let len = ldim.checked_mul(columns)?;
            let data = sundials_sys::SUNBandMatrix_Data(m);
            if data.is_null() && len > 0 {
                return None;
            }
            Some(Self {
                rows: to_len(sundials_sys::SUNBandMatrix_Rows(m))?,
                columns,
                upper: to_len(sundials_sys::SUNBandMatrix_UpperBandwidth(m))?,
                lower: to_len(sundials_sys::SUNBandMatrix_LowerBandwidth(m))?,
                stored_upper: to_len(sundials_sys::SUNBandMatrix_StoredUpperBandwidth(m))?,
                ldim,
                data,
                len,
            })
        }
    }

    /// The data as a slice.
    ///
    /// # Safety
    /// The matrix must stay live, and nothing may write its data during the borrow.
    pub(crate) unsafe fn slice<'a>(&self) -> &'a [f64] {
        if self.len == 0 {
            return &[];
        }
        // SAFETY: `data` holds `len` doubles (checked in `of`); the caller's contract does the rest.
        unsafe { std::slice::from_raw_parts(self.data, self.len) }
    }

    /// The data as a mutable slice.
    ///
    /// # Safety
    /// As for [`Self::slice`], and nothing else may access the data during the borrow.
    pub(crate) unsafe fn slice_mut<'a>(&self) -> &'a mut [f64] {
        if self.len == 0 {
            return &mut [];
        }
        // SAFETY: as in `slice`, and unique by the caller's contract.
        unsafe { std::slice::from_raw_parts_mut(self.data, self.len) }
    }
}

/// A band matrix handed to a Jacobian callback, as a safe writer.
pub(crate) struct BandMut<'a> {
    data: &'a mut [f64],
    ldim: usize,
    stored_upper: usize,
    upper: usize,
    lower: usize,
    n: usize,
}

impl<'a> BandMut<'a> {
    /// None unless `m` is a square band matrix whose stored upper bandwidth holds its upper one (so
    /// that every entry of the band lies in the storage; the `set` index is then checked anyway).
    ///
    /// # Safety
    /// `m` must be a live SUNMatrix that nothing else accesses during the borrow.
    pub(crate) unsafe fn new(m: SUNMatrix) -> Option<Self> {
        // SAFETY: `m` is live (the caller's contract).
        let b = unsafe { BandStorage::of(m) }?;
        if b.rows != b.columns || b.stored_upper < b.upper {
            return None;
        }
        // SAFETY: the storage of the live matrix, which nothing else accesses during the borrow.
        let data = unsafe { b.slice_mut() };
        Some(Self { data, ldim: b.ldim, stored_upper: b.stored_upper, upper: b.upper, lower: b.lower, n: b.columns })
    }
}

impl MatrixSink for BandMut<'_> {
    fn set(&mut self, row: usize, col: usize, value: f64) {
        // Column-major band storage: A(i, j) lives at data[j * ldim + s_mu + i - j] (SM_ELEMENT_B).
        assert!(
            row < self.n && col < self.n && row + self.upper >= col && col + self.lower >= row,
            "entry ({row}, {col}) outside the band"
        );
        // Indexing (not raw writes): an entry outside the storage panics in the callback's guard.
        self.data[col * self.ldim + self.stored_upper + row - col] = value;
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// An n x n band or sparse SUNDIALS matrix read back as a dense row-major array, straight from
    /// SUNDIALS' storage (not through the sinks under test).
    ///
    /// # Safety
    /// `m` must be a live band or CSC sparse matrix of size n.
    unsafe fn to_dense(m: SUNMatrix, n: usize) -> Vec<f64> {
        let mut a = vec![0.0; n * n];
        match sundials_sys::SUNMatGetID(m) {
            sundials_sys::SUNMatrix_ID_SUNMATRIX_BAND => {
                let (mu, ml) = (
                    sundials_sys::SUNBandMatrix_UpperBandwidth(m) as usize,
                    sundials_sys::SUNBandMatrix_LowerBandwidth(m) as usize,
                );
                for j in 0..n {
                    // SUNBandMatrix_Column points at the diagonal entry of column j.
                    let column = sundials_sys::SUNBandMatrix_Column(m, j as _);
                    for i in j.saturating_sub(mu)..n.min(j + ml + 1) {
                        a[i * n + j] = *column.offset(i as isize - j as isize);
                    }
                }
            }
            sundials_sys::SUNMatrix_ID_SUNMATRIX_SPARSE => {
                let ptrs = std::slice::from_raw_parts(sundials_sys::SUNSparseMatrix_IndexPointers(m), n + 1);
                let nnz = ptrs[n] as usize;
                let rows = std::slice::from_raw_parts(sundials_sys::SUNSparseMatrix_IndexValues(m), nnz);
                let data = std::slice::from_raw_parts(sundials_sys::SUNSparseMatrix_Data(m), nnz);
                for j in 0..n {
                    for k in ptrs[j] as usize..ptrs[j + 1] as usize {
                        a[rows[k] as usize * n + j] = data[k];
                    }
                }
            }
            id => panic!("matrix id {id} is neither band nor sparse"),
        }
        a
    }

    /// Zero the matrix as SUNDIALS does before a Jacobian evaluation, then let `fill` write into it.
    fn evaluate(kind: &LinearSolverKind, solver: &DirectSolver, fill: impl FnOnce(&mut dyn MatrixSink)) {
        // SAFETY: the matrix is live, of `kind`, and not used elsewhere during the calls.
        unsafe {
            assert_eq!(sundials_sys::SUNMatZero(solver.matrix), 0);
            let flag = with_sink(kind, solver.matrix, |sink| {
                fill(sink);
                0
            });
            assert_eq!(flag, 0);
        }
    }

    fn assert_same(band: &[f64], sparse: &[f64], n: usize, what: &str) {
        for (k, (b, s)) in band.iter().zip(sparse).enumerate() {
            assert!(b.to_bits() == s.to_bits(), "{what}: entry ({}, {}) band {b} sparse {s}", k / n, k % n);
        }
        // Tridiagonal, fully populated but for the DAE's (0, 1), which the residual does not have.
        let nonzero = band.iter().filter(|v| **v != 0.0).count();
        assert!(nonzero >= 3 * n - 3, "{what}: only {nonzero} nonzero entries");
    }

    /// The tridiagonal entries of an n x n matrix, less `skipped`, each with its own value (so that
    /// an entry stored at the wrong place cannot match).
    fn tridiagonal(n: usize, skipped: Option<(usize, usize)>) -> Vec<(usize, usize, f64)> {
        let mut entries = Vec::new();
        for i in 0..n {
            for j in i.saturating_sub(1)..n.min(i + 2) {
                if Some((i, j)) != skipped {
                    let value = 1.0 + 7.0 * i as f64 + 0.3 * j as f64;
                    entries.push((i, j, if i == j { -value } else { value }));
                }
            }
        }
        entries
    }

    /// The shapes the discretisation hands SUNDIALS: the DAE's (N + 1) x (N + 1) band without its
    /// (0, 1) entry under stress control, and the ODE's N x N tridiagonal.
    #[test]
    fn band_and_sparse_jacobians_are_equal_entry_by_entry() {
        let ctx = Context::new().unwrap();
        let cells = 40;
        let band_kind = LinearSolverKind::Band { upper: 1, lower: 1 };
        for (n, skipped) in [(cells + 1, Some((0, 1))), (cells, None)] {
            let entries = tridiagonal(n, skipped);
            let sparse_kind =
                LinearSolverKind::Sparse(Arc::new(Pattern::from_entries(n, entries.iter().map(|&(i, j, _)| (i, j)))));
            let template = NVector::new(&ctx, &vec![0.0; n], Kernels::Rust).unwrap();
            let band = DirectSolver::new(&ctx, &band_kind, &template, n, Kernels::Rust).unwrap();
            let sparse = DirectSolver::new(&ctx, &sparse_kind, &template, n, Kernels::Rust).unwrap();
            // Two fills in a row, so the second starts from a matrix SUNMatZero cleared.
            for scale in [1.0, -3.5] {
                for (kind, solver) in [(&band_kind, &band), (&sparse_kind, &sparse)] {
                    evaluate(kind, solver, |sink| {
                        for &(i, j, v) in &entries {
                            sink.set(i, j, scale * v);
                        }
                    });
                }
                // SAFETY: both matrices are live, of size n, and not in use.
                let (b, s) = unsafe { (to_dense(band.matrix, n), to_dense(sparse.matrix, n)) };
                assert_same(&b, &s, n, &format!("n = {n}, scale {scale}"));
                for &(i, j, v) in &entries {
                    assert_eq!(b[i * n + j], scale * v, "entry ({i}, {j})");
                }
            }
        }
    }
}
