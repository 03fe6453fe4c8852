//! Analytic verification: the linear law with constant mobility (`permeability =
//! "constant-mobility"`) is exactly linear diffusion, whose exact solution is the classical
//! consolidation series. With constant permeability (mobility 1/J) it is not, and `converge` must not
//! treat the series as exact there.

use tendon::analysis::consolidation::consolidation_phi;
use tendon::drive::{run, Status};
use tendon::scene::{Overrides, Scene};

/// The linear law at phi* = 1e-6 (the relative errors below do not depend on the load: the problem is
/// linear) with the given permeability.
fn linear_scene_with(permeability: &str, s_star: f64, cells: usize, rtol: f64) -> Scene {
    linear_scene_atol(permeability, s_star, cells, rtol, "atol = 1e-18")
}

/// [`linear_scene_with`] with the `[solver]` line `atol` ("" for the default).
fn linear_scene_atol(permeability: &str, s_star: f64, cells: usize, rtol: f64, atol: &str) -> Scene {
    let text = format!(
        r#"
models = ["linear"]
[material]
permeability = "{permeability}"
[load]
kind = "constant"
s_star = {s_star:?}
t_end = 1.0
[mesh]
cells = {cells}
[solver]
rtol = {rtol:?}
{atol}
[output]
times = [0.1, 0.2, 0.5, 1.0]
fields = ["phi"]
probes = [1.0]
"#
    );
    Scene::from_toml(&text, "linear.toml", "linear", &Overrides::default()).unwrap()
}

/// phi* = 1e-6 with the exact linear diffusion device.
fn linear_scene(cells: usize, rtol: f64) -> Scene {
    linear_scene_with("constant-mobility", 1e-6 * 0.6436 * 2.8, cells, rtol)
}

/// Max |phi - exact| / phi* over the cell centres (and the Z = 1 value) at every output time.
fn errors(scene: &Scene) -> (f64, f64) {
    let runs = run(scene).models;
    assert_eq!(runs[0].status, Status::Completed);
    let phi_star = runs[0].phi_ss.unwrap();
    let d = scene.material().e_t();
    let fields = runs[0].fields.as_ref().unwrap();
    let (t, z, phi) = (fields.column("t").unwrap(), fields.column("Z").unwrap(), fields.column("phi").unwrap());
    let mut inner: f64 = 0.0;
    for k in 0..phi.len() {
        if z[k] > 0.0 && z[k] < 1.0 {
            inner = inner.max((phi[k] - consolidation_phi(z[k], t[k], d, phi_star)).abs() / phi_star);
        }
    }
    let probes = runs[0].probes.as_ref().unwrap();
    let end =
        probes.rows().map(|r| (r[2] - consolidation_phi(1.0, r[0], d, phi_star)).abs() / phi_star).fold(0.0, f64::max);
    (inner, end)
}

#[test]
fn matches_the_consolidation_series_with_second_order_convergence() {
    let (e400, end400) = errors(&linear_scene(400, 1e-10));
    assert!(e400 < 1e-5, "error at 400 cells {e400:e} of phi*");
    assert!(end400 < 2e-6, "error at Z = 1, 400 cells {end400:e} of phi*");
    let (e200, _) = errors(&linear_scene(200, 1e-10));
    let order = (e200 / e400).log2();
    eprintln!("errors / phi*: 200 cells {e200:e}, 400 cells {e400:e} (Z = 1: {end400:e}), order {order:.3}");
    assert!((1.8..2.3).contains(&order), "observed order {order} ({e200:e} -> {e400:e})");
}

/// A load of 1e-12 GPa (phi* about 1e-12) without an atol: the default is fitted to the scene's
/// porosity scale, so the run matches the series as closely, relative to phi*, as at phi* = 1e-6
/// with atol = 1e-18 (with atol = 1e-9 it was 9-19% off); an atol given at that scale is refused.
#[test]
fn a_tiny_load_matches_the_series_at_the_default_atol() {
    let tiny = linear_scene_atol("constant-mobility", 1e-12, 100, 1e-6, "");
    let phi_star =
        tendon::physics::steady_state(tiny.law_at(tiny.models()[0], 0.0).as_ref(), 1e-12 / tiny.material().e_f_gpa());
    assert!(tiny.solver().tolerances().atol <= 1e-6 * phi_star.unwrap(), "{}", tiny.solver().tolerances().atol);
    let (inner, end) = errors(&tiny);
    let (inner_ref, end_ref) = errors(&linear_scene_with("constant-mobility", 1e-6 * 0.6436 * 2.8, 100, 1e-6));
    eprintln!("errors / phi*: 1e-12 GPa {inner:e} (Z = 1: {end:e}); phi* = 1e-6 {inner_ref:e} ({end_ref:e})");
    assert!(inner < 1e-3 && end < 1e-3, "{inner:e}, {end:e}");
    assert!(
        inner < 2.0 * inner_ref && end < 2.0 * end_ref,
        "{inner:e} against {inner_ref:e}, {end:e} against {end_ref:e}"
    );
    let text = "models = [\"linear\"]\n[load]\nkind = \"constant\"\ns_star = 1e-12\nt_end = 1.0\n\
                [solver]\natol = 1e-9\n[output]\nprobes = [1.0]\n";
    let refused = Scene::from_toml(text, "tiny.toml", "tiny", &Overrides::default()).unwrap_err();
    assert_eq!(refused.key, "[solver] atol");
    assert!(refused.message.contains("not below the scene's porosity scale"), "{refused}");
}

#[test]
fn tolerance_refinement_converges_in_time() {
    // At fixed mesh, the difference to a much tighter run shrinks as rtol shrinks.
    let reference = run(&linear_scene(100, 1e-11)).models.remove(0).fields.unwrap().column("phi").unwrap().to_vec();
    let diff = |rtol: f64| {
        let phi = run(&linear_scene(100, rtol)).models.remove(0).fields.unwrap().column("phi").unwrap().to_vec();
        phi.iter().zip(&reference).map(|(a, b)| (a - b).abs()).fold(0.0, f64::max) / 1e-6
    };
    let (loose, tight) = (diff(1e-5), diff(1e-8));
    eprintln!("difference to rtol 1e-11 / phi*: rtol 1e-5 {loose:e}, rtol 1e-8 {tight:e}");
    assert!(tight < loose / 30.0, "rtol 1e-5: {loose:e}, rtol 1e-8: {tight:e}");
    assert!(tight < 1e-6, "{tight:e}");
}

#[test]
fn reference_error_estimate_bounds_the_true_error() {
    // Meshes 20, 40, 80 and 160 at rtol 1e-6 (and 1e-5 for the time error).
    let scene = linear_scene(160, 1e-6);
    let (results, estimates, failed) = tendon::analysis::convergence::reference(&scene, &Default::default(), |_| {});
    assert!(failed.is_empty(), "{failed:?}");
    let m = &results.models[0];
    assert_eq!(m.status, Status::Completed);
    let phi_star = m.phi_ss.unwrap();
    let fields = m.fields.as_ref().unwrap();
    assert_eq!(fields.columns(), ["t", "Z", "phi", "phi_err"]);
    let (t, z) = (fields.column("t").unwrap(), fields.column("Z").unwrap());
    let (phi, err) = (fields.column("phi").unwrap(), fields.column("phi_err").unwrap());
    // The solution written is at the finest mesh's points.
    assert_eq!(phi.len(), 4 * (160 + 2));
    let truth: Vec<f64> = (0..phi.len())
        .map(|k| (phi[k] - consolidation_phi(z[k], t[k], scene.material().e_t(), phi_star)).abs())
        .collect();
    let worst_true = truth.iter().copied().fold(0.0, f64::max);
    let worst_estimate = err.iter().copied().fold(0.0, f64::max);
    // Pointwise, near the error's sign changes in Z, the bar can fall short by a sliver of the
    // column's largest bar (measured: 0.3%): a 1% floor covers those points.
    let unbounded = (0..phi.len()).filter(|&k| truth[k] > err[k] + 1e-2 * worst_estimate).count();
    eprintln!("reference: true max error {worst_true:e}, estimated {worst_estimate:e}, {unbounded} points unbounded");
    assert!(worst_true <= worst_estimate, "true {worst_true:e} > estimate {worst_estimate:e}");
    assert_eq!(unbounded, 0, "{unbounded} of {} points not bounded", phi.len());
    // The extrapolated solution is closer than the finest mesh's own (measured: 3x, at rtol 1e-6).
    let (mesh_error, _) = errors(&scene);
    eprintln!("the 160-cell solution's own error: {mesh_error:e} phi*");
    assert!(worst_true < mesh_error * phi_star / 2.0, "{worst_true:e} against {mesh_error:e} phi*");
    let e = estimates.iter().find(|e| e.file == "fields" && e.column == "phi").unwrap();
    assert_eq!(e.max_estimate, worst_estimate);
    assert!(e.extrapolated > 0);
}

#[test]
fn converge_uses_the_exact_solution_and_sees_second_order() {
    let rows = tendon::analysis::convergence::converge(&linear_scene(100, 1e-10), &[100, 200, 400], &[1e-10], |_| {});
    let phi: Vec<_> = rows.iter().filter(|r| r.file == "fields" && r.column == "phi").collect();
    assert_eq!(phi.len(), 3);
    assert!(phi.iter().all(|r| r.against == "exact"));
    assert!(phi[0].order.is_none());
    for r in &phi[1..] {
        let order = r.order.unwrap();
        assert!((1.8..2.3).contains(&order), "{} cells: order {order}", r.cells);
    }
}

/// At the paper's load (phi* = 0.038) the constant-mobility scene is still exactly linear: `converge`
/// compares it with the series and sees the scheme's second order. The same scene with constant
/// permeability has mobility 1/J (its phi differs from the series by the model difference), so
/// `converge` must compare it with its finest mesh instead.
#[test]
fn converge_calls_the_series_exact_only_for_linear_diffusion() {
    let s_star = 0.069;
    let study = |permeability: &str| {
        let scene = linear_scene_with(permeability, s_star, 100, 1e-10);
        tendon::analysis::convergence::converge(&scene, &[100, 200, 400], &[1e-10], |_| {})
    };
    let rows = study("constant-mobility");
    let phi: Vec<_> = rows.iter().filter(|r| r.file == "fields" && r.column == "phi").collect();
    assert_eq!(phi.len(), 3);
    assert!(phi.iter().all(|r| r.against == "exact"));
    for r in &phi[1..] {
        let order = r.order.unwrap();
        assert!((1.8..2.3).contains(&order), "{} cells: order {order}", r.cells);
    }
    let rows = study("constant");
    assert!(!rows.is_empty());
    assert!(rows.iter().all(|r| r.against == "finest"), "constant permeability is not linear diffusion");
    assert!(rows.iter().all(|r| r.cells < 400), "the finest mesh is the reference, not a row");
}

/// On the paper's FIB load-unload scene, where the observed order is about 1.8, the reference run's
/// bars at 200 cells (meshes 25 to 200) cover the error against the continuum value from an
/// independent Richardson extrapolation of 400, 800 and 1,600 cells, at every probe and time.
#[test]
fn reference_bars_cover_the_fib_error_against_finer_meshes() {
    let scene = |cells: i64| {
        let overrides = Overrides { cells: Some(cells), rtol: Some(1e-10), atol: Some(1e-13), ..Default::default() };
        let s = Scene::from_file(std::path::Path::new("scenarios/fig6b_load_unload_long.toml"), &overrides).unwrap();
        let first = toml::Value::String(s.models()[0].name().into());
        s.replace(&[("models", toml::Value::Array(vec![first])), ("output.averages", toml::Value::Boolean(false))])
            .unwrap()
    };
    let (results, _, failed) = tendon::analysis::convergence::reference(&scene(200), &Default::default(), |_| {});
    assert!(failed.is_empty(), "{failed:?}");
    let probes = results.models[0].probes.clone().unwrap();
    let fine: Vec<_> = [400, 800, 1600].map(|n| run(&scene(n)).models.remove(0).probes.unwrap()).into();
    let mut worst: f64 = 0.0;
    for q in ["phi", "stress", "R_c"] {
        let (value, bar) = (probes.column(q).unwrap(), probes.column(&format!("{q}_err")).unwrap());
        let u: Vec<Vec<f64>> = fine.iter().map(|t| t.column(q).unwrap().to_vec()).collect();
        for k in 0..value.len() {
            let (d1, d2) = (u[1][k] - u[0][k], u[2][k] - u[1][k]);
            let r = d1 / d2;
            // The continuum value, and a quarter of its correction as its own uncertainty (at
            // R_c(1, 21) the correction is 4e-8, its error 3e-10 against 3,200 and 6,400 cells).
            let (truth, slack) = if (2.0..=8.0).contains(&r) {
                (u[2][k] + d2 / (r - 1.0), 0.25 * (d2 / (r - 1.0)).abs())
            } else {
                (u[2][k], 2.0 * d2.abs())
            };
            let error = (value[k] - truth).abs();
            assert!(error <= bar[k] + slack, "{q} at row {k}: error {error:e} > bar {:e} + {slack:e}", bar[k]);
            if bar[k] > 0.0 {
                worst = worst.max(error / bar[k]);
            }
        }
    }
    eprintln!("largest error / bar: {worst:.3}");
}

/// Tolerances below what double precision delivers (rtol 1e-20, atol 1e-30 on phi* = 1e-3 / E) are
/// refused by SUNDIALS itself on the first steps (its too-much-accuracy test, uround ||y||_wrms > 1):
/// the run fails with that flag and the advice to loosen them, and never reports a result.
#[test]
fn tolerances_below_double_precision_fail_with_that_advice() {
    for (method, flag) in [("ida", "IDA_TOO_MUCH_ACC"), ("cvode", "CV_TOO_MUCH_ACC")] {
        let text = format!(
            r#"
models = ["linear"]
[material]
permeability = "constant-mobility"
[load]
kind = "constant"
s_star = 0.001
t_end = 1.0
[mesh]
cells = 20
[solver]
method = "{method}"
rtol = 1e-20
atol = 1e-30
[output]
times = [0.5, 1.0]
fields = ["phi"]
"#
        );
        let scene = Scene::from_toml(&text, "accuracy.toml", "accuracy", &Overrides::default()).unwrap();
        let m = run(&scene).models.remove(0);
        let Status::Failed { t_reached, error } = &m.status else { panic!("{method}: the run completed") };
        assert_eq!(error.flag_name(), flag, "{method}: {error}");
        assert!(*t_reached < 0.5, "{method}: failed at {t_reached}");
        let advice = error.advice();
        assert!(advice.contains("below what double precision can deliver"), "{method}: {advice}");
    }
}
