//! The ODE form on CVODE: unknowns phi_0..phi_{N-1}, the muscle boundary value phi_b(t) eliminated:
//! under an applied stress by inverting the law for s*(t), under an applied displacement not needed
//! (the inflow du/dt is prescribed) and recovered from the face-flux condition when asked.

use super::sensitivity::{Perturbed, StateParts};
use super::{admissible, BoundaryFailure, ErrorScratch, Integrator, LocalErrors};
use crate::discretisation::{BoundaryError, FiniteVolume, MuscleEnd};
use crate::scene::{Control, LoadPiece, Phase};
use crate::sundials::{
    CallbackError, CallbackResult, Cvode, Error, Kernels, LinearSolverKind, MatrixSink, NVector, OdeEquations,
    SensitivityOptions, SensitivityStatistics, Statistics, Step, Tolerances,
};

/// phi_b for the right-hand side and its Jacobian: the inverted law under an applied stress (the
/// grid caches the last inversion); unused, NaN, under a prescribed inflow.
pub(super) fn boundary_for_rhs(fv: &mut FiniteVolume, end: MuscleEnd) -> Result<f64, CallbackError> {
    match end {
        // Loads are checked against the law's range before the run; failing here is a bug-level event.
        MuscleEnd::Stress(_) => fv.boundary_value(end, 0.0).map(|b| b.0).map_err(|_| CallbackError::Unrecoverable),
        MuscleEnd::Inflow(_) => Ok(f64::NAN),
    }
}

/// The scheme as an ODE in the current load phase, the boundary value eliminated.
struct OdeForm {
    fv: FiniteVolume,
    /// Set by the driver at each phase start, between steps.
    phase: Phase,
    /// The grid's copies for the sensitivities, one per parameter (none for a plain run).
    copies: Vec<Perturbed>,
    /// The sensitivity equations' Jacobian and df/dp at the last state they were asked at.
    parts: StateParts,
}

impl OdeEquations for OdeForm {
    fn rhs(&mut self, t: f64, phi: &[f64], dphi: &mut [f64]) -> CallbackResult {
        admissible(phi)?;
        let end = self.phase.muscle_end(t);
        let phi_b = boundary_for_rhs(&mut self.fv, end)?;
        self.fv.rhs(phi_b, end, phi, dphi);
        Ok(())
    }

    fn jacobian(&mut self, t: f64, phi: &[f64], jac: &mut dyn MatrixSink) -> CallbackResult {
        admissible(phi)?;
        let end = self.phase.muscle_end(t);
        let phi_b = boundary_for_rhs(&mut self.fv, end)?;
        self.fv.rhs_jacobian(phi_b, end, phi, jac);
        Ok(())
    }

    fn root_count(&self) -> usize {
        self.fv.root_count()
    }

    fn roots(&mut self, t: f64, phi: &[f64], g: &mut [f64]) -> CallbackResult {
        let (end, rate) = (self.phase.muscle_end(t), self.phase.muscle_end_rate(t));
        self.fv.roots(end, rate, phi, g);
        Ok(())
    }

    fn sensitivity_rhs(
        &mut self,
        t: f64,
        phi: &[f64],
        _dphi: &[f64],
        i: usize,
        ys: &[f64],
        out: &mut [f64],
    ) -> CallbackResult {
        self.parts.ode(&mut self.fv, self.phase.muscle_end(t), &mut self.copies, t, phi)?;
        self.parts.ode_sensitivity(i, ys, out);
        Ok(())
    }
}

pub struct CvodeIntegrator {
    /// Owns the equations, whose grid also evaluates the right-hand side at phase starts and the
    /// boundary value when asked.
    cvode: Cvode<OdeForm>,
    dense: NVector,
    t_phase: f64,
    /// Whether a step was taken since the phase started (CVodeGetDky needs one).
    stepped: bool,
    failure: BoundaryFailure,
    errors: ErrorScratch,
    /// The sensitivities at the phase start, one per parameter (none for a plain run).
    ys: Vec<Vec<f64>>,
}

impl CvodeIntegrator {
    /// `sensitivities`: the grid's copies and the options, for a run with sensitivities.
    pub fn new(
        fv: FiniteVolume,
        kind: LinearSolverKind,
        tolerances: &Tolerances,
        nonnegative: bool,
        kernels: Kernels,
        sensitivities: Option<(Vec<Perturbed>, SensitivityOptions)>,
    ) -> Result<Self, Error> {
        let phase = Phase { t_start: 0.0, t_end: 0.0, piece: LoadPiece::Constant(0.0), control: Control::Stress };
        let n = fv.cells();
        let (copies, options) = sensitivities.unzip();
        let copies = copies.unwrap_or_default();
        let ys = vec![vec![0.0; n]; copies.len()];
        let mut cvode =
            Cvode::new(n, OdeForm { fv, phase, copies, parts: StateParts::default() }, kind, tolerances, kernels)?;
        if let Some(options) = options {
            cvode.init_sensitivities(&ys, &options)?;
        }
        if nonnegative {
            cvode.set_nonnegative()?;
        }
        let dense = cvode.new_vector()?;
        Ok(Self {
            cvode,
            dense,
            t_phase: 0.0,
            stepped: false,
            failure: BoundaryFailure::default(),
            errors: ErrorScratch::default(),
            ys,
        })
    }

    /// The boundary value at t for cell 0 at phi_0; NaN, with the reason recorded, if there is none.
    fn phi_b(&mut self, t: f64, phi_0: f64) -> f64 {
        let equations = self.cvode.equations();
        match equations.fv.boundary_value(equations.phase.muscle_end(t), phi_0) {
            Ok((phi_b, _)) => phi_b,
            Err(e) => {
                self.failure.record(t, e);
                f64::NAN
            }
        }
    }
}

impl Integrator for CvodeIntegrator {
    fn set_max_step(&mut self, h_max: Option<f64>) -> Result<(), Error> {
        self.cvode.set_max_step(h_max)
    }

    fn start(&mut self, phase: &Phase, phi: &[f64], event: bool) -> Result<(), Error> {
        // The state is continuous across a load switch, and so are its sensitivities.
        self.ys = self.sensitivities()?;
        self.stepped = false;
        let equations = self.cvode.equations();
        equations.phase = *phase;
        equations.parts.forget();
        for (copy, ys) in equations.copies.iter_mut().zip(&self.ys) {
            copy.enter(phase, phi, ys);
        }
        let end = phase.muscle_end(phase.t_start);
        if !event {
            equations.fv.settle(phase.t_start, end, phase.muscle_end_rate(phase.t_start), phi);
        }
        self.t_phase = phase.t_start;
        self.cvode.reinit(phase.t_start, phi)?;
        if !self.ys.is_empty() {
            self.cvode.reinit_sensitivities(&self.ys)?;
        }
        self.cvode.set_stop_time(phase.t_end)
    }

    fn step(&mut self, t_stop: f64) -> Result<Step, Error> {
        let step = self.cvode.step(t_stop)?;
        self.t_phase = step.t;
        self.stepped = true;
        Ok(step)
    }

    fn state_at(&mut self, t: f64) -> Result<(f64, &[f64]), Error> {
        self.cvode.dky(t, 0, &mut self.dense)?;
        let phi_0 = self.dense.as_slice()[0];
        let phi_b = self.phi_b(t, phi_0);
        Ok((phi_b, self.dense.as_slice()))
    }

    fn current(&mut self) -> (f64, &[f64]) {
        let phi_b = self.phi_b(self.t_phase, self.cvode.y()[0]);
        (phi_b, self.cvode.y())
    }

    fn boundary_rates(&mut self) -> Result<(f64, f64), Error> {
        let (t, phase) = (self.t_phase, self.cvode.equations().phase);
        let phi_b = self.phi_b(t, self.cvode.y()[0]);
        // Under an applied stress d phi_b/dt = (ds*/dt)/s'(phi_b); a prescribed inflow's rate does not
        // need it (the inflow is du/dt itself).
        let dphi_b = match (phase.control, self.cvode.equations().fv.boundary_slope(phi_b)) {
            (Control::Stress, slope) if slope > 0.0 => phase.piece.rate(t) / slope,
            _ => 0.0,
        };
        // The derivative of CVODE's interpolant at the last step; at a phase start (no step yet) the
        // right-hand side itself, which is exact for the initial state.
        if self.stepped {
            self.cvode.dky(t, 1, &mut self.dense)?;
        } else {
            let phi = self.cvode.y().to_vec();
            self.cvode.equations().fv.rhs(phi_b, phase.muscle_end(t), &phi, self.dense.as_mut_slice());
        }
        Ok((dphi_b, self.dense.as_slice()[0]))
    }

    fn root_info(&mut self) -> Result<Vec<i32>, Error> {
        self.cvode.root_info()
    }

    fn grid(&mut self) -> &mut FiniteVolume {
        &mut self.cvode.equations().fv
    }

    fn boundary_failure(&self) -> Option<(f64, BoundaryError)> {
        self.failure.get()
    }

    fn statistics(&mut self) -> Result<Statistics, Error> {
        self.cvode.statistics()
    }

    fn sensitivities(&mut self) -> Result<Vec<Vec<f64>>, Error> {
        if self.ys.is_empty() || !self.stepped {
            return Ok(self.ys.clone());
        }
        Ok(self.cvode.sensitivities()?.into_iter().map(<[f64]>::to_vec).collect())
    }

    fn sensitivities_at(&mut self, t: f64) -> Result<Vec<Vec<f64>>, Error> {
        if self.ys.is_empty() {
            return Ok(Vec::new());
        }
        Ok(self.cvode.sensitivities_at(t)?.into_iter().map(<[f64]>::to_vec).collect())
    }

    fn perturbed(&mut self) -> &mut [Perturbed] {
        &mut self.cvode.equations().copies
    }

    fn sensitivity_statistics(&mut self) -> Result<Option<SensitivityStatistics>, Error> {
        if self.ys.is_empty() {
            return Ok(None);
        }
        self.cvode.sensitivity_statistics().map(Some)
    }

    fn local_errors(&mut self) -> Result<LocalErrors<'_>, Error> {
        let cvode = &mut self.cvode;
        let (errors, weights) = self.errors.get(|| cvode.new_vector())?;
        let step = cvode.weighted_local_errors(errors, weights)?;
        Ok(LocalErrors { step, boundary: 0.0, cells: errors.as_slice() })
    }
}
