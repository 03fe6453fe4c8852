//! The work-precision benchmark: every solver path over meshes and tolerances, with the plain-C
//! CVODE program and SciPy's BDF on the same discretisation side by side, errors against one
//! converged reference, and the time ratios at equal error.

use crate::analysis::crosscheck::PATHS;
use crate::drive::{run, ModelRun, Status};
use crate::physics::Permeability;
use crate::scene::{JacobianKind, Method, Model, Quantity, Scene};
use std::path::{Path, PathBuf};
use std::time::Instant;

mod floor;
mod report;

pub use floor::{floor, format_floors, Floor};
pub use report::{format_rows, target_report, write_phases, write_rows};

/// What one benchmarked configuration cost and how accurate it was.
#[derive(Debug, Clone, serde::Serialize)]
pub struct BenchRow {
    /// The integrator and its Jacobian (`ida/band`, a peer's name).
    pub solver: String,
    /// The stress law's name.
    pub model: &'static str,
    /// The mesh, in cells.
    pub cells: usize,
    /// The relative tolerance.
    pub rtol: f64,
    /// The absolute tolerance (porosity units).
    pub atol: f64,
    /// Median wall time of the repeats, seconds.
    pub wall_seconds: f64,
    /// Internal steps.
    pub steps: u64,
    /// Residual or right-hand-side evaluations.
    pub rhs_evals: u64,
    /// Jacobian evaluations.
    pub jac_evals: u64,
    /// Linear solver setups (factorisations).
    pub lin_setups: u64,
    /// The total error: max |phi(Z, t) - continuum| over the cell centres at the end of every load
    /// phase (peers: the final time only), against [`continuum`].
    pub error_phi: f64,
    /// |R_c(1, t_end) - continuum| (FIB only).
    pub error_r_c: Option<f64>,
    /// Newton iterations.
    pub nonlin_iters: u64,
    /// The time-integration error: the same against the same mesh at a very tight tolerance.
    pub time_error_phi: f64,
    /// The time-integration error in R_c(1, t_end) (FIB only).
    pub time_error_r_c: Option<f64>,
    /// What the run's counters cost per step at the kernels' floor ([`Floor::per_step`]), seconds.
    pub floor_per_step: Option<f64>,
    /// The same counters per load phase (written to bench_phases.csv).
    #[serde(skip)]
    pub phases: Vec<PhaseCounts>,
}

/// What one load phase of a benchmarked run cost.
#[derive(Debug, Clone, PartialEq, serde::Serialize)]
pub struct PhaseCounts {
    /// The phase's start.
    pub t_start: f64,
    /// The phase's end.
    pub t_end: f64,
    /// Internal steps.
    pub steps: u64,
    /// Residual or right-hand-side evaluations.
    pub rhs_evals: u64,
    /// Jacobian evaluations.
    pub jac_evals: u64,
    /// Linear solver setups.
    pub lin_setups: u64,
}

impl std::fmt::Display for PhaseCounts {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        write!(
            f,
            "t = {}..{}: {} steps, {} rhs, {} jac, {} setups",
            self.t_start, self.t_end, self.steps, self.rhs_evals, self.jac_evals, self.lin_setups
        )
    }
}

/// A reference: profiles at cell centres at the end of every load phase, and R_c(1) at the final
/// time, of one mesh at a very tight tolerance ([`reference`](fn@reference)) or of the continuum ([`continuum`]).
#[derive(Debug, Clone, serde::Serialize, serde::Deserialize)]
pub struct Reference {
    /// The mesh, in cells (0 for the continuum).
    pub cells: usize,
    /// The relative tolerance it was run at.
    pub rtol: f64,
    /// The cell centres of the profiles.
    pub z: Vec<f64>,
    /// One profile per phase end, the last at the final time.
    pub phi: Vec<Vec<f64>>,
    /// R_c(1) at the final time (FIB only).
    pub r_c_end: Option<f64>,
    /// The continuum's error bars: the largest over the profiles, and R_c(1)'s.
    pub phi_err: Option<f64>,
    /// The error bar of `r_c_end`.
    pub r_c_end_err: Option<f64>,
}

/// The two references a run is measured against.
pub struct References<'a> {
    /// The continuum, for the total error.
    pub continuum: &'a Reference,
    /// One per mesh, at the run's mesh.
    pub meshes: &'a [Reference],
}

impl References<'_> {
    /// (total error in phi, in R_c(1); time-integration error in phi, in R_c(1)) of a run on `cells`
    /// with profiles `phi` at `z` and R_c(1) `r_c`.
    pub fn errors(
        &self,
        cells: usize,
        z: &[f64],
        phi: &[Vec<f64>],
        r_c: Option<f64>,
    ) -> (f64, Option<f64>, f64, Option<f64>) {
        let mesh = self.meshes.iter().find(|r| r.cells == cells).expect("a reference for every mesh");
        let diff = |r: &Reference| r_c.zip(r.r_c_end).map(|(a, b)| (a - b).abs());
        (self.continuum.error_phi(z, phi), diff(self.continuum), mesh.error_phi(z, phi), diff(mesh))
    }
}

impl Reference {
    /// Profile k at z, by linear interpolation between its (finer) cell centres.
    fn phi_at(&self, k: usize, z: f64) -> f64 {
        let i = self.z.partition_point(|&zi| zi <= z).clamp(1, self.z.len() - 1);
        let w = (z - self.z[i - 1]) / (self.z[i] - self.z[i - 1]);
        (1.0 - w) * self.phi[k][i - 1] + w * self.phi[k][i]
    }

    /// The largest error of profiles ending at the reference's last (the peers give only the last).
    fn error_phi(&self, z: &[f64], profiles: &[Vec<f64>]) -> f64 {
        let offset = self.phi.len() - profiles.len();
        let mut e = 0.0_f64;
        for (k, phi) in profiles.iter().enumerate() {
            for (&z, &p) in z.iter().zip(phi) {
                e = e.max((p - self.phi_at(offset + k, z)).abs());
            }
        }
        e
    }
}

/// The benchmark scene: the final state only, as probes (R_c at Z = 1) and the phi profile.
fn bench_scene(scene: &Scene, model: Model, cells: usize, rtol: f64, atol: f64, path: (Method, JacobianKind)) -> Scene {
    let mut s = scene.clone();
    s.models = vec![model];
    s.cells = cells;
    s.solver.tolerances.rtol = rtol;
    s.solver.tolerances.atol = atol;
    (s.solver.method, s.solver.jacobian) = path;
    s.output.times = s.load.as_ref().map(|l| l.phases().iter().map(|p| p.t_end).collect());
    s.output.fields = vec![Quantity::Phi];
    s.output.probes = vec![1.0];
    s.output.probe_fields = vec![Quantity::RC];
    s.output.averages = false;
    s
}

/// Z at cell centres, the profiles there at the phase ends, R_c(1) at the final time, with the run's
/// statistics and time.
struct Outcome {
    z: Vec<f64>,
    phi: Vec<Vec<f64>>,
    r_c_end: Option<f64>,
    wall: f64,
    stats: crate::sundials::Statistics,
    phases: Vec<PhaseCounts>,
}

fn run_once(scene: &Scene) -> Option<Outcome> {
    let started = Instant::now();
    let results = run(scene);
    let wall = started.elapsed().as_secs_f64();
    let m = results.models.into_iter().next()?;
    if m.status != Status::Completed {
        return None;
    }
    let (z, profiles, r_c_end) = profiles(&m, scene.cells)?;
    let phases = m
        .phases
        .iter()
        .map(|p| PhaseCounts {
            t_start: p.t_start,
            t_end: p.t_end,
            steps: p.statistics.steps,
            rhs_evals: p.statistics.rhs_evals,
            jac_evals: p.statistics.jac_evals,
            lin_setups: p.statistics.lin_setups,
        })
        .collect();
    Some(Outcome { z, phi: profiles, r_c_end, wall, stats: m.total, phases })
}

/// Z at the cell centres, the phi profiles there at the output times, and R_c(1) at the last.
type Profiles = (Vec<f64>, Vec<Vec<f64>>, Option<f64>);

/// The [`Profiles`] of a run of [`bench_scene`] on `cells` cells; with `suffix` "_err", their error
/// bars instead.
fn profiles_of(m: &ModelRun, cells: usize, suffix: &str) -> Option<Profiles> {
    let fields = m.fields.as_ref()?;
    let (z, phi) = (fields.column("Z")?, fields.column(&format!("phi{suffix}"))?);
    // Each time is a block of N + 2 points; keep the cell centres (drop Z = 0 and Z = 1).
    let block = cells + 2;
    let profiles = phi.chunks(block).map(|b| b[1..block - 1].to_vec()).collect();
    let r_c_end = m.probes.as_ref().and_then(|p| p.column(&format!("R_c{suffix}"))).and_then(|c| c.last().copied());
    Some((z[1..block - 1].to_vec(), profiles, r_c_end))
}

fn profiles(m: &ModelRun, cells: usize) -> Option<Profiles> {
    profiles_of(m, cells, "")
}

/// The reference `kind` for `model` at `cells` and `rtol`: from the cache in `dir` when its key
/// matches, else computed by `compute` (on the bench scene, IDA, band) and cached.
fn cached(
    kind: &str,
    scene: &Scene,
    model: Model,
    (cells, rtol): (usize, f64),
    dir: &Path,
    compute: impl FnOnce(&Scene) -> Option<Reference>,
) -> Option<Reference> {
    let atol = rtol * scene.solver.tolerances.atol / scene.solver.tolerances.rtol;
    let key = format!("{}\n{}\n{cells}\n{rtol:e}\n{atol:e}", scene.source, model.name());
    let path = dir.join(format!("{kind}-{}-{:016x}.json", model.file_prefix(), crate::output::fnv1a(&key)));
    if let Some(cached) = std::fs::read_to_string(&path).ok().and_then(|t| serde_json::from_str(&t).ok()) {
        return Some(cached);
    }
    let r = compute(&bench_scene(scene, model, cells, rtol, atol, (Method::Ida, JacobianKind::Band)))?;
    let _ = crate::table::write_atomic(&path, |w| serde_json::to_writer(w, &r).map_err(std::io::Error::other));
    Some(r)
}

/// The time-integration reference for `model` on `cells` cells: the same mesh at `rtol` (cached).
pub fn reference(scene: &Scene, model: Model, cells: usize, rtol: f64, dir: &Path) -> Option<Reference> {
    cached("reference", scene, model, (cells, rtol), dir, |s| {
        let outcome = run_once(s)?;
        let (z, phi, r_c_end) = (outcome.z, outcome.phi, outcome.r_c_end);
        Some(Reference { cells, rtol, z, phi, r_c_end, phi_err: None, r_c_end_err: None })
    })
}

/// The continuum reference for `model`: a reference run ([`crate::analysis::convergence::reference`],
/// Richardson with the observed order from meshes cells/8 to `cells`, which is made a multiple of 8)
/// at `rtol` (cached).
pub fn continuum(scene: &Scene, model: Model, cells: usize, rtol: f64, dir: &Path) -> Option<Reference> {
    let cells = cells.div_ceil(8).max(2) * 8;
    cached("continuum", scene, model, (cells, rtol), dir, |s| {
        let (results, _, failed) = crate::analysis::convergence::reference(s, &Default::default(), |_| {});
        if !failed.is_empty() {
            return None;
        }
        let m = results.models.first().filter(|m| m.status == Status::Completed)?;
        let (z, phi, r_c_end) = profiles(m, cells)?;
        let (_, bars, r_c_end_err) = profiles_of(m, cells, "_err")?;
        let phi_err = Some(bars.iter().flatten().copied().fold(0.0, f64::max));
        Some(Reference { cells, rtol, z, phi, r_c_end, phi_err, r_c_end_err })
    })
}

/// The median of `v` (the upper one of an even count; NaN for none).
pub fn median(mut v: Vec<f64>) -> f64 {
    v.sort_by(f64::total_cmp);
    v.get(v.len() / 2).copied().unwrap_or(f64::NAN)
}

/// Run every path at every (cells, rtol) `repeat` times.
pub fn bench_paths(
    scene: &Scene,
    model: Model,
    cells: &[usize],
    rtols: &[f64],
    repeat: usize,
    references: &References,
    mut progress: impl FnMut(&str),
) -> Vec<BenchRow> {
    let atol_ratio = scene.solver.tolerances.atol / scene.solver.tolerances.rtol;
    let mut rows = Vec::new();
    for &path in &PATHS {
        for &n in cells {
            for &rtol in rtols {
                let s = bench_scene(scene, model, n, rtol, rtol * atol_ratio, path);
                let outcomes: Vec<Outcome> = (0..repeat.max(1)).filter_map(|_| run_once(&s)).collect();
                let label = format!("{}/{}", path.0.name(), path.1.name());
                progress(&format!("{label} {} {n} cells rtol {rtol:e}", model.name()));
                let Some(first) = outcomes.first() else { continue };
                let (error_phi, error_r_c, time_error_phi, time_error_r_c) =
                    references.errors(n, &first.z, &first.phi, first.r_c_end);
                rows.push(BenchRow {
                    solver: format!("tendon {label}"),
                    model: model.name(),
                    cells: n,
                    rtol,
                    atol: rtol * atol_ratio,
                    wall_seconds: median(outcomes.iter().map(|o| o.wall).collect()),
                    steps: first.stats.steps,
                    rhs_evals: first.stats.rhs_evals,
                    jac_evals: first.stats.jac_evals,
                    lin_setups: first.stats.lin_setups,
                    error_phi,
                    error_r_c,
                    nonlin_iters: first.stats.nonlin_iters,
                    time_error_phi,
                    time_error_r_c,
                    floor_per_step: None,
                    phases: first.phases.clone(),
                });
            }
        }
    }
    rows
}

/// Why the peers cannot run this scene, if they cannot: they implement the paper's FIB load-unload
/// problem (t1 = 3, t2 = 21, base parameters) and nothing else.
pub fn peers_unsupported(scene: &Scene) -> Option<String> {
    let m = &scene.material;
    let paper_material = (m.c_f, m.theta_0, m.nu, m.phi_0) == (0.64, 0.29, 0.3, 0.55)
        && (m.e_m - 0.01).abs() < 1e-12
        && m.permeability == Permeability::KozenyCarman { phi_0: 0.55 };
    let paper_load = matches!(scene.load.as_ref().and_then(|l| l.load_unload()), Some((s_star, t1, t2))
        if (s_star - 0.069 / 2.8).abs() < 1e-12 && t1 == 3.0 && t2 == 21.0);
    (!(paper_material && paper_load))
        .then(|| "the peers implement only the paper's FIB load-unload scene (t1 = 3, t2 = 21, base parameters)".into())
}

/// Which error a comparison uses.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Measure {
    /// Against the continuum value: what a user of the result gets.
    Total,
    /// Against the same mesh at a very tight tolerance: what an integrator comparison needs.
    Time,
}

impl Measure {
    /// Both measures, in the report's order.
    pub const ALL: [Measure; 2] = [Measure::Total, Measure::Time];

    /// The row's error in R_c(1, t_end) and in phi by this measure.
    pub fn r_c(self, row: &BenchRow) -> Option<f64> {
        match self {
            Measure::Total => row.error_r_c,
            Measure::Time => row.time_error_r_c,
        }
    }

    /// The row's error in phi by this measure.
    pub fn phi(self, row: &BenchRow) -> f64 {
        match self {
            Measure::Total => row.error_phi,
            Measure::Time => row.time_error_phi,
        }
    }

    /// What the measure is, for a figure's axis.
    pub fn describe(self) -> &'static str {
        match self {
            Measure::Total => "total error (against the continuum value)",
            Measure::Time => "time-integration error (against the same mesh at a hundredth of the tightest rtol)",
        }
    }

    /// The suffix of its work-precision diagram's file name.
    pub fn file_suffix(self) -> &'static str {
        match self {
            Measure::Total => "",
            Measure::Time => "_time",
        }
    }
}

/// The time a curve needs for `error`, interpolating log(time) against log(error) between the two
/// runs that bracket it; `None` outside the curve's range.
pub fn time_at_error(rows: &[&BenchRow], error: f64, measure: Measure) -> Option<f64> {
    let mut pts: Vec<(f64, f64)> = rows
        .iter()
        .filter_map(|r| measure.r_c(r).filter(|e| *e > 0.0).map(|e| (e.ln(), r.wall_seconds.ln())))
        .collect();
    pts.sort_by(|a, b| a.0.total_cmp(&b.0));
    let x = error.ln();
    pts.windows(2).find(|w| w[0].0 <= x && x <= w[1].0).map(|w| {
        let f = if w[1].0 > w[0].0 { (x - w[0].0) / (w[1].0 - w[0].0) } else { 0.0 };
        (w[0].1 + f * (w[1].1 - w[0].1)).exp()
    })
}

/// The cheapest run of a curve whose error in R_c(1, t_end) is at most `error`.
pub fn cheapest_within<'a>(rows: &[&'a BenchRow], error: f64, measure: Measure) -> Option<&'a BenchRow> {
    rows.iter()
        .copied()
        .filter(|r| measure.r_c(r).is_some_and(|e| e <= error))
        .min_by(|a, b| a.wall_seconds.total_cmp(&b.wall_seconds))
}

/// Where the bench keeps its files.
pub fn default_dir() -> PathBuf {
    PathBuf::from("out/bench")
}

/// What outputs cost: the scene's first model at its own mesh and tolerances with 1000 output times,
/// once asking for one probe (R_c at Z = 1) and once for every field at every point. The steps must be
/// the same (output times never shorten steps); only the sampling work differs.
pub fn output_cost(scene: &Scene, repeat: usize) -> Vec<(String, f64, u64)> {
    let t_end = scene.load.as_ref().map_or(1.0, |l| l.t_end());
    let times: Vec<f64> = (1..=1000).map(|k| t_end * k as f64 / 1000.0).collect();
    let mut base = scene.clone();
    base.models.truncate(1);
    base.output.times = Some(times);
    base.output.averages = false;
    let mut probes_only = base.clone();
    probes_only.output.fields = Vec::new();
    probes_only.output.probes = vec![1.0];
    probes_only.output.probe_fields = vec![Quantity::RC];
    let mut full = base;
    full.output.fields = Quantity::ALL.to_vec();
    full.output.probes = Vec::new();
    let mut rows = Vec::new();
    for (label, s) in
        [("probes only (R_c at Z = 1), 1000 times", probes_only), ("every field at every point, 1000 times", full)]
    {
        let mut walls = Vec::new();
        let mut steps = 0;
        for _ in 0..repeat.max(1) {
            let started = Instant::now();
            let results = run(&s);
            walls.push(started.elapsed().as_secs_f64());
            steps = results.models.first().map_or(0, |m| m.total.steps);
        }
        rows.push((format!("{} {}: {label}", s.models[0].name(), s.cells), median(walls), steps));
    }
    rows
}

/// (wall seconds, error) per solver and mesh for the work-precision diagram of `model` by `measure`:
/// the error in R_c(1, t_end) for a law with fibrils, else in phi.
pub fn work_precision_series(
    rows: &[BenchRow],
    model: Model,
    material: &crate::scene::Material,
    measure: Measure,
) -> Vec<crate::plot::Series> {
    let mut series: Vec<crate::plot::Series> = Vec::new();
    for r in rows.iter().filter(|r| r.model == model.name()) {
        let label = format!("{} ({} cells)", r.solver, r.cells);
        let error = if model.has_fibrils(material) { measure.r_c(r).unwrap_or(measure.phi(r)) } else { measure.phi(r) };
        match series.iter_mut().find(|(l, _)| *l == label) {
            Some((_, points)) => points.push((r.wall_seconds, error)),
            None => series.push((label, vec![(r.wall_seconds, error)])),
        }
    }
    series
}
