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

/// Why [`StepKernels::solve`] did not solve.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum SolveError {
    /// There are no factors to solve with: no [`StepKernels::setup`] has succeeded since the kernels
    /// were made, since the last failed one, or since [`StepKernels::jacobian`] overwrote the matrix
    /// (where SUNDIALS' band LU keeps its factors). The solve is refused before SUNDIALS sees it:
    /// `SUNLinSol_Band` would read its pivot array uninitialised.
    #[error("SUNLinSolSolve: not factorised (no successful setup since the matrix was last filled)")]
    NotFactorised,
    /// SUNDIALS' solve failed.
    #[error("{0}")]
    Sundials(#[source] Error),
}

impl crate::exit::Classified for SolveError {
    fn class(&self) -> crate::exit::ErrorClass {
        crate::exit::ErrorClass::Solver
    }
}

/// A band matrix (mu = ml = 1) and its solver, a saved copy of the Jacobian (as CVODE keeps one),
/// and the vectors of one step.
pub struct StepKernels {
    solver: DirectSolver,
    saved: SUNMatrix,
    /// The solver holds the factors of the last setup, which succeeded, and the matrix has not been
    /// written since (with `Kernels::Sundials` the factors and pivots are SUNDIALS' band LU's, made
    /// in place): what [`Self::solve`] needs.
    factorised: bool,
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
        let mut k = Self { solver, saved, factorised: false, v };
        k.v[8].as_mut_slice().fill(1.0); // constraints >= 0, as the integrators set them
        Ok(k)
    }

    fn raw(&self, i: usize) -> N_Vector {
        self.v[i].raw()
    }

    /// What a Jacobian evaluation does with the matrix: zero it, `fill` it, save a copy. The last
    /// factors are gone (SUNDIALS' band LU kept them in the matrix): solves need a new setup.
    pub fn jacobian(&mut self, fill: impl FnOnce(&mut dyn MatrixSink)) -> Result<(), Error> {
        self.factorised = false;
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
    /// factorisation), without, IDA's (the factorisation of J as filled). Either kernel factors a
    /// fresh copy of the saved J, made in this call (so a timed setup includes the copy, by the
    /// kernel's own matrix operations as CVODE's setup makes it, on both kernels): SUNDIALS' band LU
    /// overwrites the matrix with its factors, so setting up the matrix as it stands would factor the
    /// last factors. A failed setup leaves no factors.
    pub fn setup(&mut self, gamma: Option<f64>) -> Result<(), Error> {
        self.factorised = false;
        // SAFETY: both matrices are live band matrices of one shape, owned by self and not borrowed.
        let flag = unsafe { sundials_sys::SUNMatCopy(self.saved, self.solver.matrix) };
        checked("SUNMatCopy", flag)?;
        if let Some(gamma) = gamma {
            // SAFETY: the solver's matrix is live, owned by self and not borrowed.
            let flag = unsafe { sundials_sys::SUNMatScaleAddI(-gamma, self.solver.matrix) };
            checked("SUNMatScaleAddI", flag)?;
        }
        // SAFETY: the solver and its matrix are live and were made for each other (`DirectSolver`).
        let flag = unsafe { sundials_sys::SUNLinSolSetup(self.solver.solver, self.solver.matrix) };
        checked("SUNLinSolSetup", flag)?;
        self.factorised = true;
        Ok(())
    }

    /// One linear solve, delta = A^-1 res, with the last factors; refused without them
    /// ([`SolveError::NotFactorised`]) on either kernel.
    pub fn solve(&mut self) -> Result<(), SolveError> {
        if !self.factorised {
            return Err(SolveError::NotFactorised);
        }
        // SAFETY: the last setup succeeded and nothing has written the matrix since, so the factors
        // (and SUNDIALS' pivot array) are initialised; delta and res are live vectors of the
        // matrix's size.
        let flag = unsafe {
            sundials_sys::SUNLinSolSolve(self.solver.solver, self.solver.matrix, self.raw(2), self.raw(3), 0.0)
        };
        checked("SUNLinSolSolve", flag).map_err(SolveError::Sundials)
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

#[cfg(test)]
mod tests {
    use super::*;

    const KERNELS: [Kernels; 2] = [Kernels::Sundials, Kernels::Rust];

    /// A tridiagonal n x n matrix, dense and row-major, whose first row needs a row exchange (a_00
    /// small against a_10, like IDA's boundary row), so that its LU factors are far from the matrix.
    fn tridiagonal(n: usize) -> Vec<f64> {
        let mut a = vec![0.0; n * n];
        for i in 0..n {
            a[i * n + i] = 4.0 + 0.1 * i as f64;
            if i + 1 < n {
                a[i * n + i + 1] = -1.0 + 0.05 * i as f64;
                a[(i + 1) * n + i] = 1.5 - 0.03 * i as f64;
            }
        }
        a[0] = 0.01;
        a[n] = 3.0;
        a
    }

    /// Write the band of the dense `a` into a Jacobian evaluation.
    fn fill(a: &[f64], n: usize) -> impl FnOnce(&mut dyn MatrixSink) + '_ {
        move |jac| {
            for i in 0..n {
                for j in i.saturating_sub(1)..n.min(i + 2) {
                    jac.set(i, j, a[i * n + j]);
                }
            }
        }
    }

    /// A x, dense.
    fn times(a: &[f64], x: &[f64]) -> Vec<f64> {
        let n = x.len();
        (0..n).map(|i| (0..n).map(|j| a[i * n + j] * x[j]).sum()).collect()
    }

    /// Solve A x = b with the last factors: res = b, then delta.
    fn solve(k: &mut StepKernels, b: &[f64]) -> Result<Vec<f64>, SolveError> {
        k.v[3].as_mut_slice().copy_from_slice(b);
        k.solve()?;
        Ok(k.v[2].as_slice().to_vec())
    }

    /// Safe code cannot make either kernel solve without factors: not before the first setup, not
    /// after a failed one (IDA's or CVODE's), not after a Jacobian evaluation overwrote the matrix.
    #[test]
    fn a_solve_without_factors_is_refused_on_both_kernels() {
        let n = 6;
        let good = tridiagonal(n);
        // Column 2 of J is zero: J is singular (IDA's setup fails at that column).
        let mut singular = good.clone();
        for i in 1..4 {
            singular[i * n + 2] = 0.0;
        }
        // Column 2 of J is e_2 / gamma: I - gamma J has a zero column (CVODE's setup fails).
        let gamma = 0.125;
        let mut singular_cvode = good.clone();
        for i in 1..4 {
            singular_cvode[i * n + 2] = if i == 2 { 1.0 / gamma } else { 0.0 };
        }
        let b = vec![1.0; n];
        for kernels in KERNELS {
            let mut k = StepKernels::new(&vec![0.0; n], kernels).unwrap();
            assert_eq!(solve(&mut k, &b), Err(SolveError::NotFactorised), "{kernels:?}: before any setup");
            k.jacobian(fill(&singular, n)).unwrap();
            assert!(matches!(k.setup(None), Err(Error::Flag { flag: 808, .. })), "{kernels:?}: singular J");
            assert_eq!(solve(&mut k, &b), Err(SolveError::NotFactorised), "{kernels:?}: after IDA's failed setup");
            // A good setup makes the solve possible; a failed one after it takes that back.
            k.jacobian(fill(&good, n)).unwrap();
            k.setup(None).unwrap();
            assert!(solve(&mut k, &b).is_ok(), "{kernels:?}: after a good setup");
            k.jacobian(fill(&singular_cvode, n)).unwrap();
            assert!(matches!(k.setup(Some(gamma)), Err(Error::Flag { flag: 808, .. })), "{kernels:?}");
            assert_eq!(solve(&mut k, &b), Err(SolveError::NotFactorised), "{kernels:?}: after CVODE's failed setup");
            // A Jacobian evaluation overwrites the matrix that holds SUNDIALS' factors.
            k.jacobian(fill(&good, n)).unwrap();
            k.setup(Some(gamma)).unwrap();
            k.jacobian(fill(&good, n)).unwrap();
            assert_eq!(solve(&mut k, &b), Err(SolveError::NotFactorised), "{kernels:?}: after a new Jacobian");
        }
        assert!(SolveError::NotFactorised.to_string().contains("not factorised"));
    }

    /// Every setup factors the Jacobian as evaluated (IDA's) or I - gamma J of it (CVODE's), however
    /// often it is repeated, on both kernels: the solutions against x from A x computed here.
    #[test]
    fn repeated_setups_factor_the_same_matrix_on_both_kernels() {
        let n = 9;
        let j = tridiagonal(n);
        let x: Vec<f64> = (0..n).map(|i| 1.0 + 0.25 * i as f64 - 0.1 * (i * i) as f64).collect();
        let scale = x.iter().fold(0.0_f64, |m, v| m.max(v.abs()));
        for kernels in KERNELS {
            for gamma in [None, Some(0.125)] {
                let a: Vec<f64> = match gamma {
                    None => j.clone(),
                    Some(g) => (0..n * n).map(|k| f64::from(u8::from(k / n == k % n)) - g * j[k]).collect(),
                };
                let b = times(&a, &x);
                let mut k = StepKernels::new(&vec![0.0; n], kernels).unwrap();
                k.jacobian(fill(&j, n)).unwrap();
                for round in 0..3 {
                    k.setup(gamma).unwrap();
                    let got = solve(&mut k, &b).unwrap();
                    let error = got.iter().zip(&x).fold(0.0_f64, |m, (g, x)| m.max((g - x).abs()));
                    assert!(
                        error <= 1e-12 * scale,
                        "{kernels:?}, gamma {gamma:?}, setup {}: max error {error:e} in {got:?}",
                        round + 1
                    );
                }
            }
        }
    }
}
