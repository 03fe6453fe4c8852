//! `tendon fit`: synthetic data made from known parameters plus seeded noise are fitted back, and
//! the true values lie within the fit's 95% intervals; the parameter the model barely depends on is
//! named unidentifiable; bad fit files are refused (exit 2) before any run; fit.json has every key.
//! The method itself is tested on Moré-Garbow-Hillstrom problems (src/fit/lm/mgh.rs).

use crate::common::{scratch, tendon};
use std::path::{Path, PathBuf};

fn root() -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).to_path_buf()
}

/// splitmix64 and Box-Muller: seeded standard normal deviates, the same on every machine.
struct Normal(u64);

impl Normal {
    fn uniform(&mut self) -> f64 {
        self.0 = self.0.wrapping_add(0x9e3779b97f4a7c15);
        let mut z = self.0;
        z = (z ^ (z >> 30)).wrapping_mul(0xbf58476d1ce4e5b9);
        z = (z ^ (z >> 27)).wrapping_mul(0x94d049bb133111eb);
        (((z ^ (z >> 31)) >> 11) as f64 + 0.5) / (1u64 << 53) as f64
    }

    fn next(&mut self) -> f64 {
        let (u, v) = (self.uniform(), self.uniform());
        (-2.0 * u.ln()).sqrt() * (2.0 * std::f64::consts::PI * v).cos()
    }
}

/// The generator of synthetic data: experiment `index` of the fit file `fit` run at the `truth`
/// values (a value for each parameter, in the file's order) at `times`, plus Gaussian noise of the
/// experiment's sigma from `seed`; written as CSV (t and the observable) at `out`. The fit file's own
/// data file for that experiment must exist (any values at `times`): it is read for the setup only.
pub fn synthesize(fit: &Path, index: usize, truth: &[f64], seed: u64, out: &Path) {
    let file = tendon::fit::read(fit).unwrap_or_else(|e| panic!("{e}"));
    let evaluator = tendon::fit::Evaluator::new(&file);
    let u: Vec<f64> = file.parameters.iter().zip(truth).map(|(p, v)| p.internal(*v)).collect();
    let e = &file.experiments[index];
    let model = evaluator.simulate(e, &u, None).unwrap();
    let mut noise = Normal(seed);
    let mut text = format!("t,{}\n", e.observable_name);
    for ((t, m), s) in e.t.iter().zip(&model).zip(&e.sigma) {
        text += &format!("{t:?},{:?}\n", m + s * noise.next());
    }
    std::fs::write(out, text).unwrap();
}

/// `n` times from `a` to `b`, evenly spaced in log.
fn log_times(a: f64, b: f64, n: usize) -> Vec<f64> {
    (0..n).map(|k| a * (b / a).powf(k as f64 / (n - 1) as f64)).collect()
}

/// Write a data file with columns t and `observable` (zeros) at `times`, for the generator's setup.
fn placeholder(path: &Path, observable: &str, times: &[f64]) {
    let rows: String = times.iter().map(|t| format!("{t:?},0\n")).collect();
    std::fs::write(path, format!("t,{observable}\n{rows}")).unwrap();
}

const TRUTH: [f64; 3] = [2.8, 0.29, 1.0];

/// The shipped data of scenarios/fit/ are the generator's output at the true values stated in the
/// fit files (regenerated into a scratch copy and compared); TENDON_WRITE_FIT_DATA=1 rewrites them.
#[test]
fn shipped_data_are_the_generators() {
    let shipped = root().join("scenarios/fit");
    let dir = scratch("fit", "shipped");
    std::fs::create_dir_all(&dir).unwrap();
    for f in ["creep_scene.toml", "relaxation_scene.toml", "creep_relaxation.toml"] {
        std::fs::copy(shipped.join(f), dir.join(f)).unwrap();
    }
    let sets = [
        ("creep.csv", "extension", log_times(0.01, 3.0, 25), 0, 1),
        ("relaxation.csv", "s_total", log_times(0.01, 3.0, 25), 1, 2),
    ];
    for (name, observable, times, _, _) in &sets {
        placeholder(&dir.join(name), observable, times);
    }
    for (name, _, _, index, seed) in &sets {
        let made = dir.join(format!("made_{name}"));
        synthesize(&dir.join("creep_relaxation.toml"), *index, &TRUTH, *seed, &made);
        if std::env::var_os("TENDON_WRITE_FIT_DATA").is_some() {
            std::fs::copy(&made, shipped.join(name)).unwrap();
        }
        let read = |p: &Path| -> Vec<Vec<f64>> {
            let text = std::fs::read_to_string(p).unwrap();
            text.lines().skip(1).map(|l| l.split(',').map(|v| v.parse().unwrap()).collect()).collect()
        };
        let (want, got) = (read(&made), read(&shipped.join(name)));
        assert_eq!(want.len(), got.len(), "{name}");
        for (w, g) in want.iter().zip(&got) {
            assert_eq!(w[0], g[0], "{name}: times");
            // The solver's round-off may differ between machines; the noise is 1e-4 and more.
            assert!((w[1] - g[1]).abs() < 1e-8, "{name}: {w:?} against {g:?}");
        }
    }
    std::fs::remove_dir_all(&dir).unwrap();
}

/// A scratch folder holding the creep scene at 40 cells and data made by the generator at
/// `times` from `truth` (for `fit_text`'s parameters), with the fit file `fit.toml` = `fit_text`.
fn small_fit(name: &str, fit_text: &str, truth: &[f64], times: &[f64], seed: u64) -> PathBuf {
    let dir = scratch("fit", name);
    let scene = std::fs::read_to_string(root().join("scenarios/fit/creep_scene.toml")).unwrap();
    std::fs::write(dir.join("creep_scene.toml"), scene.replace("cells = 200", "cells = 40")).unwrap();
    placeholder(&dir.join("creep.csv"), "extension", times);
    std::fs::write(dir.join("fit.toml"), fit_text).unwrap();
    let made = dir.join("made.csv");
    synthesize(&dir.join("fit.toml"), 0, truth, seed, &made);
    std::fs::rename(made, dir.join("creep.csv")).unwrap();
    dir
}

const CREEP: &str = r#"
[[experiments]]
name = "creep"
scene = "creep_scene.toml"
data = "creep.csv"
observable = "extension"
sigma = 2e-4
"#;

fn fit_json(dir: &Path) -> serde_json::Value {
    serde_json::from_str(&std::fs::read_to_string(dir.join("out/fit.json")).unwrap()).unwrap()
}

fn run_fit(dir: &Path, extra: &[&str]) -> std::process::Output {
    let mut command = tendon();
    command.arg("fit").arg(dir.join("fit.toml")).arg("--out").arg(dir.join("out")).args(extra);
    crate::common::output_within(&mut command, std::time::Duration::from_secs(300))
}

/// Three parameters from a creep test at ten times: each true value lies in its 95% interval, the
/// model at the estimate reproduces fit.csv's data within the noise, fit.json has every key, and a
/// profile of theta_0 has its least chi2 at the estimate (within a grid step).
#[test]
fn a_synthetic_fit_recovers_known_parameters_within_their_intervals() {
    let parameters = r#"
[parameters]
"material.E_f" = { initial = 2.0, bounds = [1.0, 6.0], scale = "log" }
"material.theta_0" = { initial = 0.32, bounds = [0.1, 0.5] }
"heterogeneity.permeability" = { initial = 0.7, bounds = [0.2, 5.0], scale = "log" }
"#;
    let dir = small_fit("recover", &format!("{CREEP}{parameters}"), &TRUTH, &log_times(0.02, 3.0, 10), 11);
    let out = run_fit(&dir, &["--profile", "material.theta_0", "--jobs", "2"]);
    assert!(out.status.success(), "{}", String::from_utf8_lossy(&out.stderr));
    let json = fit_json(&dir);
    for key in [
        "status",
        "parameters",
        "correlation",
        "singular_values",
        "unidentifiable",
        "chi2",
        "dof",
        "iterations",
        "runs",
    ] {
        assert!(json.get(key).is_some(), "fit.json lacks {key}");
    }
    assert_eq!(json["status"], "converged");
    assert_eq!(json["dof"], 7);
    let paths = ["material.E_f", "material.theta_0", "heterogeneity.permeability"];
    for (path, truth) in paths.iter().zip(TRUTH) {
        let p = &json["parameters"][path];
        let (lo, hi) = (p["ci95"][0].as_f64().unwrap(), p["ci95"][1].as_f64().unwrap());
        assert!(lo < truth && truth < hi, "{path}: {truth} outside [{lo}, {hi}]");
        assert!(p["std_error"].as_f64().unwrap() > 0.0 && p["estimate"].as_f64().is_some());
    }
    let correlation = json["correlation"].as_array().unwrap();
    assert_eq!(correlation.len(), 3);
    for (i, row) in correlation.iter().enumerate() {
        assert!((row[i].as_f64().unwrap() - 1.0).abs() < 1e-12);
    }
    // chi2 from fit.csv's residuals, independently of the fit's own sum.
    let csv = std::fs::read_to_string(dir.join("out/fit.csv")).unwrap();
    let mut lines = csv.lines();
    assert_eq!(lines.next(), Some("experiment,t,data,model,residual"));
    let chi2: f64 = lines.map(|l| l.rsplit(',').next().unwrap().parse::<f64>().unwrap() / 2e-4).map(|r| r * r).sum();
    assert!((chi2 - json["chi2"].as_f64().unwrap()).abs() < 1e-9 * chi2, "{chi2}");
    let profile = std::fs::read_to_string(dir.join("out/profile.csv")).unwrap();
    let rows: Vec<(f64, f64)> = profile
        .lines()
        .skip(1)
        .map(|l| {
            let v: Vec<&str> = l.split(',').collect();
            (v[0].parse().unwrap(), v[1].parse().unwrap())
        })
        .collect();
    let least = rows.iter().min_by(|a, b| a.1.total_cmp(&b.1)).unwrap();
    let estimate = json["parameters"]["material.theta_0"]["estimate"].as_f64().unwrap();
    let step = (rows[1].0 - rows[0].0).abs();
    assert!((least.0 - estimate).abs() <= step, "profile least at {} against {estimate}", least.0);
    assert!(least.1 >= json["chi2"].as_f64().unwrap() * (1.0 - 1e-6));
    std::fs::remove_dir_all(&dir).unwrap();
}

/// E_m with E_f under FIB's creep: the data cannot determine E_m, and fit.json and the warning say so.
#[test]
fn the_matrix_modulus_is_named_unidentifiable() {
    let parameters = r#"
[parameters]
"material.E_f" = { initial = 2.5, bounds = [1.0, 6.0], scale = "log" }
"material.E_m" = { initial = 0.05, bounds = [0.001, 0.5], scale = "log" }
"#;
    let dir = small_fit("unidentifiable", &format!("{CREEP}{parameters}"), &[2.8, 0.028], &log_times(0.02, 3.0, 10), 5);
    let out = run_fit(&dir, &[]);
    let stderr = String::from_utf8_lossy(&out.stderr);
    let json = fit_json(&dir);
    let named: Vec<&str> = json["unidentifiable"].as_array().unwrap().iter().filter_map(|v| v.as_str()).collect();
    assert!(named.iter().any(|n| n.contains("material.E_m")), "{named:?}");
    let warning: Vec<&str> = stderr.lines().filter(|l| l.starts_with("warning:")).collect();
    assert!(warning.len() == 1 && warning[0].contains("material.E_m"), "{stderr}");
    std::fs::remove_dir_all(&dir).unwrap();
}

/// Each bad fit file is refused with exit status 2 and one line naming the file and the key, before
/// any run (no output folder is made).
#[test]
fn bad_fit_files_are_refused_before_any_run() {
    let good = r#"
[parameters]
"material.E_f" = { initial = 2.0, bounds = [1.0, 6.0], scale = "log" }
"#;
    let dir = small_fit("bad", &format!("{CREEP}{good}"), &[2.8], &[0.1, 0.5, 1.0], 3);
    std::fs::write(dir.join("no_t.csv"), "time,extension\n0.1,0.01\n").unwrap();
    std::fs::write(dir.join("no_column.csv"), "t,strain\n0.1,0.01\n").unwrap();
    std::fs::write(dir.join("late.csv"), "t,extension\n0.1,0.01\n7.5,0.05\n").unwrap();
    let parameter = |line: &str| format!("{CREEP}\n[parameters]\n{line}\n");
    let cases: Vec<(String, &str, &str)> = vec![
        (parameter(r#""material.bogus" = { initial = 1.0, bounds = [0.5, 2.0] }"#), "material.bogus", "bogus"),
        (parameter(r#""load.kind" = { initial = 1.0, bounds = [0.5, 2.0] }"#), "load.kind", "number"),
        (parameter(r#""mesh.cells" = { initial = 40.0, bounds = [20.0, 80.0] }"#), "mesh.cells", "model parameter"),
        (parameter(r#""material.E_f" = { initial = 2.0, bounds = [6.0, 1.0] }"#), "material.E_f", "lower < upper"),
        (parameter(r#""material.E_f" = { initial = 7.0, bounds = [1.0, 6.0] }"#), "material.E_f", "within the bounds"),
        (parameter(r#""material.c_f" = { initial = 0.5, bounds = [0.0, 0.9], scale = "log" }"#), "material.c_f", "log"),
        (format!("{}{good}", CREEP.replace("creep.csv", "no_t.csv")), "data", "\"t\""),
        (format!("{}{good}", CREEP.replace("creep.csv", "no_column.csv")), "data", "\"extension\""),
        (format!("{}{good}", CREEP.replace("creep.csv", "late.csv")), "data", "[0, 3]"),
        (format!("{}{good}", CREEP.replace("\"extension\"", "\"strain\"")), "observable", "\"strain\""),
        (format!("{}{good}", CREEP.replace("2e-4", "-1.0")), "sigma", "positive"),
        (format!("{}{good}", CREEP.replace("2e-4", "0.0")), "sigma", "positive"),
        (format!("{CREEP}{good}\n[fit]\nstarts = 0\n"), "starts", ">= 1"),
    ];
    for (text, key, what) in cases {
        std::fs::write(dir.join("fit.toml"), &text).unwrap();
        let out = run_fit(&dir, &[]);
        let stderr = String::from_utf8_lossy(&out.stderr);
        assert_eq!(out.status.code(), Some(2), "{key}: {stderr}");
        assert_eq!(stderr.lines().count(), 1, "{stderr}");
        assert!(
            stderr.contains(key) && stderr.contains(what) && (stderr.contains(".toml") || stderr.contains(".csv")),
            "{key}, {what}: {stderr}"
        );
        assert!(!dir.join("out").exists(), "{key}: the output folder was made");
    }
    std::fs::write(dir.join("fit.toml"), format!("{CREEP}{good}")).unwrap();
    let out = run_fit(&dir, &["--profile", "material.nu"]);
    let stderr = String::from_utf8_lossy(&out.stderr);
    assert_eq!(out.status.code(), Some(2), "{stderr}");
    assert!(stderr.contains("--profile") && stderr.contains("material.E_f"), "{stderr}");
    std::fs::remove_dir_all(&dir).unwrap();
}

/// The fit's Jacobian from the forward sensitivities equals central differences of whole runs at the
/// start of scenarios/fit/creep.toml (40 cells), and with a fitted time scale (its column from the
/// same run's observable at the rescaled times): every column within 1e-4 of its norm, the
/// reference's own error (truncation h^2 / 6 and the solver's rtol / h at h = 1e-2, rtol = 1e-6).
#[test]
fn the_jacobian_from_sensitivities_matches_central_differences() {
    use tendon::fit::Accuracy;
    use tendon::fit::Derivative::{Differences, Sensitivities};
    let dir = scratch("fit", "jacobian");
    let shipped = root().join("scenarios/fit");
    let scene = std::fs::read_to_string(shipped.join("creep_scene.toml")).unwrap();
    std::fs::write(dir.join("creep_scene.toml"), scene.replace("cells = 200", "cells = 40")).unwrap();
    std::fs::copy(shipped.join("creep.csv"), dir.join("creep.csv")).unwrap();
    let creep = std::fs::read_to_string(shipped.join("creep.toml")).unwrap();
    let timed =
        creep.replace("[fit]", "\"time_scale\" = { initial = 1.2, bounds = [1.0, 2.0], scale = \"log\" }\n\n[fit]");
    for (text, derivatives) in
        [(creep, vec![Sensitivities; 3]), (timed, vec![Sensitivities, Sensitivities, Sensitivities, Differences])]
    {
        std::fs::write(dir.join("fit.toml"), text).unwrap();
        let file = tendon::fit::read(&dir.join("fit.toml")).unwrap_or_else(|e| panic!("{e}"));
        let evaluator = tendon::fit::Evaluator::new(&file);
        assert_eq!(evaluator.derivatives, derivatives);
        let u: Vec<f64> = file.parameters.iter().map(|p| p.internal(p.initial)).collect();
        let r = evaluator.residuals_at(&u).unwrap();
        let jacobians =
            [Accuracy::Final, Accuracy::Steering].map(|a| tendon::fit::jacobian(&evaluator, &u, &r, a).unwrap());
        let h = 1e-2;
        for ((j, p), jacobian) in file.parameters.iter().enumerate().flat_map(|p| jacobians.iter().map(move |j| (p, j)))
        {
            let at = |x: f64| {
                let mut v = u.clone();
                v[j] += x;
                evaluator.residuals_at(&v).unwrap()
            };
            let (up, down) = (at(h), at(-h));
            let reference: Vec<f64> = up.iter().zip(&down).map(|(a, b)| (a - b) / (2.0 * h)).collect();
            let scale = reference.iter().map(|v| v * v).sum::<f64>().sqrt();
            let worst = jacobian.column(j).iter().zip(&reference).map(|(a, b)| (a - b).abs()).fold(0.0, f64::max);
            assert!(worst < 1e-4 * scale, "{}: {:?} against {reference:?}", p.path, jacobian.column(j));
        }
    }
    std::fs::remove_dir_all(&dir).unwrap();
}
