//! Accuracy-driven resolution (`[solver] target`): the mesh and rtol that make every output column
//! accurate to a fraction of its range over the run, chosen from a short pilot on coarse meshes with
//! the estimators of the reference runs ([`convergence`](super::convergence)).
//!
//! Errors are measured relative to each column's scale, its range over the run (max - min; its
//! largest |value| where the range is 0), so that one number serves phi, stress, R_c and the
//! boundary columns alike. The pilot:
//!
//! - **Time**: the scene at `PILOT_CELLS` cells and rtol r and 10 r, r a power of ten from
//!   `first_rtol(target)` down, until `TIME_SAFETY` tau(r) is at most `TIME_SHARE` of the target,
//!   tau(r) = max |u(10 r) - u(r)|. tau(r) bounds the time error of the r run when a tenfold tighter
//!   tolerance at least halves it (the reference runs' assumption); the factor covers the time error
//!   of a finer mesh, measured only on the coarse one.
//! - **Space**: the meshes N0, 3 N0, 9 N0 at r/10 (whose time error eta = |u(r) - u(r/10)| is
//!   measured on N0), tripled so that every coarse point is a fine one; the differences
//!   D1 = max |u_3N0 - u_N0| and D2 = max |u_9N0 - u_3N0| and their ratio R = D1 / D2. Where D2 is
//!   well above the time noise and R >= 3 (observed order p = log3 R, at least 1; above R = 27 the
//!   scheme's order 2 is taken), the error of mesh N is estimated as
//!   `SPACE_SAFETY` (D2 + 2 `TIME_SAFETY` eta) / (R - 1) (9 N0 / N)^p. Otherwise the finest pilot's
//!   error is bounded by 2 (D2 + 2 `TIME_SAFETY` eta) (each refinement shrinking the error by at
//!   least 1.5, as the reference runs assume), for it and any finer mesh; or, when that is not
//!   enough, the pilot goes one mesh finer (up to `MAX_PILOT_CELLS`).
//! - Outputs at the instants where the load jumps are left out (the wall's flux is singular there).
//!
//! The run then goes at the least round mesh (and the loosest rtol found) whose space and time
//! estimates add up to at most the target in every column, or is the finest pilot run when that is
//! at least as fine and meets the target at its own rtol (nothing more to run). A mesh above
//! `MAX_CELLS`, a column that shows no convergence, or a pilot run that fails stops with
//! [`TargetError`].

use crate::drive::{run_model, ModelRun, RunOptions, Status};
use crate::exit::{Classified, ErrorClass};
use crate::scene::{number, Scene};
use crate::table::Table;

/// The coarsest pilot mesh.
pub const PILOT_CELLS: usize = 20;
/// Each pilot mesh has this many times the cells of the last: tripled, every cell centre of a mesh
/// is one of the next, so the fields compare at common points (no interpolation in Z, which would
/// blur the kinks of R_c).
pub const REFINE: usize = 3;
/// The finest pilot mesh.
pub const MAX_PILOT_CELLS: usize = 540;
/// The finest mesh the tool chooses: beyond it the target is refused rather than run for hours.
pub const MAX_CELLS: usize = 6400;
/// The tightest rtol the time search tries, as a power of ten.
pub const TIGHTEST_RTOL: i32 = -11;
/// The time error's share of the target (the rest is the mesh's).
const TIME_SHARE: f64 = 0.5;
/// The factor on the time estimate: it is measured on the coarsest mesh only.
const TIME_SAFETY: f64 = 2.0;
/// The factor on the extrapolated space estimate: the observed order of coarse meshes carried to
/// finer ones.
const SPACE_SAFETY: f64 = 2.0;
/// Mesh differences below this multiple of the time noise give no order.
const NOISE: f64 = 8.0;
/// How far beyond its finest mesh the pilot's order is carried before the pilot goes finer.
const REACH: usize = 8;
/// Output times of the pilot when the scene records every internal step (whose times differ from
/// run to run): this many intervals over the run, and the load's switches.
const PILOT_INTERVALS: usize = 200;

/// Why a target cannot be met or vouched for: the run stops before solving.
#[derive(Debug, Clone)]
pub struct TargetError {
    /// The scenario file.
    pub file: String,
    /// What happened, in one line.
    pub message: String,
}

impl std::fmt::Display for TargetError {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        write!(f, "{}: [solver] target: {}", self.file, self.message)
    }
}

impl std::error::Error for TargetError {}

impl Classified for TargetError {
    fn class(&self) -> ErrorClass {
        ErrorClass::Solver
    }
}

/// One run of the pilot.
#[derive(Debug, Clone, serde::Serialize)]
pub struct PilotRun {
    /// The mesh.
    pub cells: usize,
    /// The relative tolerance.
    pub rtol: f64,
    /// The absolute tolerance.
    pub atol: f64,
    /// "time" (the tolerance search) or "space" (the meshes).
    pub purpose: &'static str,
    /// The wall time of its models' runs, summed.
    pub wall_seconds: f64,
}

/// The estimated error of one output column at the chosen mesh and rtol.
#[derive(Debug, Clone, serde::Serialize)]
pub struct ColumnEstimate {
    /// The stress law's name.
    pub model: &'static str,
    /// The output table (`fields`, `probes`, `boundary`, `probes_dense`, ...).
    pub file: &'static str,
    /// The column.
    pub column: String,
    /// Its scale: the range over the run in the finest pilot run (its largest |value| if the range is 0).
    pub scale: f64,
    /// The space part of the estimate (absolute).
    pub space: f64,
    /// The time part (absolute).
    pub time: f64,
    /// (space + time) / scale, at most the target.
    pub fraction: f64,
    /// The observed order the space part was carried with (`None`: the finest pilot's bound).
    pub order: Option<f64>,
}

/// What the pilot chose.
#[derive(Debug, Clone)]
pub struct Choice {
    /// The scene at the chosen mesh and tolerances, to be run.
    pub scene: Scene,
    /// The target.
    pub target: f64,
    /// The pilot's runs, in order.
    pub pilot: Vec<PilotRun>,
    /// Every column's estimate at the choice.
    pub estimates: Vec<ColumnEstimate>,
    /// The run at the choice when it is a pilot run (every model's, in the scene's order); `None`:
    /// the scene is still to be run.
    pub run: Option<Vec<ModelRun>>,
}

/// What `target` does, for run.json.
pub const TARGET_NOTE: &str = "target: every output column accurate to this fraction of its range over the run; \
time: rtol r and 10 r at the coarsest pilot mesh, tau = max |u(10 r) - u(r)| (assumes a tenfold tighter rtol at least \
halves the time error), time part = 2 tau; space: meshes N0, 3 N0, 9 N0 at r/10 (compared at the coarse points), D1, D2 \
their successive max differences, space part = 2 (D2 + time noise) / (R - 1) (9 N0 / N)^p with R = D1/D2 and p = log3 R \
(2 above R = 27), or, where the differences give no order, 2 (D2 + time noise) at N >= 9 N0 (assumes each refinement \
shrinks the error by at least 1.5); outputs at the instants the load jumps are not estimated";

impl Choice {
    /// run.json's `target` entry.
    pub fn record(&self) -> serde_json::Value {
        let t = &self.scene.solver.tolerances;
        serde_json::json!({
            "target": self.target,
            "note": TARGET_NOTE,
            "chosen": {"cells": self.scene.cells, "rtol": t.rtol, "atol": t.atol},
            "pilot": self.pilot,
            "error_estimates": self.estimates,
        })
    }

    /// The largest estimate, as a fraction of its column's scale.
    pub fn largest(&self) -> Option<&ColumnEstimate> {
        self.estimates.iter().max_by(|a, b| a.fraction.total_cmp(&b.fraction))
    }
}

/// The first rtol the time search tries, as a power of ten: a decade below the target, at most 1e-3.
fn first_rtol(target: f64) -> i32 {
    (target.log10().floor() as i32 - 1).min(-3)
}

/// rtol times the scene's atol/rtol ratio, to 12 digits (1e-7, not 1.0000000000000001e-7).
fn scaled_atol(rtol: f64, ratio: f64) -> f64 {
    format!("{:.11e}", rtol * ratio).parse().expect("a decimal literal")
}

/// 10^k, as the decimal literal reads (no round-off from repeated division).
fn decade(k: i32) -> f64 {
    format!("1e{k}").parse().expect("a decimal literal")
}

/// The round meshes from `least` up: 1, 1.5, 2, 2.5, 3, 4, 5, 6 and 8 times a power of ten.
fn round_meshes(least: usize) -> impl Iterator<Item = usize> {
    (1..=6u32)
        .flat_map(|k| [10, 15, 20, 25, 30, 40, 50, 60, 80].map(|m| m * 10usize.pow(k) / 10))
        .filter(move |&n| n >= least)
}

/// One recorded column of one run, at its own points.
struct Column {
    /// Index of the model in the scene.
    model: usize,
    file: &'static str,
    name: String,
    values: Vec<f64>,
    /// The rows' keys (t, and Z where the table has it), to check that two runs' points match.
    keys: Vec<f64>,
}

/// The tables a run records (not the step log), with their kinds.
fn recorded(m: &ModelRun) -> Vec<(&'static str, &Table)> {
    let tables =
        m.tables().into_iter().filter(|(kind, _)| *kind != "steps").filter_map(|(k, t)| Some((k, t.as_ref()?)));
    tables.chain(m.dense.iter().map(|(k, t)| (*k, t))).collect()
}

/// The instants where the applied load jumps (a step at t = 0 from the unloaded rest, a switch
/// between phases): there the flux at the wall is singular (it grows as the mesh is refined), so
/// the outputs at these instants are left out of the estimates.
fn jumps(scene: &Scene) -> Vec<f64> {
    let Some(load) = scene.load.as_ref() else { return Vec::new() };
    let mut before: Option<(crate::scene::Control, f64)> = None;
    let mut out = Vec::new();
    for p in load.phases() {
        let start = p.piece.value(p.t_start);
        let continuous = match before {
            None => start == 0.0,
            Some((control, value)) => control == p.control && value == start,
        };
        if !continuous {
            out.push(p.t_start);
        }
        before = Some((p.control, p.piece.value(p.t_end)));
    }
    out
}

/// Every recorded column of every model's run, in a fixed order (the same for every run of a
/// scene), without the rows at the times `skip`.
fn columns(run: &[ModelRun], skip: &[f64]) -> Vec<Column> {
    let mut out = Vec::new();
    for (k, m) in run.iter().enumerate() {
        for (file, table) in recorded(m) {
            let t = table.column("t").unwrap_or_default();
            let rows: Vec<usize> = (0..t.len()).filter(|&i| !skip.contains(&t[i])).collect();
            let keys: Vec<f64> = match table.column("Z") {
                Some(z) if file != "fields" => rows.iter().flat_map(|&i| [t[i], z[i]]).collect(),
                _ => rows.iter().map(|&i| t[i]).collect(),
            };
            for name in table.columns().iter().filter(|c| *c != "t" && *c != "Z") {
                let column = table.column(name).unwrap_or_default();
                let values = rows.iter().map(|&i| column[i]).collect();
                out.push(Column { model: k, file, name: name.clone(), values, keys: keys.clone() });
            }
        }
    }
    out
}

/// max |fine - coarse| per column, `fine` on the same mesh as `coarse` (`coarse_cells` cells) or on
/// `REFINE` times its cells. Every table but the fields has the same points on every mesh; the
/// fields (the wall, the cell centres, the end, at each time) are compared at the coarse points,
/// each of which is a point of the finer mesh too. `None` if the points differ.
fn differences(coarse: &[Column], coarse_cells: usize, fine: &[Column], fine_cells: usize) -> Option<Vec<f64>> {
    let max = |pairs: &mut dyn Iterator<Item = (f64, f64)>| pairs.map(|(a, b)| (a - b).abs()).fold(0.0, f64::max);
    coarse
        .iter()
        .zip(fine)
        .map(|(c, f)| {
            if c.file != "fields" || fine_cells == coarse_cells {
                (c.keys == f.keys).then(|| max(&mut c.values.iter().copied().zip(f.values.iter().copied())))
            } else {
                let (nc, nf) = (coarse_cells + 2, fine_cells + 2);
                let times = c.values.len() / nc;
                let shaped = fine_cells == REFINE * coarse_cells
                    && c.values.len() == times * nc
                    && f.values.len() == times * nf
                    && (0..times).all(|b| c.keys[b * nc] == f.keys[b * nf]);
                shaped.then(|| {
                    let pairs = (0..times).flat_map(|b| {
                        let (u, v) = (&c.values[b * nc..(b + 1) * nc], &f.values[b * nf..(b + 1) * nf]);
                        // Coarse point k (0 the wall, 1..=N the centres, N + 1 the end) is fine point
                        // REFINE (k - 1) + (REFINE + 1) / 2 for the centres.
                        let centres = (1..=coarse_cells).map(move |k| (u[k], v[REFINE * (k - 1) + REFINE.div_ceil(2)]));
                        [(u[0], v[0]), (u[nc - 1], v[nf - 1])].into_iter().chain(centres)
                    });
                    max(&mut pairs.into_iter())
                })
            }
        })
        .collect()
}

/// A column's scale: its range, or its largest |value| where the range is 0.
fn scale(values: &[f64]) -> f64 {
    let (lo, hi) = values.iter().fold((f64::INFINITY, f64::NEG_INFINITY), |(lo, hi), &v| (lo.min(v), hi.max(v)));
    let range = hi - lo;
    if range > 0.0 {
        range
    } else {
        lo.abs().max(hi.abs())
    }
}

/// The space estimate of one column from a mesh triple.
#[derive(Debug, Clone, Copy)]
enum Space {
    /// Carried with the observed order from the triple's finest mesh (`cells`).
    Order { at_finest: f64, order: f64, cells: usize },
    /// A bound at the finest mesh and finer, no order.
    Bound { bound: f64, cells: usize },
}

impl Space {
    fn from(d1: f64, d2: f64, eta: f64, cells: usize) -> Space {
        let noisy = d2 + 2.0 * TIME_SAFETY * eta;
        let (ratio, refine) = (d1 / d2, REFINE as f64);
        // Observed orders from 1 to 3; above, the scheme's 2.
        if d2 > NOISE * eta && ratio >= refine {
            let (ratio, order) =
                if ratio <= refine.powi(3) { (ratio, ratio.ln() / refine.ln()) } else { (refine * refine, 2.0) };
            Space::Order { at_finest: SPACE_SAFETY * noisy / (ratio - 1.0), order, cells }
        } else {
            Space::Bound { bound: 2.0 * noisy, cells }
        }
    }

    /// The estimate at `n` cells (`None` below the finest mesh of a bound).
    fn at(self, n: usize) -> Option<f64> {
        match self {
            Space::Order { at_finest, order, cells } => Some(at_finest * (cells as f64 / n as f64).powf(order)),
            Space::Bound { bound, cells } => (n >= cells).then_some(bound),
        }
    }

    fn order(self) -> Option<f64> {
        match self {
            Space::Order { order, .. } => Some(order),
            Space::Bound { .. } => None,
        }
    }
}

/// The pilot's runs of one scene, and its record.
struct Pilot<'a> {
    scene: Scene,
    options: RunOptions,
    file: &'a str,
    /// The scene's atol over its rtol, kept at every rtol.
    atol_ratio: f64,
    runs: Vec<PilotRun>,
    progress: &'a (dyn Fn(&str) + Sync),
    /// The load's jumps, left out of the comparisons.
    skip: Vec<f64>,
}

impl Pilot<'_> {
    /// Every model of the scene at `cells` and `rtol`, in parallel; an error if one fails.
    fn run(&mut self, cells: usize, rtol: f64, purpose: &'static str) -> Result<Vec<ModelRun>, TargetError> {
        use rayon::prelude::*;
        let mut s = self.scene.clone();
        s.cells = cells;
        s.solver.tolerances.rtol = rtol;
        s.solver.tolerances.atol = scaled_atol(rtol, self.atol_ratio);
        let runs: Vec<ModelRun> = s.models.par_iter().map(|&m| run_model(&s, m, &self.options)).collect();
        (self.progress)(&format!("target pilot: {cells} cells, rtol {rtol:e}"));
        self.runs.push(PilotRun {
            cells,
            rtol,
            atol: s.solver.tolerances.atol,
            purpose,
            wall_seconds: runs.iter().map(|m| m.wall_seconds).sum(),
        });
        for m in &runs {
            if let Status::Failed { t_reached, error } = &m.status {
                return Err(TargetError {
                    file: self.file.to_string(),
                    message: format!(
                        "the pilot run at {cells} cells, rtol {rtol:e} failed ({}): the estimators cannot vouch for the target; run with --cells and --rtol",
                        error.report(m.model.name(), *t_reached)
                    ),
                });
            }
        }
        Ok(runs)
    }

    /// [`differences`], or the error that the runs' points differ.
    fn differences(
        &self,
        coarse: &[ModelRun],
        coarse_cells: usize,
        fine: &[ModelRun],
        fine_cells: usize,
    ) -> Result<Vec<f64>, TargetError> {
        differences(&columns(coarse, &self.skip), coarse_cells, &columns(fine, &self.skip), fine_cells).ok_or_else(
            || TargetError {
                file: self.file.to_string(),
                message: "the pilot runs' outputs do not share their points: cannot compare them".to_string(),
            },
        )
    }
}

/// Choose the mesh and rtol that meet the scene's target (module documentation), running the pilot
/// with `options`; `progress` hears of every pilot run. A scene without a target is an error.
pub fn choose(scene: &Scene, options: &RunOptions, progress: &(dyn Fn(&str) + Sync)) -> Result<Choice, TargetError> {
    let fail = |message: String| TargetError { file: scene.file.clone(), message };
    let Some(target) = scene.solver.target else {
        return Err(fail("not given".to_string()));
    };
    // Runs that record every internal step have no common points: the pilot samples them.
    let sampled = scene.load.as_ref().filter(|_| scene.output.times.is_none()).map(|load| {
        let t_end = load.t_end();
        let mut times: Vec<f64> = (0..=PILOT_INTERVALS).map(|k| t_end * k as f64 / PILOT_INTERVALS as f64).collect();
        times.extend(load.phases().iter().map(|p| p.t_start));
        times.sort_by(f64::total_cmp);
        times.dedup();
        times
    });
    let mut pilot_scene = scene.clone();
    if sampled.is_some() {
        pilot_scene.output.times.clone_from(&sampled);
    }
    let t = &scene.solver.tolerances;
    let mut pilot = Pilot {
        // Dense courses only where the final run has them (sampled scenes have none).
        options: RunOptions {
            figure_courses: options.figure_courses && scene.output.times.is_some(),
            cancel: options.cancel.clone(),
        },
        scene: pilot_scene,
        file: &scene.file,
        atol_ratio: t.atol / t.rtol,
        runs: Vec::new(),
        progress,
        skip: jumps(scene),
    };

    // Time: tighten rtol by decades until the time part fits its share.
    let n0 = PILOT_CELLS;
    let mut k = first_rtol(target);
    let mut loose = pilot.run(n0, decade(k + 1), "time")?;
    let mut tight = pilot.run(n0, decade(k), "time")?;
    let scales: Vec<f64> = columns(&tight, &pilot.skip).iter().map(|c| scale(&c.values)).collect();
    let relative = |d: Vec<f64>, scales: &[f64]| -> Vec<f64> {
        d.iter().zip(scales).map(|(d, s)| if *s > 0.0 { d / s } else { 0.0 }).collect()
    };
    let mut tau = pilot.differences(&loose, n0, &tight, n0)?;
    while relative(tau.clone(), &scales).iter().any(|&e| TIME_SAFETY * e > TIME_SHARE * target) {
        if k <= TIGHTEST_RTOL {
            return Err(fail(format!(
                "the time error does not fall to {} of the target even at rtol 1e{k}: ask for less accuracy",
                number(TIME_SHARE)
            )));
        }
        k -= 1;
        loose = std::mem::replace(&mut tight, pilot.run(n0, decade(k), "time")?);
        tau = pilot.differences(&loose, n0, &tight, n0)?;
    }

    // Space: meshes N0, 3 N0, 9 N0 at rtol / 10, finer while the differences give no estimate.
    let (rtol, space_rtol) = (decade(k), decade(k - 1));
    let mut meshes = vec![(n0, pilot.run(n0, space_rtol, "space")?)];
    let eta = pilot.differences(&tight, n0, &meshes[0].1, n0)?;
    for n in [REFINE * n0, REFINE * REFINE * n0] {
        meshes.push((n, pilot.run(n, space_rtol, "space")?));
    }
    loop {
        let k = meshes.len();
        let (finest_cells, finest) = (meshes[k - 1].0, &meshes[k - 1].1);
        let (a, b) = (&meshes[k - 3], &meshes[k - 2]);
        let d1 = pilot.differences(&a.1, a.0, &b.1, b.0)?;
        let d2 = pilot.differences(&b.1, b.0, finest, finest_cells)?;
        let c = columns(finest, &pilot.skip);
        let scales: Vec<f64> = c.iter().map(|c| scale(&c.values)).collect();
        let spaces: Vec<Space> = (0..c.len()).map(|i| Space::from(d1[i], d2[i], eta[i], finest_cells)).collect();
        let fits = |n: usize, time: &[f64]| {
            (0..c.len()).all(|i| {
                scales[i] == 0.0 || spaces[i].at(n).is_some_and(|s| s + TIME_SAFETY * time[i] <= target * scales[i])
            })
        };
        let chosen = round_meshes(n0).take_while(|&n| n <= MAX_CELLS).find(|&n| fits(n, &tau));
        let finer = REFINE * finest_cells;
        match chosen {
            Some(n) if n <= REACH * finest_cells || finer > MAX_PILOT_CELLS => {
                // The finest pilot run, already paid for, serves when it is at least as fine and
                // meets the target at its own rtol (rtol / 10, whose time error eta bounds).
                let reuse = n <= finest_cells && sampled.is_none() && fits(finest_cells, &eta);
                let (n, rtol, time) = if reuse { (finest_cells, space_rtol, &eta) } else { (n, rtol, &tau) };
                let estimates = c
                    .iter()
                    .enumerate()
                    .map(|(i, col)| {
                        let (space, time) = (spaces[i].at(n).unwrap_or(0.0), TIME_SAFETY * time[i]);
                        ColumnEstimate {
                            model: scene.models[col.model].name(),
                            file: col.file,
                            column: col.name.clone(),
                            scale: scales[i],
                            space,
                            time,
                            fraction: if scales[i] > 0.0 { (space + time) / scales[i] } else { 0.0 },
                            order: spaces[i].order(),
                        }
                    })
                    .collect();
                let mut chosen_scene = scene.clone();
                chosen_scene.cells = n;
                chosen_scene.solver.tolerances.rtol = rtol;
                chosen_scene.solver.tolerances.atol = scaled_atol(rtol, pilot.atol_ratio);
                let run = reuse.then(|| meshes.swap_remove(k - 1).1);
                return Ok(Choice { scene: chosen_scene, target, pilot: pilot.runs, estimates, run });
            }
            _ if finer <= MAX_PILOT_CELLS => meshes.push((finer, pilot.run(finer, space_rtol, "space")?)),
            _ => {
                let worst = (0..c.len())
                    .filter(|&i| scales[i] > 0.0)
                    .max_by(|&i, &j| {
                        let e = |i: usize| spaces[i].at(MAX_CELLS).unwrap_or(f64::INFINITY) / scales[i];
                        e(i).total_cmp(&e(j))
                    })
                    .map(|i| format!(" ({} {} {})", scene.models[c[i].model].name(), c[i].file, c[i].name))
                    .unwrap_or_default();
                return Err(fail(format!(
                    "the pilot up to {finest_cells} cells cannot vouch for {} within {MAX_CELLS} cells{worst}: ask for less accuracy, or run with --cells and --rtol",
                    number(target)
                )));
            }
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn round_meshes_are_round_and_increasing() {
        let m: Vec<usize> = round_meshes(PILOT_CELLS).take(12).collect();
        assert_eq!(m, [20, 25, 30, 40, 50, 60, 80, 100, 150, 200, 250, 300]);
        assert_eq!((first_rtol(1e-3), first_rtol(3e-3), first_rtol(0.5)), (-4, -4, -3));
        assert_eq!(decade(-6), 1e-6);
    }

    /// A pure power law u = u* + C h^p on the triple: the estimate at the finest mesh is the
    /// safety factor times the true error, and it scales with h^p.
    #[test]
    fn the_space_estimate_carries_the_observed_order() {
        let (c, p) = (1e-3, 1.8);
        let e = |n: f64| c * (1.0 / n).powf(p);
        let (d1, d2) = (e(20.0) - e(60.0), e(60.0) - e(180.0));
        let s = Space::from(d1, d2, 0.0, 180);
        assert!((s.order().unwrap() - p).abs() < 1e-12);
        for n in [180, 400, 1600] {
            let ratio = s.at(n).unwrap() / e(n as f64);
            assert!((ratio - SPACE_SAFETY).abs() < 1e-9, "{n}: {ratio}");
        }
        // Differences at the noise level: a bound at the finest mesh and above, nothing below.
        let s = Space::from(1e-9, 1e-9, 1e-9, 180);
        assert!(s.order().is_none() && s.at(100).is_none());
        assert!((s.at(180).unwrap() - 2.0 * (1e-9 + 4e-9)).abs() < 1e-20);
    }

    #[test]
    fn scale_is_the_range_or_the_magnitude() {
        assert_eq!(scale(&[1.0, 3.0, 2.0]), 2.0);
        assert_eq!(scale(&[-2.0, -2.0]), 2.0);
        assert_eq!(scale(&[0.0, 0.0]), 0.0);
    }
}
