//! The kernels of one BDF step outside an integrator, for the bench's cost floor: a tridiagonal
//! Jacobian in a band matrix with its linear solver, and the vectors of a CVODE step of order 2,
//! with the kernels an integrator would use. The timing is the bench's; only the SUNDIALS calls
//! live here.

use super::context::Context;
use super::error::{Error, Module};
use super::linear::{BandMut, DirectSolver, LinearSolverKind, MatrixSink};
use super::vector::NVector;
use super::Kernels;
use sundials_sys::{N_Vector, SUNMatrix};

/// The order of the step whose vector operations [`StepKernels::step_vectors`] makes.
const ORDER: usize = 2;

/// A band matrix (mu = ml = 1) and its solver, a saved copy of the Jacobian (as CVODE keeps one),
/// and the vectors of one step.
pub struct StepKernels {
    solver: DirectSolver,
    saved: SUNMatrix,
    /// y, ycor, delta, res, ftemp, acor, ewt, tempv, constraints, then zn[0..=ORDER].
    v: Vec<NVector>,
}

impl StepKernels {
    /// For `n` unknowns, all vectors holding `state` (of length n).
    pub fn new(state: &[f64], kernels: Kernels) -> Result<Self, Error> {
        let ctx = Context::new()?;
        let v = (0..9 + ORDER + 1).map(|_| NVector::new(&ctx, state, kernels)).collect::<Result<Vec<_>, _>>()?;
        let band = LinearSolverKind::Band { upper: 1, lower: 1 };
        let solver = DirectSolver::new(&ctx, &band, &v[0], state.len(), kernels)?;
        // SAFETY: the solver's matrix is live; the clone is checked for NULL and freed in Drop.
        let saved = unsafe { sundials_sys::SUNMatClone(solver.matrix) };
        if saved.is_null() {
            return Err(Error::Null { function: "SUNMatClone" });
        }
        let mut k = Self { solver, saved, v };
        k.v[8].as_mut_slice().fill(1.0); // constraints >= 0, as the integrators set them
        Ok(k)
    }

    fn raw(&self, i: usize) -> N_Vector {
        self.v[i].raw()
    }

    /// What a Jacobian evaluation does with the matrix: zero it, `fill` it, save a copy.
    pub fn jacobian(&mut self, fill: impl FnOnce(&mut dyn MatrixSink)) -> Result<(), Error> {
        // SAFETY: the matrix is live and only reached through this borrow during the call.
        unsafe {
            sundials_sys::SUNMatZero(self.solver.matrix);
            let mut sink = BandMut::new(self.solver.matrix).ok_or(Error::Null { function: "SUNBandMatrix" })?;
            fill(&mut sink);
            sundials_sys::SUNMatCopy(self.solver.matrix, self.saved);
        }
        Ok(())
    }

    /// A linear-solver setup: with `gamma`, CVODE's (A = I - gamma J from the saved J, then the
    /// factorisation), without, IDA's (the factorisation of the matrix as filled).
    pub fn setup(&mut self, gamma: Option<f64>) -> Result<(), Error> {
        // SAFETY: both matrices are live, of one shape, owned by self.
        let flag = unsafe {
            if let Some(gamma) = gamma {
                sundials_sys::SUNMatCopy(self.saved, self.solver.matrix);
                sundials_sys::SUNMatScaleAddI(-gamma, self.solver.matrix);
            }
            sundials_sys::SUNLinSolSetup(self.solver.solver, self.solver.matrix)
        };
        checked("SUNLinSolSetup", flag)
    }

    /// One linear solve, delta = A^-1 res, with the last factors.
    pub fn solve(&mut self) -> Result<(), Error> {
        // SAFETY: factored by `setup`; delta and res are live vectors of the matrix's size.
        let flag = unsafe {
            sundials_sys::SUNLinSolSolve(self.solver.solver, self.solver.matrix, self.raw(2), self.raw(3), 0.0)
        };
        checked("SUNLinSolSolve", flag)
    }

    /// The vector operations of one CVODE step of order 2 outside its Newton iterations, as
    /// `cvode.c` makes them: the prediction (q (q + 1) / 2 sums), acor = 0, y = zn_0 + acor and the
    /// constraint mask after the solve, the Nordsieck update (one scale-add of q + 1 vectors), and the
    /// error weights (abs, scale, add, min, inverse).
    pub fn step_vectors(&mut self) {
        let (y, acor, ewt, tempv, constraints, zn) = (0, 5, 6, 7, 8, 9);
        // SAFETY: live vectors of one kind and length; the coefficient and vector arrays have
        // ORDER + 1 entries.
        unsafe {
            for k in 1..=ORDER {
                for j in (k..=ORDER).rev() {
                    sundials_sys::N_VLinearSum(1.0, self.raw(zn + j - 1), 1.0, self.raw(zn + j), self.raw(zn + j - 1));
                }
            }
            sundials_sys::N_VConst(0.0, self.raw(acor));
            sundials_sys::N_VLinearSum(1.0, self.raw(zn), 1.0, self.raw(acor), self.raw(y));
            sundials_sys::N_VConstrMask(self.raw(constraints), self.raw(y), self.raw(tempv));
            let mut l = [1.0, 1.5, 0.5];
            let mut z: [N_Vector; ORDER + 1] = std::array::from_fn(|j| self.raw(zn + j));
            sundials_sys::N_VScaleAddMulti(3, l.as_mut_ptr(), self.raw(acor), z.as_mut_ptr(), z.as_mut_ptr());
            sundials_sys::N_VAbs(self.raw(y), self.raw(tempv));
            sundials_sys::N_VScale(1e-6, self.raw(tempv), self.raw(tempv));
            sundials_sys::N_VAddConst(self.raw(tempv), 1e-9, self.raw(tempv));
            sundials_sys::N_VMin(self.raw(tempv));
            sundials_sys::N_VInv(self.raw(tempv), self.raw(ewt));
        }
    }

    /// The vector operations of one Newton iteration of CVODE (`cvode_nls.c`, the Newton solver):
    /// y = zn_0 + ycor, res = rl1 zn_1 + ycor then res - gamma ftemp, delta = -delta, ycor += delta,
    /// and the WRMS norm of delta.
    pub fn iteration_vectors(&mut self) {
        let (y, ycor, delta, res, ftemp, ewt, zn) = (0, 1, 2, 3, 4, 6, 9);
        // SAFETY: live vectors of one kind and length.
        unsafe {
            sundials_sys::N_VLinearSum(1.0, self.raw(zn), 1.0, self.raw(ycor), self.raw(y));
            sundials_sys::N_VLinearSum(0.5, self.raw(zn + 1), 1.0, self.raw(ycor), self.raw(res));
            sundials_sys::N_VLinearSum(-1e-3, self.raw(ftemp), 1.0, self.raw(res), self.raw(res));
            sundials_sys::N_VScale(-1.0, self.raw(delta), self.raw(delta));
            sundials_sys::N_VLinearSum(1.0, self.raw(ycor), 1.0, self.raw(delta), self.raw(ycor));
            sundials_sys::N_VWrmsNorm(self.raw(delta), self.raw(ewt));
        }
    }
}

fn checked(function: &'static str, flag: i32) -> Result<(), Error> {
    match flag {
        0 => Ok(()),
        flag => Err(Error::Flag {
            module: Module::Matrix,
            function,
            flag,
            name: super::error::flag_name(Module::Matrix, flag),
            message: String::new(),
        }),
    }
}

impl Drop for StepKernels {
    fn drop(&mut self) {
        // SAFETY: the clone made in `new`, freed once (the solver and vectors free themselves).
        unsafe { sundials_sys::SUNMatDestroy(self.saved) };
    }
}
