//! Convergence studies over meshes and tolerances, and reference runs that state their own accuracy:
//! Richardson extrapolation with the observed order from four meshes, each point's error bar from the
//! difference of two extrapolations and the time errors of an rtol pair ([`extrapolate`],
//! [`reference`](fn@reference)).

use super::compare::{self, CompareOptions};
use super::consolidation::consolidation_phi;
use crate::drive::{run, ModelRun, Results, RunOptions, Status};
use crate::physics::Permeability;
use crate::scene::{Model, Scene};
use crate::table::Table;

/// A result table in the comparison module's form.
fn as_compare_table(table: &Table, source: &str) -> compare::KeyedTable {
    compare::KeyedTable::new(table.clone().named(source)).expect("result tables have unique, finite key columns")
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
    /// The mesh, in cells.
    pub cells: usize,
    /// The relative tolerance.
    pub rtol: f64,
    /// The stress law's name.
    pub model: &'static str,
    /// The output table (`fields`, `probes`, `averages`).
    pub file: &'static str,
    /// The column.
    pub column: String,
    /// "exact" (the consolidation series) or "finest" (the finest mesh at this tolerance).
    pub against: &'static str,
    /// The largest absolute error.
    pub max_abs: f64,
    /// The root mean square error.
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
    crate::table::write_atomic(path, |w| {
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
    /// The stress law's name.
    pub model: &'static str,
    /// The output table (`fields`, `probes`, `averages`).
    pub file: &'static str,
    /// The column.
    pub column: String,
    /// The largest error estimate over the column's points.
    pub max_estimate: f64,
    /// The largest space part of the estimate, and the largest time part.
    pub max_space: f64,
    /// The largest time part.
    pub max_time: f64,
    /// How many of the column's points were extrapolated (the others keep the finest mesh's value).
    pub extrapolated: usize,
    /// The column's points.
    pub points: usize,
}

/// The ratios of successive mesh differences accepted as convergence: observed orders from 1 to 3
/// (the scheme's is 2; the FIB law's kinks make it about 1.8 on the paper's scene). Outside, the
/// differences are noise or not yet asymptotic, and the point is not extrapolated.
const RATIOS: std::ops::RangeInclusive<f64> = 2.0..=8.0;

/// One point of a reference run: its value (extrapolated, or the finest mesh's) and the space and
/// time parts of its error bar.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct PointEstimate {
    /// The value: Richardson-extrapolated, or the finest mesh's.
    pub value: f64,
    /// The space part of the error bar.
    pub space: f64,
    /// The time part of the error bar.
    pub time: f64,
    /// Whether the value was extrapolated.
    pub extrapolated: bool,
}

/// How much each refinement is assumed to shrink the error at least, of the meshes and of their
/// extrapolations. Measured on the paper's FIB load-unload scene: 3.4 for the meshes, 1.8 for the
/// extrapolations just after unloading (where the observed order still creeps up), far more
/// elsewhere.
const REDUCTION: f64 = 1.5;

/// The estimate at one point from the values `u` on meshes N/8, N/4, N/2, N (same rtol) and a bound
/// `tau` on each of their time errors.
///
/// Richardson with the observed ratio r = (u_{k-1} - u_{k-2}) / (u_k - u_{k-1}) of successive
/// differences: E = u_k + (u_k - u_{k-1}) / (r - 1), from the three coarser meshes (E_a) and the
/// three finer (E_b). The one assumption: each refinement shrinks the error at least by
/// q = `REDUCTION`, of the extrapolations (|e_a| >= q |e_b|) as of the meshes. Then
/// |E_a - E_b| >= (q - 1) |e_b| less the time errors' share: with time errors up to tau on every mesh
/// E moves by at most S(r) tau, S(r) = 1 + 4 r / (r - 1)^2 (the sum of |dE/du_i|), so the bar is
/// (|E_a - E_b| + (S(r_a) + S(r_b)) tau) / (q - 1) + S(r_b) tau. Without extrapolation (a ratio
/// outside `RATIOS`) the finest value is kept with the bar (|u_N - u_{N/2}| + 2 tau) / (q - 1) + tau,
/// by the same argument. Of the two, the smaller bar is taken.
pub fn extrapolate(u: [f64; 4], tau: f64) -> PointEstimate {
    let d = [u[1] - u[0], u[2] - u[1], u[3] - u[2]];
    let q = REDUCTION - 1.0;
    let finest = PointEstimate { value: u[3], space: d[2].abs() / q, time: 2.0 * tau / q + tau, extrapolated: false };
    let (ra, rb) = (d[0] / d[1], d[1] / d[2]);
    if !(RATIOS.contains(&ra) && RATIOS.contains(&rb)) {
        return finest;
    }
    let (ea, eb) = (u[2] + d[1] / (ra - 1.0), u[3] + d[2] / (rb - 1.0));
    let s = |r: f64| 1.0 + 4.0 * r / ((r - 1.0) * (r - 1.0));
    let richardson = PointEstimate {
        value: eb,
        space: (ea - eb).abs() / q,
        time: (s(ra) + s(rb)) * tau / q + s(rb) * tau,
        extrapolated: true,
    };
    if richardson.space + richardson.time < finest.space + finest.time {
        richardson
    } else {
        finest
    }
}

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

/// What a reference run did, for run.json.
pub const REFERENCE_NOTE: &str = "reference run: meshes N/8, N/4, N/2, N at rtol and N/8, N at 10 rtol (N = cells_written); \
<q> = Richardson with the observed ratio of mesh differences, pointwise, from the three finer meshes (or the N-cell value where \
a ratio is outside 2..8, orders 1 to 3); <q>_err = 2 |E(N/8..N/2) - E(N/4..N)| + the time errors' share (or 2 |u(N) - u(N/2)| + \
5 tau), tau = the larger difference to the 10 rtol run; assumes each refinement shrinks the error by at least 1.5; the dense \
time courses are the N-cell run's";

/// The meshes of a reference run at `cells` (the finest), coarsest first.
pub fn reference_meshes(cells: usize) -> [usize; 4] {
    [cells / 8, cells / 4, cells / 2, cells]
}

/// Why a mesh cannot be a reference run's finest, if it cannot: it is halved three times.
pub fn reference_cells_invalid(cells: usize) -> Option<String> {
    (!cells.is_multiple_of(8) || cells < 16)
        .then(|| format!("{cells}: a reference run halves the mesh three times: a multiple of 8, at least 16"))
}

/// A reference run at the scene's N cells, rtol and atol (see [`extrapolate`]): the scene on the
/// meshes N/8, N/4, N/2 and N, and on N/8 and N at 10 rtol and 10 atol, whose differences to the
/// rtol runs bound the time error of every mesh (the time error of a run at least halves when the
/// tolerances shrink tenfold, and is about the same on every mesh: the larger of the two is taken
/// for all). The runs go in parallel. Returned: the N-cell run with every output column q
/// extrapolated and beside it `q_err`, the error bar (the fields' coarse profiles are taken at the
/// fine points by quadratic interpolation in Z, whose O(h^3) error stays below the O(h^1.8)
/// being estimated; the dense time courses stay the N-cell run's). Also returned: the runs that
/// failed (model, cells, rtol), whose models have no estimate.
pub fn reference(
    scene: &Scene,
    options: &RunOptions,
    progress: impl Fn(&str) + Sync,
) -> (Results, Vec<ErrorEstimate>, Vec<String>) {
    use rayon::prelude::*;
    let variant = |cells: usize, loose: bool| {
        let mut s = scene.clone();
        s.cells = cells;
        if loose {
            s.solver.tolerances.rtol *= 10.0;
            s.solver.tolerances.atol *= 10.0;
        }
        s
    };
    let meshes = reference_meshes(scene.cells);
    // The costliest first, so that two threads finish together.
    let variants = [(3, false), (3, true), (2, false), (1, false), (0, false), (0, true)];
    let jobs: Vec<(usize, bool, Model)> =
        variants.iter().flat_map(|&(k, loose)| scene.models.iter().map(move |&m| (k, loose, m))).collect();
    let rtol = |loose: bool| scene.solver.tolerances.rtol * if loose { 10.0 } else { 1.0 };
    let mut runs: Vec<((usize, bool, Model), ModelRun)> = jobs
        .into_par_iter()
        .map(|(k, loose, model)| {
            let m = crate::drive::run_model(&variant(meshes[k], loose), model, options);
            progress(&format!("{} {} cells, rtol {:e}", model.name(), meshes[k], rtol(loose)));
            ((k, loose, model), m)
        })
        .collect();
    let mut take = |k: usize, loose: bool, model: Model| {
        let i = runs.iter().position(|(key, _)| *key == (k, loose, model)).expect("every variant ran");
        runs.swap_remove(i).1
    };
    let mut estimates = Vec::new();
    let mut failed = Vec::new();
    let mut finest_runs = Vec::new();
    for &model in &scene.models {
        let mut fine = take(3, false, model);
        let others = [take(0, false, model), take(1, false, model), take(2, false, model)];
        let loose = [take(0, true, model), take(3, true, model)];
        let runs = [(0, false, &others[0]), (1, false, &others[1]), (2, false, &others[2]), (0, true, &loose[0])];
        let mut complete = fine.status == Status::Completed;
        for (k, is_loose, m) in runs.into_iter().chain([(3, true, &loose[1])]) {
            if m.status != Status::Completed {
                complete = false;
                failed.push(format!("{} at {} cells, rtol {:e}", model.name(), meshes[k], rtol(is_loose)));
            }
        }
        if complete {
            estimates.extend(estimate_model(&mut fine, &others, &loose));
        }
        finest_runs.push(fine);
    }
    (Results { models: finest_runs }, estimates, failed)
}

/// Replace the finest run's tables by the estimates from the coarser runs (N/8, N/4, N/2) and the
/// looser ones (N/8 and N at 10 rtol); the largest estimate of every column.
fn estimate_model(fine: &mut ModelRun, coarse: &[ModelRun; 3], loose: &[ModelRun; 2]) -> Vec<ErrorEstimate> {
    let model = fine.model.name();
    let mut estimates = Vec::new();
    let pick = |m: &ModelRun, file: &str| match file {
        "fields" => m.fields.clone(),
        "probes" => m.probes.clone(),
        _ => m.averages.clone(),
    };
    for file in ["fields", "probes", "averages"] {
        let slot = match file {
            "fields" => &mut fine.fields,
            "probes" => &mut fine.probes,
            _ => &mut fine.averages,
        };
        let Some(tf) = slot.as_mut() else { continue };
        let (Some(tables), Some(loose_tables)) = (
            coarse.iter().map(|m| pick(m, file)).collect::<Option<Vec<Table>>>(),
            loose.iter().map(|m| pick(m, file)).collect::<Option<Vec<Table>>>(),
        ) else {
            continue;
        };
        let t = tf.column("t").unwrap_or_default();
        let z = tf.column("Z");
        // Another table's column q at this table's points.
        let at_fine = |other: &Table, q: &str| -> Vec<Option<f64>> {
            if file == "fields" {
                quadratic_profiles(other, tf, q)
            } else {
                compare::resample(&as_compare_table(other, "other"), t, z, q).unwrap_or_default()
            }
        };
        let quantities: Vec<String> = tf.columns().iter().filter(|c| *c != "t" && *c != "Z").cloned().collect();
        let mut columns = Vec::new();
        for q in &quantities {
            let values = tf.column(q).unwrap_or_default();
            let coarse_values: Vec<Vec<Option<f64>>> = tables.iter().map(|c| at_fine(c, q)).collect();
            let loose_values: Vec<Vec<Option<f64>>> = loose_tables.iter().map(|c| at_fine(c, q)).collect();
            let points: Vec<PointEstimate> = (0..values.len())
                .map(|i| {
                    let get = |v: &[Option<f64>]| v.get(i).copied().flatten().unwrap_or(f64::NAN);
                    let u = [get(&coarse_values[0]), get(&coarse_values[1]), get(&coarse_values[2]), values[i]];
                    let tau = (get(&loose_values[0]) - u[0]).abs().max((get(&loose_values[1]) - u[3]).abs());
                    extrapolate(u, tau)
                })
                .collect();
            let max = |f: fn(&PointEstimate) -> f64| points.iter().map(f).fold(0.0, f64::max);
            estimates.push(ErrorEstimate {
                model,
                file,
                column: q.clone(),
                max_estimate: max(|p| p.space + p.time),
                max_space: max(|p| p.space),
                max_time: max(|p| p.time),
                extrapolated: points.iter().filter(|p| p.extrapolated).count(),
                points: points.len(),
            });
            columns.push(points);
        }
        let mut with_errors = Table::new(
            tf.columns()
                .iter()
                .flat_map(|c| if c == "t" || c == "Z" { vec![c.clone()] } else { vec![c.clone(), format!("{c}_err")] })
                .collect(),
        );
        let keys: Vec<&[f64]> = (0..tf.columns().len() - quantities.len()).filter_map(|k| tf.column_at(k)).collect();
        let mut row = Vec::new();
        for i in 0..tf.len() {
            row.clear();
            row.extend(keys.iter().map(|k| k[i]));
            for points in &columns {
                row.push(points[i].value);
                row.push(points[i].space + points[i].time);
            }
            with_errors.push_row(&row);
        }
        *tf = with_errors;
    }
    estimates
}

#[cfg(test)]
mod tests {
    use super::extrapolate;

    /// u(h) = u* + C h^p + D h^q on meshes h, h/2, h/4, h/8: the extrapolation recovers u* to the
    /// second term's share, and the bar covers the error.
    #[test]
    fn extrapolation_with_the_observed_order_recovers_the_limit() {
        let (limit, c, p, d, q) = (0.25, 3e-3, 1.8, -1e-3, 2.8);
        let u = [0.08, 0.04, 0.02, 0.01].map(|h: f64| limit + c * h.powf(p) + d * h.powf(q));
        let e = extrapolate(u, 0.0);
        assert!(e.extrapolated);
        let error = (e.value - limit).abs();
        assert!(error < 2e-2 * (u[3] - limit).abs(), "{error:e} against the finest mesh's {:e}", u[3] - limit);
        assert!(error <= e.space && e.time == 0.0, "{error:e} > {:e}", e.space);
        // Pure power law: exact.
        let u = [0.08, 0.04, 0.02, 0.01].map(|h: f64| limit + c * h.powf(p));
        assert!((extrapolate(u, 0.0).value - limit).abs() < 1e-16);
    }

    /// Differences that do not shrink like a power of h (noise) are not extrapolated: the finest
    /// value stays, with twice its last difference and the time share as the bar.
    #[test]
    fn noise_is_not_extrapolated() {
        let e = extrapolate([1.0, 1.0 + 1e-9, 1.0 - 1e-9, 1.0], 1e-10);
        assert!(!e.extrapolated);
        assert_eq!(e.value, 1.0);
        assert!((e.space - 2e-9).abs() < 1e-15 && (e.time - 5e-10).abs() < 1e-20, "{e:?}");
        let e = extrapolate([2.0; 4], 0.0);
        assert_eq!((e.value, e.space, e.time, e.extrapolated), (2.0, 0.0, 0.0, false));
    }
}
