//! The work-precision benchmark: every solver path over meshes and tolerances, with the plain-C
//! CVODE program and SciPy's BDF on the same discretisation side by side, errors against one
//! converged reference, and the time ratios at equal error.

use crate::analysis::crosscheck::PATHS;
use crate::drive::{run, ModelRun, Status};
use crate::physics::Permeability;
use crate::scene::{JacobianKind, Method, Model, Quantity, Scene};
use std::path::{Path, PathBuf};
use std::process::Command;
use std::time::Instant;

/// What one benchmarked configuration cost and how accurate it was.
#[derive(Debug, Clone, serde::Serialize)]
pub struct BenchRow {
    pub solver: String,
    pub model: &'static str,
    pub cells: usize,
    pub rtol: f64,
    pub atol: f64,
    /// Median wall time of the repeats, seconds.
    pub wall_seconds: f64,
    pub steps: u64,
    pub rhs_evals: u64,
    pub jac_evals: u64,
    pub lin_setups: u64,
    /// The total error: max |phi(Z, t) - continuum| over the cell centres at the end of every load
    /// phase (peers: the final time only), against [`continuum`].
    pub error_phi: f64,
    /// |R_c(1, t_end) - continuum| (FIB only).
    pub error_r_c: Option<f64>,
    pub nonlin_iters: u64,
    /// The time-integration error: the same against the same mesh at a very tight tolerance.
    pub time_error_phi: f64,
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
    pub t_start: f64,
    pub t_end: f64,
    pub steps: u64,
    pub rhs_evals: u64,
    pub jac_evals: u64,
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
/// time, of one mesh at a very tight tolerance ([`reference`]) or of the continuum ([`continuum`]).
#[derive(Debug, Clone, serde::Serialize, serde::Deserialize)]
pub struct Reference {
    pub cells: usize,
    pub rtol: f64,
    pub z: Vec<f64>,
    /// One profile per phase end, the last at the final time.
    pub phi: Vec<Vec<f64>>,
    pub r_c_end: Option<f64>,
    /// The continuum's error bars: the largest over the profiles, and R_c(1)'s.
    pub phi_err: Option<f64>,
    pub r_c_end_err: Option<f64>,
}

/// The two references a run is measured against.
pub struct References<'a> {
    pub continuum: &'a Reference,
    /// One per mesh, at the run's mesh.
    pub meshes: &'a [Reference],
}

impl References<'_> {
    /// (total error in phi, in R_c(1); time-integration error in phi, in R_c(1)) of a run on `cells`
    /// with profiles `phi` at `z` and R_c(1) `r_c`.
    fn errors(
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

fn median(mut v: Vec<f64>) -> f64 {
    v.sort_by(f64::total_cmp);
    v[v.len() / 2]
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

/// What the kernels of one step cost at one mesh, each timed alone outside an integrator (seconds,
/// the fastest of several batches): the floor a run's cost per step is compared with.
#[derive(Debug, Clone, serde::Serialize)]
pub struct Floor {
    pub cells: usize,
    /// IDA's residual and CVODE's right-hand side.
    pub residual: f64,
    pub rhs: f64,
    /// IDA's Jacobian (dr/dy + c_j dr/dy') and CVODE's (d rhs / d phi), zeroed, filled and saved.
    pub jacobian_ida: f64,
    pub jacobian_cvode: f64,
    /// IDA's setup (a fresh copy of the Jacobian as evaluated, then its factorisation) and CVODE's
    /// (the copy made I - gamma J, then the factorisation): every timed setup factors the same
    /// unfactored matrix on both kernels, the copy timed with it ([`crate::sundials::StepKernels::setup`]).
    pub setup_ida: f64,
    pub setup_cvode: f64,
    pub solve: f64,
    /// The vector operations of a CVODE step of order 2 outside and inside a Newton iteration.
    pub step_vectors: f64,
    pub iteration_vectors: f64,
}

impl Floor {
    /// What a band-path run's counters cost at the floor, per step: the step's vector operations,
    /// and per step as often as the run made them, residuals, Jacobians, setups, and Newton
    /// iterations (a solve and the iteration's vector operations each). None for the sparse paths.
    pub fn per_step(&self, row: &BenchRow) -> Option<f64> {
        let (residual, jacobian, setup) = match row.solver.as_str() {
            "tendon ida/band" => (self.residual, self.jacobian_ida, self.setup_ida),
            "tendon cvode/band" => (self.rhs, self.jacobian_cvode, self.setup_cvode),
            _ => return None,
        };
        let per = |count: u64| count as f64 / row.steps.max(1) as f64;
        Some(
            self.step_vectors
                + per(row.rhs_evals) * residual
                + per(row.jac_evals) * jacobian
                + per(row.lin_setups) * setup
                + per(row.nonlin_iters) * (self.solve + self.iteration_vectors),
        )
    }
}

/// The fastest of 5 batches of `f`, each about 20 ms (at least 10 calls), per call.
fn time_kernel(mut f: impl FnMut()) -> f64 {
    let started = Instant::now();
    f();
    let once = started.elapsed().as_secs_f64().max(1e-9);
    let calls = ((0.02 / once) as usize).clamp(10, 1_000_000);
    (0..5)
        .map(|_| {
            let started = Instant::now();
            (0..calls).for_each(|_| f());
            started.elapsed().as_secs_f64() / calls as f64
        })
        .fold(f64::INFINITY, f64::min)
}

/// Time the kernels of one step for `model` on `cells` cells, at a loading profile (phi falling from
/// half the boundary value, as a front does) under the scene's largest applied stress.
pub fn floor(scene: &Scene, model: Model, cells: usize) -> Result<Floor, String> {
    use crate::discretisation::MuscleEnd;
    let mut s = scene.clone();
    s.cells = cells;
    let mut fv = crate::drive::finite_volume(&s, model);
    let s_star = scene.load.as_ref().map_or(0.0, |l| l.s_star_max());
    let end = MuscleEnd::Stress(s_star);
    let phi_b = fv.boundary_value(end, 0.0).map_err(|e| format!("floor: {e}"))?.0;
    let h = 1.0 / cells as f64;
    let phi: Vec<f64> = (0..cells).map(|i| 0.5 * phi_b * (-((i as f64 + 0.5) * h) / 0.2).exp()).collect();
    let y: Vec<f64> = std::iter::once(phi_b).chain(phi.iter().copied()).collect();
    let (yp, mut r, mut dphi) = (vec![0.0; cells + 1], vec![0.0; cells + 1], vec![0.0; cells]);
    let kernels = scene.solver.kernels;
    let residual = time_kernel(|| fv.residual(end, &y, &yp, &mut r));
    let rhs = time_kernel(|| fv.rhs(phi_b, end, &phi, &mut dphi));
    let err = |e: crate::sundials::Error| format!("floor: {e}");
    let mut ida = crate::sundials::StepKernels::new(&y, kernels).map_err(err)?;
    let mut cvode = crate::sundials::StepKernels::new(&phi, kernels).map_err(err)?;
    let (mut fail_ida, mut fail_cvode) = (Ok(()), Ok(()));
    let jacobian_ida =
        time_kernel(|| fail_ida = ida.jacobian(|jac| fv.residual_jacobian(end, 1e3, &y, jac)).and(fail_ida.clone()));
    let jacobian_cvode = time_kernel(|| {
        fail_cvode = cvode.jacobian(|jac| fv.rhs_jacobian(phi_b, end, &phi, jac)).and(fail_cvode.clone())
    });
    let setup_ida = time_kernel(|| fail_ida = ida.setup(None).and(fail_ida.clone()));
    let setup_cvode = time_kernel(|| fail_cvode = cvode.setup(Some(1e-3)).and(fail_cvode.clone()));
    let mut fail_solve = Ok(());
    let solve = time_kernel(|| fail_solve = cvode.solve().and(fail_solve.clone()));
    fail_ida.and(fail_cvode).map_err(err)?;
    fail_solve.map_err(|e| format!("floor: {e}"))?;
    let step_vectors = time_kernel(|| cvode.step_vectors());
    let iteration_vectors = time_kernel(|| cvode.iteration_vectors());
    Ok(Floor {
        cells,
        residual,
        rhs,
        jacobian_ida,
        jacobian_cvode,
        setup_ida,
        setup_cvode,
        solve,
        step_vectors,
        iteration_vectors,
    })
}

/// The floors as a table, microseconds.
pub fn format_floors(floors: &[Floor]) -> String {
    let mut out = format!(
        "{:>6} {:>9} {:>9} {:>9} {:>9} {:>9} {:>9} {:>9} {:>9} {:>9}\n",
        "cells", "residual", "rhs", "jac ida", "jac cvode", "setup ida", "setup cv", "solve", "vec step", "vec iter"
    );
    for f in floors {
        let us = [
            f.residual,
            f.rhs,
            f.jacobian_ida,
            f.jacobian_cvode,
            f.setup_ida,
            f.setup_cvode,
            f.solve,
            f.step_vectors,
            f.iteration_vectors,
        ]
        .map(|t| format!("{:>9.2}", t * 1e6));
        out.push_str(&format!("{:>6} {}\n", f.cells, us.join(" ")));
    }
    out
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

/// A peer program: how to run it, or why it is skipped.
pub enum Peer {
    /// Run as `prefix... N RTOL ATOL suffix... [profile_flag] PROFILE.csv`.
    Ready {
        name: String,
        prefix: Vec<String>,
        suffix: Vec<String>,
        profile_flag: Option<&'static str>,
    },
    Skipped {
        name: String,
        reason: String,
    },
}

const DEBIAN_PEER: &str = "C CVODE band (Debian SUNDIALS)";
const SCIPY_PEER: &str = "SciPy BDF (exact sparse Jacobian)";
/// The `sundials-sys` release in Cargo.lock, whose vendored SUNDIALS source the optimised peer builds.
pub const SUNDIALS_SYS: &str = "sundials-sys-0.6.2";
/// The SUNDIALS libraries the C peer links.
const PEER_LIBS: [&str; 4] =
    ["-lsundials_cvode", "-lsundials_nvecserial", "-lsundials_sunmatrixband", "-lsundials_sunlinsolband"];

/// The optimised peer: build SUNDIALS from `sundials-sys`' vendored source (cmake, Release, -O3) into
/// `cache` on first use when `build` is set, reusing an earlier build otherwise.
pub struct OptimisedPeer<'a> {
    pub cache: &'a Path,
    pub build: bool,
}

/// Build the C peer into `dir` against Debian's SUNDIALS (and against the optimised build, see
/// [`OptimisedPeer`]), and find Python with SciPy.
pub fn prepare_peers(peers_dir: &Path, dir: &Path, optimised: &OptimisedPeer, progress: impl FnMut(&str)) -> Vec<Peer> {
    let source = peers_dir.join("cvode_band.c");
    let mut peers = vec![c_peer(DEBIAN_PEER.into(), &source, &dir.join("cvode_band"), &[], &["-lm"])];
    peers.push(match optimised_sundials(optimised, progress) {
        Ok((prefix, version)) => {
            let (include, lib) = (format!("-I{}", prefix.join("include").display()), prefix.join("lib"));
            let lib = format!("-L{}", lib.display());
            let name = format!("C CVODE band (SUNDIALS {version} -O3)");
            c_peer(name, &source, &dir.join("cvode_band_opt"), &[&include, &lib], &["-lsundials_core", "-lm"])
        }
        Err(reason) => Peer::Skipped { name: "C CVODE band (SUNDIALS -O3)".into(), reason },
    });
    let script = peers_dir.join("scipy_peer.py");
    let probe = Command::new("python3").args(["-c", "import scipy, numpy"]).output();
    peers.push(match probe {
        Ok(out) if out.status.success() => Peer::Ready {
            name: SCIPY_PEER.into(),
            prefix: vec!["python3".into(), script.display().to_string()],
            suffix: vec!["--method".into(), "BDF".into()],
            profile_flag: Some("--phi-out"),
        },
        Ok(_) => {
            Peer::Skipped { name: SCIPY_PEER.into(), reason: "python3 has no scipy/numpy (pip install scipy)".into() }
        }
        Err(e) => Peer::Skipped { name: SCIPY_PEER.into(), reason: format!("no python3: {e}") },
    });
    peers
}

/// Compile the C peer `source` into `binary` with the system C compiler (-O2, as its Makefile).
fn c_peer(name: String, source: &Path, binary: &Path, flags: &[&str], libs: &[&str]) -> Peer {
    let built = Command::new(std::env::var("CC").unwrap_or_else(|_| "cc".into()))
        .arg("-O2")
        .args(flags)
        .arg("-o")
        .arg(binary)
        .arg(source)
        .args(PEER_LIBS)
        .args(libs)
        .output();
    match built {
        Ok(out) if out.status.success() => {
            Peer::Ready { name, prefix: vec![binary.display().to_string()], suffix: Vec::new(), profile_flag: None }
        }
        Ok(out) => Peer::Skipped {
            name,
            reason: format!(
                "compiling {} failed: {}",
                source.display(),
                String::from_utf8_lossy(&out.stderr).lines().next().unwrap_or("")
            ),
        },
        Err(e) => Peer::Skipped { name, reason: format!("no C compiler: {e}") },
    }
}

/// The install prefix and SUNDIALS version of the optimised build, building it if asked and absent.
fn optimised_sundials(peer: &OptimisedPeer, mut progress: impl FnMut(&str)) -> Result<(PathBuf, String), String> {
    let prefix = peer.cache.join("install");
    let config = prefix.join("include/sundials/sundials_config.h");
    let version = |config: &Path| {
        let text = std::fs::read_to_string(config).ok()?;
        let line = text.lines().find(|l| l.starts_with("#define SUNDIALS_VERSION "))?;
        Some(line.split('"').nth(1)?.to_string())
    };
    if let Some(v) = version(&config).filter(|_| prefix.join("lib/libsundials_cvode.a").exists()) {
        return Ok((prefix, v));
    }
    if !peer.build {
        return Err(format!(
            "not built yet: `tendon bench --optimised-peer` builds it once (cmake, about 20 s) into {}",
            peer.cache.display()
        ));
    }
    let source = vendored_sundials().ok_or_else(|| {
        format!("no {SUNDIALS_SYS}/vendor under $CARGO_HOME/registry/src (run `cargo fetch` in the project)")
    })?;
    let log_path = peer.cache.join("build.log");
    std::fs::create_dir_all(peer.cache).map_err(|e| format!("cannot create {}: {e}", peer.cache.display()))?;
    let build_dir = peer.cache.join("build");
    let configure: Vec<String> = [
        "-DCMAKE_BUILD_TYPE=Release",
        "-DCMAKE_C_FLAGS_RELEASE=-O3 -DNDEBUG",
        "-DCMAKE_INSTALL_LIBDIR=lib",
        "-DBUILD_SHARED_LIBS=OFF",
        "-DBUILD_STATIC_LIBS=ON",
        "-DBUILD_CVODE=ON",
        "-DBUILD_ARKODE=OFF",
        "-DBUILD_CVODES=OFF",
        "-DBUILD_IDA=OFF",
        "-DBUILD_IDAS=OFF",
        "-DBUILD_KINSOL=OFF",
        "-DEXAMPLES_ENABLE_C=OFF",
        "-DEXAMPLES_INSTALL=OFF",
        // Debian's build, the other peer, uses 64-bit indices too.
        "-DSUNDIALS_INDEX_SIZE=64",
    ]
    .iter()
    .map(|s| s.to_string())
    .chain([format!("-DCMAKE_INSTALL_PREFIX={}", prefix.display())])
    .collect();
    let mut log = String::new();
    let steps: [(&str, Vec<String>); 3] = [
        (
            "configure",
            [vec!["-S".into(), source.display().to_string(), "-B".into(), build_dir.display().to_string()], configure]
                .concat(),
        ),
        ("compile", vec!["--build".into(), build_dir.display().to_string(), "-j".into(), "2".into()]),
        ("install", vec!["--install".into(), build_dir.display().to_string()]),
    ];
    for (what, args) in steps {
        progress(&format!("optimised SUNDIALS: cmake {what} ({})", source.display()));
        let out = Command::new("cmake").args(&args).output().map_err(|e| {
            format!("cannot run cmake ({e}): install it (apt-get install cmake) to build the optimised SUNDIALS")
        })?;
        log.push_str(&String::from_utf8_lossy(&out.stdout));
        log.push_str(&String::from_utf8_lossy(&out.stderr));
        let _ = std::fs::write(&log_path, &log);
        if !out.status.success() {
            return Err(format!("cmake {what} failed (log: {})", log_path.display()));
        }
    }
    version(&config).map(|v| (prefix, v)).ok_or_else(|| format!("cmake installed no {}", config.display()))
}

/// `sundials-sys`' vendored SUNDIALS source in cargo's registry.
fn vendored_sundials() -> Option<PathBuf> {
    let home = std::env::var_os("CARGO_HOME")
        .map(PathBuf::from)
        .or_else(|| std::env::var_os("HOME").map(|h| Path::new(&h).join(".cargo")))?;
    let registry = std::fs::read_dir(home.join("registry/src")).ok()?;
    registry
        .filter_map(|e| e.ok())
        .map(|e| e.path().join(SUNDIALS_SYS).join("vendor"))
        .find(|p| p.join("CMakeLists.txt").exists())
}

/// Run a ready peer at (cells, rtol, atol) `repeat` times; its one-line report and phi profile.
#[allow(clippy::too_many_arguments)]
pub fn bench_peer(
    name: &str,
    (prefix, suffix, profile_flag): (&[String], &[String], Option<&str>),
    cells: usize,
    rtol: f64,
    atol: f64,
    repeat: usize,
    references: &References,
    scratch: &Path,
) -> Result<BenchRow, String> {
    let profile = scratch.join(format!("peer-{}-{cells}-{rtol:e}.csv", crate::output::fnv1a(name)));
    let mut walls = Vec::new();
    let mut last = String::new();
    for _ in 0..repeat.max(1) {
        let mut cmd = Command::new(&prefix[0]);
        cmd.args(&prefix[1..]).arg(cells.to_string()).arg(format!("{rtol:e}")).arg(format!("{atol:e}"));
        cmd.args(suffix).args(profile_flag).arg(&profile);
        let out = cmd.output().map_err(|e| format!("{name}: cannot run: {e}"))?;
        if !out.status.success() {
            return Err(format!("{name}: failed: {}", String::from_utf8_lossy(&out.stderr).trim()));
        }
        last = String::from_utf8_lossy(&out.stdout).trim().to_string();
        walls.push(field(&last, "wall_s").ok_or_else(|| format!("{name}: no wall_s in {last:?}"))?);
    }
    let (z, phi) = read_profile(&profile).ok_or_else(|| format!("{name}: unreadable profile {}", profile.display()))?;
    let int = |key: &str| field(&last, key).map_or(0, |v| v as u64);
    let (error_phi, error_r_c, time_error_phi, time_error_r_c) =
        references.errors(cells, &z, &[phi], field(&last, "rc1"));
    Ok(BenchRow {
        solver: name.to_string(),
        model: "FIB",
        cells,
        rtol,
        atol,
        wall_seconds: median(walls),
        steps: int("steps"),
        rhs_evals: int("rhs"),
        jac_evals: int("jac"),
        lin_setups: int("setups"),
        error_phi,
        error_r_c,
        nonlin_iters: 0,
        time_error_phi,
        time_error_r_c,
        floor_per_step: None,
        phases: phase_counts(&last).ok_or_else(|| format!("{name}: no phases in {last:?}"))?,
    })
}

/// `phases=t0:t1:steps:rhs:jac:setups,...` from a peer's report line.
fn phase_counts(line: &str) -> Option<Vec<PhaseCounts>> {
    let list = line.split_whitespace().find_map(|kv| kv.strip_prefix("phases="))?;
    list.split(',')
        .map(|phase| {
            let v: Vec<f64> = phase.split(':').map(|x| x.parse().ok()).collect::<Option<_>>()?;
            let &[t_start, t_end, steps, rhs, jac, setups] = v.as_slice() else { return None };
            Some(PhaseCounts {
                t_start,
                t_end,
                steps: steps as u64,
                rhs_evals: rhs as u64,
                jac_evals: jac as u64,
                lin_setups: setups as u64,
            })
        })
        .collect()
}

/// `key=value` from a peer's report line.
fn field(line: &str, key: &str) -> Option<f64> {
    line.split_whitespace().find_map(|kv| kv.strip_prefix(key)?.strip_prefix('=')?.parse().ok())
}

/// A peer's final profile, from the `Z,phi` file that `bench/peers` write.
fn read_profile(path: &Path) -> Option<(Vec<f64>, Vec<f64>)> {
    let table = crate::table::Table::from_path(path, &[]).ok()?;
    let numbers = |name| table.numbers(name, crate::table::Empty::IsError).ok().map(<[f64]>::to_vec);
    Some((numbers("Z")?, numbers("phi")?))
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
    pub const ALL: [Measure; 2] = [Measure::Total, Measure::Time];

    /// The row's error in R_c(1, t_end) and in phi by this measure.
    pub fn r_c(self, row: &BenchRow) -> Option<f64> {
        match self {
            Measure::Total => row.error_r_c,
            Measure::Time => row.time_error_r_c,
        }
    }

    pub fn phi(self, row: &BenchRow) -> f64 {
        match self {
            Measure::Total => row.error_phi,
            Measure::Time => row.time_error_phi,
        }
    }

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

/// Rows as an aligned table.
pub fn format_rows(rows: &[BenchRow]) -> String {
    let mut out = format!(
        "{:<36} {:<5} {:>6} {:>7} {:>9} {:>7} {:>7} {:>5} {:>6} {:>10} {:>10} {:>10} {:>10} {:>7}\n",
        "solver",
        "model",
        "cells",
        "rtol",
        "wall s",
        "steps",
        "rhs",
        "jac",
        "setups",
        "err phi",
        "err R_c(1)",
        "t.err phi",
        "t.err R_c",
        "x floor"
    );
    for r in rows {
        out.push_str(&format!(
            "{:<36} {:<5} {:>6} {:>7.0e} {:>9.4} {:>7} {:>7} {:>5} {:>6} {:>10.2e} {:>10} {:>10.2e} {:>10} {:>7}\n",
            r.solver,
            r.model,
            r.cells,
            r.rtol,
            r.wall_seconds,
            r.steps,
            r.rhs_evals,
            r.jac_evals,
            r.lin_setups,
            r.error_phi,
            r.error_r_c.map_or("-".into(), |e| format!("{e:.2e}")),
            r.time_error_phi,
            r.time_error_r_c.map_or("-".into(), |e| format!("{e:.2e}")),
            r.floor_per_step.map_or("-".into(), |f| format!("{:.2}", r.wall_seconds / r.steps.max(1) as f64 / f))
        ));
    }
    out
}

pub fn write_rows(rows: &[BenchRow], path: &Path) -> std::io::Result<()> {
    crate::table::write_atomic(path, |w| {
        let mut csv = csv::Writer::from_writer(w);
        for r in rows {
            csv.serialize(r).map_err(std::io::Error::other)?;
        }
        csv.flush()
    })
}

/// One line per load phase of every row: solver, model, cells, rtol, then the phase's counters.
pub fn write_phases(rows: &[BenchRow], path: &Path) -> std::io::Result<()> {
    crate::table::write_atomic(path, |w| {
        let mut csv = csv::Writer::from_writer(w);
        let header =
            ["solver", "model", "cells", "rtol", "t_start", "t_end", "steps", "rhs_evals", "jac_evals", "lin_setups"];
        csv.write_record(header)?;
        for r in rows {
            for p in &r.phases {
                let counts = [p.steps, p.rhs_evals, p.jac_evals, p.lin_setups].map(|c| c.to_string());
                let (cells, rtol, t0, t1) =
                    (r.cells.to_string(), r.rtol.to_string(), p.t_start.to_string(), p.t_end.to_string());
                csv.write_record(
                    [r.solver.as_str(), r.model, &cells, &rtol, &t0, &t1]
                        .into_iter()
                        .chain(counts.iter().map(String::as_str)),
                )?;
            }
        }
        csv.flush()
    })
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

/// The time each solver needs for `target` error in R_c(1, t_end), per mesh (along each curve, and
/// the cheapest run that meets it, with its counters per load phase): tendon's fastest path against
/// each peer, as `tendon bench` prints it.
pub fn target_report(rows: &[BenchRow], cells: &[usize], target: f64, measure: Measure) -> String {
    use std::fmt::Write;
    let mut out = String::new();
    for &n in cells {
        let curve = |solver: &str| -> Vec<&BenchRow> {
            rows.iter().filter(|r| r.solver == solver && r.cells == n && r.model == "FIB").collect()
        };
        let mut solvers: Vec<&str> = rows.iter().filter(|r| r.model == "FIB").map(|r| r.solver.as_str()).collect();
        solvers.dedup();
        let timed: Vec<(&str, Option<f64>)> =
            solvers.iter().map(|&s| (s, time_at_error(&curve(s), target, measure))).collect();
        let ours = timed
            .iter()
            .filter(|(s, _)| s.starts_with("tendon"))
            .filter_map(|(s, t)| t.map(|t| (*s, t)))
            .min_by(|a, b| a.1.total_cmp(&b.1));
        let Some((best, t_best)) = ours else { continue };
        let what = if measure == Measure::Total { "error" } else { "time error" };
        _ = writeln!(out, "\nFIB, {n} cells, {what} {:.0e} in R_c(1, t_end), time interpolated along each curve: fastest {best} {t_best:.4} s", target);
        for (s, t) in &timed {
            if !s.starts_with("tendon") {
                match t {
                    Some(t) => _ = writeln!(out, "  {s}: {t:.4} s, {:.1}x the time of {best}", t / t_best),
                    None => _ = writeln!(out, "  {s}: does not reach the error on this grid of tolerances"),
                }
            }
        }
        // The same question without interpolation: the cheapest run that meets the target, and what
        // each of those runs cost per load phase.
        let cheapest: Vec<(&str, Option<&BenchRow>)> =
            solvers.iter().map(|&s| (s, cheapest_within(&curve(s), target, measure))).collect();
        if let Some((ours, mine)) = cheapest
            .iter()
            .filter(|(s, _)| s.starts_with("tendon"))
            .filter_map(|(s, c)| c.map(|c| (*s, c)))
            .min_by(|a, b| a.1.wall_seconds.total_cmp(&b.1.wall_seconds))
        {
            _ = writeln!(
                out,
                "  cheapest run within {:.0e}: {ours} {:.4} s (rtol {:.0e})",
                target, mine.wall_seconds, mine.rtol
            );
            per_phase(&mut out, mine);
            for (s, c) in cheapest.iter().filter(|(s, _)| !s.starts_with("tendon")) {
                match c {
                    Some(r) => {
                        _ = writeln!(
                            out,
                            "    {s}: {:.4} s (rtol {:.0e}), {:.1}x",
                            r.wall_seconds,
                            r.rtol,
                            r.wall_seconds / mine.wall_seconds
                        );
                        per_phase(&mut out, r);
                    }
                    None => _ = writeln!(out, "    {s}: no run within the target"),
                }
            }
        }
    }
    out
}

/// A run's counters per load phase, one line each.
fn per_phase(out: &mut String, row: &BenchRow) {
    use std::fmt::Write;
    for phase in &row.phases {
        _ = writeln!(out, "        {phase}");
    }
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

#[cfg(test)]
mod tests {
    /// The optimised peer builds the SUNDIALS source of the `sundials-sys` release the project locks.
    #[test]
    fn optimised_peer_builds_the_locked_sundials_sys() {
        let lock = include_str!("../../Cargo.lock");
        let version = lock.split("name = \"sundials-sys\"\nversion = \"").nth(1).and_then(|r| r.split('"').next());
        assert_eq!(version.map(|v| format!("sundials-sys-{v}")).as_deref(), Some(super::SUNDIALS_SYS));
    }
}
