//! The DAE form on IDA: unknowns (phi_b, phi_0..phi_{N-1}), the muscle boundary algebraic.

use super::sensitivity::{Perturbed, StateParts};
use super::{admissible, BoundaryFailure, ErrorScratch, Integrator, LocalErrors};
use crate::discretisation::FiniteVolume;
use crate::scene::{Control, LoadPiece, Phase};
use crate::sundials::{
    CallbackError, CallbackResult, DaeEquations, Error, Ida, Kernels, LinearSolverKind, MatrixSink, NVector,
    SensitivityOptions, SensitivityStatistics, Statistics, Step, Tolerances,
};

/// The scheme as a DAE in the current load phase: r_0 = phi_b - B(t, phi_0), r_i = phi_i' + div Q.
struct DaeForm {
    fv: FiniteVolume,
    /// Set by the driver at each phase start, between steps.
    phase: Phase,
    /// The grid's copies for the sensitivities, one per parameter (none for a plain run).
    copies: Vec<Perturbed>,
    /// The sensitivity equations' Jacobian and dF/dp at the last state they were asked at.
    parts: StateParts,
}

impl DaeEquations for DaeForm {
    fn residual(&mut self, t: f64, y: &[f64], yp: &[f64], r: &mut [f64]) -> CallbackResult {
        admissible(y)?;
        self.fv.residual(self.phase.muscle_end(t), y, yp, r);
        recoverable(&mut self.fv)
    }

    fn jacobian(&mut self, t: f64, cj: f64, y: &[f64], _yp: &[f64], jac: &mut dyn MatrixSink) -> CallbackResult {
        admissible(y)?;
        self.fv.residual_jacobian(self.phase.muscle_end(t), cj, y, jac);
        recoverable(&mut self.fv)
    }

    fn root_count(&self) -> usize {
        self.fv.root_count()
    }

    fn roots(&mut self, t: f64, y: &[f64], _yp: &[f64], g: &mut [f64]) -> CallbackResult {
        let (end, rate) = (self.phase.muscle_end(t), self.phase.muscle_end_rate(t));
        self.fv.roots(end, rate, &y[1..], g);
        Ok(())
    }

    #[allow(clippy::too_many_arguments)]
    fn sensitivity_residual(
        &mut self,
        t: f64,
        y: &[f64],
        yp: &[f64],
        i: usize,
        ys: &[f64],
        yps: &[f64],
        out: &mut [f64],
    ) -> CallbackResult {
        self.parts.dae(&mut self.fv, self.phase.muscle_end(t), &mut self.copies, t, y, yp)?;
        self.parts.dae_sensitivity(i, ys, yps, out);
        Ok(())
    }
}

pub struct IdaIntegrator {
    /// Owns the equations, whose grid also gives consistent y' at phase starts and the boundary
    /// value at output times.
    ida: Ida<DaeForm>,
    failure: BoundaryFailure,
    /// The time of the last step (or the phase start).
    t: f64,
    dense: NVector,
    y: Vec<f64>,
    yp: Vec<f64>,
    errors: ErrorScratch,
    /// The sensitivities of (phi_b, phi) at the phase start, one per parameter (none for a plain
    /// run), and whether a step was taken since.
    ys: Vec<Vec<f64>>,
    stepped: bool,
}

impl IdaIntegrator {
    /// `sensitivities`: the grid's copies and the options, for a run with sensitivities.
    pub fn new(
        fv: FiniteVolume,
        linear: LinearSolverKind,
        tolerances: &Tolerances,
        nonnegative: bool,
        kernels: Kernels,
        sensitivities: Option<(Vec<Perturbed>, SensitivityOptions)>,
    ) -> Result<Self, Error> {
        let n = fv.cells() + 1;
        let phase = Phase { t_start: 0.0, t_end: 0.0, piece: LoadPiece::Constant(0.0), control: Control::Stress };
        let mut differential = vec![true; n];
        differential[0] = false;
        let (copies, options) = sensitivities.unzip();
        let copies = copies.unwrap_or_default();
        let ys = vec![vec![0.0; n]; copies.len()];
        let mut ida = Ida::new(
            &differential,
            DaeForm { fv, phase, copies, parts: StateParts::default() },
            linear,
            tolerances,
            kernels,
        )?;
        if let Some(options) = options {
            ida.init_sensitivities(&ys, &ys, &options)?;
        }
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
            failure: BoundaryFailure::default(),
            t: 0.0,
            dense,
            y: zeros.clone(),
            yp: zeros,
            errors: ErrorScratch::default(),
            ys,
            stepped: false,
        })
    }
}

impl Integrator for IdaIntegrator {
    fn set_max_step(&mut self, h_max: Option<f64>) -> Result<(), Error> {
        self.ida.set_max_step(h_max)
    }

    fn start(&mut self, phase: &Phase, phi: &[f64], event: bool) -> Result<(), Error> {
        // The state is continuous across a load switch, and so are its sensitivities.
        if self.stepped && !self.ys.is_empty() {
            self.ys = self.ida.sensitivities()?.into_iter().map(<[f64]>::to_vec).collect();
        }
        self.stepped = false;
        let equations = self.ida.equations();
        equations.phase = *phase;
        equations.parts.forget();
        for (copy, ys) in equations.copies.iter_mut().zip(&self.ys) {
            copy.enter(phase, phi, &ys[1..]);
        }
        self.t = phase.t_start;
        let end = phase.muscle_end(phase.t_start);
        if !event {
            equations.fv.settle(phase.t_start, end, phase.muscle_end_rate(phase.t_start), phi);
        }
        // The exact algebraic value; IDACalcIC then only has to confirm it and the y' that goes with it.
        let phi_b = match equations.fv.boundary_value(end, phi[0]) {
            Ok((phi_b, _)) => phi_b,
            Err(e) => {
                self.failure.record(phase.t_start, e);
                self.y[0]
            }
        };
        self.y[0] = phi_b;
        self.y[1..].copy_from_slice(phi);
        equations.fv.rhs(phi_b, end, phi, &mut self.yp[1..]);
        self.yp[0] = 0.0;
        self.ida.reinit(phase.t_start, &self.y, &self.yp)?;
        if !self.ys.is_empty() {
            // Consistent values, as for the state: IDACalcIC then only confirms them (from zero
            // guesses its line search can fail on the steep boundary layer of a new load).
            // The boundary value's from the copies' muscle ends, the cells' rates from the ODE form's
            // sensitivity equations. Without a boundary value or the ODE form's parts the guesses
            // stay; IDACalcIC reports what it cannot solve.
            let mut yps = vec![vec![0.0; self.y.len()]; self.ys.len()];
            let DaeForm { fv, copies, parts, .. } = self.ida.equations();
            let ode = parts.ode(fv, end, copies, phase.t_start, phi).is_ok();
            for (i, ((copy, ys), yps)) in copies.iter_mut().zip(&mut self.ys).zip(&mut yps).enumerate() {
                if let Some(b) = copy.boundary_sensitivity(phase.t_start, phi[0], ys[1]) {
                    ys[0] = b;
                    if ode {
                        parts.ode_sensitivity(i, &ys[1..], &mut yps[1..]);
                    }
                }
            }
            parts.forget();
            self.ida.reinit_sensitivities(&self.ys, &yps)?;
        }
        self.ida.set_stop_time(phase.t_end)?;
        self.ida.calc_ic(phase.t_end)?;
        if !self.ys.is_empty() {
            self.ys = self.ida.consistent_sensitivities()?.0.into_iter().map(<[f64]>::to_vec).collect();
        }
        Ok(())
    }

    fn step(&mut self, t_stop: f64) -> Result<Step, Error> {
        let step = self.ida.step(t_stop)?;
        self.stepped = true;
        self.t = step.t;
        Ok(step)
    }

    fn state_at(&mut self, t: f64) -> Result<(f64, &[f64]), Error> {
        self.ida.dky(t, 0, &mut self.dense)?;
        let y = self.dense.as_slice();
        // The boundary value from its own equation at the interpolated phi_0 (left out of the error
        // test, its interpolant is not held to the tolerance).
        let equations = self.ida.equations();
        let phi_b = match equations.fv.boundary_value(equations.phase.muscle_end(t), y[1]) {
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
        let phi_0 = self.ida.y()[1];
        let equations = self.ida.equations();
        if let Err(e) = equations.fv.boundary_value(equations.phase.muscle_end(self.t), phi_0) {
            self.failure.record(self.t, e);
            return (f64::NAN, &self.ida.y()[1..]);
        }
        let y = self.ida.y();
        (y[0], &y[1..])
    }

    fn root_info(&mut self) -> Result<Vec<i32>, Error> {
        self.ida.root_info()
    }

    fn grid(&mut self) -> &mut FiniteVolume {
        &mut self.ida.equations().fv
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

    fn sensitivities(&mut self) -> Result<Vec<Vec<f64>>, Error> {
        if self.ys.is_empty() || !self.stepped {
            return Ok(self.ys.iter().map(|s| s[1..].to_vec()).collect());
        }
        Ok(self.ida.sensitivities()?.into_iter().map(|s| s[1..].to_vec()).collect())
    }

    fn sensitivities_at(&mut self, t: f64) -> Result<Vec<Vec<f64>>, Error> {
        if self.ys.is_empty() {
            return Ok(Vec::new());
        }
        Ok(self.ida.sensitivities_at(t)?.into_iter().map(|s| s[1..].to_vec()).collect())
    }

    fn perturbed(&mut self) -> &mut [Perturbed] {
        &mut self.ida.equations().copies
    }

    fn sensitivity_statistics(&mut self) -> Result<Option<SensitivityStatistics>, Error> {
        if self.ys.is_empty() {
            return Ok(None);
        }
        self.ida.sensitivity_statistics().map(Some)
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
