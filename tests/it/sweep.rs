//! Sweeps: the metrics against the exact solution of the linear limit, the expansion and its table,
//! resuming, shards and their merge, and bad sweep files.

use crate::common;

use std::path::{Path, PathBuf};
use tendon::analysis::consolidation::{consolidation_phi, consolidation_volume};
use tendon::sweep::{self, Options};

use common::tendon;

fn scratch(name: &str) -> PathBuf {
    common::scratch("sweep", name)
}

/// The linear law with constant permeability at phi* = 1e-6 is linear diffusion with D = E_T (the
/// mobility 1/J differs from 1 by 1e-6): the consolidation series is its exact solution.
const LINEAR_BASE: &str = r#"
models = ["linear"]
[material]
permeability = "constant"
[load]
kind = "constant"
s_star = 1.80208e-6
t_end = 0.5
[mesh]
cells = 100
[solver]
rtol = 1e-10
atol = 1e-18
[output]
probes = [1.0]
"#;

const LINEAR_METRICS: &str = r#"
[metrics]
net_strain = { integral = "abs_phi" }
net_flux = { integral = "abs_Q" }
loop = { integral = "hysteresis" }
phi_mid = { field = "phi", Z = 0.5, t = 0.3 }
t_half = { field = "phi", Z = 1.0, fraction = 0.5 }
"#;

fn write_sweep(dir: &Path, base: &str, sweep: &str) -> PathBuf {
    std::fs::write(dir.join("base.toml"), base).unwrap();
    let path = dir.join("sweep.toml");
    std::fs::write(&path, format!("base = \"base.toml\"\n{sweep}")).unwrap();
    path
}

fn options(out: &Path, jobs: usize) -> Options {
    Options { out: out.to_path_buf(), jobs, shard: None, keep_all: false, progress: false, cancel: Default::default() }
}

/// The integral over [0, T] of f by the substitution t = u^2 and composite Simpson in u (the
/// sqrt(t) start of the step response is smooth in u): independent of the sweep's Gauss rule.
fn simpson_sqrt(f: impl Fn(f64) -> f64, t_end: f64) -> f64 {
    let n = 20_000;
    let du = t_end.sqrt() / n as f64;
    let g = |u: f64| f(u * u) * 2.0 * u;
    let inner: f64 = (1..n).map(|k| if k % 2 == 1 { 4.0 } else { 2.0 } * g(k as f64 * du)).sum();
    (g(0.0) + inner + g(n as f64 * du)) * du / 3.0
}

#[test]
fn metrics_match_the_consolidation_series_and_converge_at_second_order() {
    let dir = scratch("linear");
    let file = write_sweep(&dir, LINEAR_BASE, &format!("[vary]\n\"mesh.cells\" = [50, 100, 200]\n{LINEAR_METRICS}"));
    let plan = sweep::read(&file).unwrap();
    let (report, _) = sweep::run(&plan, &options(&dir.join("out"), 2)).unwrap();
    assert_eq!(report.metrics, ["net_strain", "net_flux", "loop", "phi_mid", "t_half"]);
    let scene = plan.scenes()[0].scene();
    let (d, t_end) = (scene.material().e_t(), 0.5);
    let phi_star = scene.phi_ss(tendon::scene::Model::parse("linear").unwrap()).unwrap();
    // Exact: net strain = integral of the volume; net flux = integral of D (phi* - phi(1, t)), since Q
    // >= 0 and the integral over Z of Q = -D phi_Z is D (phi(0) - phi(1)); the loop of the linear law
    // is E_T e(T)^2 / 2 along any path; phi(0.5, 0.3) and the half-rise time from the series itself.
    let strain = simpson_sqrt(|t| consolidation_volume(t, d, phi_star), t_end);
    let flux = simpson_sqrt(|t| d * (phi_star - consolidation_phi(1.0, t, d, phi_star)), t_end);
    let e_end = consolidation_volume(t_end, d, phi_star);
    let hysteresis = d * e_end * e_end / 2.0;
    let phi_mid = consolidation_phi(0.5, 0.3, d, phi_star);
    let half = 0.5 * consolidation_phi(1.0, t_end, d, phi_star);
    let (mut lo, mut hi) = (0.0, t_end);
    for _ in 0..200 {
        let mid = 0.5 * (lo + hi);
        if consolidation_phi(1.0, mid, d, phi_star) < half {
            lo = mid
        } else {
            hi = mid
        }
    }
    let exact = [strain, flux, hysteresis, phi_mid, 0.5 * (lo + hi)];
    let errors: Vec<Vec<f64>> = report
        .rows
        .iter()
        .map(|r| {
            assert_eq!(r.status, "completed");
            r.metrics.iter().zip(&exact).map(|(m, e)| (m.unwrap() - e).abs() / e.abs()).collect()
        })
        .collect();
    eprintln!("relative errors at 50, 100, 200 cells (net strain, net flux, loop, phi_mid, t_half): {errors:?}");
    for (k, name) in report.metrics.iter().enumerate() {
        assert!(errors[2][k] < 2e-5, "{name} at 200 cells: relative error {:e}", errors[2][k]);
        // Second order in space: each halving of the cell size divides the error by about four (the
        // time quadrature and the integrator are far below it).
        let order = (errors[1][k] / errors[2][k]).log2();
        assert!(order > 1.7, "{name}: observed order {order} ({:e} -> {:e})", errors[1][k], errors[2][k]);
    }
}

#[test]
fn peak_inflow_under_a_ramp_is_the_ramp_response() {
    // Under s*(t) = a t the boundary porosity rises like r t, r = a/E_T, and by Duhamel the inflow
    // is r times the volume taken up after a unit step: Q(0, t) = V(t; phi* = r), largest at the end.
    // (atol 1e-15: at 1e-16 and below IDA's first step from the rest state fails its error test.)
    let base = LINEAR_BASE
        .replace(
            "kind = \"constant\"\ns_star = 1.80208e-6\nt_end = 0.5",
            "kind = \"piecewise\"\npoints = [[0.0, 0.0], [0.5, 1.80208e-6]]",
        )
        .replace("atol = 1e-18", "atol = 1e-15");
    let dir = scratch("ramp");
    let file =
        write_sweep(&dir, &base, "[vary]\n\"mesh.cells\" = [100, 200]\n[metrics]\npeak = { peak = \"inflow\" }\n");
    let plan = sweep::read(&file).unwrap();
    let scene = plan.scenes()[0].scene();
    let rate = 1.80208e-6 / scene.material().e_f_gpa() / scene.material().e_t() / 0.5;
    let exact = consolidation_volume(0.5, scene.material().e_t(), rate);
    let (report, _) = sweep::run(&plan, &options(&dir.join("out"), 1)).unwrap();
    let errors: Vec<f64> = report.rows.iter().map(|r| (r.metrics[0].unwrap() - exact).abs() / exact).collect();
    eprintln!("peak inflow relative errors at 100, 200 cells: {errors:?}");
    assert!(errors[1] < 5e-5, "{errors:?}");
    assert!(errors[1] < errors[0] / 3.0, "the error does not shrink at second order: {errors:?}");
}

fn read_table(path: &Path) -> (Vec<String>, Vec<Vec<String>>) {
    let mut reader = csv::Reader::from_path(path).unwrap_or_else(|e| panic!("{}: {e}", path.display()));
    let header = reader.headers().unwrap().iter().map(String::from).collect();
    let rows = reader.records().map(|r| r.unwrap().iter().map(String::from).collect()).collect();
    (header, rows)
}

/// The table without its wall-time column (the only one that differs between identical runs).
fn without_wall(path: &Path) -> (Vec<String>, Vec<Vec<String>>) {
    let (header, rows) = read_table(path);
    let k = header.iter().position(|h| h == "wall_seconds").unwrap();
    let drop = |v: &[String]| v.iter().enumerate().filter(|(i, _)| *i != k).map(|(_, x)| x.clone()).collect();
    (drop(&header), rows.iter().map(|r| drop(r)).collect())
}

const SMALL_BASE: &str = r#"
models = ["FIB", "NH"]
[load]
kind = "load-unload"
s_star = 0.069
t1 = 1.0
t2 = 3.0
[mesh]
cells = 20
[output]
probes = [1.0]
"#;

const SMALL_SWEEP: &str = r#"
[vary]
"load.s_star" = [0.01, 0.069]
"material.theta_0" = { linspace = [0.25, 0.35, 3] }
[zip]
"load.t1" = [1.0, 1.5]
"load.t2" = [3.0, 2.5]
[metrics]
R_c_end = { field = "R_c", Z = 1.0, t = 2.5 }
nh_phi = { field = "phi", Z = 1.0, t = 1.0, model = "NH" }
net_strain = { integral = "abs_phi" }
"#;

#[test]
fn the_table_has_a_row_per_scene_in_product_order_and_a_rerun_reuses_every_outcome() {
    let dir = scratch("table");
    let file = write_sweep(&dir, SMALL_BASE, SMALL_SWEEP);
    let out = dir.join("out");
    let first =
        crate::common::limited(tendon().args(["sweep"]).arg(&file).arg("--out").arg(&out).args(["--jobs", "2"]));
    assert!(first.status.success(), "{}", String::from_utf8_lossy(&first.stderr));
    let stdout = String::from_utf8_lossy(&first.stdout);
    assert!(stdout.contains("12 scenes: 12 run, 0 reused, 0 failed"), "{stdout}");
    let (header, rows) = read_table(&out.join("sweep.csv"));
    assert_eq!(
        header,
        [
            "index",
            "load.s_star",
            "material.theta_0",
            "load.t1",
            "load.t2",
            "status",
            "steps",
            "wall_seconds",
            "R_c_end",
            "nh_phi",
            "net_strain"
        ]
    );
    assert_eq!(rows.len(), 12);
    // The first key varies slowest, the zipped pair fastest, and values keep full precision.
    let row = |i: usize| &rows[i][..5];
    assert_eq!(row(0), ["0", "0.01", "0.25", "1.0", "3.0"]);
    assert_eq!(row(1), ["1", "0.01", "0.25", "1.5", "2.5"]);
    assert_eq!(row(3), ["3", "0.01", "0.3", "1.5", "2.5"]);
    assert_eq!(row(11), ["11", "0.069", "0.35", "1.5", "2.5"]);
    assert!(rows.iter().all(|r| r[5] == "completed" && r[8..].iter().all(|m| m.parse::<f64>().is_ok())));
    // More load, more strain; the NH metric does not depend on the fibrils' theta_0.
    let metric = |i: usize, k: usize| rows[i][k].parse::<f64>().unwrap();
    assert!(metric(6, 10) > metric(0, 10));
    assert_eq!(metric(0, 9), metric(2, 9));
    let json: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(out.join("sweep.json")).unwrap()).unwrap();
    assert_eq!(json["scenes"].as_array().unwrap().len(), 12);
    assert_eq!(json["scenes"][11]["values"]["load.s_star"], 0.069);
    assert_eq!(json["tendon_version"], env!("CARGO_PKG_VERSION"));
    // No field files in metrics-only mode.
    assert!(!out.join("scenes").exists());

    let (_, old) = without_wall(&out.join("sweep.csv"));
    let again = crate::common::limited(tendon().args(["sweep"]).arg(&file).arg("--out").arg(&out));
    assert!(again.status.success());
    assert!(String::from_utf8_lossy(&again.stdout).contains("12 scenes: 0 run, 12 reused"));
    assert_eq!(without_wall(&out.join("sweep.csv")).1, old);
    // A value added at the end of the slowest key: the old scenes keep their indices, only the new run.
    let more = SMALL_SWEEP.replace("[0.01, 0.069]", "[0.01, 0.069, 0.03]");
    let file = write_sweep(&dir, SMALL_BASE, &more);
    let third = crate::common::limited(tendon().args(["sweep"]).arg(&file).arg("--out").arg(&out));
    assert!(String::from_utf8_lossy(&third.stdout).contains("18 scenes: 6 run, 12 reused"));
    let (_, grown) = without_wall(&out.join("sweep.csv"));
    assert_eq!(grown.len(), 18);
    assert_eq!(grown[..12], old[..]);
}

#[test]
fn shards_cover_the_sweep_and_their_merge_equals_the_whole_run() {
    let dir = scratch("shards");
    let file = write_sweep(&dir, SMALL_BASE, SMALL_SWEEP);
    let (whole, sharded) = (dir.join("whole"), dir.join("sharded"));
    assert!(crate::common::limited(tendon().arg("sweep").arg(&file).arg("--out").arg(&whole)).status.success());
    // Shard 2 from the SLURM array environment, shards 1 and 3 from --shard.
    for k in [1, 3] {
        let run =
            common::limited(tendon().arg("sweep").arg(&file).arg("--out").arg(&sharded).arg(format!("--shard={k}/3")));
        assert!(run.status.success());
    }
    let partial = crate::common::limited(tendon().args(["sweep", "merge"]).arg(&sharded));
    assert_eq!(partial.status.code(), Some(1), "a missing shard is reported");
    let said = String::from_utf8_lossy(&partial.stderr);
    assert!(said.contains("shards that wrote nothing: 2") && said.contains("missing scenes: 1, 4, 7, 10"), "{said}");
    let task = crate::common::limited(
        tendon()
            .arg("sweep")
            .arg(&file)
            .arg("--out")
            .arg(&sharded)
            .env("SLURM_ARRAY_TASK_ID", "6")
            .env("SLURM_ARRAY_TASK_MIN", "5")
            .env("SLURM_ARRAY_TASK_MAX", "7"),
    );
    assert!(String::from_utf8_lossy(&task.stdout).contains("4 scenes (shard 2/3)"));
    let merged = crate::common::limited(tendon().args(["sweep", "merge"]).arg(&sharded));
    assert!(merged.status.success(), "{}", String::from_utf8_lossy(&merged.stderr));
    assert_eq!(without_wall(&sharded.join("sweep.csv")), without_wall(&whole.join("sweep.csv")));
}

#[test]
fn keep_all_writes_each_scenes_usual_output() {
    let dir = scratch("keep");
    let base = SMALL_BASE.replace("probes = [1.0]", "probes = [1.0]\nprobe_fields = [\"phi\", \"R_c\"]");
    let file = write_sweep(
        &dir,
        &base,
        "[vary]\n\"load.s_star\" = [0.01, 0.069]\n[metrics]\nR_c_end = { field = \"R_c\", Z = 1.0, t = 3.0 }\n",
    );
    let out = dir.join("out");
    let run = crate::common::limited(tendon().arg("sweep").arg(&file).arg("--out").arg(&out).args(["--keep", "all"]));
    assert!(run.status.success(), "{}", String::from_utf8_lossy(&run.stderr));
    let (header, rows) = read_table(&out.join("sweep.csv"));
    assert_eq!(rows.len(), 2);
    for (i, row) in rows.iter().enumerate() {
        let scene = out.join("scenes").join(i.to_string());
        for f in ["run.json", "fib_probes.csv", "nh_probes.csv"] {
            assert!(scene.join(f).exists(), "{}", scene.join(f).display());
        }
        // The kept probes are the scene's own (every internal step); their last R_c is the metric.
        let (h, probes) = read_table(&scene.join("fib_probes.csv"));
        let k = h.iter().position(|c| c == "R_c").unwrap();
        let last: f64 = probes.last().unwrap()[k].parse().unwrap();
        let metric: f64 = row[header.iter().position(|c| c == "R_c_end").unwrap()].parse().unwrap();
        assert_eq!(last, metric);
    }
}

#[test]
fn bad_sweeps_name_the_file_the_path_and_the_scene_and_exit_2_before_running() {
    let dir = scratch("bad");
    let cases = [
        (
            "[vary]\n\"load.s_sta\" = [0.1]\n[metrics]\nx = { field = \"phi\", Z = 1.0, t = 1.0 }\n",
            "load.s_sta = 0.1: scene 0: in",
        ),
        (
            "[vary]\n\"load.s_star\" = [0.01, -50.0]\n[metrics]\nx = { field = \"phi\", Z = 1.0, t = 1.0 }\n",
            "load.s_star = -50.0: scene 1: in",
        ),
        (
            "[vary]\n\"load.t2\" = [3.0, 5.0]\n[metrics]\nx = { field = \"phi\", Z = 1.0, t = 4.0 }\n",
            "[metrics] x: scene 0: t = 4 is outside the load's time span [0, 3]",
        ),
        (
            "[vary]\n\"load.s_star\" = { linspace = [1, 2] }\n[metrics]\nx = { integral = \"abs_phi\" }\n",
            ":3: [vary.\"load.s_star\"] linspace: must be [a, b, n] (n an integer >= 1)",
        ),
        (
            "[vary]\n\"load.s_star\" = [0.01]\n[metrics]\nx = { integral = \"phi\" }\n",
            ":5: [metrics.x] integral: \"phi\" is not allowed: must be \"abs_phi\", \"abs_Q\" or \"hysteresis\"",
        ),
        ("[vary]\n\"load.s_star\" = [0.01]\n[metrics]\nx = { peak = \"inflow\" }\n", "peak inflow is unbounded"),
        (
            "[vary]\n\"load.s_star\" = [0.01]\n[metrics]\nx = { field = \"R_c\", Z = 1.0, t = 1.0, model = \"NH\" }\n",
            "R_c is not defined for the NH law",
        ),
        (
            "[zip]\n\"load.t1\" = [1.0, 2.0]\n\"load.t2\" = [3.0]\n[metrics]\nx = { integral = \"abs_phi\" }\n",
            "[zip] load.t2",
        ),
        ("[vary]\n\"load.s_star\" = [0.01]\n", "[metrics]: empty"),
    ];
    for (k, (sweep, expected)) in cases.iter().enumerate() {
        let file = write_sweep(&dir, SMALL_BASE, sweep);
        let out = dir.join(format!("out{k}"));
        let run = crate::common::limited(tendon().arg("sweep").arg(&file).arg("--out").arg(&out));
        let stderr = String::from_utf8_lossy(&run.stderr);
        assert_eq!(run.status.code(), Some(2), "{sweep}: {stderr}");
        assert_eq!(stderr.lines().count(), 1, "{stderr}");
        assert!(stderr.contains(&format!("{}:", file.display())) && stderr.contains(expected), "{sweep}: {stderr}");
        assert!(!out.exists(), "nothing runs before every scene is valid");
    }
}

#[test]
fn a_folder_holding_another_sweeps_results_is_refused_and_kept() {
    let dir = scratch("claim");
    let first = write_sweep(
        &dir,
        SMALL_BASE,
        "[vary]\n\"load.s_star\" = [0.01]\n[metrics]\nx = { field = \"phi\", Z = 1.0, t = 1.0 }\n",
    );
    let other = dir.join("other.toml");
    std::fs::copy(&first, &other).unwrap();
    let out = dir.join("out");
    assert!(crate::common::limited(tendon().arg("sweep").arg(&first).arg("--out").arg(&out)).status.success());
    let table = std::fs::read(out.join("sweep.csv")).unwrap();
    let refused = crate::common::limited(tendon().arg("sweep").arg(&other).arg("--out").arg(&out));
    assert_eq!(refused.status.code(), Some(3));
    assert!(String::from_utf8_lossy(&refused.stderr).contains("holds the results of the sweep"));
    assert_eq!(std::fs::read(out.join("sweep.csv")).unwrap(), table);
}
