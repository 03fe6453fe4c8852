//! Derived quantities at output times: only those the scene asks for are computed.

use super::Table;
use crate::discretisation::{FiniteVolume, MuscleEnd};
use crate::scene::{Output, Quantity};
use crate::sundials::LastStep;

/// Evaluates the requested fields, probes and averages of one model at a state and appends rows.
pub struct Sampler {
    fv: FiniteVolume,
    fields: Vec<Quantity>,
    probe_fields: Vec<Quantity>,
    probes: Vec<f64>,
    /// Output points: Z = 0, the cell centres, Z = 1.
    z: Vec<f64>,
    phi: Vec<f64>,
    u: Vec<f64>,
    q: Vec<f64>,
    dphi: Vec<f64>,
    row: Vec<f64>,
    pub fields_table: Option<Table>,
    pub probes_table: Option<Table>,
    pub averages_table: Option<Table>,
    pub steps_table: Option<Table>,
    pub boundary_table: Option<Table>,
}

/// The columns of the boundary file: what an experiment measures at the muscle end.
pub const BOUNDARY_COLUMNS: [&str; 4] = ["t", "s_total", "extension", "inflow"];

/// The columns of the step log: time, step size and order, the point (Z, phi there) where the
/// weighted local error estimate |e_i w_i| peaks, and the share of the error norm's square carried by
/// that point and its three neighbours on either side.
pub const STEP_COLUMNS: [&str; 6] = ["t", "h", "order", "Z_err", "phi_err", "err_share"];

fn columns(quantities: &[Quantity]) -> Vec<String> {
    ["t", "Z"].into_iter().map(String::from).chain(quantities.iter().map(|q| q.name().to_string())).collect()
}

impl Sampler {
    /// Quantities the law cannot give (fibril parts of a law without fibrils) are dropped.
    pub fn new(fv: FiniteVolume, output: &Output) -> Self {
        let has_fibrils = fv.law().components(0.0).is_some();
        let keep = |qs: &[Quantity]| -> Vec<Quantity> {
            qs.iter().copied().filter(|q| has_fibrils || !q.needs_fibrils()).collect()
        };
        let fields = keep(&output.fields);
        let probe_fields = keep(&output.probe_fields);
        let n = fv.cells();
        let mut z = Vec::with_capacity(n + 2);
        z.push(0.0);
        z.extend((0..n).map(|i| fv.centre(i)));
        z.push(1.0);
        let probes = if probe_fields.is_empty() { Vec::new() } else { output.probes.clone() };
        Self {
            fields_table: (!fields.is_empty()).then(|| Table::new(columns(&fields))),
            probes_table: (!probes.is_empty()).then(|| Table::new(columns(&probe_fields))),
            averages_table: output.averages.then(|| Table::new(vec!["t".into(), "s_avg".into(), "e_avg".into()])),
            steps_table: output.steps.then(|| Table::new(STEP_COLUMNS.iter().map(|c| c.to_string()).collect())),
            boundary_table: output
                .boundary
                .then(|| Table::new(BOUNDARY_COLUMNS.iter().map(|c| c.to_string()).collect())),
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

    fn wants(&self, q: Quantity) -> bool {
        self.fields.contains(&q) || (!self.probes.is_empty() && self.probe_fields.contains(&q))
    }

    /// A quantity that depends on the local porosity only.
    fn local(&self, q: Quantity, phi: f64, s_star: f64) -> f64 {
        let law = self.fv.law();
        match q {
            Quantity::Phi => phi,
            Quantity::Stress => law.stress(phi),
            Quantity::P => law.stress(phi) - s_star,
            Quantity::D => crate::physics::diffusivity(law, self.fv.permeability(), phi),
            _ => {
                let c = law.components(phi).expect("fibril quantities are filtered for laws without fibrils");
                match q {
                    Quantity::SF => c.s_f,
                    Quantity::SM => c.s_m,
                    Quantity::EF => c.e_f,
                    Quantity::EM => c.e_m,
                    _ => c.r_c,
                }
            }
        }
    }

    /// Record the state (boundary value phi_b, cell porosities phi) at time t under the muscle-end
    /// condition `end`.
    pub fn record(&mut self, t: f64, end: MuscleEnd, phi_b: f64, phi: &[f64]) {
        // The total stress, uniform in Z (P(0, t) = 0): the load, or the reaction to a displacement.
        let s_star = self.fv.total_stress(phi_b, end);
        let n = phi.len();
        let h = self.fv.h();
        // Point values: boundary, centres, and at Z = 1 the zero-slope quadratic through the last two
        // centres (the no-flux condition), second-order like the scheme.
        self.phi[0] = phi_b;
        self.phi[1..=n].copy_from_slice(phi);
        self.phi[n + 1] = phi[n - 1] + (phi[n - 1] - phi[n - 2]) / 8.0;
        if self.wants(Quantity::U) {
            // U(Z) = -int_Z^1 phi with the cell averages: exact at faces, half a cell at centres.
            let mut tail = 0.0;
            self.u[n + 1] = 0.0;
            for i in (0..n).rev() {
                self.u[i + 1] = -(tail + 0.5 * h * phi[i]);
                tail += h * phi[i];
            }
            self.u[0] = -tail;
        }
        if self.wants(Quantity::Q) {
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
                self.fill_row(t, self.z[k], k, 0.0, s_star, true);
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
                self.fill_row(t, z, k, w, s_star, false);
                table.push_row(&self.row);
            }
            self.probes_table = Some(table);
        }
        if let Some(table) = &mut self.averages_table {
            // Midpoint sums over cells: e_avg = -U(0) and the fluid volume the scheme conserves.
            let law = self.fv.law();
            let s_avg: f64 = phi.iter().map(|&p| law.stress(p)).sum::<f64>() * h;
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

    /// Row (t, Z, quantities...) at point k + w (w in [0, 1) interpolates towards point k + 1).
    fn fill_row(&mut self, t: f64, z: f64, k: usize, w: f64, s_star: f64, fields: bool) {
        let lerp = |v: &[f64]| if w == 0.0 { v[k] } else { (1.0 - w) * v[k] + w * v[k + 1] };
        let phi = lerp(&self.phi);
        let (u, q) = (lerp(&self.u), lerp(&self.q));
        let quantities = if fields { &self.fields } else { &self.probe_fields };
        let mut row = std::mem::take(&mut self.row);
        row.clear();
        row.push(t);
        row.push(z);
        for &quantity in quantities {
            row.push(match quantity {
                Quantity::U => u,
                Quantity::Q => q,
                other => self.local(other, phi, s_star),
            });
        }
        self.row = row;
    }
}
