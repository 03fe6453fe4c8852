//! Jacobian matrices and the direct linear solvers that factor them.

use super::context::Context;
use super::error::Error;
use super::vector::NVector;
use super::{rust_band, Kernels};
use std::ffi::c_int;
use sundials_sys::{SUNLinearSolver, SUNMatrix};

/// Where a Jacobian callback writes its entries. Rows are equations, columns unknowns.
pub trait MatrixSink {
    /// Set entry (row, col). Entries never set are zero.
    fn set(&mut self, row: usize, col: usize, value: f64);
}

/// The shape of the Jacobian and how to factor it.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum LinearSolverKind {
    /// SUNDIALS' band matrix and band LU, with `upper` and `lower` bandwidths.
    Band { upper: usize, lower: usize },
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
        match *kind {
            LinearSolverKind::Band { upper, lower } => {
                // SAFETY: SUNBandMatrix allocates an n x n band matrix (its stored upper bandwidth
                // leaves room for LU fill-in); NULL is checked before use.
                let matrix = unsafe { sundials_sys::SUNBandMatrix(n as _, upper as _, lower as _, ctx.raw()) };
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
        LinearSolverKind::Band { .. } => fill(&mut BandMut::new(m)),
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
    /// # Safety
    /// `m` must be a live SUNDIALS band matrix that nothing else accesses during the borrow.
    pub(crate) unsafe fn new(m: SUNMatrix) -> Self {
        let n = sundials_sys::SUNBandMatrix_Columns(m) as usize;
        let ldim = sundials_sys::SUNBandMatrix_LDim(m) as usize;
        let data = std::slice::from_raw_parts_mut(sundials_sys::SUNBandMatrix_Data(m), ldim * n);
        Self {
            data,
            ldim,
            stored_upper: sundials_sys::SUNBandMatrix_StoredUpperBandwidth(m) as usize,
            upper: sundials_sys::SUNBandMatrix_UpperBandwidth(m) as usize,
            lower: sundials_sys::SUNBandMatrix_LowerBandwidth(m) as usize,
            n,
        }
    }
}

impl MatrixSink for BandMut<'_> {
    fn set(&mut self, row: usize, col: usize, value: f64) {
        // Column-major band storage: A(i, j) lives at data[j * ldim + s_mu + i - j] (SM_ELEMENT_B).
        assert!(
            row < self.n && col < self.n && row + self.upper >= col && col + self.lower >= row,
            "entry ({row}, {col}) outside the band"
        );
        self.data[col * self.ldim + self.stored_upper + row - col] = value;
    }
}
