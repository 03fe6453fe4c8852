//! Forward sensitivities of a run (`[output] sensitivities`). The sensitivity equations are linear
//! in the sensitivities: fS_i = (df/dy) yS_i + df/dp_i, with df/dy the scheme's analytic Jacobian at
//! the state and df/dp_i the central difference in the parameter alone, through two copies of the
//! grid built from the scene at p + h and p - h:
//!
//! df/dp = [f(t, y; p + h) - f(t, y; p - h)] / (2h)
//!
//! (the DAE residual likewise, with dF/dy' the identity on the cells). Both are computed once per
//! state for all parameters ([`StateParts`]). An output g's derivative is
//! [g(y + h yS; p + h) - g(y - h yS; p - h)] / (2h) through the copies' samplers. The copies carry
//! everything the parameter changes: laws, profiles, the load and the muscle end's inversion.

use super::cvode::boundary_for_rhs;
use super::{admissible, finite_volume, Sampler};
use crate::discretisation::{BoundaryError, FiniteVolume, MuscleEnd};
use crate::scene::{Model, Output, Phase, Scene, SceneError};
use crate::sundials::{CallbackError, CallbackResult, MatrixSink, SensitivityOptions};
use crate::table::Table;

/// One parameter's copies of the grid and their load phases.
pub(crate) struct Perturbed {
    h: f64,
    /// At p + h and p - h.
    grids: [FiniteVolume; 2],
    phases: [Vec<Phase>; 2],
    /// The phase each copy is in (set at each phase start).
    current: [Phase; 2],
    /// A perturbed state (for the outputs) and the copies' evaluations.
    y: Vec<f64>,
    out: [Vec<f64>; 2],
}

/// The copies' samplers of one parameter, at p + h and p - h.
pub(crate) type CopySamplers = [Sampler; 2];

/// The copies of every parameter of the scene for one model, with their samplers (probes and the
/// boundary only) and the integrators' options.
pub(crate) fn copies(
    scene: &Scene,
    model: Model,
) -> Result<(Vec<Perturbed>, Vec<CopySamplers>, SensitivityOptions), SceneError> {
    let output =
        Output { fields: Vec::new(), averages: false, steps: false, watch_steps: false, ..scene.output.clone() };
    let (mut copies, mut samplers) = (Vec::new(), Vec::new());
    for (k, parameter) in scene.output.sensitivities.iter().enumerate() {
        let [plus, minus] = scene.perturbed(k)?;
        let grid = |s: &Scene| finite_volume(s, model);
        let sampler = |s: &Scene| {
            let local = |z| (s.law_at(model, z), s.parameters_at(z));
            Sampler::new(finite_volume(s, model), &output, local)
        };
        let phases = |s: &Scene| s.load.as_ref().map(|l| l.phases().to_vec()).unwrap_or_default();
        let n = scene.cells + 1;
        let first = |s: &Scene| phases(s)[0];
        copies.push(Perturbed {
            h: parameter.step(),
            grids: [grid(&plus), grid(&minus)],
            current: [first(&plus), first(&minus)],
            phases: [phases(&plus), phases(&minus)],
            y: vec![0.0; n],
            out: [vec![0.0; n], vec![0.0; n]],
        });
        samplers.push([sampler(&plus), sampler(&minus)]);
    }
    let options = SensitivityOptions {
        scales: scene.output.sensitivities.iter().map(|s| s.scale()).collect(),
        error_control: scene.solver.sensitivity_error_control,
    };
    Ok((copies, samplers, options))
}

/// The sign of copy k: + for p + h, - for p - h.
fn sign(k: usize) -> f64 {
    if k == 0 {
        1.0
    } else {
        -1.0
    }
}

impl Perturbed {
    /// Enter the phase that starts at `phase.t_start`, from the cell porosities `phi` with their
    /// sensitivity `ys` (a ramp from the current extension starts from each copy's own).
    pub(crate) fn enter(&mut self, phase: &Phase, phi: &[f64], ys: &[f64]) {
        for k in 0..2 {
            let at = self.phases[k].iter().find(|p| p.t_start == phase.t_start).copied().unwrap_or(*phase);
            let h = self.grids[k].h();
            let extension: f64 = phi.iter().zip(ys).map(|(p, s)| p + sign(k) * self.h * s).sum::<f64>() * h;
            self.current[k] = at.from_extension(extension);
        }
    }

    /// df/dp of the ODE's right-hand side (the boundary value eliminated as in the plain run) at
    /// the state `phi`.
    fn rhs(&mut self, t: f64, phi: &[f64], out: &mut [f64]) -> CallbackResult {
        let n = phi.len();
        for k in 0..2 {
            let end = self.current[k].muscle_end(t);
            let fv = &mut self.grids[k];
            let phi_b = boundary_for_rhs(fv, end)?;
            fv.rhs(phi_b, end, phi, &mut self.out[k][..n]);
        }
        self.difference(out);
        Ok(())
    }

    /// dF/dp of the DAE residual at (`y`, `yp`).
    fn residual(&mut self, t: f64, y: &[f64], yp: &[f64], out: &mut [f64]) -> CallbackResult {
        for k in 0..2 {
            let fv = &mut self.grids[k];
            fv.residual(self.current[k].muscle_end(t), y, yp, &mut self.out[k]);
            if fv.take_boundary_failure().is_some() {
                return Err(CallbackError::Recoverable);
            }
        }
        self.difference(out);
        Ok(())
    }

    /// The boundary value's sensitivity at t from the first cell's `phi_0` and its sensitivity
    /// `ys_0`: the difference of the copies' muscle-end values. `None` if a copy has none there.
    pub(crate) fn boundary_sensitivity(&mut self, t: f64, phi_0: f64, ys_0: f64) -> Option<f64> {
        let mut b = [0.0; 2];
        for (k, value) in b.iter_mut().enumerate() {
            let end = self.current[k].muscle_end(t);
            *value = self.grids[k].boundary_value(end, phi_0 + sign(k) * self.h * ys_0).ok()?.0;
        }
        Some((b[0] - b[1]) / (2.0 * self.h))
    }

    fn difference(&self, out: &mut [f64]) {
        let [plus, minus] = &self.out;
        for ((o, a), b) in out.iter_mut().zip(plus).zip(minus) {
            *o = (a - b) / (2.0 * self.h);
        }
    }

    /// Record the copies' outputs at t from the cell porosities `phi` and their sensitivity `ys`;
    /// each copy's boundary value from its own muscle-end condition (the reason if a copy has none).
    pub(crate) fn record(
        &mut self,
        samplers: &mut CopySamplers,
        t: f64,
        phi: &[f64],
        ys: &[f64],
    ) -> Result<(), BoundaryError> {
        let n = phi.len();
        for (k, sampler) in samplers.iter_mut().enumerate() {
            let y = &mut self.y[..n];
            for ((v, p), s) in y.iter_mut().zip(phi).zip(ys) {
                *v = p + sign(k) * self.h * s;
            }
            let end = self.current[k].muscle_end(t);
            let (phi_b, _) = self.grids[k].boundary_value(end, y[0])?;
            sampler.record(t, end, phi_b, y);
        }
        Ok(())
    }
}

/// A tridiagonal matrix as the scheme's Jacobians write it: row i holds columns i - 1, i, i + 1.
#[derive(Default)]
struct Tridiagonal {
    lower: Vec<f64>,
    diagonal: Vec<f64>,
    upper: Vec<f64>,
}

impl MatrixSink for Tridiagonal {
    #[inline]
    fn set(&mut self, row: usize, col: usize, value: f64) {
        match (col + 1).checked_sub(row) {
            Some(0) => self.lower[row] = value,
            Some(1) => self.diagonal[row] = value,
            Some(2) => self.upper[row] = value,
            _ => unreachable!("the scheme's Jacobians are tridiagonal, not ({row}, {col})"),
        }
    }
}

impl Tridiagonal {
    /// Ready for an n x n Jacobian. Both Jacobians write every entry the product reads but (0, 1),
    /// which the DAE's writes only under a prescribed inflow: that one is zeroed, not the rest.
    fn clear(&mut self, n: usize) {
        for band in [&mut self.lower, &mut self.diagonal, &mut self.upper] {
            band.resize(n, 0.0);
        }
        self.upper[0] = 0.0;
    }

    /// out = A v.
    fn product(&self, v: &[f64], out: &mut [f64]) {
        let n = v.len();
        for (i, o) in out.iter_mut().enumerate() {
            let mut sum = self.diagonal[i] * v[i];
            if i > 0 {
                sum += self.lower[i] * v[i - 1];
            }
            if i + 1 < n {
                sum += self.upper[i] * v[i + 1];
            }
            *o = sum;
        }
    }
}

/// What the sensitivity equations need at one state, for every parameter: the state's Jacobian
/// df/dy (the scheme's analytic one) and each parameter's df/dp through its copies. The staggered
/// corrector evaluates every parameter's right-hand side at the same (t, y) in each of its
/// iterations, so both are computed once per state.
#[derive(Default)]
pub(crate) struct StateParts {
    /// The t they hold at `y`; `None` before the first and after a phase change.
    at: Option<f64>,
    y: Vec<f64>,
    jacobian: Tridiagonal,
    dp: Vec<Vec<f64>>,
}

impl StateParts {
    /// Drop what is held (the load phase changed: the same (t, y) has other parts).
    pub(crate) fn forget(&mut self) {
        self.at = None;
    }

    fn holds(&self, t: f64, y: &[f64]) -> bool {
        self.at == Some(t) && self.y == y
    }

    fn begin(&mut self, n: usize, parameters: usize) {
        self.at = None;
        self.jacobian.clear(n);
        self.dp.resize(parameters, Vec::new());
        for dp in &mut self.dp {
            dp.resize(n, 0.0);
        }
    }

    /// The ODE form's parts at (t, `phi`) on the grid `fv` with the muscle end `end`.
    pub(crate) fn ode(
        &mut self,
        fv: &mut FiniteVolume,
        end: MuscleEnd,
        copies: &mut [Perturbed],
        t: f64,
        phi: &[f64],
    ) -> CallbackResult {
        if self.holds(t, phi) {
            return Ok(());
        }
        self.begin(phi.len(), copies.len());
        admissible(phi)?;
        let phi_b = boundary_for_rhs(fv, end)?;
        fv.rhs_jacobian(phi_b, end, phi, &mut self.jacobian);
        for (copy, dp) in copies.iter_mut().zip(&mut self.dp) {
            copy.rhs(t, phi, dp)?;
        }
        self.at = Some(t);
        self.y.clear();
        self.y.extend_from_slice(phi);
        Ok(())
    }

    /// The DAE form's parts at (t, `y`, `yp`): dF/dy (dF/dp does not depend on y').
    pub(crate) fn dae(
        &mut self,
        fv: &mut FiniteVolume,
        end: MuscleEnd,
        copies: &mut [Perturbed],
        t: f64,
        y: &[f64],
        yp: &[f64],
    ) -> CallbackResult {
        if self.holds(t, y) {
            return Ok(());
        }
        self.begin(y.len(), copies.len());
        admissible(y)?;
        fv.residual_jacobian(end, 0.0, y, &mut self.jacobian);
        if fv.take_boundary_failure().is_some() {
            return Err(CallbackError::Recoverable);
        }
        for (copy, dp) in copies.iter_mut().zip(&mut self.dp) {
            copy.residual(t, y, yp, dp)?;
        }
        self.at = Some(t);
        self.y.clear();
        self.y.extend_from_slice(y);
        Ok(())
    }

    /// The ODE's sensitivity right-hand side of parameter i, (df/dy) yS + df/dp_i (after [`Self::ode`]).
    pub(crate) fn ode_sensitivity(&self, i: usize, ys: &[f64], out: &mut [f64]) {
        self.jacobian.product(ys, out);
        for (o, d) in out.iter_mut().zip(&self.dp[i]) {
            *o += d;
        }
    }

    /// The DAE's sensitivity residual of parameter i, (dF/dy) yS + y'S on the cells + dF/dp_i (after
    /// [`Self::dae`]; the algebraic row has no y').
    pub(crate) fn dae_sensitivity(&self, i: usize, ys: &[f64], yps: &[f64], out: &mut [f64]) {
        self.jacobian.product(ys, out);
        for (o, d) in out.iter_mut().zip(&self.dp[i]) {
            *o += d;
        }
        for (o, d) in out[1..].iter_mut().zip(&yps[1..]) {
            *o += d;
        }
    }
}

/// The derivative tables of the copies' samplers: (probes, boundary), a block of rows per parameter
/// in the order listed, each block row for row the plain run's table, with the parameter's path in
/// column `parameter` and d<column> = (copy at p + h - copy at p - h) / (2h) for each value column.
pub(crate) fn tables(scene: &Scene, samplers: Vec<CopySamplers>) -> (Option<Table>, Option<Table>) {
    let mut probes = None;
    let mut boundary = None;
    for (parameter, [mut plus, mut minus]) in scene.output.sensitivities.iter().zip(samplers) {
        let h = parameter.step();
        for (into, a, b) in [
            (&mut probes, plus.probes_table.take(), minus.probes_table.take()),
            (&mut boundary, plus.boundary_table.take(), minus.boundary_table.take()),
        ] {
            let (Some(a), Some(b)) = (a, b) else { continue };
            let keys = a.columns().iter().take_while(|c| *c == "t" || *c == "Z").count();
            let table = into.get_or_insert_with(|| {
                let mut columns: Vec<String> = a.columns()[..keys].to_vec();
                columns.push("parameter".into());
                columns.extend(a.columns()[keys..].iter().map(|c| format!("d{c}")));
                Table::labelled(columns, keys)
            });
            for (ra, rb) in a.rows().zip(b.rows()) {
                let mut row: Vec<f64> = ra[..keys].to_vec();
                row.extend(ra[keys..].iter().zip(&rb[keys..]).map(|(x, y)| (x - y) / (2.0 * h)));
                table.push_labelled_row(&parameter.path, &row);
            }
        }
    }
    (probes, boundary)
}
