//! The DAE form on IDA: unknowns (phi_b, phi_0..phi_{N-1}), the muscle boundary algebraic.

use super::{admissible, BoundaryFailure, ErrorScratch, Integrator, LocalErrors};
use crate::discretisation::FiniteVolume;
use crate::scene::Phase;
use crate::sundials::{CallbackError, Error, Ida, Kernels, LinearSolverKind, NVector, Statistics, Step, Tolerances};
use std::cell::Cell;
use std::rc::Rc;

pub struct IdaIntegrator {
    ida: Ida,
    /// The current phase, shared with the residual and Jacobian closures.
    phase: Rc<Cell<Phase>>,
    /// Computes consistent y' at phase starts and the boundary value at output times.
    fv: FiniteVolume,
    failure: BoundaryFailure,
    /// The time of the last step (or the phase start).
    t: f64,
    dense: NVector,
    y: Vec<f64>,
    yp: Vec<f64>,
    errors: ErrorScratch,
}

impl IdaIntegrator {
    pub fn new(
        make_fv: impl Fn() -> FiniteVolume,
        linear: LinearSolverKind,
        tolerances: &Tolerances,
        nonnegative: bool,
        kernels: Kernels,
    ) -> Result<Self, Error> {
        let fv = make_fv();
        let n = fv.cells() + 1;
        let phase = Rc::new(Cell::new(Phase {
            t_start: 0.0,
            t_end: 0.0,
            piece: crate::scene::LoadPiece::Constant(0.0),
            control: crate::scene::Control::Stress,
        }));
        let (mut res_fv, res_phase) = (make_fv(), phase.clone());
        let residual = Box::new(move |t: f64, y: &[f64], yp: &[f64], r: &mut [f64]| {
            admissible(y)?;
            res_fv.residual(res_phase.get().muscle_end(t), y, yp, r);
            recoverable(&mut res_fv)
        });
        let (mut jac_fv, jac_phase) = (make_fv(), phase.clone());
        let jacobian =
            Box::new(move |t: f64, cj: f64, y: &[f64], _yp: &[f64], jac: &mut dyn crate::sundials::MatrixSink| {
                admissible(y)?;
                jac_fv.residual_jacobian(jac_phase.get().muscle_end(t), cj, y, jac);
                recoverable(&mut jac_fv)
            });
        let mut differential = vec![true; n];
        differential[0] = false;
        let mut ida = Ida::new(&differential, residual, jacobian, linear, tolerances, kernels)?;
        // phi_b = B(t, phi_0) is a function of the differential state, solved to round-off at every
        // residual and recomputed from its equation at output times (`state_at`): it carries no
        // integration error of its own. In the error test it would only make the step follow the
        // boundary value's own steepness (dphi_b/ds* ~ 1/E_m in the slack state), which CVODE, with
        // phi_b eliminated, never sees.
        ida.set_suppress_alg()?;
        if nonnegative {
            ida.set_nonnegative()?;
        }
        let dense = ida.new_vector()?;
        let zeros = vec![0.0; n];
        Ok(Self {
            ida,
            phase,
            fv,
            failure: BoundaryFailure::default(),
            t: 0.0,
            dense,
            y: zeros.clone(),
            yp: zeros,
            errors: ErrorScratch::default(),
        })
    }
}

impl Integrator for IdaIntegrator {
    fn set_max_step(&mut self, h_max: Option<f64>) -> Result<(), Error> {
        self.ida.set_max_step(h_max)
    }

    fn start(&mut self, phase: &Phase, phi: &[f64]) -> Result<(), Error> {
        self.phase.set(*phase);
        self.t = phase.t_start;
        let end = phase.muscle_end(phase.t_start);
        // The exact algebraic value; IDACalcIC then only has to confirm it and the y' that goes with it.
        let phi_b = match self.fv.boundary_value(end, phi[0]) {
            Ok((phi_b, _)) => phi_b,
            Err(e) => {
                self.failure.record(phase.t_start, e);
                self.y[0]
            }
        };
        self.y[0] = phi_b;
        self.y[1..].copy_from_slice(phi);
        self.fv.rhs(phi_b, end, phi, &mut self.yp[1..]);
        self.yp[0] = 0.0;
        self.ida.reinit(phase.t_start, &self.y, &self.yp)?;
        self.ida.set_stop_time(phase.t_end)?;
        self.ida.calc_ic(phase.t_end)
    }

    fn step(&mut self, t_stop: f64) -> Result<Step, Error> {
        let step = self.ida.step(t_stop)?;
        self.t = step.t;
        Ok(step)
    }

    fn state_at(&mut self, t: f64) -> Result<(f64, &[f64]), Error> {
        self.ida.dky(t, 0, &mut self.dense)?;
        let y = self.dense.as_slice();
        // The boundary value from its own equation at the interpolated phi_0 (left out of the error
        // test, its interpolant is not held to the tolerance).
        let phi_b = match self.fv.boundary_value(self.phase.get().muscle_end(t), y[1]) {
            Ok((phi_b, _)) => phi_b,
            Err(e) => {
                self.failure.record(t, e);
                f64::NAN
            }
        };
        Ok((phi_b, &self.dense.as_slice()[1..]))
    }

    fn current(&mut self) -> (f64, &[f64]) {
        // An accepted state whose inflow is infeasible has no boundary value (the residual used the
        // closest one): NaN, recorded for the driver.
        if let Err(e) = self.fv.boundary_value(self.phase.get().muscle_end(self.t), self.ida.y()[1]) {
            self.failure.record(self.t, e);
            return (f64::NAN, &self.ida.y()[1..]);
        }
        let y = self.ida.y();
        (y[0], &y[1..])
    }

    fn boundary_rates(&mut self) -> Result<(f64, f64), Error> {
        let yp = self.ida.yp();
        Ok((yp[0], yp[1]))
    }

    fn boundary_failure(&self) -> Option<(f64, crate::discretisation::BoundaryError)> {
        self.failure.get()
    }

    fn statistics(&mut self) -> Result<Statistics, Error> {
        self.ida.statistics()
    }

    fn local_errors(&mut self) -> Result<LocalErrors<'_>, Error> {
        let ida = &mut self.ida;
        let (errors, weights) = self.errors.get(|| ida.new_vector())?;
        let step = ida.weighted_local_errors(errors, weights)?;
        let e = errors.as_slice();
        Ok(LocalErrors { step, boundary: e[0], cells: &e[1..] })
    }
}

/// An unreachable stress (NaN residual) lets IDA retry a smaller step.
fn recoverable(fv: &mut FiniteVolume) -> Result<(), CallbackError> {
    match fv.take_boundary_failure() {
        Some(_) => Err(CallbackError::Recoverable),
        None => Ok(()),
    }
}
