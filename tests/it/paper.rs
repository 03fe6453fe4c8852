//! The paper's numbers and the scheme's conservation, through the library.

use crate::common;

use tendon::drive::{run, ModelRun, Status};
use tendon::physics::{invert_stress, Fib};
use tendon::scene::Scene;

fn scene(text: &str) -> Scene {
    common::scene("paper", text)
}

fn model<'a>(runs: &'a [ModelRun], name: &str) -> &'a ModelRun {
    let m = runs.iter().find(|m| m.model.name() == name).expect("model ran");
    assert_eq!(m.status, Status::Completed, "{name} failed");
    m
}

/// The probe value of `column` at (t, Z).
fn probe(m: &ModelRun, t: f64, z: f64, column: &str) -> f64 {
    let table = m.probes.as_ref().expect("probes written");
    let (times, at, values) = (table.column("t").unwrap(), table.column("Z").unwrap(), table.column(column).unwrap());
    (0..values.len()).find(|&i| times[i] == t && at[i] == z).map(|i| values[i]).expect("row present")
}

/// Loaded long enough, the porosity is the inverted stress law everywhere (FIB 0.0599437, NH with
/// nu = 0.3: 0.0240277, for s* = 0.069 GPa).
#[test]
fn steady_states_equal_the_inverted_law() {
    let runs = run(&scene(
        r#"
models = ["FIB", "NH"]
[load]
kind = "constant"
s_star = 0.069
t_end = 40.0
[mesh]
cells = 100
[solver]
rtol = 1e-8
atol = 1e-11
[output]
times = [40.0]
fields = ["phi", "stress"]
"#,
    ))
    .models;
    for (name, expected) in [("FIB", 0.0599437), ("NH", 0.0240277)] {
        let m = model(&runs, name);
        let fields = m.fields.as_ref().unwrap();
        let exact = m.phi_ss.unwrap();
        assert!((exact - expected).abs() < 5e-8, "{name}: inverted law {exact}");
        for phi in fields.column("phi").unwrap() {
            assert!((phi - exact).abs() < 1e-7 * exact, "{name}: phi {phi} vs {exact}");
        }
        for s in fields.column("stress").unwrap() {
            assert!((s - 0.069 / 2.8).abs() < 1e-7 * 0.0246, "{name}: stress {s}");
        }
    }
}

/// d/dt of the fluid volume (the integral of phi) equals the inflow Q(0, t): the volume gained
/// between two times equals the integral of the inflow, by Simpson's rule on dense output.
#[test]
fn fluid_volume_is_conserved() {
    let n = 2000;
    let (t0, t1) = (0.2, 3.0);
    let times: Vec<String> = (0..=n).map(|k| format!("{:?}", t0 + (t1 - t0) * k as f64 / n as f64)).collect();
    let runs = run(&scene(&format!(
        r#"
models = ["FIB"]
[load]
kind = "constant"
s_star = 0.069
t_end = 3.0
[mesh]
cells = 200
[solver]
rtol = 1e-9
atol = 1e-12
[output]
times = [{}]
probes = [0.0]
probe_fields = ["Q"]
averages = true
"#,
        times.join(", ")
    )))
    .models;
    let m = model(&runs, "FIB");
    let q = m.probes.as_ref().unwrap().column("Q").unwrap();
    let e = m.averages.as_ref().unwrap().column("e_avg").unwrap();
    let dt = (t1 - t0) / n as f64;
    let simpson: f64 = (0..n / 2).map(|k| dt / 3.0 * (q[2 * k] + 4.0 * q[2 * k + 1] + q[2 * k + 2])).sum();
    let gained = e[n] - e[0];
    assert!((gained - simpson).abs() < 1e-6 * gained, "volume gained {gained}, inflow {simpson}");
    // The run's own balance over [0, 3]: the volume at the end against the integrated inflow.
    let b = m.volume_balance;
    assert!((b.volume - e[n]).abs() < 1e-15, "balance volume {} vs e_avg {}", b.volume, e[n]);
    assert!(b.error.abs() < 1e-6 * b.volume, "volume balance error {:e} of {:e}", b.error, b.volume);
}

/// Section 3.2: R_c(Z = 1, t = 21) about 26% after loading to t1 = 3 (our converged value is 0.2546);
/// at s* = 0.0025 E_f about 65% of fibrils are recruited at the end of loading (t1 = 10).
#[test]
fn recruitment_matches_the_paper() {
    let long = run(&scene(
        r#"
models = ["FIB"]
[load]
kind = "load-unload"
s_star = 0.069
t1 = 3.0
t2 = 21.0
[mesh]
cells = 400
[solver]
rtol = 1e-7
atol = 1e-10
[output]
times = [21.0]
probes = [1.0]
probe_fields = ["R_c"]
"#,
    ))
    .models;
    let r_c = probe(model(&long, "FIB"), 21.0, 1.0, "R_c");
    assert!((r_c - 0.26).abs() < 0.01, "R_c(1, 21) = {r_c}");

    let small = run(&scene(
        r#"
models = ["FIB"]
[load]
kind = "load-unload"
s_star = 0.007
t1 = 10.0
t2 = 20.0
[mesh]
cells = 200
[output]
times = [10.0]
probes = [0.0, 0.5, 1.0]
probe_fields = ["R_c"]
"#,
    ))
    .models;
    let law = Fib::paper();
    let steady = law.r_c(invert_stress(&law, 0.0025).unwrap());
    assert!((steady - 0.65).abs() < 0.01, "R_c at steady state {steady}");
    for z in [0.0, 0.5, 1.0] {
        let r = probe(model(&small, "FIB"), 10.0, z, "R_c");
        assert!((r - steady).abs() < 2e-3, "R_c({z}, 10) = {r}, steady {steady}");
    }
}
