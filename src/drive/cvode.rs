//! The ODE form on CVODE: unknowns phi_0..phi_{N-1}, the muscle boundary value phi_b(t) eliminated
//! by inverting the stress law for s*(t).

use super::{admissible, ErrorScratch, Integrator, LocalErrors};
use crate::discretisation::FiniteVolume;
use crate::physics::{invert_stress, StressLaw};
use crate::scene::{LoadPiece, Phase};
use crate::sundials::{
    CallbackError, Cvode, Error, Kernels, LinearSolverKind, MatrixSink, NVector, Statistics, Step, Tolerances,
};
use std::cell::Cell;
use std::rc::Rc;
use std::sync::Arc;

/// phi_b(t) = s'^{-1}(s*(t)), remembering the last time asked (the right-hand side and the Jacobian
/// ask for the same t) and, for a constant load, the only value there is.
#[derive(Clone)]
struct Boundary {
    law: Arc<dyn StressLaw>,
    piece: Rc<Cell<LoadPiece>>,
    last: Rc<Cell<Option<(f64, LoadPiece, f64)>>>,
}

impl Boundary {
    fn at(&self, t: f64) -> Result<(f64, f64), CallbackError> {
        let piece = self.piece.get();
        let s_star = piece.s_star(t);
        if let Some((t_last, piece_last, phi_b)) = self.last.get() {
            if piece_last == piece && (t_last == t || matches!(piece, LoadPiece::Constant(_))) {
                return Ok((phi_b, s_star));
            }
        }
        // Loads are checked against the law's range before the run; failing here is a bug-level event.
        let phi_b = invert_stress(self.law.as_ref(), s_star).map_err(|_| CallbackError::Unrecoverable)?;
        self.last.set(Some((t, piece, phi_b)));
        Ok((phi_b, s_star))
    }
}

pub struct CvodeIntegrator {
    cvode: Cvode,
    boundary: Boundary,
    dense: NVector,
    t_phase: f64,
    /// Whether a step was taken since the phase started (CVodeGetDky needs one).
    stepped: bool,
    /// Evaluates the right-hand side at phase starts.
    fv: FiniteVolume,
    errors: ErrorScratch,
}

impl CvodeIntegrator {
    pub fn new(
        make_fv: impl Fn() -> FiniteVolume,
        kind: LinearSolverKind,
        tolerances: &Tolerances,
        nonnegative: bool,
        kernels: Kernels,
    ) -> Result<Self, Error> {
        let (mut rhs_fv, mut jac_fv) = (make_fv(), make_fv());
        let law: Arc<dyn StressLaw> = rhs_fv.law_arc();
        let boundary =
            Boundary { law, piece: Rc::new(Cell::new(LoadPiece::Constant(0.0))), last: Rc::new(Cell::new(None)) };
        let rhs_boundary = boundary.clone();
        let rhs = Box::new(move |t: f64, phi: &[f64], dphi: &mut [f64]| {
            admissible(phi)?;
            let (phi_b, s_star) = rhs_boundary.at(t)?;
            rhs_fv.rhs(phi_b, s_star, phi, dphi);
            Ok(())
        });
        let jac_boundary = boundary.clone();
        let jacobian = Box::new(move |t: f64, phi: &[f64], jac: &mut dyn MatrixSink| {
            admissible(phi)?;
            let (phi_b, s_star) = jac_boundary.at(t)?;
            jac_fv.rhs_jacobian(phi_b, s_star, phi, jac);
            Ok(())
        });
        let mut cvode = Cvode::new(make_fv().cells(), rhs, jacobian, kind, tolerances, kernels)?;
        if nonnegative {
            cvode.set_nonnegative()?;
        }
        let dense = cvode.new_vector()?;
        Ok(Self {
            cvode,
            boundary,
            dense,
            t_phase: 0.0,
            stepped: false,
            fv: make_fv(),
            errors: ErrorScratch::default(),
        })
    }

    fn phi_b(&self, t: f64) -> f64 {
        self.boundary.at(t).map_or(f64::NAN, |(phi_b, _)| phi_b)
    }
}

impl Integrator for CvodeIntegrator {
    fn set_max_step(&mut self, h_max: Option<f64>) -> Result<(), Error> {
        self.cvode.set_max_step(h_max)
    }

    fn start(&mut self, phase: &Phase, phi: &[f64]) -> Result<(), Error> {
        self.stepped = false;
        self.boundary.piece.set(phase.piece);
        self.t_phase = phase.t_start;
        self.cvode.reinit(phase.t_start, phi)?;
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
        Ok((self.phi_b(t), self.dense.as_slice()))
    }

    fn current(&self) -> (f64, &[f64]) {
        (self.phi_b(self.t_phase), self.cvode.y())
    }

    fn boundary_rates(&mut self) -> Result<(f64, f64), Error> {
        let (t, piece) = (self.t_phase, self.boundary.piece.get());
        // The load was checked against the law before the run, so the inversion succeeds (NaN if not).
        let phi_b = self.phi_b(t);
        let dphi_b = match self.boundary.law.dstress(phi_b) {
            slope if slope > 0.0 => piece.ds_star(t) / slope,
            _ => 0.0,
        };
        // The derivative of CVODE's interpolant at the last step; at a phase start (no step yet) the
        // right-hand side itself, which is exact for the initial state.
        if self.stepped {
            self.cvode.dky(t, 1, &mut self.dense)?;
        } else {
            self.fv.rhs(phi_b, piece.s_star(t), self.cvode.y(), self.dense.as_mut_slice());
        }
        Ok((dphi_b, self.dense.as_slice()[0]))
    }

    fn statistics(&mut self) -> Result<Statistics, Error> {
        self.cvode.statistics()
    }

    fn local_errors(&mut self) -> Result<LocalErrors<'_>, Error> {
        let cvode = &mut self.cvode;
        let (errors, weights) = self.errors.get(|| cvode.new_vector())?;
        let step = cvode.weighted_local_errors(errors, weights)?;
        Ok(LocalErrors { step, boundary: 0.0, cells: errors.as_slice() })
    }
}
