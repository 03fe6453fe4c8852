//! Convergence studies over meshes and tolerances, and reference runs that state their own accuracy.

use super::compare::{self, CompareOptions};
use super::consolidation::consolidation_phi;
use crate::drive::{run, ModelRun, Results, Status};
use crate::output::Table;
use crate::physics::Permeability;
use crate::scene::{Model, Scene};

/// A result table in the comparison module's form.
fn as_compare_table(table: &Table, source: &str) -> compare::Table {
    let columns = table.columns.iter().map(|c| (c.clone(), table.column(c).unwrap_or_default())).collect();
    compare::Table::from_columns(source, columns).expect("result tables have unique, finite key columns")
}

/// The tables of one model's run, with their file kind.
fn tables(m: &ModelRun) -> Vec<(&'static str, &Table)> {
    [("fields", &m.fields), ("probes", &m.probes), ("averages", &m.averages)]
        .into_iter()
        .filter_map(|(kind, t)| t.as_ref().map(|t| (kind, t)))
        .collect()
}

/// The exact solution, only when the scene is exactly linear diffusion: the linear law, constant
/// mobility, a homogeneous tendon and a constant load. (Constant permeability is not enough: its
/// mobility 1/J makes the diffusivity E_T/J, and the series would then measure the model difference,
/// not the error.)
fn exact_phi(scene: &Scene, model: Model) -> Option<impl Fn(f64, f64) -> f64> {
    let s_star = scene.load.as_ref()?.constant_stress()?;
    let d = model.law(&scene.material).linear_modulus()?;
    if scene.material.permeability != Permeability::ConstantMobility || !scene.heterogeneity.is_uniform() {
        return None;
    }
    let phi_star = s_star / d;
    Some(move |z: f64, t: f64| consolidation_phi(z, t, d, phi_star))
}

/// One line of a convergence table.
#[derive(Debug, Clone, serde::Serialize)]
pub struct ErrorRow {
    pub cells: usize,
    pub rtol: f64,
    pub model: &'static str,
    pub file: &'static str,
    pub column: String,
    /// "exact" (the consolidation series) or "finest" (the finest mesh at this tolerance).
    pub against: &'static str,
    pub max_abs: f64,
    pub rms: f64,
    /// log2 of the error ratio to the next coarser mesh over log2 of the cell ratio.
    pub order: Option<f64>,
}

/// (file, column, max abs, RMS) of each output column.
type ColumnErrors = Vec<(&'static str, String, f64, f64)>;

/// Errors of `run` against `reference` (interpolated where grids differ).
fn errors_against(run: &ModelRun, reference: &ModelRun) -> ColumnErrors {
    let mut out = Vec::new();
    for ((kind, ours), (_, theirs)) in tables(run).into_iter().zip(tables(reference)) {
        let (r, o) = (as_compare_table(theirs, "reference"), as_compare_table(ours, "run"));
        if let Ok(c) = compare::compare_tables(&r, &o, &CompareOptions::default()) {
            out.extend(c.columns.into_iter().map(|e| (kind, e.column, e.max_abs, e.l2)));
        }
    }
    out
}

/// Errors of phi against the exact solution at every written point.
fn errors_exact(run: &ModelRun, exact: &impl Fn(f64, f64) -> f64) -> ColumnErrors {
    let mut out = Vec::new();
    for (kind, table) in tables(run) {
        let (Some(t), Some(z), Some(phi)) = (table.column("t"), table.column("Z"), table.column("phi")) else {
            continue;
        };
        let e: Vec<f64> = (0..phi.len()).map(|k| (phi[k] - exact(z[k], t[k])).abs()).collect();
        let max = e.iter().copied().fold(0.0, f64::max);
        let rms = (e.iter().map(|x| x * x).sum::<f64>() / e.len().max(1) as f64).sqrt();
        out.push((kind, "phi".to_string(), max, rms));
    }
    out
}

/// Run the scene on every mesh and tolerance; errors against the exact solution where one exists,
/// else against the finest mesh at the same tolerance. Failed runs are reported through `progress`
/// and left out.
pub fn converge(scene: &Scene, cells: &[usize], rtols: &[f64], mut progress: impl FnMut(&str)) -> Vec<ErrorRow> {
    let mut cells = cells.to_vec();
    cells.sort_unstable();
    cells.dedup();
    let mut rows = Vec::new();
    for &rtol in rtols {
        let runs: Vec<(usize, Results)> = cells
            .iter()
            .map(|&n| {
                let mut s = scene.clone();
                s.cells = n;
                s.solver.tolerances.rtol = rtol;
                let r = run(&s);
                progress(&format!("{n} cells, rtol {rtol:e}{}", if r.completed() { "" } else { ": FAILED" }));
                (n, r)
            })
            .collect();
        let finest = runs.last().map(|(_, r)| r);
        for (k, &model) in scene.models.iter().enumerate() {
            let exact = exact_phi(scene, model);
            let mut previous: Option<(usize, ColumnErrors)> = None;
            for (n, results) in &runs {
                let m = &results.models[k];
                if m.status != Status::Completed {
                    continue;
                }
                let (errors, against) = match (&exact, finest) {
                    (Some(exact), _) => (errors_exact(m, exact), "exact"),
                    (None, Some(f)) if f.models[k].status == Status::Completed && *n != cells[cells.len() - 1] => {
                        (errors_against(m, &f.models[k]), "finest")
                    }
                    _ => continue,
                };
                for (file, column, max_abs, rms) in &errors {
                    let order = previous.as_ref().and_then(|(n0, prev)| {
                        let (_, _, e0, _) = prev.iter().find(|(f, c, _, _)| f == file && c == column)?;
                        (*e0 > 0.0 && *max_abs > 0.0).then(|| (e0 / max_abs).log2() / (*n as f64 / *n0 as f64).log2())
                    });
                    rows.push(ErrorRow {
                        cells: *n,
                        rtol,
                        model: model.name(),
                        file,
                        column: column.clone(),
                        against,
                        max_abs: *max_abs,
                        rms: *rms,
                        order,
                    });
                }
                previous = Some((*n, errors));
            }
        }
    }
    rows
}

/// Convergence rows as an aligned table.
pub fn format_rows(rows: &[ErrorRow]) -> String {
    let mut out = format!(
        "{:>7} {:>8} {:<7} {:<9} {:<8} {:<7} {:>11} {:>11} {:>6}\n",
        "cells", "rtol", "model", "file", "column", "against", "max abs", "RMS", "order"
    );
    for r in rows {
        let order = r.order.map_or("-".to_string(), |p| format!("{p:.2}"));
        out.push_str(&format!(
            "{:>7} {:>8.0e} {:<7} {:<9} {:<8} {:<7} {:>11.3e} {:>11.3e} {:>6}\n",
            r.cells, r.rtol, r.model, r.file, r.column, r.against, r.max_abs, r.rms, order
        ));
    }
    out
}

/// Write convergence rows as CSV.
pub fn write_rows(rows: &[ErrorRow], path: &std::path::Path) -> std::io::Result<()> {
    crate::output::write_atomic(path, |w| {
        let mut csv = csv::Writer::from_writer(w);
        for r in rows {
            csv.serialize(r).map_err(std::io::Error::other)?;
        }
        csv.flush()
    })
}

/// The largest estimated error of one output column of a reference run.
#[derive(Debug, Clone, serde::Serialize)]
pub struct ErrorEstimate {
    pub model: &'static str,
    pub file: &'static str,
    pub column: String,
    pub max_estimate: f64,
    pub max_space: f64,
    pub max_time: f64,
}

/// Roache's safety factor for Richardson estimates from two meshes (the grid convergence index):
/// the observed order is assumed, not measured, so the estimate is widened by a quarter.
const SAFETY: f64 = 1.25;

/// `coarse`'s column `q` at the points of `fine`: both are fields tables with the same times in the
/// same order, each time a block of rows with Z ascending.
fn quadratic_profiles(coarse: &Table, fine: &Table, q: &str) -> Vec<Option<f64>> {
    let (Some(cz), Some(cv), Some(ct)) = (coarse.column("Z"), coarse.column(q), coarse.column("t")) else {
        return Vec::new();
    };
    let (Some(fz), Some(ft)) = (fine.column("Z"), fine.column("t")) else { return Vec::new() };
    let mut out = Vec::with_capacity(fz.len());
    let mut start = 0;
    for (k, &z) in fz.iter().enumerate() {
        // Move to the coarse block of this row's time.
        if k > 0 && ft[k] != ft[k - 1] {
            while start < ct.len() && ct[start] != ft[k] {
                start += 1;
            }
        }
        let end = start + ct[start..].iter().take_while(|&&t| t == ft[k]).count();
        let (zs, vs) = (&cz[start..end], &cv[start..end]);
        if zs.len() < 3 {
            out.push(None);
            continue;
        }
        // The three coarse points nearest z.
        let i = zs.partition_point(|&zc| zc < z).clamp(1, zs.len() - 1);
        let j =
            if i + 1 < zs.len() && (i == 1 || (zs[i + 1] - z).abs() < (z - zs[i - 2]).abs()) { i - 1 } else { i - 2 };
        let (x0, x1, x2) = (zs[j], zs[j + 1], zs[j + 2]);
        let l0 = (z - x1) * (z - x2) / ((x0 - x1) * (x0 - x2));
        let l1 = (z - x0) * (z - x2) / ((x1 - x0) * (x1 - x2));
        let l2 = (z - x0) * (z - x1) / ((x2 - x0) * (x2 - x1));
        out.push(Some(l0 * vs[j] + l1 * vs[j + 1] + l2 * vs[j + 2]));
    }
    out
}

/// A reference run: the scene at N cells and rtol/100 (A), 2N cells and rtol (B), 2N cells and rtol/100
/// (C). C is returned with, beside every output column q, a column `q_err` estimating its error:
/// 1.25 |C - A| / 3 (Richardson for the scheme's second order in space, with Roache's safety factor)
/// plus |B - C| (the error of the rtol run, which bounds that of the rtol/100 run).
pub fn reference(scene: &Scene, mut progress: impl FnMut(&str)) -> (Results, Vec<ErrorEstimate>) {
    let variant = |cells: usize, rtol: f64| {
        let mut s = scene.clone();
        s.cells = cells;
        s.solver.tolerances.rtol = rtol;
        s.solver.tolerances.atol = scene.solver.tolerances.atol * rtol / scene.solver.tolerances.rtol;
        s
    };
    let (n, rtol) = (scene.cells, scene.solver.tolerances.rtol);
    let a = run(&variant(n, rtol / 100.0));
    progress(&format!("{n} cells, rtol {:e}", rtol / 100.0));
    let b = run(&variant(2 * n, rtol));
    progress(&format!("{} cells, rtol {rtol:e}", 2 * n));
    let mut c = run(&variant(2 * n, rtol / 100.0));
    progress(&format!("{} cells, rtol {:e}", 2 * n, rtol / 100.0));
    let mut estimates = Vec::new();
    for k in 0..c.models.len() {
        let (ma, mb) = (&a.models[k], &b.models[k]);
        let mc = &mut c.models[k];
        if [&ma.status, &mb.status, &mc.status].iter().any(|s| **s != Status::Completed) {
            continue;
        }
        let model = mc.model.name();
        let slots = [
            ("fields", &mut mc.fields, &ma.fields, &mb.fields),
            ("probes", &mut mc.probes, &ma.probes, &mb.probes),
            ("averages", &mut mc.averages, &ma.averages, &mb.averages),
        ];
        for (file, tc, ta, tb) in slots {
            let (Some(tc), Some(ta), Some(tb)) = (tc.as_mut(), ta.as_ref(), tb.as_ref()) else { continue };
            let (ca, cb, cc) = (as_compare_table(ta, "A"), as_compare_table(tb, "B"), as_compare_table(tc, "C"));
            let t = tc.column("t").unwrap_or_default();
            let z = tc.column("Z");
            let quantities: Vec<String> = tc.columns.iter().filter(|c| *c != "t" && *c != "Z").cloned().collect();
            let mut with_errors = Table::new(
                tc.columns
                    .iter()
                    .flat_map(
                        |c| if c == "t" || c == "Z" { vec![c.clone()] } else { vec![c.clone(), format!("{c}_err")] },
                    )
                    .collect(),
            );
            let mut columns_err = Vec::new();
            for q in &quantities {
                let values = cc.column(q).unwrap_or(&[]).to_vec();
                // Fields: the coarse profile at the fine points by quadratic interpolation in Z, whose
                // O(h^3) error stays below the O(h^2) discretisation error being estimated (linear
                // interpolation would be of the same order and spoil the estimate).
                let at_a = if file == "fields" {
                    quadratic_profiles(ta, tc, q)
                } else {
                    compare::resample(&ca, &t, z.as_deref(), q).unwrap_or_default()
                };
                let at_b = compare::resample(&cb, &t, z.as_deref(), q).unwrap_or_default();
                let space: Vec<f64> = values
                    .iter()
                    .zip(&at_a)
                    .map(|(v, a)| a.map_or(f64::NAN, |a| SAFETY * (v - a).abs() / 3.0))
                    .collect();
                let time: Vec<f64> =
                    values.iter().zip(&at_b).map(|(v, b)| b.map_or(f64::NAN, |b| (v - b).abs())).collect();
                let max = |v: &[f64]| v.iter().copied().fold(0.0, f64::max);
                let total: Vec<f64> = space.iter().zip(&time).map(|(s, t)| s + t).collect();
                estimates.push(ErrorEstimate {
                    model,
                    file,
                    column: q.clone(),
                    max_estimate: max(&total),
                    max_space: max(&space),
                    max_time: max(&time),
                });
                columns_err.push((values, total));
            }
            let mut row = Vec::new();
            for (i, r) in tc.rows().enumerate() {
                row.clear();
                row.extend_from_slice(&r[..tc.columns.len() - quantities.len()]);
                for (values, err) in &columns_err {
                    row.push(values[i]);
                    row.push(err[i]);
                }
                with_errors.push_row(&row);
            }
            *tc = with_errors;
        }
    }
    (c, estimates)
}
