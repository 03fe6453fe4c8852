//! Derived quantities at output times: only those the scene asks for are computed.

use crate::discretisation::{FiniteVolume, MuscleEnd};
use crate::physics::StressLaw;
use crate::scene::{Evaluation, Output, Parameters, Point, Quantity, QuantitySpec};
use crate::sundials::LastStep;
use crate::table::Table;
use std::sync::Arc;

/// The law and the parameters at one output position (sampled once).
struct Local {
    law: Arc<dyn StressLaw>,
    parameters: Parameters,
}

/// What every internal step reached, over every cell and the wall value: the stress suite's view
/// between output times.
#[derive(Debug, Clone, Copy, PartialEq, serde::Serialize)]
pub struct StepExtremes {
    /// The least porosity over every cell and step.
    pub phi_min: f64,
    /// The largest porosity over every cell and step.
    pub phi_max: f64,
    /// The largest |integral of phi - time integral of the inflow| at the end of any step.
    pub balance_error: f64,
    /// Internal steps watched.
    pub steps: u64,
}

/// Evaluates the requested fields, probes and averages of one model at a state and appends rows.
pub struct Sampler {
    fv: FiniteVolume,
    fields: Vec<&'static QuantitySpec>,
    probe_fields: Vec<&'static QuantitySpec>,
    probes: Vec<f64>,
    /// Output points: Z = 0, the cell centres, Z = 1.
    z: Vec<f64>,
    /// The law and parameters at each output point and at each probe.
    at_points: Vec<Local>,
    at_probes: Vec<Local>,
    phi: Vec<f64>,
    u: Vec<f64>,
    q: Vec<f64>,
    dphi: Vec<f64>,
    row: Vec<f64>,
    pub(crate) fields_table: Option<Table>,
    pub(crate) probes_table: Option<Table>,
    pub(crate) averages_table: Option<Table>,
    pub(crate) steps_table: Option<Table>,
    pub(crate) boundary_table: Option<Table>,
    pub(crate) step_extremes: Option<StepExtremes>,
}

/// The columns of the boundary file: what an experiment measures at the muscle end.
pub const BOUNDARY_COLUMNS: [&str; 4] = ["t", "s_total", "extension", "inflow"];

/// The columns of the step log: time, step size and order, the point (Z, phi there) where the
/// weighted local error estimate |e_i w_i| peaks, and the share of the error norm's square carried by
/// that point and its three neighbours on either side.
pub const STEP_COLUMNS: [&str; 6] = ["t", "h", "order", "Z_err", "phi_err", "err_share"];

fn columns(quantities: &[&QuantitySpec]) -> Vec<String> {
    ["t", "Z"].into_iter().map(String::from).chain(quantities.iter().map(|q| q.name.to_string())).collect()
}

/// phi at the bone wall Z = 1 from the last two cell centres: the zero-slope quadratic through them
/// (the no-flux condition), limited where the profile is not smooth on the grid.
///
/// With zero slope at the wall, the last centre itself is within O(h^2) of the wall value; the
/// quadratic's correction (phi_{N-1} - phi_{N-2})/8 only sharpens the constant where the profile is
/// smooth. At the foot of a loading front the two centres differ by much more than the last one's
/// value, and the unlimited correction overshoots past zero (phi(1) = -5e-6 at 400 cells with
/// E_m = 1e-4 E_f while every cell is >= 0). So a correction towards zero is held to half the last
/// centre's value: the wall value keeps that value's sign (it stays in the physical range whenever
/// the cells are), and scaling the correction by a factor in [0, 1] keeps the O(h^2) accuracy.
fn wall_value(last: f64, before_last: f64) -> f64 {
    let correction = (last - before_last) / 8.0;
    let limit = 0.5 * last.abs();
    // Signs compared, not multiplied: the product of two tiny values underflows to -0. At last = 0
    // any correction would change the sign: the limit (zero) holds.
    let towards_zero = (correction < 0.0 && last >= 0.0) || (correction > 0.0 && last <= 0.0);
    if towards_zero && correction.abs() > limit {
        last - limit * last.signum()
    } else {
        last + correction
    }
}

impl Sampler {
    /// Quantities the law cannot give (fibril parts of a law without fibrils) are dropped. `local`
    /// gives the law and the parameters at a position Z.
    pub fn new(fv: FiniteVolume, output: &Output, local: impl Fn(f64) -> (Arc<dyn StressLaw>, Parameters)) -> Self {
        let has_fibrils = fv.law().components(0.0).is_some();
        let keep = |qs: &[Quantity]| -> Vec<&'static QuantitySpec> {
            qs.iter().filter(|q| has_fibrils || !q.needs_fibrils()).map(|q| q.spec()).collect()
        };
        let fields = keep(&output.fields);
        let probe_fields = keep(&output.probe_fields);
        let n = fv.cells();
        let mut z = Vec::with_capacity(n + 2);
        z.push(0.0);
        z.extend((0..n).map(|i| fv.centre(i)));
        z.push(1.0);
        let probes = if probe_fields.is_empty() { Vec::new() } else { output.probes.clone() };
        let sample = |zs: &[f64]| -> Vec<Local> {
            zs.iter()
                .map(|&z| {
                    let (law, parameters) = local(z);
                    Local { law, parameters }
                })
                .collect()
        };
        let (at_points, at_probes) = (sample(&z), sample(&probes));
        Self {
            at_points,
            at_probes,
            fields_table: (!fields.is_empty()).then(|| Table::new(columns(&fields))),
            probes_table: (!probes.is_empty()).then(|| Table::new(columns(&probe_fields))),
            averages_table: output.averages.then(|| Table::new(vec!["t".into(), "s_avg".into(), "e_avg".into()])),
            steps_table: output.steps.then(|| Table::new(STEP_COLUMNS.iter().map(|c| c.to_string()).collect())),
            boundary_table: output
                .boundary
                .then(|| Table::new(BOUNDARY_COLUMNS.iter().map(|c| c.to_string()).collect())),
            step_extremes: output.watch_steps.then_some(StepExtremes {
                phi_min: 0.0,
                phi_max: 0.0,
                balance_error: 0.0,
                steps: 0,
            }),
            fv,
            fields,
            probe_fields,
            probes,
            z,
            phi: vec![0.0; n + 2],
            u: vec![0.0; n + 2],
            q: vec![0.0; n + 2],
            dphi: vec![0.0; n],
            row: Vec::new(),
        }
    }

    /// The fields and probes tables recorded so far, taken out (a caller's own evaluation of states).
    pub fn take_fields_and_probes(&mut self) -> (Option<Table>, Option<Table>) {
        (self.fields_table.take(), self.probes_table.take())
    }

    /// Follow progressive breaking's modes (the integrator's, after a switch).
    pub fn set_history(&mut self, history: Option<&crate::discretisation::History>) {
        self.fv.set_history(history);
    }

    /// Whether a requested quantity is evaluated as `of` tells.
    fn wants(&self, of: fn(&Evaluation) -> bool) -> bool {
        let any = |qs: &[&QuantitySpec]| qs.iter().any(|q| of(&q.evaluation));
        any(&self.fields) || (!self.probes.is_empty() && any(&self.probe_fields))
    }

    /// A quantity that depends on the local porosity and parameters only (and, with progressive
    /// breaking, on the history of output point `point`).
    fn local(&self, evaluate: fn(&Point) -> f64, phi: f64, s_star: f64, at: &Local, point: usize) -> f64 {
        let in_mode = self.fv.history().map(|h| h.point_law(point));
        let law = in_mode.as_ref().map_or(at.law.as_ref(), |l| l as &dyn StressLaw);
        evaluate(&Point { phi, law, parameters: &at.parameters, permeability: self.fv.permeability(), s_star })
    }

    /// Record the state (boundary value phi_b, cell porosities phi) at time t under the muscle-end
    /// condition `end`.
    pub fn record(&mut self, t: f64, end: MuscleEnd, phi_b: f64, phi: &[f64]) {
        // The total stress, uniform in Z (P(0, t) = 0): the load, or the reaction to a displacement.
        let s_star = self.fv.total_stress(phi_b, end);
        let n = phi.len();
        let h = self.fv.h();
        // Point values: boundary, centres, and the wall value at Z = 1.
        self.phi[0] = phi_b;
        self.phi[1..=n].copy_from_slice(phi);
        self.phi[n + 1] = wall_value(phi[n - 1], phi[n - 2]);
        if self.wants(|e| matches!(e, Evaluation::Displacement)) {
            // U(Z) = -int_Z^1 phi with the cell averages: exact at faces, half a cell at centres.
            // U(1) = 0: the last entry is never written.
            let mut tail = 0.0;
            for i in (0..n).rev() {
                self.u[i + 1] = -(tail + 0.5 * h * phi[i]);
                tail += h * phi[i];
            }
            self.u[0] = -tail;
        }
        if self.wants(|e| matches!(e, Evaluation::Flux)) {
            self.fv.rhs(phi_b, end, phi, &mut self.dphi);
            let flux = self.fv.fluxes();
            self.q[0] = flux[0];
            for i in 0..n {
                self.q[i + 1] = 0.5 * (flux[i] + flux[i + 1]);
            }
            self.q[n + 1] = 0.0;
        }
        if let Some(table) = self.fields_table.take() {
            let mut table = table;
            for k in 0..n + 2 {
                self.fill_row(t, self.z[k], k, 0.0, s_star, None);
                table.push_row(&self.row);
            }
            self.fields_table = Some(table);
        }
        if let Some(mut table) = self.probes_table.take() {
            for p in 0..self.probes.len() {
                let z = self.probes[p];
                // Linear interpolation between the bracketing output points.
                let k = self.z.partition_point(|&zk| zk <= z).clamp(1, n + 1) - 1;
                let w = (z - self.z[k]) / (self.z[k + 1] - self.z[k]);
                self.fill_row(t, z, k, w, s_star, Some(p));
                table.push_row(&self.row);
            }
            self.probes_table = Some(table);
        }
        if let Some(table) = &mut self.averages_table {
            // Midpoint sums over cells: e_avg = -U(0) and the fluid volume the scheme conserves.
            let cells = &self.at_points[1..=n];
            let s_avg: f64 = match self.fv.history() {
                Some(_) => (0..n).map(|i| self.fv.cell_stress_and_slope(i, phi[i]).0).sum::<f64>() * h,
                None => phi.iter().zip(cells).map(|(&p, at)| at.law.stress(p)).sum::<f64>() * h,
            };
            let e_avg: f64 = phi.iter().sum::<f64>() * h;
            table.push_row(&[t, s_avg, e_avg]);
        }
        if let Some(table) = &mut self.boundary_table {
            // extension = -U(0, t), the integral of phi; inflow = Q(0, t).
            let extension: f64 = phi.iter().sum::<f64>() * h;
            let inflow = self.fv.inflow_and_rate(phi_b, 0.0, end, 0.0, phi[0], 0.0).0;
            table.push_row(&[t, s_star, extension, inflow]);
        }
    }

    /// Fold the state at the end of an internal step into [`StepExtremes`] (if watched), with the
    /// inflow integrated up to it.
    pub fn watch_step(&mut self, phi: &[f64], inflow: f64) {
        let Some(x) = &mut self.step_extremes else { return };
        let n = phi.len();
        let wall = wall_value(phi[n - 1], phi[n - 2]);
        let (lo, hi) = phi.iter().fold((wall, wall), |(lo, hi), &p| (lo.min(p), hi.max(p)));
        let volume = phi.iter().sum::<f64>() * self.fv.h();
        x.phi_min = x.phi_min.min(lo);
        x.phi_max = x.phi_max.max(hi);
        x.balance_error = x.balance_error.max((volume - inflow).abs());
        x.steps += 1;
    }

    /// Whether the scene asked for the step log (the local errors are fetched only then).
    pub fn records_steps(&self) -> bool {
        self.steps_table.is_some()
    }

    /// Log a step ending at t with its size and order, and the unknown where its weighted local error
    /// peaks (`None`: the boundary value phi_b; `Some(i)`: cell i) with that peak's share of the norm.
    pub fn record_step(&mut self, t: f64, step: LastStep, peak: (Option<usize>, f64), phi_b: f64, phi: &[f64]) {
        let (z, phi_peak) = match peak.0 {
            None => (0.0, phi_b),
            Some(i) => (self.fv.centre(i), phi[i]),
        };
        if let Some(table) = &mut self.steps_table {
            table.push_row(&[t, step.h, f64::from(step.order), z, phi_peak, peak.1]);
        }
    }

    /// Row (t, Z, quantities...) at point k + w (w in [0, 1) interpolates towards point k + 1): a
    /// field row at point k, or the row of probe `probe`, with the parameters there.
    fn fill_row(&mut self, t: f64, z: f64, k: usize, w: f64, s_star: f64, probe: Option<usize>) {
        let lerp = |v: &[f64]| if w == 0.0 { v[k] } else { (1.0 - w) * v[k] + w * v[k + 1] };
        let phi = lerp(&self.phi);
        let (u, q) = (lerp(&self.u), lerp(&self.q));
        let (quantities, at) = match probe {
            None => (&self.fields, &self.at_points[k]),
            Some(p) => (&self.probe_fields, &self.at_probes[p]),
        };
        let mut row = std::mem::take(&mut self.row);
        row.clear();
        row.push(t);
        row.push(z);
        for quantity in quantities {
            row.push(match quantity.evaluation {
                Evaluation::Displacement => u,
                Evaluation::Flux => q,
                // With progressive breaking, each point's own value with its own history,
                // interpolated (a point's history goes with its own porosity).
                Evaluation::Local(f) if self.fv.history().is_some() && w != 0.0 => {
                    let (a, b) = (self.phi[k], self.phi[k + 1]);
                    (1.0 - w) * self.local(f, a, s_star, at, k) + w * self.local(f, b, s_star, at, k + 1)
                }
                Evaluation::Local(f) => self.local(f, phi, s_star, at, k),
            });
        }
        self.row = row;
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::physics::{Linear, Permeability};

    /// The step extremes over three steps on five cells (h = 0.2): phi's extremes over the cells and
    /// the wall value (the zero-slope quadratic last + (last - before)/8, unlimited here), the largest
    /// |h sum phi - inflow|, and the count; from zeros, the state at rest.
    #[test]
    fn step_extremes_take_every_cell_the_wall_and_the_worst_balance() {
        let law: Arc<dyn StressLaw> = Arc::new(Linear::new(1.0));
        let fv = FiniteVolume::new(law.clone(), Permeability::Constant, 5);
        let output = Output { watch_steps: true, ..Output::default() };
        let parameters = Parameters { stiffness: 1.0, permeability_factor: 1.0, c_f: 0.0, theta_0: 0.0 };
        let mut sampler = Sampler::new(fv, &output, |_| (law.clone(), parameters));
        let rest = StepExtremes { phi_min: 0.0, phi_max: 0.0, balance_error: 0.0, steps: 0 };
        assert_eq!(sampler.step_extremes, Some(rest));
        // Start from an empty range, so that the first step sets both ends.
        sampler.step_extremes = Some(StepExtremes { phi_min: 1.0, phi_max: -1.0, ..rest });
        let close = |x: StepExtremes, expected: (f64, f64, f64, u64)| {
            let got = (x.phi_min, x.phi_max, x.balance_error, x.steps);
            assert!(
                (got.0 - expected.0).abs() < 1e-15
                    && (got.1 - expected.1).abs() < 1e-15
                    && (got.2 - expected.2).abs() < 1e-15
                    && got.3 == expected.3,
                "{got:?} vs {expected:?}"
            );
        };
        // The wall, 0.1 - 0.1/8, is the least; volume 0.2 x 1.5 against 0.2 entered.
        sampler.watch_step(&[0.5, 0.4, 0.3, 0.2, 0.1], 0.2);
        close(sampler.step_extremes.unwrap(), (0.0875, 0.5, 0.1, 1));
        // The wall, 0.6 + 0.1/8, is the most; volume 0.3 against 0.6.
        sampler.watch_step(&[-0.2, 0.1, 0.5, 0.5, 0.6], 0.6);
        close(sampler.step_extremes.unwrap(), (-0.2, 0.6125, 0.3, 2));
        // Back at rest: only the count changes.
        sampler.watch_step(&[0.0; 5], 0.0);
        close(sampler.step_extremes.unwrap(), (-0.2, 0.6125, 0.3, 3));
    }

    /// A smooth profile with zero slope at the wall, cos(pi (1 - Z)) + 2: the quadratic is exact for
    /// the even part up to Z^2, so the wall error falls like h^4 (as long as nothing is limited).
    #[test]
    fn the_wall_value_is_the_zero_slope_quadratic_where_the_profile_is_smooth() {
        let f = |z: f64| (std::f64::consts::PI * (1.0 - z)).cos() + 2.0;
        let error = |n: usize| {
            let h = 1.0 / n as f64;
            (wall_value(f(1.0 - 0.5 * h), f(1.0 - 1.5 * h)) - f(1.0)).abs()
        };
        let (coarse, fine) = (error(50), error(100));
        assert!(coarse < 1e-6 && (coarse / fine).log2() > 3.8, "{coarse} {fine}");
        // A smooth profile whose minimum, zero, sits at the wall is limited (the correction equals the
        // last value), and the limited value is still second-order accurate.
        let g = |z: f64| 1e-3 * (1.0 - (std::f64::consts::PI * (1.0 - z)).cos());
        let limited = |n: usize| {
            let h = 1.0 / n as f64;
            wall_value(g(1.0 - 0.5 * h), g(1.0 - 1.5 * h)) - g(1.0)
        };
        let (coarse, fine) = (limited(50), limited(100));
        assert!(coarse > 0.0 && ((coarse / fine).log2() - 2.0).abs() < 0.01, "{coarse} {fine}");
    }

    /// The foot of a front: the last centre holds 4.6e-6, the one before 8.4e-5 (400 cells,
    /// E_m = 1e-4 E_f). The unlimited quadratic gives -5.3e-6; the wall value must stay in [0, last].
    #[test]
    fn the_wall_value_never_crosses_zero_at_a_fronts_foot() {
        let (last, before) = (4.6e-6, 8.4e-5);
        assert!(last + (last - before) / 8.0 < 0.0, "the unlimited value overshoots");
        let w = wall_value(last, before);
        assert!((0.0..=last).contains(&w), "{w}");
        // Compression mirrors it, and a profile rising towards the wall is never limited.
        assert_eq!(wall_value(-last, -before), -w);
        assert_eq!(wall_value(before, last), before + (before - last) / 8.0);
        // Nor is one that moves away from zero however steep it is: rising from below zero, falling
        // from above it.
        assert_eq!(wall_value(1e-3, -0.1), 1e-3 + 0.101 / 8.0);
        assert_eq!(wall_value(-1e-3, 0.1), -1e-3 - 0.101 / 8.0);
        // A last centre at exactly zero (the front not yet there) gives zero, whatever is behind it.
        assert_eq!((wall_value(0.0, 1e-300), wall_value(0.0, -1e-3)), (0.0, 0.0));
        // Values whose product underflows (the cells ahead of the front decay into subnormals).
        assert_eq!(wall_value(2.4e-304, 1e-301), 1.2e-304);
    }
}
