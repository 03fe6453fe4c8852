//! The Rust kernels (vector operations and band LU) against SUNDIALS' serial vector and
//! `SUNLinSol_Band` on a whole run: the FIB load-unload scene of figure 6b at 100 cells and tight
//! tolerances, by IDA and by CVODE. The Rust kernels agree with SUNDIALS' arithmetic to round-off
//! (8-lane sums, reciprocal pivots; the unit tests bound each kernel's difference), so the runs take
//! slightly different steps and must agree to the tolerance the runs are made at.

use tendon::drive::{run, ModelRun, Status};
use tendon::scene::{Kernels, Method, Overrides, Scene};
use tendon::table::Table;

const RTOL: f64 = 1e-8;

fn scene(method: Method, kernels: Kernels) -> Scene {
    let text = r#"
models = ["FIB", "NH"]
[load]
kind = "load-unload"
s_star = 0.069
t1 = 3.0
t2 = 21.0
[mesh]
cells = 100
[solver]
rtol = 1e-8
atol = 1e-11
[output]
times = [0.0, 0.5, 1.0, 2.0, 3.0, 4.0, 6.0, 9.0, 12.0, 15.0, 18.0, 21.0]
fields = ["phi", "stress"]
probes = [0.0, 0.5, 1.0]
probe_fields = ["phi", "stress", "R_c"]
averages = true
"#;
    let s = Scene::from_toml(text, "kernels.toml", "kernels", &Overrides::default()).unwrap();
    assert_eq!(s.solver().kernels(), Kernels::Rust, "the default");
    let (method, kernels) = (toml::Value::try_from(method).unwrap(), toml::Value::try_from(kernels).unwrap());
    s.replace(&[("solver.method", method), ("solver.kernels", kernels)]).unwrap()
}

/// The largest difference between two tables, relative to each column's largest magnitude.
fn max_relative_difference(a: &Table, b: &Table) -> f64 {
    assert_eq!(a.columns(), b.columns());
    assert_eq!(a.len(), b.len());
    let mut worst: f64 = 0.0;
    for column in a.columns() {
        let (x, y) = (a.column(column).unwrap(), b.column(column).unwrap());
        let scale = x.iter().fold(f64::MIN_POSITIVE, |m, v| m.max(v.abs()));
        for (p, q) in x.iter().zip(y) {
            worst = worst.max((p - q).abs() / scale);
        }
    }
    worst
}

fn tables(m: &ModelRun) -> [(&'static str, &Table); 3] {
    [
        ("probes", m.probes.as_ref().unwrap()),
        ("averages", m.averages.as_ref().unwrap()),
        ("fields", m.fields.as_ref().unwrap()),
    ]
}

/// The runs' step counts agree to 2% and every output to 10 rtol relative to its column's
/// largest magnitude: the kernels differ at round-off, which moves the step sequence, and each run's
/// own time-integration error is of the order of rtol (with `kernels = "sundials"` these outputs
/// differ from the same run at rtol 1e-10 by up to 3.3 rtol), so two runs may differ by the sum of
/// theirs. (They differ by 2.1 rtol at most: CVODE's FIB probes; NH by 3e-15.)
#[test]
fn rust_kernels_take_sundials_steps_and_write_sundials_numbers_to_tolerance() {
    for method in [Method::Ida, Method::Cvode] {
        let sundials = run(&scene(method, Kernels::Sundials));
        let rust = run(&scene(method, Kernels::Rust));
        for (s, r) in sundials.models.iter().zip(&rust.models) {
            let label = format!("{method:?} {:?}", s.model);
            assert_eq!(s.status, Status::Completed, "{label} sundials");
            assert_eq!(r.status, Status::Completed, "{label} rust");
            eprintln!(
                "{label}: sundials {} steps, {} evaluations; rust {} steps, {} evaluations",
                s.total.steps, s.total.rhs_evals, r.total.steps, r.total.rhs_evals
            );
            let (a, b) = (s.total.steps as f64, r.total.steps as f64);
            assert!((a - b).abs() <= 0.02 * a, "{label}: {a} and {b} steps");
            for ((name, a), (_, b)) in tables(s).into_iter().zip(tables(r)) {
                let d = max_relative_difference(a, b);
                eprintln!("{label} {name}: relative difference {d:e}");
                assert!(d <= 10.0 * RTOL, "{label} {name}: relative difference {d:e}");
            }
        }
    }
}
