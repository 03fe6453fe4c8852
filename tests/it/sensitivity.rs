//! Forward sensitivities (`[output] sensitivities`) against what the code does not compute: central
//! differences of whole runs at p +- h, the implicit function theorem at steady state with the
//! closed-form law, the linear problem's exact scaling and its consolidation series differentiated
//! term by term; and the refusals, with exit status 2.

use crate::common;
use tendon::drive::{run, ModelRun};
use tendon::scene::{Scene, Sensitivity};
use tendon::table::Table;
use toml::Value;

const RTOL: f64 = 1e-8;

/// The load-unload of figure 6 at 40 cells, shortened, with tight tolerances.
fn load_unload(models: &str, method: &str, parameters: &str) -> String {
    format!(
        r#"
models = {models}
[material]
E_f = 2.8
theta_0 = 0.29
[load]
kind = "load-unload"
s_star = 0.069
t1 = 1.0
t2 = 3.0
[mesh]
cells = 40
[solver]
method = "{method}"
rtol = {RTOL}
atol = 1e-11
[output]
times = [0.0, 0.25, 0.5, 1.0, 1.5, 2.0, 3.0]
probes = [0.0, 0.5, 1.0]
probe_fields = ["phi", "stress", "R_c"]
boundary = true
sensitivities = {parameters}
"#
    )
}

/// The relaxation of an applied displacement (NH and FIB).
fn relaxation(method: &str) -> String {
    format!(
        r#"
models = ["FIB", "NH"]
[material]
E_f = 2.8
nu = 0.3
[load]
kind = "ramp-hold-displacement"
extension = 0.02
ramp_time = 0.2
t_end = 2.0
[mesh]
cells = 40
[solver]
method = "{method}"
rtol = {RTOL}
atol = 1e-11
[output]
times = [0.0, 0.1, 0.2, 0.5, 1.0, 2.0]
probes = [0.0, 1.0]
probe_fields = ["phi", "stress"]
boundary = true
sensitivities = ["material.E_f", "material.nu", "load.extension"]
"#
    )
}

/// The scene at parameter k + `dp`, without sensitivities.
fn at(scene: &Scene, s: &Sensitivity, dp: f64) -> Scene {
    scene
        .replace(&[(s.path.as_str(), Value::Float(s.value + dp)), ("output.sensitivities", Value::Array(Vec::new()))])
        .unwrap()
}

/// Every value column of `sens` (block k of the parameters) against the central difference of
/// `plain`'s tables from runs at p +- h; relative to the column's largest derivative, within `tol`.
fn check_block(what: &str, sens: &Table, k: usize, plus: &Table, minus: &Table, h: f64, tol: f64) {
    let rows = plus.len();
    for name in plus.columns().iter().filter(|c| *c != "t" && *c != "Z") {
        let d = &sens.column(&format!("d{name}")).unwrap()[k * rows..(k + 1) * rows];
        let (a, b) = (plus.column(name).unwrap(), minus.column(name).unwrap());
        let fd: Vec<f64> = a.iter().zip(b).map(|(x, y)| (x - y) / (2.0 * h)).collect();
        let scale = fd.iter().fold(0.0f64, |m, v| m.max(v.abs()));
        let worst = d.iter().zip(&fd).map(|(x, y)| (x - y).abs()).fold(0.0, f64::max);
        assert!(worst <= tol * scale + 1e-9, "{what}: d{name}: {worst:e} off, against {scale:e}");
    }
}

/// The sensitivities of every model of `text` against central differences of whole runs: h = 1e-3 p,
/// whose truncation (h^2, 1e-6) and tolerance noise (rtol p / h, 1e-5) allow a relative error of
/// about 1e-5; checked to 1e-3 of each column's scale.
fn against_differences(text: &str) {
    let scene = common::scene("sens", text);
    let runs = run(&scene);
    assert!(runs.completed(), "{:?}", runs.models.iter().map(|m| &m.status).collect::<Vec<_>>());
    for (k, s) in scene.output().sensitivities().iter().enumerate() {
        let h = 1e-3 * s.value.abs();
        let (plus, minus) = (run(&at(&scene, s, h)), run(&at(&scene, s, -h)));
        for ((r, p), m) in runs.models.iter().zip(&plus.models).zip(&minus.models) {
            let what = format!("{} {} d/d {}", r.model.name(), scene.solver().method().name(), s.path);
            let tables = |x: &ModelRun| (x.probes.clone().unwrap(), x.boundary.clone().unwrap());
            let ((pp, pb), (mp, mb)) = (tables(p), tables(m));
            check_block(&what, r.sensitivities.as_ref().unwrap(), k, &pp, &mp, h, 1e-3);
            check_block(&what, r.boundary_sensitivities.as_ref().unwrap(), k, &pb, &mb, h, 1e-3);
        }
    }
}

#[test]
fn sensitivities_of_a_load_unload_match_differences_of_whole_runs() {
    for method in ["cvode", "ida"] {
        against_differences(&load_unload(
            r#"["FIB", "NH"]"#,
            method,
            r#"["material.E_f", "material.theta_0", "load.s_star"]"#,
        ));
    }
}

#[test]
fn sensitivities_under_an_applied_displacement_match_differences_of_whole_runs() {
    against_differences(&relaxation("cvode"));
    against_differences(&relaxation("ida"));
}

/// Under a constant load the porosity settles at phi_ss(p), the root of s'(phi; p) = s*(p): by the
/// implicit function theorem its derivative is a derivative of that root, taken here by a tiny
/// central difference of the closed-form law's inverse (no run involved), to 1e-6.
#[test]
fn at_steady_state_the_sensitivity_is_the_implicit_function_theorems() {
    for method in ["cvode", "ida"] {
        let text = format!(
            "models = [\"FIB\"]\n[material]\nE_f = 2.8\ntheta_0 = 0.29\nc_f = 0.64\n[load]\nkind = \"constant\"\ns_star = 0.069\nt_end = 40.0\n[mesh]\ncells = 20\n[solver]\nmethod = \"{method}\"\nrtol = 1e-9\natol = 1e-12\n[output]\ntimes = [40.0]\nprobes = [1.0]\nsensitivities = [\"material.theta_0\", \"load.s_star\", \"material.c_f\"]\n"
        );
        let scene = common::scene("sens", &text);
        let r = &run(&scene).models[0];
        let d = r.sensitivities.as_ref().unwrap().column("dphi").unwrap();
        for (k, s) in scene.output().sensitivities().iter().enumerate() {
            let phi_ss = |dp: f64| {
                let copy = at(&scene, s, dp);
                let model = copy.models()[0];
                tendon::physics::steady_state(copy.law_at(model, 0.0).as_ref(), copy.load().unwrap().s_star_max())
                    .unwrap()
            };
            let h = 1e-6 * s.value.abs();
            let ift = (phi_ss(h) - phi_ss(-h)) / (2.0 * h);
            assert!((d[k] - ift).abs() <= 1e-6 * ift.abs(), "{method} d/d {}: {} vs {ift}", s.path, d[k]);
        }
    }
}

/// The linear law with a constant mobility makes the problem linear in the load: phi = s_star f(Z, t),
/// so d phi/d s_star = phi / s_star at every probe and time, and the same for the other columns.
#[test]
fn for_the_linear_problem_the_load_sensitivity_is_phi_over_s_star() {
    for method in ["cvode", "ida"] {
        let text = format!(
            "models = [\"linear\"]\n[material]\npermeability = \"constant-mobility\"\n[load]\nkind = \"load-unload\"\ns_star = 0.05\nt1 = 0.5\nt2 = 1.5\n[mesh]\ncells = 60\n[solver]\nmethod = \"{method}\"\n[output]\ntimes = [0.1, 0.5, 0.8, 1.5]\nprobes = [0.0, 0.3, 1.0]\nprobe_fields = [\"phi\", \"U\"]\nboundary = true\nsensitivities = [\"load.s_star\"]\n"
        );
        let r = &run(&common::scene("sens", &text)).models[0];
        for (plain, sens) in [(&r.probes, &r.sensitivities), (&r.boundary, &r.boundary_sensitivities)] {
            let (plain, sens) = (plain.as_ref().unwrap(), sens.as_ref().unwrap());
            for name in plain.columns().iter().filter(|c| *c != "t" && *c != "Z") {
                let (v, d) = (plain.column(name).unwrap(), sens.column(&format!("d{name}")).unwrap());
                let scale = v.iter().fold(0.0f64, |m, x| m.max(x.abs())) / 0.05;
                for (x, y) in v.iter().zip(d) {
                    assert!((x / 0.05 - y).abs() <= 1e-7 * scale, "{method} d{name}: {y} vs {}", x / 0.05);
                }
            }
        }
    }
}

/// The linear law with constant mobility is linear diffusion: phi = phi* u(Z, D t), phi* = s*/E_T and
/// D = E_T/E_f (the time unit holds E_f), with the consolidation series over odd k, lambda = k pi/2,
/// u = 1 - sum (4/(k pi)) sin(lambda Z) e^(-lambda^2 D t) and the extension (the volume)
/// v = phi* [1 - sum (8/(k pi)^2) e^(-lambda^2 D t)]. Differentiated term by term,
/// d phi/dp = (d phi*/dp) u + phi* t (dD/dp) sum (4/(k pi)) lambda^2 sin(lambda Z) e^(-lambda^2 D t),
/// and alike for v (each of its terms times lambda^2 is 2). For each parameter, returns the
/// derivative's (dphi at Z, dextension) at t.
fn series_derivatives(path: &str, z: f64, t: f64, e_t: f64, e_f: f64, s_star: f64) -> (f64, f64) {
    let (phi_star, d) = (s_star / e_t, e_t / e_f);
    // (d phi*/dp, dD/dp)
    let (dphi_star, dd) = match path {
        "load.s_star" => (1.0 / e_t, 0.0),
        "material.E_T" => (-phi_star / e_t, 1.0 / e_f),
        "material.E_f" => (0.0, -e_t / (e_f * e_f)),
        _ => unreachable!("{path}"),
    };
    let (mut u, mut du, mut v, mut dv) = (1.0, 0.0, 1.0, 0.0);
    for n in 0.. {
        let k = f64::from(2 * n + 1);
        let lambda = k * std::f64::consts::PI / 2.0;
        let decay = (-lambda * lambda * d * t).exp();
        // Past lambda^2 D t = 80 the rest, even times lambda^2, is below 1e-30.
        if lambda * lambda * d * t > 80.0 {
            break;
        }
        let (c, w) = (4.0 / (k * std::f64::consts::PI), 2.0 / (lambda * lambda));
        u -= c * (lambda * z).sin() * decay;
        du += c * lambda * lambda * (lambda * z).sin() * decay;
        v -= w * decay;
        dv += 2.0 * decay;
    }
    (dphi_star * u + phi_star * t * dd * du, dphi_star * v + phi_star * t * dd * dv)
}

/// The linear problem's sensitivities to the load, E_T (phi* and D) and E_f (D alone) against the
/// consolidation series differentiated term by term, at probes and times, on both integrators: to
/// the scheme's second-order spatial error (the run is tight in time; measured: 1.27 h^2 of each
/// column's scale, 4.0 times less at twice the cells), so within 2 h^2 at 100 and 200 cells and with
/// an observed order of at least 1.8.
#[test]
fn the_linear_problems_sensitivities_are_the_consolidation_series_differentiated() {
    let (e_t, e_f, s_star) = (1.8, 2.8, 0.05);
    let parameters = ["load.s_star", "material.E_T", "material.E_f"];
    for method in ["cvode", "ida"] {
        let mut errors = Vec::new();
        for cells in [100, 200] {
            let text = format!(
                "models = [\"linear\"]\n[material]\nE_f = {e_f:?}\nE_T = {e_t:?}\npermeability = \"constant-mobility\"\n\
                 [load]\nkind = \"constant\"\ns_star = {s_star:?}\nt_end = 1.0\n[mesh]\ncells = {cells}\n\
                 [solver]\nmethod = \"{method}\"\nrtol = 1e-9\natol = 1e-13\n[output]\ntimes = [0.05, 0.1, 0.3, 1.0]\n\
                 probes = [0.0, 0.3, 1.0]\nprobe_fields = [\"phi\"]\nboundary = true\nsensitivities = {parameters:?}\n"
            );
            let r = &run(&common::scene("sens", &text)).models[0];
            let (probes, boundary) = (r.sensitivities.as_ref().unwrap(), r.boundary_sensitivities.as_ref().unwrap());
            let (t, z, dphi) =
                (probes.column("t").unwrap(), probes.column("Z").unwrap(), probes.column("dphi").unwrap());
            let (tb, dext) = (boundary.column("t").unwrap(), boundary.column("dextension").unwrap());
            let (rows, rows_b) = (t.len() / parameters.len(), tb.len() / parameters.len());
            let h2 = (1.0 / cells as f64).powi(2);
            let mut worst: f64 = 0.0;
            for (k, path) in parameters.iter().enumerate() {
                let series = |z: f64, t: f64| series_derivatives(path, z, t, e_t, e_f, s_star);
                let exact_phi: Vec<f64> = (k * rows..(k + 1) * rows).map(|i| series(z[i], t[i]).0).collect();
                let exact_extension: Vec<f64> = (k * rows_b..(k + 1) * rows_b).map(|i| series(0.0, tb[i]).1).collect();
                for (what, values, exact) in
                    [("dphi", &dphi[k * rows..], exact_phi), ("dextension", &dext[k * rows_b..], exact_extension)]
                {
                    let scale = exact.iter().fold(0.0f64, |m, x| m.max(x.abs()));
                    for (i, (v, x)) in values.iter().zip(&exact).enumerate() {
                        let error = (v - x).abs() / scale;
                        worst = worst.max(error);
                        assert!(error <= 2.0 * h2, "{method} {cells} {what}/d {path} at row {i}: {v} vs {x}");
                    }
                }
            }
            errors.push(worst);
        }
        let order = (errors[0] / errors[1]).log2();
        eprintln!(
            "{method}: sensitivity error / scale at 100, 200 cells: {:.2e}, {:.2e}; order {order:.2}",
            errors[0], errors[1]
        );
        assert!(order >= 1.8, "{method}: order {order}");
    }
}

/// A scene without sensitivities writes no sensitivity table and records nothing of them.
#[test]
fn a_plain_run_has_no_sensitivity_tables() {
    let text = load_unload(r#"["FIB"]"#, "cvode", "[]");
    let r = &run(&common::scene("sens", &text)).models[0];
    assert!(r.sensitivities.is_none() && r.boundary_sensitivities.is_none() && r.sensitivity_total.is_none());
    assert!(r.phases.iter().all(|p| p.sensitivity.is_none()));
}

#[test]
fn what_cannot_be_differentiated_is_refused_with_status_2() {
    let base = load_unload(r#"["FIB"]"#, "cvode", "PARAMETERS");
    let cases: &[(&str, &str, &str)] = &[
        ("unknown", r#"["material.E_q"]"#, r#""material.E_q" is not a key this file sets"#),
        ("text", r#"["solver.method"]"#, r#""solver.method" is not a parameter of the model"#),
        ("mesh", r#"["mesh.cells"]"#, r#""mesh.cells" is not a parameter of the model"#),
        ("switch", r#"["load.t1"]"#, r#""load.t1" moves a load switch time"#),
        ("twice", r#"["load.s_star", "load.s_star"]"#, "is listed twice"),
    ];
    let breaking = base.replace("theta_0 = 0.29", "theta_0 = 0.29\n[material.breaking]\nfailure_strain = 0.05");
    let breaking = breaking.replace("PARAMETERS", r#"["material.E_f"]"#);
    let mut all: Vec<(String, &str)> = cases.iter().map(|(_, p, m)| (base.replace("PARAMETERS", p), *m)).collect();
    all.push((breaking, "not available with [material.breaking]"));
    for (i, (text, message)) in all.iter().enumerate() {
        let dir = common::scratch("sens-bad", &i.to_string());
        let file = dir.join("scene.toml");
        std::fs::write(&file, text).unwrap();
        let out = common::limited(common::tendon().args([
            "run",
            file.to_str().unwrap(),
            "--out",
            dir.join("out").to_str().unwrap(),
        ]));
        let stderr = String::from_utf8_lossy(&out.stderr);
        assert_eq!(out.status.code(), Some(2), "{stderr}");
        assert!(stderr.contains("[output] sensitivities") && stderr.contains(message), "{stderr}");
        assert!(stderr.contains("scene.toml") && stderr.trim().lines().count() == 1, "{stderr}");
        assert!(!dir.join("out").exists(), "no work before the refusal");
    }
}
