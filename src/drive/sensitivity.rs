//! Forward sensitivities of a run (`[output] sensitivities`): for each parameter, two copies of the
//! grid built from the scene at p + h and p - h, through which the sensitivity equations and the
//! recorded outputs are central differences along the sensitivity's direction:
//!
//! fS = [f(t, y + h yS; p + h) - f(t, y - h yS; p - h)] / (2h),
//!
//! (the DAE residual likewise along (yS, y'S)), and an output g's derivative is
//! [g(y + h yS; p + h) - g(y - h yS; p - h)] / (2h) through the copies' samplers. The copies carry
//! everything the parameter changes: laws, profiles, the load and the muscle end's inversion.

use super::{admissible, finite_volume, Sampler};
use crate::discretisation::{BoundaryError, FiniteVolume};
use crate::scene::{Model, Output, Phase, Scene, SceneError};
use crate::sundials::{CallbackError, CallbackResult, SensitivityOptions};
use crate::table::Table;

/// One parameter's copies of the grid and their load phases.
pub(crate) struct Perturbed {
    h: f64,
    /// At p + h and p - h.
    grids: [FiniteVolume; 2],
    phases: [Vec<Phase>; 2],
    /// The phase each copy is in (set at each phase start).
    current: [Phase; 2],
    /// The perturbed state, its derivative, and the copies' evaluations.
    y: Vec<f64>,
    yp: Vec<f64>,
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
            yp: vec![0.0; n],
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

    /// The central difference of the ODE's right-hand side (the boundary value eliminated as in
    /// the plain run) along `ys`.
    pub(crate) fn rhs(&mut self, t: f64, phi: &[f64], ys: &[f64], out: &mut [f64]) -> CallbackResult {
        let n = phi.len();
        for k in 0..2 {
            let y = &mut self.y[..n];
            for ((v, p), s) in y.iter_mut().zip(phi).zip(ys) {
                *v = p + sign(k) * self.h * s;
            }
            admissible(y)?;
            let end = self.current[k].muscle_end(t);
            let fv = &mut self.grids[k];
            let phi_b = super::cvode::boundary_for_rhs(fv, end)?;
            fv.rhs(phi_b, end, y, &mut self.out[k][..n]);
        }
        self.difference(out);
        Ok(())
    }

    /// The central difference of the DAE residual along (`ys`, `yps`).
    pub(crate) fn residual(
        &mut self,
        t: f64,
        y: &[f64],
        yp: &[f64],
        ys: &[f64],
        yps: &[f64],
        out: &mut [f64],
    ) -> CallbackResult {
        for k in 0..2 {
            let step = sign(k) * self.h;
            for (v, (a, s)) in self.y.iter_mut().zip(y.iter().zip(ys)) {
                *v = a + step * s;
            }
            for (v, (a, s)) in self.yp.iter_mut().zip(yp.iter().zip(yps)) {
                *v = a + step * s;
            }
            admissible(&self.y)?;
            let fv = &mut self.grids[k];
            fv.residual(self.current[k].muscle_end(t), &self.y, &self.yp, &mut self.out[k]);
            if fv.take_boundary_failure().is_some() {
                return Err(CallbackError::Recoverable);
            }
        }
        self.difference(out);
        Ok(())
    }

    /// Consistent sensitivities of the DAE form at t from the cells' (`ys[1..]`): the boundary
    /// value's (`ys[0]`, the difference of the copies' muscle-end values) and the cells' rates
    /// (`yps[1..]`, the ODE form's sensitivity right-hand side). `None` if a copy has no boundary
    /// value there.
    pub(crate) fn consistent(&mut self, t: f64, phi: &[f64], ys: &mut [f64], yps: &mut [f64]) -> Option<()> {
        let mut b = [0.0; 2];
        for (k, value) in b.iter_mut().enumerate() {
            let end = self.current[k].muscle_end(t);
            *value = self.grids[k].boundary_value(end, phi[0] + sign(k) * self.h * ys[1]).ok()?.0;
        }
        ys[0] = (b[0] - b[1]) / (2.0 * self.h);
        yps[0] = 0.0;
        self.rhs(t, phi, &ys[1..], &mut yps[1..]).ok()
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
