//! Faer's sparse LU as the solver's content: safe code on slices. The symbolic factorisation is
//! made at the first setup and kept; each setup refactors the values numerically, and solves work
//! in place in a preallocated workspace. The C shells in the parent module check SUNDIALS' matrix
//! and vectors and hand over their values as slices.

use super::pattern::Pattern;
use super::{RECOVERABLE, SUCCESS, UNRECOVERABLE};
use faer::dyn_stack::{MemBuffer, MemStack};
use faer::sparse::linalg::lu::{factorize_symbolic_lu, LuRef, NumericLu, SymbolicLu};
use faer::sparse::linalg::LuError;
use faer::sparse::SparseColMatRef;
use faer::{Conj, MatMut, Par};
use std::ffi::c_int;
use std::sync::Arc;
use sundials_sys::sunindextype;

/// The symbolic factorisation and the workspace sized for both numeric factorisation and solves.
pub(super) struct Symbolic {
    lu: SymbolicLu<usize>,
    workspace: MemBuffer,
}

/// The content of the custom SUNLinearSolver.
pub(super) struct FaerLu {
    pub(super) pattern: Arc<Pattern>,
    /// Made at the first setup from the pattern, kept for the life of the solver.
    pub(super) symbolic: Option<Symbolic>,
    numeric: NumericLu<usize, f64>,
    /// The numeric factors belong to the last matrix set up successfully.
    pub(super) factored: bool,
    pub(super) last_flag: sunindextype,
}

impl FaerLu {
    /// The content of a new solver for matrices of `pattern`, before its first setup.
    pub(super) fn new(pattern: Arc<Pattern>) -> Self {
        FaerLu {
            pattern,
            symbolic: None,
            numeric: NumericLu::new(),
            factored: false,
            last_flag: SUCCESS as sunindextype,
        }
    }

    /// Factor the matrix of the pattern with these values (in the pattern's order); SUNDIALS' flags.
    pub(super) fn factor(&mut self, values: &[f64]) -> c_int {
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

    /// Whether a setup has left factors to solve with.
    pub(super) fn has_factors(&self) -> bool {
        self.factored && self.symbolic.is_some()
    }

    /// rhs = A^{-1} rhs with the factors of the last setup; SUNDIALS' flags.
    pub(super) fn solve_in_place(&mut self, rhs: &mut [f64]) -> c_int {
        let (true, Some(symbolic)) = (self.factored, self.symbolic.as_mut()) else {
            return UNRECOVERABLE;
        };
        let n = self.pattern.n;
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
