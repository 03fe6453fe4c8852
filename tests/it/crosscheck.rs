//! Every solver path solves the same scene to the same answer, within a small multiple of the
//! tolerance, at every output.

use tendon::analysis::crosscheck::{crosscheck, PATHS};
use tendon::scene::{Overrides, Scene};

fn scene(models: &str) -> Scene {
    // R_c is a quantity of the FIB law only: asking an NH-only scene for it is an error.
    let r_c = if models.contains("FIB") { r#", "R_c""# } else { "" };
    let text = format!(
        r#"
models = {models}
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
times = [0.01, 0.1, 1.0, 3.0, 3.5, 6.0, 21.0]
fields = ["phi", "stress"]
probes = [0.0, 0.5, 1.0]
probe_fields = ["phi", "stress"{r_c}]
averages = true
"#
    );
    Scene::from_toml(&text, "crosscheck.toml", "crosscheck", &Overrides::default()).unwrap()
}

#[test]
fn all_paths_agree_for_fib_load_unload_and_nh() {
    for models in [r#"["FIB"]"#, r#"["NH"]"#] {
        let check = crosscheck(&scene(models), 10.0, None, |_| {});
        assert_eq!(check.runs.len(), PATHS.len());
        assert!(check.runs.iter().all(|r| r.results.completed()));
        // Every path is compared on every written column.
        let columns = if models.contains("FIB") { 2 + 3 + 2 } else { 2 + 2 + 2 };
        assert_eq!(check.differences.len(), (PATHS.len() - 1) * columns);
        for d in &check.differences {
            assert!(
                d.max_abs <= d.allowed,
                "{} {} {} {}: {:e} > {:e}",
                d.path,
                d.model,
                d.table,
                d.column,
                d.max_abs,
                d.allowed
            );
        }
        assert!(check.passes());
    }
}
