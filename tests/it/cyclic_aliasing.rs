//! A cyclic load must be seen by the integrator whatever the step sequence. IDA's first step is a
//! thousandth of the phase, so over 1000 periods it is one whole period: without a step bound every
//! step lands where s* = 0 and the run reports an unloaded tendon. The check is physical,
//! not a comparison of the code with itself: at the load's peaks the boundary porosity is the inverted
//! law's phi_ss(A), and the porosity inside lies between 0 and that quasi-static bound (a maximum
//! principle of the diffusion problem) and well above 0 near the muscle.

use std::f64::consts::TAU;
use tendon::physics::invert_stress;
use tendon::scene::{Overrides, Scene};

fn peak_porosity(method: &str, omega: f64, periods: f64) -> (f64, Vec<f64>) {
    let period = TAU / omega;
    // Peaks of s* = A/2 (1 - cos omega t) over the last three periods.
    let times: Vec<String> = (1..=3).rev().map(|k| format!("{:e}", (periods - k as f64 + 0.5) * period)).collect();
    let text = format!(
        r#"
        models = ["NH"]
        [load]
        kind = "cyclic"
        amplitude = 0.069
        omega = {omega:e}
        t_end = {t_end:e}
        [solver]
        method = "{method}"
        atol = 1e-11
        [mesh]
        cells = 50
        [output]
        times = [{times}]
        probes = [0.0, 0.01, 0.1]
        probe_fields = ["phi"]
        "#,
        t_end = periods * period,
        times = times.join(", ")
    );
    let scene = Scene::from_toml(&text, "aliasing.toml", "aliasing", &Overrides::default()).unwrap();
    let results = tendon::run(&scene);
    assert!(results.completed(), "{method} omega={omega}: {:?}", results.models[0].status);
    let law = scene.models()[0].law(scene.material());
    let phi_ss = invert_stress(law.as_ref(), scene.load().unwrap().s_star_max()).unwrap();
    (phi_ss, results.models[0].probes.as_ref().unwrap().column("phi").unwrap().to_vec())
}

#[test]
fn every_period_of_a_fast_cyclic_load_is_seen_by_both_integrators() {
    for method in ["ida", "cvode"] {
        let (phi_ss, phi) = peak_porosity(method, 1e4, 1000.0);
        // Rows: for each of the three peak times, the probes Z = 0, 0.01 (first cell centre: h/2) and 0.1.
        for row in phi.chunks(3) {
            // phi_b is dense output here (IDA interpolates the algebraic unknown too): not exact.
            assert!(
                (row[0] - phi_ss).abs() <= 1e-6 * phi_ss,
                "{method}: phi(0) = {} at a peak, phi_ss = {phi_ss}",
                row[0]
            );
            for &p in &row[1..] {
                assert!(p <= phi_ss * (1.0 + 1e-6) && p >= -1e-9, "{method}: {p} outside [0, phi_ss = {phi_ss}]");
            }
            assert!(row[1] > 0.5 * phi_ss, "{method}: phi(h/2) = {} at a peak: the load was not seen", row[1]);
            assert!(row[2] > 0.1 * phi_ss, "{method}: phi(0.1) = {} at a peak: the load was not seen", row[2]);
        }
    }
}
