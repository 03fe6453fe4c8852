//! Progressive breaking at the edges of its range: a band so narrow that IDA once stalled on its
//! envelope events, and failure strains so small that the root finder's sign test underflowed.

use crate::common;

use std::path::PathBuf;
use tendon::drive::Status;
use tendon::scene::Scene;

fn scene(text: &str) -> Scene {
    common::scene("breaking-edges", text)
}

/// scenarios/recruitment/weak_band_breaking.toml with its band narrowed to width 0.0707 on 40 cells:
/// near the steady state IDA once ended every step on a root of an envelope cell's rate hovering at
/// zero and stalled at t = 65.3. It completes on both integrators within a time limit, and their
/// probes agree to a few times the global error rtol/atol allow.
#[test]
fn a_narrow_weak_band_completes_on_ida_and_agrees_with_cvode() {
    let dir = common::scratch("breaking", "narrow-band");
    let text = std::fs::read_to_string(
        PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("scenarios/recruitment/weak_band_breaking.toml"),
    )
    .unwrap()
    .replace("width = 0.1 }", "width = 0.0707 }");
    assert!(text.contains("width = 0.0707"));
    let file = dir.join("narrow.toml");
    std::fs::write(&file, text).unwrap();
    let limit = std::time::Duration::from_secs(60);
    let mut probes = Vec::new();
    for method in ["ida", "cvode"] {
        let out = dir.join(method);
        let args = ["run", file.to_str().unwrap(), "--cells", "40", "--method", method, "--out", out.to_str().unwrap()];
        let run = common::tendon_within(&args, limit);
        assert!(run.status.success(), "{method}: {}", String::from_utf8_lossy(&run.stderr));
        probes.push(out.join("fib_probes.csv").display().to_string());
    }
    for (column, tol) in [("phi", "2e-6"), ("broken_fraction", "1e-5")] {
        let args = ["compare", &probes[1], &probes[0], "--columns", column, "--tol", tol];
        let compared = common::tendon_within(&args, limit);
        assert!(compared.status.success(), "{column}: {}", String::from_utf8_lossy(&compared.stdout));
    }
}

/// Failure strains far below any strain the run resolves break as 1e-140 does: the interior cells'
/// event functions phi - eps_f, from -eps_f at rest, cross zero where the product SUNDIALS tests the
/// sign change by underflows (below 1e-150 it once left the interior intact: R_c = 1, nothing
/// broken). Under s* = 0.069 every fibril breaks; phi agrees with 1e-140's to 1e-6 (relative), on
/// both integrators.
#[test]
fn tiny_failure_strains_break_as_the_small_ones_do() {
    let text = |eps: &str, method: &str| {
        format!(
            "models = [\"FIB\"]\n[material.breaking]\nfailure_strain = {eps}\n\
             [load]\nkind = \"load-unload\"\ns_star = 0.069\nt1 = 3.0\nt2 = 21.0\n[mesh]\ncells = 20\n\
             [solver]\nmethod = \"{method}\"\n[output]\ntimes = [1.0, 3.0]\nprobes = [0.5]\n\
             probe_fields = [\"phi\", \"broken_fraction\", \"R_c\"]\n"
        )
    };
    let probes = |eps: &str, method: &str| {
        let results = tendon::run(&scene(&text(eps, method)));
        let run = &results.models[0];
        assert_eq!(run.status, Status::Completed, "{eps} on {method}");
        let table = run.probes.as_ref().unwrap();
        let column = |name: &str| table.column(name).unwrap().to_vec();
        (column("phi"), column("broken_fraction"), column("R_c"))
    };
    for method in ["ida", "cvode"] {
        let (phi_small, broken_small, _) = probes("1e-140", method);
        assert!(broken_small.iter().all(|&b| (b - 1.0).abs() < 1e-12), "{broken_small:?}");
        for eps in ["1e-150", "1e-155", "1e-200", "1e-308", "5e-324"] {
            let (phi, broken, r_c) = probes(eps, method);
            assert_eq!(broken, broken_small, "{eps} on {method}");
            assert!(r_c.iter().all(|&r| r == 0.0), "{eps} on {method}: {r_c:?}");
            for (a, b) in phi.iter().zip(&phi_small) {
                assert!((a - b).abs() <= 1e-6 * b, "{eps} on {method}: phi {a} against {b}");
            }
        }
    }
}
