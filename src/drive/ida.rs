//! The DAE form on IDA: unknowns (phi_b, phi_0..phi_{N-1}), the muscle boundary algebraic.

use super::{admissible, ErrorScratch, Integrator, LocalErrors};
use crate::discretisation::FiniteVolume;
use crate::physics::invert_stress;
use crate::scene::{LoadPiece, Phase};
use crate::sundials::{Error, Ida, Kernels, LinearSolverKind, NVector, Statistics, Step, Tolerances};
use std::cell::Cell;
use std::rc::Rc;

pub struct IdaIntegrator {
    ida: Ida,
    /// The load of the current phase, shared with the residual and Jacobian closures.
    piece: Rc<Cell<LoadPiece>>,
    /// Computes consistent y' at phase starts.
    fv: FiniteVolume,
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
        let piece = Rc::new(Cell::new(LoadPiece::Constant(0.0)));
        let (mut res_fv, res_piece) = (make_fv(), piece.clone());
        let residual = Box::new(move |t: f64, y: &[f64], yp: &[f64], r: &mut [f64]| {
            admissible(y)?;
            res_fv.residual(res_piece.get().s_star(t), y, yp, r);
            Ok(())
        });
        let (mut jac_fv, jac_piece) = (make_fv(), piece.clone());
        let jacobian =
            Box::new(move |t: f64, cj: f64, y: &[f64], _yp: &[f64], jac: &mut dyn crate::sundials::MatrixSink| {
                admissible(y)?;
                jac_fv.residual_jacobian(jac_piece.get().s_star(t), cj, y, jac);
                Ok(())
            });
        let mut differential = vec![true; n];
        differential[0] = false;
        let ida = Ida::new(&differential, residual, jacobian, linear, tolerances, kernels)?;
        let zeros = vec![0.0; n];
        let mut ida = ida;
        if nonnegative {
            ida.set_nonnegative()?;
        }
        let dense = ida.new_vector()?;
        Ok(Self { ida, piece, fv, dense, y: zeros.clone(), yp: zeros, errors: ErrorScratch::default() })
    }
}

impl Integrator for IdaIntegrator {
    fn set_max_step(&mut self, h_max: Option<f64>) -> Result<(), Error> {
        self.ida.set_max_step(h_max)
    }

    fn start(&mut self, phase: &Phase, phi: &[f64]) -> Result<(), Error> {
        self.piece.set(phase.piece);
        let s_star = phase.piece.s_star(phase.t_start);
        // The inverted law is the exact algebraic value; IDACalcIC then only has to confirm it and
        // the y' that goes with it.
        let phi_b = invert_stress(self.fv.law(), s_star).unwrap_or(self.y[0]);
        self.y[0] = phi_b;
        self.y[1..].copy_from_slice(phi);
        self.fv.rhs(phi_b, s_star, phi, &mut self.yp[1..]);
        self.yp[0] = 0.0;
        self.ida.reinit(phase.t_start, &self.y, &self.yp)?;
        self.ida.set_stop_time(phase.t_end)?;
        self.ida.calc_ic(phase.t_end)
    }

    fn step(&mut self, t_stop: f64) -> Result<Step, Error> {
        self.ida.step(t_stop)
    }

    fn state_at(&mut self, t: f64) -> Result<(f64, &[f64]), Error> {
        self.ida.dky(t, 0, &mut self.dense)?;
        let y = self.dense.as_slice();
        Ok((y[0], &y[1..]))
    }

    fn current(&self) -> (f64, &[f64]) {
        let y = self.ida.y();
        (y[0], &y[1..])
    }

    fn boundary_rates(&mut self) -> Result<(f64, f64), Error> {
        let yp = self.ida.yp();
        Ok((yp[0], yp[1]))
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
