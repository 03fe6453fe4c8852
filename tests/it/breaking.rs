//! Progressive fibril breaking in whole runs, against independent truths: the broken fraction never
//! decreases and is at least the closed-form F of the largest strain written; a failure strain never
//! reached is the unbroken run; a softening load stops (exit 1) at the closed-form time and place.

use crate::common;

use std::collections::BTreeMap;
use std::path::PathBuf;
use std::process::Command;
use tendon::drive::{Status, Stop};
use tendon::scene::{Overrides, Scene};

fn scene(text: &str) -> Scene {
    common::scene("breaking", text)
}

/// scenarios/recruitment/cyclic_overload_breaking.toml on a coarser mesh and a shorter span.
fn cyclic(breaking: &str, method: &str) -> String {
    let times: Vec<String> = (0..=24).map(|k| format!("{}", k as f64 * 0.25)).collect();
    format!(
        "models = [\"FIB\"]\n[material.recruitment]\ndistribution = \"triangular\"\nlambda_max = 1.08\nmode = 1.08\n{breaking}\n\
         [load]\nkind = \"cyclic\"\namplitude = 0.015\nomega = 3.141592653589793\nt_end = 6.0\n[mesh]\ncells = 40\n\
         [solver]\nmethod = \"{method}\"\n[output]\ntimes = [{}]\nfields = [\"phi\", \"broken_fraction\", \"intact_fraction\", \"stress\"]\n\
         probes = [0.3, 0.61]\nprobe_fields = [\"broken_fraction\", \"stress\"]\n",
        times.join(", ")
    )
}

/// Triangular critical stretch on [1, 1.08] with its mode at 1.08: F(x) = x^2 / 0.08^2.
fn triangular_cdf(x: f64) -> f64 {
    (x.max(0.0) / 0.08).min(1.0).powi(2)
}

/// The cyclic scene with `breaking` on `method`, checked at every row written (in time order): the
/// broken fraction never decreases, is at least `broken_at` the largest phi written so far (J_max is
/// at least that, and the broken fraction increases with J_max) and adds up with the intact fraction
/// to 1. Returns, per output point, the largest phi written and the last broken fraction, and the
/// run's mode switches.
fn broken_by_point(breaking: &str, method: &str, broken_at: impl Fn(f64) -> f64) -> (BTreeMap<u64, (f64, f64)>, u64) {
    let results = tendon::run(&scene(&cyclic(breaking, method)));
    assert!(results.completed(), "{method}: {:?}", results.models[0].status);
    let run = &results.models[0];
    let fields = run.fields.as_ref().unwrap();
    let (z, phi, broken, intact) = (
        fields.column("Z").unwrap(),
        fields.column("phi").unwrap(),
        fields.column("broken_fraction").unwrap(),
        fields.column("intact_fraction").unwrap(),
    );
    let mut points: BTreeMap<u64, (f64, f64)> = BTreeMap::new();
    for k in 0..z.len() {
        let (phi_max, last) = points.entry(z[k].to_bits()).or_insert((0.0, 0.0));
        assert!(broken[k] >= *last, "{method}: Z = {} broke back from {last} to {}", z[k], broken[k]);
        *phi_max = phi_max.max(phi[k]);
        let lower = broken_at(*phi_max);
        assert!(broken[k] >= lower - 1e-6, "{method}: Z = {}: {} < {lower}", z[k], broken[k]);
        assert_eq!(broken[k] + intact[k], 1.0);
        *last = broken[k];
    }
    // A probe is the linear interpolation of the bracketing points' own values (each point with its
    // own history), Z = 0.3 halfway between the centres 0.2875 and 0.3125, Z = 0.61 at 9/10 of the
    // way from 0.5875 to 0.6125.
    let (probes, stress) = (run.probes.as_ref().unwrap(), fields.column("stress").unwrap());
    let (pt, pz) = (probes.column("t").unwrap(), probes.column("Z").unwrap());
    let (p_broken, p_stress) = (probes.column("broken_fraction").unwrap(), probes.column("stress").unwrap());
    let t = fields.column("t").unwrap();
    assert_eq!(pt.len(), 2 * 25, "{method}");
    for j in 0..pt.len() {
        let (left, w) = if pz[j] == 0.3 { (0.2875, 0.5) } else { (0.5875, 0.9) };
        let at = |point: f64| (0..t.len()).find(|&k| t[k] == pt[j] && (z[k] - point).abs() < 1e-12).unwrap();
        let (a, b) = (at(left), at(left + 0.025));
        for (probe, field, name) in [(p_broken, broken, "broken"), (p_stress, stress, "stress")] {
            let expected = (1.0 - w) * field[a] + w * field[b];
            assert!(
                (probe[j] - expected).abs() <= 1e-14 * expected.abs().max(1e-3),
                "{method}: t = {}, Z = {}: probe {name} {} vs {expected}",
                pt[j],
                pz[j],
                probe[j]
            );
        }
    }
    // The fluid that entered through the muscle face (Q_0 from the laws in their modes; its rule also
    // takes dQ_0/dt, through d phi_b/dt = (ds*/dt)/s'(phi_b)) is the volume gained, to the
    // integration's error: each switch restarts the integration, whose local errors are held to the
    // tolerance anew, so the global error can grow by about a tolerance a restart (CVODE's does: 2.7e-6
    // at rtol 1e-6 over 153 switches, 2.6e-9 at rtol 1e-9).
    let switches: u64 = run.phases.iter().map(|p| p.switches.unwrap()).sum();
    let (b, tolerances) = (run.volume_balance, scene(&cyclic(breaking, method)).solver().tolerances().clone());
    let allowed = (1 + switches) as f64 * (tolerances.rtol * b.throughput + tolerances.atol);
    assert!(b.throughput > 0.01 && b.error.abs() < allowed, "{method}: {b:?}, allowed {allowed:e}");
    (points, switches)
}

#[test]
fn the_broken_fraction_never_decreases_and_follows_the_largest_strain() {
    let eps = 0.03;
    for method in ["ida", "cvode"] {
        // Fibrils with lambda_c < J_max/(1 + eps) are broken.
        let broken_at = |phi_max: f64| triangular_cdf((phi_max - eps) / (1.0 + eps));
        let (points, switches) = broken_by_point("[material.breaking]\nfailure_strain = 0.03", method, broken_at);
        // At the muscle end the peak strain is the envelope's inverse of the peak stress: reached at
        // t = 1 and every other peak, so the bound is attained there.
        let (peak, at_muscle) = points[&0f64.to_bits()];
        assert!((at_muscle - broken_at(peak)).abs() < 1e-6 && at_muscle > 0.25, "{method}: {at_muscle} vs {peak}");
        // Broken near the muscle end, barely at the bone end by t = 6.
        assert!(points[&1f64.to_bits()].1 < 0.01 * at_muscle, "{method}");
        // Each of the 41 points switches at most twice a load period (it rejoins the envelope as the load
        // rises past its last peak and freezes as it falls), three periods by t = 6: no event fires
        // again at a flat maximum.
        assert!(switches > 40 && switches <= 41 * 2 * 3, "{method}: {switches}");
    }
}

/// int_a^b h by composite Simpson on 20,000 intervals.
fn simpson(h: impl Fn(f64) -> f64, a: f64, b: f64) -> f64 {
    let n = 20_000;
    let dx = (b - a) / n as f64;
    let inner: f64 = (1..n).map(|i| if i % 2 == 1 { 4.0 } else { 2.0 } * h(a + i as f64 * dx)).sum();
    (h(a) + h(b) + inner) * dx / 3.0
}

/// The broken fraction at J_max = 1 + phi_max from its definition, for the triangular critical
/// stretch (density 2x/0.08^2 on [0, 0.08]) and failure strains Weibull(4, 0.035), independent of
/// it: int G((phi_max - x)/(1 + x)) dF(x) over the stretched fibrils x < phi_max.
fn weibull_broken(phi_max: f64) -> f64 {
    let g = |e: f64| if e <= 0.0 { 0.0 } else { -(-(e / 0.035).powi(4)).exp_m1() };
    simpson(|x| g((phi_max - x) / (1.0 + x)) * 2.0 * x / 0.0064, 0.0, phi_max.clamp(0.0, 0.08))
}

#[test]
fn a_distributed_failure_strain_breaks_monotonically_by_its_definition() {
    let breaking = "[material.breaking]\nfailure_strain = { distribution = \"weibull\", shape = 4.0, scale = 0.035 }";
    for method in ["ida", "cvode"] {
        let (points, _) = broken_by_point(breaking, method, weibull_broken);
        // The muscle end reaches its largest strain at the load's peaks, written at t = 1, 3, 5.
        let (peak, at_muscle) = points[&0f64.to_bits()];
        let expected = weibull_broken(peak);
        assert!((at_muscle - expected).abs() < 1e-6 && at_muscle > 0.2, "{method}: {at_muscle} vs {expected}");
        // Breaking starts at once: even the bone end has lost some by t = 6, far less than Z = 0.
        let at_bone = points[&1f64.to_bits()].1;
        assert!(at_bone > 0.0 && at_bone < 0.05 * at_muscle, "{method}: {at_bone}");
    }
}

#[test]
fn a_failure_strain_never_reached_is_the_unbroken_run() {
    let unbroken = tendon::run(&scene(&cyclic("", "ida")));
    let never = tendon::run(&scene(&cyclic("[material.breaking]\nfailure_strain = 1000.0", "ida")));
    let (a, b) = (&unbroken.models[0], &never.models[0]);
    assert!(unbroken.completed() && never.completed());
    assert_eq!(a.total.steps, b.total.steps);
    assert_eq!(b.phases[0].switches, Some(0));
    let (x, y) = (a.fields.as_ref().unwrap().column("phi").unwrap(), b.fields.as_ref().unwrap().column("phi").unwrap());
    assert!(x.iter().zip(y).all(|(p, q)| p.to_bits() == q.to_bits()));
    assert!(b.fields.as_ref().unwrap().column("broken_fraction").unwrap().iter().all(|&f| f == 0.0));
}

/// The envelope's stress at its fold ([`uniform_fold`]).
fn uniform_fold_stress(l: f64, eps: f64) -> f64 {
    uniform_fold(l, eps).1
}

/// Uniform critical stretch on [1, l]: beyond l the envelope's slope is
/// c_f/(l - 1) [ln(l (1 + eps)/J) - eps/(1 + eps)] + ds_m/dJ; its zero J* by bisection, and the
/// envelope's stress there, c_f/(l - 1) [J ln(l/lo) - (l - lo)] + s_m(J) with lo = J/(1 + eps).
fn uniform_fold(l: f64, eps: f64) -> (f64, f64) {
    let (c_f, e_m, nu) = (0.64, 0.01, 0.3);
    let (c1, d1, w) = (e_m / (4.0 * (1.0 + nu)), e_m / (6.0 * (1.0 - 2.0 * nu)), 2.0 * (1.0 - c_f));
    let slope = |j: f64| {
        c_f / (l - 1.0) * ((l * (1.0 + eps) / j).ln() - eps / (1.0 + eps)) + w * (c1 * (1.0 + 1.0 / (j * j)) + d1)
    };
    let (mut a, mut b) = (l, l * (1.0 + eps));
    for _ in 0..200 {
        let m = 0.5 * (a + b);
        if slope(m) > 0.0 {
            a = m;
        } else {
            b = m;
        }
    }
    let lo = b / (1.0 + eps);
    (b, c_f / (l - 1.0) * (b * (l / lo).ln() - (l - lo)) + w * (c1 * (b - 1.0 / b) + d1 * (b - 1.0)))
}

#[test]
fn a_softening_envelope_stops_the_run_where_and_when_the_closed_form_says() {
    let path = PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("scenarios/recruitment/ill_posed/softening_stops.toml");
    // The ramp s* = 0.01 GPa t (E_f = 2.8 GPa) reaches the fold's stress at the muscle end first.
    let t_star = uniform_fold_stress(1.06, 0.02) * 2.8 / 0.01;
    for method in ["ida", "cvode"] {
        let overrides = Overrides {
            method: clap::ValueEnum::from_str(method, false).ok(),
            cells: Some(40),
            ..Overrides::default()
        };
        let results = tendon::run(&Scene::from_file(&path, &overrides).unwrap());
        match &results.models[0].status {
            Status::Failed { t_reached, error: error @ Stop::IllPosed { t, z } } => {
                assert!(
                    (t - t_star).abs() < 1e-10 && *t_reached == *t && *z == 0.0,
                    "{method}: {t} vs {t_star}, Z = {z}"
                );
                assert!(error.advice().contains("lower the load or raise failure_strain"), "{method}");
            }
            other => panic!("{method}: {other:?}"),
        }
        // The outputs before it are kept, none after.
        let times = results.models[0].fields.as_ref().unwrap().column("t").unwrap();
        assert!(times.contains(&0.5) && times.iter().all(|&t| t < t_star), "{method}");
    }
    // From the command line: exit status 1, one line saying where and when, the data written.
    let out = std::env::temp_dir().join(format!("tendon-breaking-cli-{}", std::process::id()));
    let output = crate::common::limited(Command::new(env!("CARGO_BIN_EXE_tendon")).args([
        "run",
        path.to_str().unwrap(),
        "--cells",
        "40",
        "--force",
        "--out",
        out.to_str().unwrap(),
    ]));
    assert_eq!(output.status.code(), Some(1));
    let stderr = String::from_utf8_lossy(&output.stderr);
    let expected = format!("at t = {:.6}", t_star);
    assert!(
        stderr.contains(&expected[..expected.len() - 1]) && stderr.contains("Z = 0: fibril breaking softens"),
        "{stderr}"
    );
    assert!(out.join("fib_fields.csv").exists() && out.join("run.json").exists());
    std::fs::remove_dir_all(&out).ok();
}

/// softening_stops.toml with the failure strain uniform on [0.02 - w, 0.02 + w] (a table) instead of
/// 0.02: it too stops at Z = 0, near the single value's closed-form time. Only the fibrils of
/// critical stretch within J [1/(1.02 + w), 1/(1.02 - w)] can break differently, a fraction at most
/// J 2w/(1.02 - w)^2/(l - 1) each carrying at most 0.02 + w: the envelopes, so their largest
/// stresses (the fold's), differ by at most c_f times that, and the ramp takes 280 time units per
/// unit stress (E_f = 2.8 GPa, 0.01 GPa per unit time).
#[test]
fn a_narrow_distributed_failure_strain_stops_where_the_single_value_does() {
    let w: f64 = 2.5e-4;
    std::fs::write(
        common::scene_dir("breaking").join("narrow_failure.csv"),
        format!("failure_strain,fraction\n{},0\n{},1\n", 0.02 - w, 0.02 + w),
    )
    .unwrap();
    let path = PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("scenarios/recruitment/ill_posed/softening_stops.toml");
    let text = std::fs::read_to_string(path).unwrap().replace(
        "failure_strain = 0.02",
        "failure_strain = { distribution = \"table\", file = \"narrow_failure.csv\" }",
    );
    let text = text.replace("cells = 100", "cells = 40");
    let t_star = uniform_fold_stress(1.06, 0.02) * 2.8 / 0.01;
    let j = 1.07;
    let bound = 280.0 * 0.64 * (j * 2.0 * w / (1.02 - w).powi(2) / 0.06) * (0.02 + w);
    for method in ["ida", "cvode"] {
        let results = tendon::run(&scene(&text.replace("[load]", &format!("[solver]\nmethod = \"{method}\"\n[load]"))));
        match &results.models[0].status {
            Status::Failed { error: Stop::IllPosed { t, z }, .. } => {
                assert!((t - t_star).abs() <= bound && *z == 0.0, "{method}: {t} vs {t_star} (bound {bound}), Z = {z}");
            }
            other => panic!("{method}: {other:?}"),
        }
    }
}

/// The triangular envelope (critical stretch triangular on [1, 1.08], mode 1.08, eps_f = 0.03) in
/// closed form for 1 + eps_f <= J <= 1.08: the fibrils lo = J/(1 + eps_f) <= lambda <= J, density
/// 2 (lambda - 1)/0.08^2, each carrying J/lambda - 1:
/// c_f 2/0.08^2 [(J + 1) lambda - J ln lambda - lambda^2/2] from lo to J, plus the matrix's
/// 2 (1 - c_f) [C_1 (J - 1/J) + D_1 (J - 1)] (docs/model.md, *The FIB law*).
fn triangular_envelope(phi: f64) -> f64 {
    let (c_f, e_m, nu, eps) = (0.64, 0.01, 0.3, 0.03);
    let j = 1.0 + phi;
    let lo = (j / (1.0 + eps)).max(1.0);
    let antiderivative = |l: f64| (j + 1.0) * l - j * l.ln() - l * l / 2.0;
    let fibrils = if j > 1.0 { c_f * 2.0 / 0.0064 * (antiderivative(j) - antiderivative(lo)) } else { 0.0 };
    let (c1, d1) = (e_m / (4.0 * (1.0 + nu)), e_m / (6.0 * (1.0 - 2.0 * nu)));
    fibrils + 2.0 * (1.0 - c_f) * (c1 * (j - 1.0 / j) + d1 * (j - 1.0))
}

/// scenarios/recruitment/weak_band_breaking.toml: at the steady state (t = 100) each cell carries
/// s*, so a(Z) s_env(phi) = s* with a the stiffness profile: phi is the closed-form envelope's
/// inverse there, and the broken fraction F((phi - eps_f)/(1 + eps_f)); the most broken cell is the
/// weakest.
#[test]
fn breaking_in_a_weak_band_follows_the_local_steady_state() {
    let path = PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("scenarios/recruitment/weak_band_breaking.toml");
    for method in ["ida", "cvode"] {
        let overrides = Overrides {
            method: clap::ValueEnum::from_str(method, false).ok(),
            cells: Some(40),
            ..Overrides::default()
        };
        let results = tendon::run(&Scene::from_file(&path, &overrides).unwrap());
        assert!(results.completed(), "{method}: {:?}", results.models[0].status);
        let fields = results.models[0].fields.as_ref().unwrap();
        let (t, z, phi, broken, stress) = (
            fields.column("t").unwrap(),
            fields.column("Z").unwrap(),
            fields.column("phi").unwrap(),
            fields.column("broken_fraction").unwrap(),
            fields.column("stress").unwrap(),
        );
        let s_star = 0.008 / 2.8;
        let mut weakest = (0.0, 0.0);
        for k in (0..z.len()).filter(|&k| t[k] == 100.0) {
            // The last cell's value is written at Z = 1 (its centre is 1 - h/2).
            let zc = z[k].min(1.0 - 0.5 / 40.0);
            let a = 1.0 - 0.3 * (-(zc - 0.5f64).powi(2) / (2.0 * 0.01)).exp();
            let lo = bisect(|phi| a * triangular_envelope(phi) - s_star, (0.03, 0.08));
            // The hold of 99 time units leaves the stress within 1e-10 of s*; what is left is the
            // integration's error, within rtol |phi| = 5e-8 (rtol 1e-6), and F's slope (at most
            // 2 x 0.05/0.08^2/1.03 = 15) times that in the broken fraction.
            assert!((phi[k] - lo).abs() < 1e-7, "{method}: Z = {}: phi {} vs {lo}", z[k], phi[k]);
            let expected = triangular_cdf((lo - 0.03) / 1.03);
            assert!((broken[k] - expected).abs() < 1.5e-6, "{method}: Z = {}: {} vs {expected}", z[k], broken[k]);
            // Each point's stress is its own law's (its stiffness) in its own mode: s* at the steady
            // state, to the envelope's slope (below 0.5) times phi's error.
            assert!((stress[k] - s_star).abs() < 5e-8, "{method}: Z = {}: s' {} vs {s_star}", z[k], stress[k]);
            if broken[k] > weakest.1 {
                weakest = (z[k], broken[k]);
            }
        }
        assert!((weakest.0 - 0.5f64).abs() < 0.02 && weakest.1 > 2.0 * broken[z.len() - 1], "{method}: {weakest:?}");
    }
}

/// A tendon uniform in c_f, written as a profile, takes the heterogeneous path (a law and a history
/// per cell): the same run as the homogeneous one to round-off.
#[test]
fn a_uniform_profile_breaks_as_the_homogeneous_tendon() {
    let breaking = "[material.breaking]\nfailure_strain = 0.03";
    let homogeneous = tendon::run(&scene(&cyclic(breaking, "ida")));
    let profiled = tendon::run(&scene(&cyclic(&format!("{breaking}\n[heterogeneity]\nc_f = 0.64"), "ida")));
    assert!(homogeneous.completed() && profiled.completed());
    let (a, b) = (homogeneous.models[0].fields.as_ref().unwrap(), profiled.models[0].fields.as_ref().unwrap());
    for column in ["phi", "broken_fraction"] {
        let (x, y) = (a.column(column).unwrap(), b.column(column).unwrap());
        assert_eq!(x.len(), y.len());
        let worst = x.iter().zip(y).map(|(p, q)| (p - q).abs()).fold(0.0, f64::max);
        assert!(worst <= 1e-14, "{column}: {worst}");
    }
    assert_eq!(homogeneous.models[0].phases[0].switches, profiled.models[0].phases[0].switches);
}

/// softening_stops.toml's law in a tendon 30% weaker about Z = 0.5, under a held stress the envelope
/// bears at full stiffness: s* below the fold's stress s_fold (closed form), so only cells with
/// a(Z) s_fold < s* can soften, |Z - 0.5| < 0.1 sqrt(2 ln(0.3/(1 - s*/s_fold))). The run stops there
/// (exit 1), not at the muscle end.
#[test]
fn a_weak_band_softens_first_where_the_local_fold_is_below_the_load() {
    let path = PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("scenarios/recruitment/ill_posed/softening_stops.toml");
    let text = std::fs::read_to_string(path)
        .unwrap()
        .replace("cells = 100", "cells = 40\n[heterogeneity]\nstiffness = { shape = \"gaussian\", location = 0.5, depth = 0.3, width = 0.1 }")
        .replace("points = [[0.0, 0.0], [1.0, 0.01]]", "points = [[0.0, 0.0], [1.0, 0.0065], [20.0, 0.0065]]");
    let s_fold = uniform_fold_stress(1.06, 0.02);
    let s_star = 0.0065 / 2.8;
    assert!(s_star < s_fold);
    let half_width = 0.1 * (2.0 * (0.3 / (1.0 - s_star / s_fold)).ln()).sqrt();
    for method in ["ida", "cvode"] {
        let results = tendon::run(&scene(&text.replace("[load]", &format!("[solver]\nmethod = \"{method}\"\n[load]"))));
        match &results.models[0].status {
            Status::Failed { error: Stop::IllPosed { z, .. }, .. } => {
                assert!((z - 0.5).abs() < half_width, "{method}: Z = {z}, band half-width {half_width}");
            }
            other => panic!("{method}: {other:?}"),
        }
    }
}

/// The steady state a run reports (run.json's phi_ss) lies on the envelope's increasing branch: under a
/// load just below the fold's stress it is the closed form's preimage between lambda_max and J*; under
/// a load beyond it there is none (the envelope takes that stress again only far past the fold, at
/// phi = 0.69, through an ill-posed problem).
#[test]
fn the_steady_state_is_on_the_increasing_branch_of_the_envelope() {
    let (c_f, e_m, nu, l, eps) = (0.64, 0.01, 0.3, 1.06, 0.02);
    let (c1, d1, w) = (e_m / (4.0 * (1.0 + nu)), e_m / (6.0 * (1.0 - 2.0 * nu)), 2.0 * (1.0 - c_f));
    // The envelope's stress for J in [lambda_max, J*] (every fibril taut, those below J/(1 + eps) broken).
    let stress = |j: f64| {
        let lo = j / (1.0 + eps);
        c_f / (l - 1.0) * (j * (l / lo).ln() - (l - lo)) + w * (c1 * (j - 1.0 / j) + d1 * (j - 1.0))
    };
    let (j_star, fold) = uniform_fold(l, eps);
    // With a stiffness factor a at the muscle end the stresses scale by a, the fold's porosity stays.
    for a in [1.0, 0.5] {
        let scene_at = |s_max_gpa: f64| {
            scene(&format!(
                "models = [\"FIB\"]\n[material.recruitment]\ndistribution = \"uniform\"\nlambda_max = 1.06\n\
                 [material.breaking]\nfailure_strain = 0.02\n[heterogeneity]\nstiffness = {a}\n[load]\n\
                 kind = \"piecewise\"\npoints = [[0.0, 0.0], [1.0, {s_max_gpa}]]\n[mesh]\ncells = 20\n\
                 [output]\nprobes = [0.0]\n"
            ))
        };
        let law = scene_at(0.001).law_at(tendon::scene::Model::parse("FIB").unwrap(), 0.0);
        let phi_fold = law.softens_at().expect("the envelope softens");
        assert!((phi_fold - (j_star - 1.0)).abs() < 1e-12, "a = {a}: fold at {phi_fold}, closed form {}", j_star - 1.0);
        let s = 0.5 * (stress(l) + fold);
        let steady = |s: &Scene| s.phi_ss(s.models()[0]);
        let phi_ss = steady(&scene_at(a * s * 2.8)).expect("below the fold");
        assert!(
            phi_ss > l - 1.0 && (stress(1.0 + phi_ss) - s).abs() < 1e-12,
            "a = {a}, {phi_ss}: {} vs {s}",
            stress(1.0 + phi_ss)
        );
        assert_eq!(steady(&scene_at(a * 0.01)), None, "a = {a}: {a} x 0.01 GPa is beyond the fold's {a} x {fold} E_f");
        // In compression (J < 1) every fibril is slack and none breaks: the matrix's neo-Hookean law.
        let matrix = |j: f64| w * (c1 * (j - 1.0 / j) + d1 * (j - 1.0));
        let s = -0.002;
        let phi = steady(&scene_at(a * s * 2.8)).expect("compression has a steady state");
        assert!(phi < 0.0 && (matrix(1.0 + phi) - s).abs() < 1e-15, "a = {a}, {phi}: {} vs {s}", matrix(1.0 + phi));
    }
}

/// The cyclic scene's tendon under a load-unload step, s* = 0.015 GPa (below the envelope's fold
/// stress, 0.0177 GPa in closed form) held until t1 = 60, then removed. Both jumps are phase starts,
/// where the modes are settled from the load: the muscle end enters the envelope at once (s* is past
/// the stress of 1 + eps_f), and at t1 every cell, falling, freezes at the J_max it reached. So at
/// the end of the hold every point sits at the closed-form envelope's inverse phi* of s* with
/// F((phi* - eps_f)/(1 + eps_f)) broken; after the unloading that fraction stays broken (nothing
/// heals) while phi falls back towards 0, which the muscle end takes at once. A step of 0.02 GPa, past
/// the fold's stress, stops the run at once.
#[test]
fn a_held_step_breaks_to_the_steady_state_and_the_unloading_keeps_it() {
    let lo = bisect(|phi| triangular_envelope(phi) - 0.015 / 2.8, (0.03, 0.0867));
    let expected = triangular_cdf((lo - 0.03) / 1.03);
    let text = cyclic("[material.breaking]\nfailure_strain = 0.03", "ida").replace(
        "kind = \"cyclic\"\namplitude = 0.015\nomega = 3.141592653589793\nt_end = 6.0",
        "kind = \"load-unload\"\ns_star = 0.015\nt1 = 60.0\nt2 = 100.0",
    );
    let text = text.split("times = [").next().unwrap().to_string()
        + "times = [0.0, 1.0, 5.0, 59.0, 60.5, 61.0, 65.0, 80.0, 100.0]\n\
           fields = [\"phi\", \"broken_fraction\", \"intact_fraction\"]\naverages = true\n";
    for method in ["ida", "cvode"] {
        let text = text.replace("method = \"ida\"", &format!("method = \"{method}\""));
        // A step past the fold's stress puts the muscle end beyond it at once: ill-posed at t = 0, Z = 0.
        match &tendon::run(&scene(&text.replace("s_star = 0.015", "s_star = 0.02"))).models[0].status {
            Status::Failed { error: Stop::IllPosed { t, z }, .. } => assert_eq!((*t, *z), (0.0, 0.0), "{method}"),
            other => panic!("{method}: {other:?}"),
        }
        let results = tendon::run(&scene(&text));
        assert!(results.completed(), "{method}: {:?}", results.models[0].status);
        let fields = results.models[0].fields.as_ref().unwrap();
        let (t, z, phi, broken) = (
            fields.column("t").unwrap(),
            fields.column("Z").unwrap(),
            fields.column("phi").unwrap(),
            fields.column("broken_fraction").unwrap(),
        );
        // Per point, the last (phi, broken fraction) written after t1.
        let mut unloading: BTreeMap<u64, (f64, f64)> = BTreeMap::new();
        for k in 0..z.len() {
            let at = format!("{method}: t = {}, Z = {}", t[k], z[k]);
            if t[k] == 59.0 {
                // 59 time units of hold leave phi within 1e-9 of phi*; the integration's error is
                // within rtol |phi| (rtol 1e-6), and F's slope (15 at most) times that in the fraction.
                assert!((phi[k] - lo).abs() < 1e-7, "{at}: phi {} vs {lo}", phi[k]);
                assert!((broken[k] - expected).abs() < 1.5e-6, "{at}: broken {} vs {expected}", broken[k]);
            } else if t[k] > 60.0 {
                assert!((broken[k] - expected).abs() < 1.5e-6, "{at}: broken {} vs {expected}", broken[k]);
                if z[k] == 0.0 {
                    assert_eq!(phi[k], 0.0, "{at}");
                }
                if let Some(&(before, frozen)) = unloading.get(&z[k].to_bits()) {
                    assert!(phi[k] < before || z[k] == 0.0, "{at}: phi rose from {before} to {}", phi[k]);
                    assert_eq!(broken[k], frozen, "{at}: the broken fraction changed while frozen");
                }
                unloading.insert(z[k].to_bits(), (phi[k], broken[k]));
            }
        }
        // At the steady state the stress is s* everywhere, each cell's on its own branch: its average
        // is s*, and the strain's is phi*.
        let averages = results.models[0].averages.as_ref().unwrap();
        let (t, s_avg, e_avg) =
            (averages.column("t").unwrap(), averages.column("s_avg").unwrap(), averages.column("e_avg").unwrap());
        let k = t.iter().position(|&t| t == 59.0).unwrap();
        assert!((s_avg[k] - 0.015 / 2.8).abs() < 1e-8, "{method}: s_avg {} vs {}", s_avg[k], 0.015 / 2.8);
        assert!((e_avg[k] - lo).abs() < 1e-7, "{method}: e_avg {} vs {lo}", e_avg[k]);
        // Far from recovered at t2: the unloaded tendon's diffusivity has collapsed.
        assert_eq!(unloading.len(), 42, "{method}");
        // Each of the 41 points (the muscle end and 40 cells) enters the envelope once under the load
        // and freezes once, at t1 at the latest (a cell may freeze at its steady state, within
        // round-off of phi*, and never go past it again).
        let switches: u64 = results.models[0].phases.iter().map(|p| p.switches.unwrap()).sum();
        assert_eq!(switches, 82, "{method}");
        assert!(unloading[&1f64.to_bits()].0 > 0.01, "{method}: {:?}", unloading[&1f64.to_bits()]);
    }
}

/// The triangular frozen law (the envelope's fibrils, [`triangular_envelope`], with those below
/// lo = J_max/(1 + eps_f) broken) at phi, for a point whose largest porosity was phi_max.
fn triangular_frozen(phi: f64, phi_max: f64) -> f64 {
    let (c_f, e_m, nu) = (0.64, 0.01, 0.3);
    let j = 1.0 + phi;
    let (lo, hi) = (((1.0 + phi_max) / 1.03).max(1.0), j.min(1.08));
    let antiderivative = |l: f64| (j + 1.0) * l - j * l.ln() - l * l / 2.0;
    let fibrils = if hi > lo { c_f * 2.0 / 0.0064 * (antiderivative(hi) - antiderivative(lo)) } else { 0.0 };
    let (c1, d1) = (e_m / (4.0 * (1.0 + nu)), e_m / (6.0 * (1.0 - 2.0 * nu)));
    fibrils + 2.0 * (1.0 - c_f) * (c1 * (j - 1.0 / j) + d1 * (j - 1.0))
}

/// The root of an increasing `f` on [lo, hi], by bisection.
fn bisect(f: impl Fn(f64) -> f64, (mut lo, mut hi): (f64, f64)) -> f64 {
    for _ in 0..100 {
        let mid = 0.5 * (lo + hi);
        if f(mid) < 0.0 {
            lo = mid;
        } else {
            hi = mid;
        }
    }
    lo
}

/// The muscle end under a protocol: s* ramped to 0.015 GPa over [0, 1] on the envelope, then, from a
/// phase start, dropped to 0.005 GPa at once or ramped down to it over [1, 2]. At t = 1 it is at the
/// closed-form envelope's inverse phi* of the peak; once the load falls it is frozen with
/// J_max = 1 + phi* (the largest it reached during the ramp, not at an event), so it keeps
/// F((phi* - eps_f)/(1 + eps_f)) broken, and under 0.005 GPa it sits at the closed-form frozen law's
/// inverse.
#[test]
fn a_dropped_load_freezes_the_muscle_end_at_the_largest_strain_it_reached() {
    let peak = bisect(|phi| triangular_envelope(phi) - 0.015 / 2.8, (0.03, 0.0867));
    let held = bisect(|phi| triangular_frozen(phi, peak) - 0.005 / 2.8, (0.0, peak));
    let broken = triangular_cdf((peak - 0.03) / 1.03);
    let phase = |shape: &str, duration: f64| {
        format!("[[load.phases]]\ncontrol = \"stress\"\nduration = {duration}\nshape = \"{shape}\"\n")
    };
    let up = phase("ramp", 1.0) + "from = 0.0\nto = 0.015\n";
    let dropped = format!("kind = \"protocol\"\n{up}{}value = 0.005", phase("constant", 3.0));
    let ramped_down = format!(
        "kind = \"protocol\"\n{up}{}from = 0.015\nto = 0.005\n{}value = 0.005",
        phase("ramp", 1.0),
        phase("constant", 2.0)
    );
    for (protocol, method) in [(&dropped, "ida"), (&dropped, "cvode"), (&ramped_down, "ida"), (&ramped_down, "cvode")] {
        let held_from = if protocol == &dropped { 1.5 } else { 2.0 };
        let text = cyclic("[material.breaking]\nfailure_strain = 0.03", method)
            .replace("kind = \"cyclic\"\namplitude = 0.015\nomega = 3.141592653589793\nt_end = 6.0", protocol);
        let text = text.split("times = [").next().unwrap().to_string()
            + "times = [0.0, 0.5, 1.0, 1.5, 2.0, 4.0]\nfields = [\"phi\", \"broken_fraction\", \"intact_fraction\"]\n";
        let results = tendon::run(&scene(&text));
        assert!(results.completed(), "{method}: {:?}", results.models[0].status);
        let fields = results.models[0].fields.as_ref().unwrap();
        let (t, z, phi, fraction) = (
            fields.column("t").unwrap(),
            fields.column("Z").unwrap(),
            fields.column("phi").unwrap(),
            fields.column("broken_fraction").unwrap(),
        );
        for k in (0..z.len()).filter(|&k| z[k] == 0.0 && t[k] >= 1.0) {
            // The boundary value is the load's inverse, to the inversion's round-off.
            if t[k] == 1.0 || t[k] >= held_from {
                let expected = if t[k] == 1.0 { peak } else { held };
                assert!((phi[k] - expected).abs() < 1e-12, "{method}: t = {}: phi_b {} vs {expected}", t[k], phi[k]);
            }
            // (F's slope, 15 at most, times that.)
            assert!((fraction[k] - broken).abs() < 1.5e-11, "{method}: t = {}: {} vs {broken}", t[k], fraction[k]);
        }
    }
}
