//! Displacement control at the muscle end, checked against what holds independently of the solver:
//! the volume the prescribed extension puts in, the exact constant-flux consolidation series, the
//! stress-controlled run it must reproduce, and the uniform state a held extension relaxes to. Also the
//! near-zero-diffusion limit of the algebraic boundary.

use crate::common;

use tendon::analysis::consolidation::constant_flux_phi;
use tendon::drive::{run, run_model, ModelRun, Status, Stop};
use tendon::scene::{Model, Scene};
use tendon::table::Table;

fn scene(text: &str) -> Scene {
    common::scene("displacement", text)
}

fn with_method(scene: Scene, method: &str) -> Scene {
    scene.replace(&[("solver.method", toml::Value::String(method.into()))]).unwrap()
}

fn column(table: &Option<Table>, name: &str) -> Vec<f64> {
    table.as_ref().expect("table written").column(name).expect("column").to_vec()
}

fn completed(m: &ModelRun) {
    assert_eq!(m.status, Status::Completed, "{} did not complete", m.model.name());
}

/// The time reached and the stop of a run that must have failed.
fn failed<'a>(m: &'a ModelRun, method: &str) -> (f64, &'a Stop) {
    let Status::Failed { t_reached, error } = &m.status else { panic!("{method}: the run completed") };
    (*t_reached, error)
}

const TIMES: &str = "[0.0, 0.05, 0.1, 0.2, 0.4, 0.6, 0.8, 1.0, 1.5, 2.0]";

/// Under displacement control the integral of phi is u(t) at every output time, to the Newton
/// tolerance: the prescribed inflow enters the cell equations directly and BDF keeps linear invariants.
#[test]
fn the_integral_of_phi_is_the_prescribed_extension() {
    for method in ["ida", "cvode"] {
        let s = with_method(
            scene(&format!(
                r#"
models = ["FIB", "NH"]
[load]
kind = "ramp-hold-displacement"
extension = 0.05
ramp_time = 0.5
t_end = 2.0
[output]
times = {TIMES}
averages = true
boundary = true
"#
            )),
            method,
        );
        for m in run(&s).models {
            completed(&m);
            let (t, e_avg) = (column(&m.averages, "t"), column(&m.averages, "e_avg"));
            let extension = column(&m.boundary, "extension");
            for k in 0..t.len() {
                let u = 0.05 * (t[k] / 0.5).min(1.0);
                // rtol 1e-6 of the extension per Newton solve, a few hundred steps.
                assert!(
                    (e_avg[k] - u).abs() < 1e-9,
                    "{method} {}: t={} e_avg {} u {u}",
                    m.model.name(),
                    t[k],
                    e_avg[k]
                );
                assert_eq!(extension[k], e_avg[k]);
            }
        }
    }
}

/// The linear law with mobility 1 under an extension ramp u = q t is exactly linear diffusion with a
/// constant inflow q: phi matches the constant-flux series, at second order in space.
#[test]
fn an_extension_ramp_of_the_linear_law_matches_the_constant_flux_series() {
    let error = |cells: usize, method: &str| {
        let s = with_method(
            scene(&format!(
                r#"
models = ["linear"]
[material]
permeability = "constant-mobility"
[load]
kind = "ramp-hold-displacement"
extension = 0.01
ramp_time = 1.0
t_end = 1.0
[mesh]
cells = {cells}
[solver]
rtol = 1e-10
atol = 1e-16
[output]
times = [0.1, 0.2, 0.5, 1.0]
fields = ["phi"]
"#
            )),
            method,
        );
        let m = run_model(&s, Model::parse("linear").unwrap(), &Default::default());
        completed(&m);
        let d = s.material().e_t();
        let (t, z, phi) = (column(&m.fields, "t"), column(&m.fields, "Z"), column(&m.fields, "phi"));
        (0..phi.len())
            .filter(|&k| z[k] > 0.0 && z[k] < 1.0)
            .map(|k| (phi[k] - constant_flux_phi(z[k], t[k], d, 0.01)).abs() / 0.01)
            .fold(0.0, f64::max)
    };
    for method in ["ida", "cvode"] {
        let (e100, e200) = (error(100, method), error(200, method));
        let order = (e100 / e200).log2();
        assert!(e200 < 1e-4, "{method}: error at 200 cells {e200:e} of u");
        assert!(order > 1.8, "{method}: observed order {order} ({e100:e} -> {e200:e})");
    }
}

/// Stress control and the displacement control that prescribes its computed extension give the same
/// phi, both ways. The histories are tables at 401 times, linear in between, and that is the only
/// difference: a linear u has a piecewise constant inflow, wrong by up to dt/2 |u''| in each interval
/// but exact on average, which reaches the cells through a boundary layer sqrt(D dt) deep, so phi moves
/// by about dt^(3/2) |u''| / sqrt(D); a linear s* is off by dt^2/8 |s*''|, phi by that over ds'/dphi.
/// The second derivatives are measured from the tables themselves.
#[test]
fn stress_and_displacement_control_agree_on_each_others_histories() {
    let dt: f64 = 0.005;
    let times: Vec<f64> = (0..=400).map(|i| i as f64 * dt).collect();
    let times_toml = format!("{times:?}");
    let probes = "probes = [0.0, 0.25, 0.5, 1.0]\nboundary = true";
    let run_one = |load: &str| {
        let s = scene(&format!(
            "models = [\"NH\"]\n[load]\n{load}\n[mesh]\ncells = 100\n[solver]\nrtol = 1e-9\natol = 1e-12\n[output]\ntimes = {times_toml}\n{probes}\n"
        ));
        let m = run_model(&s, Model::parse("NH").unwrap(), &Default::default());
        completed(&m);
        m
    };
    let table = |v: &[f64]| {
        let rows: Vec<String> = times.iter().zip(v).map(|(t, v)| format!("[{t:?}, {v:?}]")).collect();
        format!("points = [{}]", rows.join(", "))
    };
    let curvature = |v: &[f64]| v.windows(3).map(|w| (w[0] - 2.0 * w[1] + w[2]).abs() / (dt * dt)).fold(0.0, f64::max);
    let compare = |a: &ModelRun, b: &ModelRun, allowed: f64, what: &str| {
        let (pa, pb) = (column(&a.probes, "phi"), column(&b.probes, "phi"));
        let diff = pa.iter().zip(&pb).fold(0.0_f64, |d, (x, y)| d.max((x - y).abs()));
        assert!(diff <= allowed, "{what}: phi differs by {diff:e} (allowed {allowed:e})");
    };
    let e_t: f64 = 0.6436;
    // Stress -> displacement: a smooth cyclic stress, s* = A/2 (1 - cos(pi t)).
    let stress = run_one("kind = \"cyclic\"\namplitude = 0.05\nomega = 3.141592653589793\nt_end = 2.0");
    let extension = column(&stress.boundary, "extension");
    let replay = run_one(&format!("kind = \"piecewise-displacement\"\n{}", table(&extension)));
    let allowed = 2.0 * dt.powf(1.5) * curvature(&extension) / e_t.sqrt() + 1e-7;
    compare(&stress, &replay, allowed, "stress -> displacement");
    // Displacement -> stress: a smooth extension, then the recorded reaction (in GPa) as the load.
    let displaced = run_one("kind = \"cyclic-displacement\"\namplitude = 0.02\nomega = 3.141592653589793\nt_end = 2.0");
    let reaction: Vec<f64> = column(&displaced.boundary, "s_total").iter().map(|s| s * 2.8).collect();
    let replay = run_one(&format!("kind = \"piecewise\"\n{}", table(&reaction)));
    // ds'/dphi of NH stays above E_T/2 at these strains (|phi| <= 0.02).
    let allowed = 2.0 * dt * dt / 8.0 * curvature(&reaction) / 2.8 / (0.5 * e_t) + 1e-7;
    compare(&displaced, &replay, allowed, "displacement -> stress");
}

/// A held extension relaxes to uniform phi = extension, and the reaction to s'(extension).
#[test]
fn stress_relaxation_ends_uniform_with_the_reaction_of_the_law() {
    for method in ["ida", "cvode"] {
        let s = with_method(
            scene(
                r#"
models = ["FIB", "NH"]
[load]
kind = "ramp-hold-displacement"
extension = 0.0599
ramp_time = 0.5
t_end = 30.0
[output]
times = [0.0, 0.5, 30.0]
fields = ["phi"]
boundary = true
"#,
            ),
            method,
        );
        for m in run(&s).models {
            completed(&m);
            let law = m.model.law(s.material());
            let (t, phi) = (column(&m.fields, "t"), column(&m.fields, "phi"));
            let last: Vec<f64> = t.iter().zip(&phi).filter(|(t, _)| **t == 30.0).map(|(_, p)| *p).collect();
            let spread = last.iter().map(|p| (p - 0.0599).abs()).fold(0.0, f64::max);
            assert!(spread < 1e-6, "{method} {}: phi departs from the extension by {spread:e}", m.model.name());
            let reaction = *column(&m.boundary, "s_total").last().unwrap();
            let expected = law.stress(0.0599);
            assert!(
                (reaction - expected).abs() < 1e-6 * expected,
                "{method} {}: reaction {reaction} vs s'(0.0599) = {expected}",
                m.model.name()
            );
        }
    }
}

/// Shortening faster than the tendon can drain stops the run with the time, Z = 0 and the data so far.
#[test]
fn an_infeasible_shortening_rate_stops_the_run_with_its_data() {
    for method in ["ida", "cvode"] {
        let s = with_method(
            scene(
                r#"
models = ["FIB"]
[load]
kind = "piecewise-displacement"
points = [[0.0, 0.0], [1.0, 0.05], [1.001, 0.0]]
[output]
times = [0.0, 0.5, 1.0, 1.001]
probes = [0.0, 1.0]
boundary = true
"#,
            ),
            method,
        );
        let m = run_model(&s, Model::parse("FIB").unwrap(), &Default::default());
        let (t_reached, error) = failed(&m, method);
        assert!(
            matches!(error, Stop::Infeasible { .. } | Stop::OutOfRange { .. }),
            "{method}: stopped for another reason: {error}"
        );
        assert!((1.0..1.001).contains(&t_reached), "{method}: stopped at {t_reached}");
        // The advice names the remedy for this stop.
        let remedy = if matches!(error, Stop::Infeasible { .. }) { "slow it down" } else { "reduce the compression" };
        assert!(error.advice().contains(remedy), "{method}: {}", error.advice());
        assert_eq!(column(&m.boundary, "t"), vec![0.0, 0.5, 1.0], "{method}: the data up to the stop is kept");
    }
}

/// With the boundary row in porosity units IDA's step count no longer depends on
/// E_m (at most 1.5x CVODE's and 1.5x its own at E_m = 2.8e-6 GPa; it was 46x CVODE's at 1e-12 GPa).
#[test]
fn ida_steps_do_not_grow_as_the_matrix_modulus_vanishes() {
    let steps = |e_m: &str, method: &str| {
        let s = with_method(
            scene(&format!(
                r#"
models = ["FIB"]
[material]
E_m = {e_m}
[load]
kind = "load-unload"
s_star = 0.069
t1 = 3.0
t2 = 21.0
[solver]
rtol = 1e-6
atol = 1e-8
[output]
probes = [1.0]
times = [21.0]
"#
            )),
            method,
        );
        let m = run_model(&s, Model::parse("FIB").unwrap(), &Default::default());
        completed(&m);
        m.total.steps as f64
    };
    let ida_reference = steps("2.8e-6", "ida");
    for e_m in ["2.8e-10", "1e-12"] {
        let (ida, cvode) = (steps(e_m, "ida"), steps(e_m, "cvode"));
        assert!(ida <= 1.5 * cvode, "E_m = {e_m} GPa: IDA {ida} steps, CVODE {cvode}");
        assert!(ida <= 1.5 * ida_reference, "E_m = {e_m} GPa: IDA {ida} steps, {ida_reference} at 2.8e-6");
    }
}

/// A shortening of the linear law (constant mobility: linear diffusion) that drains the muscle end
/// past zero porosity (too fast for the flux to spread: the extension asked for, -0.42, is above
/// -Phi_0) stops where the constant-flux series puts phi(0, t) = -Phi_0: at Z = 0, in the step that
/// crosses that time, with the data so far and the advice to reduce the compression.
#[test]
fn a_shortening_past_zero_porosity_stops_when_the_series_reaches_it() {
    for method in ["ida", "cvode"] {
        let s = with_method(
            scene(
                r#"
models = ["linear"]
[material]
permeability = "constant-mobility"
[load]
kind = "ramp-hold-displacement"
extension = -0.42
ramp_time = 0.6
t_end = 0.6
[mesh]
cells = 200
[solver]
rtol = 1e-9
atol = 1e-14
max_step = 1e-3
[output]
times = [0.0, 0.1, 0.2, 0.5, 0.6]
boundary = true
"#,
            ),
            method,
        );
        let (d, floor) = (s.material().e_t(), -s.material().phi_0());
        // phi(0, t) falls monotonically: bisect the series for the time it reaches the floor.
        let (mut lo, mut hi) = (1e-3, 0.6);
        assert!(constant_flux_phi(0.0, lo, d, -0.7) > floor && constant_flux_phi(0.0, hi, d, -0.7) < floor);
        for _ in 0..60 {
            let mid = 0.5 * (lo + hi);
            if constant_flux_phi(0.0, mid, d, -0.7) > floor {
                lo = mid
            } else {
                hi = mid
            }
        }
        let t_c = 0.5 * (lo + hi);
        let m = run_model(&s, Model::parse("linear").unwrap(), &Default::default());
        let (t_reached, error) = failed(&m, method);
        let Stop::OutOfRange { t, z, phi, floor: reported } = error else {
            panic!("{method}: stopped for another reason: {error}")
        };
        assert_eq!((*z, *reported), (0.0, floor), "{method}");
        // The stop is at the end of the step that crosses the series' time (to the mesh's error, about
        // 1e-5 in phi at 200 cells, 1e-5 in time), and the time reached is that step's start.
        assert!(t_reached <= *t && t - t_reached <= 1e-3 * (1.0 + 1e-9), "{method}: {t_reached} and {t}");
        assert!(*t > t_c - 1e-4 && t_reached < t_c + 1e-4, "{method}: the step [{t_reached}, {t}] misses {t_c}");
        assert!(*phi <= floor && *phi > floor - 2e-3, "{method}: phi = {phi}");
        assert_eq!(error.flag_name(), "PHI_OUT_OF_RANGE");
        let advice = error.advice();
        assert!(advice.contains("reduce the compression"), "{method}: {advice}");
        assert_eq!(column(&m.boundary, "t"), vec![0.0, 0.1, 0.2], "{method}: the data up to the stop is kept");
    }
}
