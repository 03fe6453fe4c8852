//! The stress suite: run a scene where naive codes break and check the invariants a trustworthy
//! result must satisfy.

use crate::drive::{run, ModelRun, Results, Status};
use crate::scene::Scene;
use crate::table::Table;
use std::time::Instant;

/// One invariant and whether it held.
#[derive(Debug, Clone, serde::Serialize)]
pub struct Check {
    /// The check's name.
    pub name: &'static str,
    /// Whether it held.
    pub passed: bool,
    /// What was measured, against what.
    pub detail: String,
}

/// A scene's checks, with what the run cost.
#[derive(Debug, Clone, serde::Serialize)]
pub struct SceneReport {
    /// The scene's name.
    pub scene: String,
    /// The mesh it ran on.
    pub cells: usize,
    /// Each check and its outcome.
    pub checks: Vec<Check>,
    /// Internal steps over its models.
    pub steps: u64,
    /// Wall time, seconds.
    pub wall_seconds: f64,
}

impl SceneReport {
    /// Whether every check held.
    pub fn passed(&self) -> bool {
        self.checks.iter().all(|c| c.passed)
    }
}

fn check(name: &'static str, passed: bool, detail: String) -> Check {
    Check { name, passed, detail }
}

fn tables(m: &ModelRun) -> impl Iterator<Item = &Table> {
    [&m.fields, &m.probes, &m.averages, &m.boundary].into_iter().flatten()
}

/// The values of a column over every table that has it.
fn values<'a>(m: &'a ModelRun, column: &'a str) -> impl Iterator<Item = f64> + 'a {
    tables(m).filter_map(move |t| t.column(column)).flatten().copied()
}

/// Largest rise of R_c at any probe between successive output times after `t1` (unloading).
fn largest_rise_while_unloading(probes: &Table, t1: f64) -> f64 {
    let (Some(t), Some(z), Some(r)) = (probes.column("t"), probes.column("Z"), probes.column("R_c")) else {
        return 0.0;
    };
    let mut rise = 0.0_f64;
    let mut last: Vec<(f64, f64)> = Vec::new(); // (Z, R_c) at the previous time, per probe
    for k in 0..t.len() {
        if t[k] < t1 {
            continue;
        }
        match last.iter_mut().find(|(zp, _)| *zp == z[k]) {
            Some((_, previous)) => {
                rise = rise.max(r[k] - *previous);
                *previous = r[k];
            }
            None => last.push((z[k], r[k])),
        }
    }
    rise
}

/// Whether `scene` can be stress-tested: a laws-only scenario (for `tendon laws`) has no models to
/// run and no load to check them under. The error is a scenario error's message, without the file.
pub fn runnable(scene: &Scene) -> Result<(), String> {
    if scene.models.is_empty() || scene.load.is_none() {
        return Err("models: this scenario has no models to run (it tabulates laws: use `tendon laws`); the stress \
                    suite runs every scene of its folder"
            .to_string());
    }
    Ok(())
}

/// Run `scene` (and again at ten times its tolerances) and check every invariant. A scene that is
/// not [`runnable`] is not run: its report is that one failed check.
pub fn stress_scene(scene: &Scene) -> SceneReport {
    let started = Instant::now();
    if let Err(message) = runnable(scene) {
        return SceneReport {
            scene: scene.name.clone(),
            cells: scene.cells,
            checks: vec![check("runnable", false, message)],
            steps: 0,
            wall_seconds: started.elapsed().as_secs_f64(),
        };
    }
    let mut scene = scene.clone();
    scene.output.watch_steps = true;
    let scene = &scene;
    let results = run(scene);
    let mut loose = scene.clone();
    loose.solver.tolerances.rtol *= 10.0;
    loose.solver.tolerances.atol *= 10.0;
    let loose_results = run(&loose);
    let checks = checks(scene, &results, &loose_results);
    SceneReport {
        scene: scene.name.clone(),
        cells: scene.cells,
        checks,
        steps: results.models.iter().map(|m| m.total.steps).sum(),
        wall_seconds: started.elapsed().as_secs_f64(),
    }
}

fn checks(scene: &Scene, results: &Results, loose: &Results) -> Vec<Check> {
    let (rtol, atol) = (scene.solver.tolerances.rtol, scene.solver.tolerances.atol);
    let load = scene.load.as_ref().expect("stress_scene runs only runnable scenes, which have a load");
    let mut checks = Vec::new();
    for m in &results.models {
        let name = m.model.name();
        checks.push(match &m.status {
            Status::Completed => check("completed", true, format!("{name}: reached t = {}", load.t_end())),
            Status::Failed { t_reached, error } => {
                check("completed", false, format!("{name}: stopped at t = {t_reached}: {error}"))
            }
        });
        let non_finite = tables(m)
            .flat_map(|t| (0..t.columns().len()).filter_map(|k| t.column_at(k)).flatten())
            .filter(|v| !v.is_finite())
            .count();
        checks.push(check("finite", non_finite == 0, format!("{name}: {non_finite} non-finite values")));
        // Over the output times and every internal step (every cell and the wall value there).
        let extremes = m.step_extremes.expect("the suite watches every step");
        let phi_min = values(m, "phi").fold(extremes.phi_min, f64::min);
        let phi_max = values(m, "phi").fold(extremes.phi_max, f64::max);
        let at_steps = format!("at {} output values and {} internal steps", values(m, "phi").count(), extremes.steps);
        if load.tension_only() {
            checks.push(check(
                "phi >= -1e-9 under tension",
                phi_min >= -1e-9,
                format!("{name}: min phi {phi_min:e} {at_steps}"),
            ));
        }
        let j_floor = 1.0 - scene.material.phi_0;
        checks.push(check("J > 1 - Phi_0", 1.0 + phi_min > j_floor, format!("{name}: min J {:.6}", 1.0 + phi_min)));
        if m.model.has_fibrils(&scene.material) {
            // R_c is non-decreasing in phi: its range over the steps is that at the porosity extremes.
            let law = m.model.law(&scene.material);
            let r_c = |phi: f64| law.components(phi).map_or(f64::NAN, |c| c.r_c);
            let (lo, hi) = values(m, "R_c").fold((r_c(phi_min), r_c(phi_max)), |(a, b), r| (a.min(r), b.max(r)));
            checks.push(check("R_c in [0, 1]", lo >= 0.0 && hi <= 1.0, format!("{name}: R_c in [{lo}, {hi}]")));
            if let (Some((_, t1, _)), Some(probes)) = (load.load_unload(), &m.probes) {
                // R_c = sqrt(1 - J^-2)/sin theta_0 has an infinite slope at J = 1, so porosity noise
                // of size atol moves it by up to sqrt(2 atol)/sin theta_0.
                let slack = 10.0 * rtol + (20.0 * atol).sqrt() / scene.material.theta_0.sin();
                let rise = largest_rise_while_unloading(probes, t1);
                checks.push(check(
                    "R_c non-increasing while unloading",
                    rise <= slack,
                    format!("{name}: largest rise {rise:.3e} (allowed {slack:.1e})"),
                ));
            }
        }
        if let (Some(boundary), Some(_)) = (&m.boundary, load.extension_at(0.0)) {
            // Under displacement control the volume is the prescribed extension, to the Newton
            // tolerance (the scheme and BDF keep it exactly).
            let (t, e) = (boundary.column("t").unwrap_or_default(), boundary.column("extension").unwrap_or_default());
            let u: Vec<f64> = t.iter().map(|&t| load.extension_at(t).unwrap_or(f64::NAN)).collect();
            let scale = u.iter().fold(0.0_f64, |s, v| s.max(v.abs()));
            let worst = e.iter().zip(&u).fold(0.0_f64, |d, (e, u)| d.max((e - u).abs()));
            let allowed = 100.0 * (rtol * scale + atol);
            checks.push(check(
                "extension = u(t)",
                worst <= allowed,
                format!("{name}: integral of phi departs from u(t) by {worst:.3e} (allowed {allowed:.1e})"),
            ));
        }
        if m.status == Status::Completed {
            // The time integration error accumulates with the fluid moved, in and out.
            // Judged at the end of every step against the final throughput (it only grows).
            let b = m.volume_balance;
            let allowed = 100.0 * (rtol * b.throughput + atol);
            let worst = extremes.balance_error.max(b.error.abs());
            checks.push(check(
                "volume balance",
                worst <= allowed,
                format!(
                    "{name}: largest error {worst:.3e} over {} steps, {:.3e} at the end, of throughput {:.3e} (allowed \
                     {allowed:.1e})",
                    extremes.steps, b.error, b.throughput
                ),
            ));
        }
    }
    // Results at two tolerances agree to within what the looser one promises.
    for (m, l) in results.models.iter().zip(&loose.models) {
        let (Some(a), Some(b)) = (&m.probes, &l.probes) else { continue };
        if m.status != Status::Completed || l.status != Status::Completed || a.len() != b.len() {
            checks.push(check(
                "two tolerances agree",
                false,
                format!("{}: a run at 10x the tolerances did not complete", m.model.name()),
            ));
            continue;
        }
        let (Some(pa), Some(pb)) = (a.column("phi"), b.column("phi")) else { continue };
        let scale = pa.iter().fold(0.0_f64, |s, v| s.max(v.abs()));
        let diff = pa.iter().zip(pb).fold(0.0_f64, |d, (x, y)| d.max((x - y).abs()));
        let allowed = 100.0 * (10.0 * rtol * scale + 10.0 * atol);
        checks.push(check(
            "two tolerances agree",
            diff <= allowed,
            format!("{}: phi differs by {diff:.3e} at 10x tolerances (allowed {allowed:.1e})", m.model.name()),
        ));
    }
    checks
}

/// The suite's table: one line per scene, with the failed checks spelled out.
pub fn format_reports(reports: &[SceneReport]) -> String {
    let mut out = format!("{:<24} {:>7} {:>9} {:>9}  {:<6} checks\n", "scene", "cells", "steps", "wall s", "result");
    for r in reports {
        let passed = r.checks.iter().filter(|c| c.passed).count();
        out.push_str(&format!(
            "{:<24} {:>7} {:>9} {:>9.2}  {:<6} {passed}/{}\n",
            r.scene,
            r.cells,
            r.steps,
            r.wall_seconds,
            if r.passed() { "pass" } else { "FAIL" },
            r.checks.len()
        ));
        for c in r.checks.iter().filter(|c| !c.passed) {
            out.push_str(&format!("    failed: {}: {}\n", c.name, c.detail));
        }
    }
    out
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::scene::Overrides;

    fn scenario(name: &str) -> Scene {
        let path = std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("scenarios").join(name);
        Scene::from_file(&path, &Overrides::default()).unwrap()
    }

    /// A laws-only scene handed to the library is reported as not runnable (it used to panic).
    #[test]
    fn a_laws_only_scene_is_reported_not_run() {
        let laws = scenario("fig2_stress_laws_nu0.toml");
        assert!(laws.models.is_empty() && laws.load.is_none(), "the case: a laws-only scenario");
        assert!(runnable(&laws).unwrap_err().contains("tendon laws"));
        let report = stress_scene(&laws);
        assert!(!report.passed());
        assert_eq!((report.checks.len(), report.checks[0].name, report.steps), (1, "runnable", 0));
        assert_eq!(runnable(&scenario("stress/load_1e-4_constant.toml")), Ok(()));
    }
}
