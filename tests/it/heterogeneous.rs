//! Heterogeneous tendons (`[heterogeneity]`): exact steady states for every profile shape and every
//! law, second-order convergence on smooth profiles, the volume balance, all four solver paths, and
//! the shipped scenarios of `scenarios/heterogeneous/`.

use crate::common;

use std::path::{Path, PathBuf};
use tendon::analysis::crosscheck::crosscheck;
use tendon::physics::{Fib, Linear, Neo, NeoHookean, NeoHookeanCoefficients, StressLaw};
use tendon::scene::{Overrides, Scene};
use toml::Value;

/// A folder for the profile table, which scenes name relative to their own file.
fn folder() -> PathBuf {
    let dir = common::scene_dir("heterogeneous");
    std::fs::write(dir.join("profile.csv"), "Z,value\n0,1.2\n0.25,0.6\n0.6,0.9\n1,1.4\n").unwrap();
    dir
}

/// A scene read from [`folder`], where the profile its tables name is.
fn scene(text: &str) -> Scene {
    folder();
    common::scene("heterogeneous", text)
}

/// A profile as scenario text and as the formula it stands for.
type Shape = (&'static str, Box<dyn Fn(f64) -> f64>);

/// The profile shapes, with their formulas written out here.
fn shapes() -> Vec<Shape> {
    let table = |z: f64| {
        let (zs, vs) = ([0.0, 0.25, 0.6, 1.0], [1.2, 0.6, 0.9, 1.4]);
        let k = (1..4).find(|&k| z <= zs[k]).unwrap_or(3);
        vs[k - 1] + (vs[k] - vs[k - 1]) * (z - zs[k - 1]) / (zs[k] - zs[k - 1])
    };
    vec![
        (
            r#"{ shape = "gaussian", location = 0.5, depth = 0.5, width = 0.1 }"#,
            Box::new(|z: f64| 1.0 - 0.5 * (-(z - 0.5) * (z - 0.5) / 0.02).exp()),
        ),
        (r#"{ shape = "linear", at_0 = 0.6, at_1 = 1.3 }"#, Box::new(|z: f64| 0.6 + 0.7 * z)),
        (r#"{ shape = "table", file = "profile.csv" }"#, Box::new(table)),
        ("0.7", Box::new(|_| 0.7)),
    ]
}

/// The root of f on (lo, hi), f increasing, by plain bisection to round-off.
fn bisect(f: impl Fn(f64) -> f64, mut lo: f64, mut hi: f64) -> f64 {
    for _ in 0..200 {
        let mid = 0.5 * (lo + hi);
        if f(mid) < 0.0 {
            lo = mid
        } else {
            hi = mid
        }
    }
    0.5 * (lo + hi)
}

/// Under a constant load the steady state has zero flux everywhere, so every cell holds
/// s'(phi_i; Z_i) = s* with its own parameters, and phi_ss(Z_i) follows from inverting the law there,
/// cell by cell (here from the physics types built with the local moduli, and bisection).
#[test]
fn long_constant_loads_reach_the_cell_by_cell_inverted_steady_state() {
    let (e_f, s_star_gpa, cells) = (2.8, 0.069, 40);
    let s_star = s_star_gpa / e_f;
    let (e_m, e_t, m, nu) = (0.01, 0.64 + 0.36 * 0.01, 0.5, 0.3);
    let shapes = shapes();
    for model in ["FIB", "NH", "linear", "neo"] {
        for (k, (stiffness, a)) in shapes.iter().enumerate() {
            // The permeability takes the next shape (it moves the transient, not the steady state);
            // FIB also takes c_f and theta_0 profiles.
            let (permeability, _) = &shapes[(k + 1) % shapes.len()];
            let fibrils = if model == "FIB" {
                "c_f = { shape = \"linear\", at_0 = 0.5, at_1 = 0.7 }\ntheta_0 = { shape = \"linear\", at_0 = 0.23, at_1 = 0.36 }\n"
            } else {
                ""
            };
            let text = format!(
                "models = [\"{model}\"]\n[material]\nE_f = {e_f}\nM = {}\n[heterogeneity]\nstiffness = {stiffness}\n\
                 permeability = {permeability}\n{fibrils}[load]\nkind = \"constant\"\ns_star = {s_star_gpa}\nt_end = 60.0\n\
                 [mesh]\ncells = {cells}\n[solver]\nrtol = 1e-8\natol = 1e-11\n[output]\ntimes = [60.0]\nfields = [\"phi\"]\n",
                m * e_f
            );
            let s = scene(&text);
            let results = tendon::run(&s);
            let run = &results.models[0];
            assert!(results.completed(), "{model} {stiffness}: {:?}", run.status);
            let phi = run.fields.as_ref().unwrap().column("phi").unwrap();
            let z = run.fields.as_ref().unwrap().column("Z").unwrap();
            let mut worst: f64 = 0.0;
            // Z = 0 (the boundary value) and every cell centre; Z = 1 is extrapolated.
            for i in 0..=cells {
                let zi = z[i];
                let law: Box<dyn StressLaw> = match model {
                    "FIB" => Box::new(Fib::new(0.5 + 0.2 * zi, 0.23 + 0.13 * zi, e_m, nu)),
                    "NH" => Box::new(NeoHookean::new(NeoHookeanCoefficients::new(a(zi) * e_t, nu))),
                    "linear" => Box::new(Linear::new(a(zi) * e_t)),
                    _ => Box::new(Neo::new(a(zi) * m, nu)),
                };
                // FIB's stress is over E_f, so the multiplier of E_f and E_m multiplies all of it.
                let scale = if model == "FIB" { a(zi) } else { 1.0 };
                let phi_ss = bisect(|p| scale * law.stress(p) - s_star, 0.0, 1.0);
                worst = worst.max((phi[i] - phi_ss).abs());
            }
            // The integrator's tolerance on phi ~ 0.05: rtol 1e-8 and atol 1e-11.
            assert!(worst < 1e-8, "{model}, stiffness {stiffness}: max |phi - phi_ss| = {worst:e}");
        }
    }
}

/// Smooth profiles on smooth laws: the differences between successive meshes at fixed probes fall
/// like h^2 (the authors' scheme is second order with the face factors at the face positions).
#[test]
fn smooth_profiles_converge_at_second_order() {
    let text = std::fs::read_to_string(scenarios().join("smooth_profiles.toml")).unwrap();
    let base = scene(&text);
    let probe_phi = |cells: usize| -> Vec<Vec<f64>> {
        let s = base
            .replace(&[
                ("mesh.cells", Value::Integer(cells as i64)),
                ("solver.rtol", Value::Float(1e-10)),
                ("solver.atol", Value::Float(1e-13)),
            ])
            .unwrap();
        let results = tendon::run(&s);
        assert!(results.completed());
        results.models.iter().map(|m| m.probes.as_ref().unwrap().column("phi").unwrap().to_vec()).collect()
    };
    let (coarse, middle, fine) = (probe_phi(100), probe_phi(200), probe_phi(400));
    for (k, model) in base.models().iter().enumerate() {
        let diff = |a: &[f64], b: &[f64]| a.iter().zip(b).map(|(x, y)| (x - y).abs()).fold(0.0, f64::max);
        let (d1, d2) = (diff(&coarse[k], &middle[k]), diff(&middle[k], &fine[k]));
        let order = (d1 / d2).log2();
        assert!(order > 1.8, "{}: differences {d1:e}, {d2:e}: order {order}", model.name());
    }
}

/// The fluid that entered through the muscle face is the change of the integral of phi, to the
/// integrator's tolerance, with damaged permeability and stiffness under cyclic load.
#[test]
fn the_volume_balance_holds_with_profiles() {
    let text = std::fs::read_to_string(scenarios().join("permeability_damage_z0.toml")).unwrap();
    for stiffness in ["", "stiffness = { shape = \"gaussian\", location = 0.2, depth = 0.6, width = 0.2 }\n"] {
        let s = scene(&text.replace("[heterogeneity]\n", &format!("[heterogeneity]\n{stiffness}")));
        let s = s.replace(&[("mesh.cells", Value::Integer(100))]).unwrap();
        let results = tendon::run(&s);
        assert!(results.completed());
        let b = results.models[0].volume_balance;
        let (rtol, atol) = (s.solver().tolerances().rtol, s.solver().tolerances().atol);
        assert!(b.throughput > 0.1, "{b:?}");
        assert!(b.error.abs() < 10.0 * (rtol * b.throughput + atol), "{b:?}");
    }
}

/// IDA and CVODE, band and sparse, agree on a damaged FIB tendon (c_f, theta_0 and stiffness
/// profiles) and on a neo tendon with damaged permeability.
#[test]
fn all_four_paths_agree_on_heterogeneous_scenes() {
    for file in ["fib_damaged_band.toml", "permeability_damage_z0.5.toml", "crimp_gradient.toml"] {
        let s = scene(&std::fs::read_to_string(scenarios().join(file)).unwrap());
        // R_c = sqrt(1 - J^-2)/sin theta_0 turns porosity noise at J = 1 into sqrt(atol): compared at
        // the probes (as in tests/it/crosscheck.rs), the fields in phi and s'.
        let fields = Value::Array(vec![Value::String("phi".into()), Value::String("stress".into())]);
        let s = s
            .replace(&[
                ("mesh.cells", Value::Integer(100)),
                ("solver.rtol", Value::Float(1e-8)),
                ("solver.atol", Value::Float(1e-11)),
                ("output.fields", fields),
            ])
            .unwrap();
        let check = crosscheck(&s, 10.0, None, |_| {});
        assert!(check.runs.iter().all(|r| r.results.completed()), "{file}");
        for d in &check.differences {
            assert!(
                d.max_abs <= d.allowed,
                "{file}: {} {} {}: {:e} > {:e}",
                d.path,
                d.table,
                d.column,
                d.max_abs,
                d.allowed
            );
        }
        assert!(!check.differences.is_empty());
    }
}

fn scenarios() -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).join("scenarios/heterogeneous")
}

/// Every shipped heterogeneous scenario validates and runs, and writes the profiles it was given
/// (values at the ends and at a damage's centre from the scenario's numbers).
#[test]
fn the_heterogeneous_scenarios_run_and_write_their_profiles() {
    let mut ran = 0;
    for entry in std::fs::read_dir(scenarios()).unwrap() {
        let path = entry.unwrap().path();
        if path.extension().is_none_or(|e| e != "toml") {
            continue;
        }
        let cells: usize = 50;
        let s = Scene::from_file(&path, &Overrides { cells: Some(cells as i64), ..Default::default() }).unwrap();
        let results = tendon::run(&s);
        assert!(results.completed(), "{}", path.display());
        ran += 1;
        let name = path.file_stem().unwrap().to_string_lossy().into_owned();
        let Some(fields) = &results.models[0].fields else { continue };
        // Rows of the last time: Z = 0, the centres, Z = 1.
        let at = |column: &str, row: usize| {
            let v = fields.column(column).unwrap();
            v[v.len() - (cells + 2) + row]
        };
        let (first, middle, last) = (0, cells / 2, cells + 1);
        match name.as_str() {
            "fib_damaged_band" => {
                assert!((at("c_f", first) - 0.64 * 0.6).abs() < 1e-15 && at("stiffness", first) == 0.5);
                assert!((at("c_f", last) - 0.64).abs() < 1e-15 && (at("stiffness", last) - 1.0).abs() < 1e-15);
            }
            "crimp_gradient" => assert_eq!((at("theta_0", first), at("theta_0", last)), (0.23, 0.36)),
            "stiffness_damage_z0" => assert_eq!(at("stiffness", first), 0.5),
            "stiffness_damage_z1" => assert_eq!(at("stiffness", last), 0.5),
            // Z = 0.5 is a face; the centres either side are half a cell from the damage's centre.
            "stiffness_damage_z0.5" => {
                let expected = 1.0 - 0.5 * (-(0.5f64 / cells as f64).powi(2) / 0.02).exp();
                assert!((at("stiffness", middle) - expected).abs() < 1e-15, "{}", at("stiffness", middle));
            }
            "permeability_damage_z0" => assert_eq!(at("permeability_factor", first), 0.5),
            "permeability_damage_z1" => assert_eq!(at("permeability_factor", last), 0.5),
            _ => {}
        }
    }
    assert!(ran >= 10, "{ran} scenarios");
}
