//! Recruitment laws and static damage in whole runs: the paper's distribution named explicitly is the
//! default law bit for bit, and a broken fraction along Z gives every cell its own law (the
//! cell-by-cell inverted steady state, from the paper's closed form).

use crate::common;

use tendon::physics::{invert_stress, Fib, StressLaw as _};
use tendon::scene::Scene;

fn scene(text: &str) -> Scene {
    common::scene("recruitment", text)
}

const LOAD_UNLOAD: &str = r#"models = ["FIB"]
[load]
kind = "load-unload"
s_star = 0.069
t1 = 3.0
t2 = 6.0
[mesh]
cells = 60
[output]
times = [0.5, 3.0, 6.0]
fields = ["phi", "stress", "R_c", "taut_area_fraction"]
"#;

#[test]
fn the_papers_distribution_named_is_the_default_law_bit_for_bit() {
    let default = tendon::run(&scene(LOAD_UNLOAD));
    let named = tendon::run(&scene(&LOAD_UNLOAD.replacen(
        "[load]",
        "[material.recruitment]\ndistribution = \"paper\"\n[load]",
        1,
    )));
    let (a, b) = (default.models[0].fields.as_ref().unwrap(), named.models[0].fields.as_ref().unwrap());
    for column in ["phi", "stress", "R_c", "taut_area_fraction"] {
        let (x, y) = (a.column(column).unwrap(), b.column(column).unwrap());
        assert!(x.iter().zip(y).all(|(p, q)| p.to_bits() == q.to_bits()), "{column}");
    }
}

/// Uniform breaking of a fraction beta leaves (1 - beta) of every fibril's share: s' = (1 - beta) s_f + s_m
/// with the paper's closed-form parts, inverted by bisection in each cell at its own beta = 0.5 Z.
#[test]
fn a_broken_fraction_along_z_reaches_the_cell_by_cell_steady_state() {
    let cells = 40;
    let text = format!(
        "models = [\"FIB\"]\n[material.breaking]\nbroken = {{ fraction = {{ shape = \"linear\", at_0 = 0.0, at_1 = 0.5 }}, which = \"uniform\" }}\n\
         [load]\nkind = \"constant\"\ns_star = 0.069\nt_end = 60.0\n[mesh]\ncells = {cells}\n[solver]\nrtol = 1e-8\natol = 1e-11\n\
         [output]\ntimes = [60.0]\nfields = [\"phi\", \"broken_fraction\", \"intact_fraction\"]\n"
    );
    let s = scene(&text);
    assert!(!s.heterogeneity().is_uniform());
    let results = tendon::run(&s);
    assert!(results.completed());
    let fields = results.models[0].fields.as_ref().unwrap();
    let (phi, broken, intact) = (
        fields.column("phi").unwrap(),
        fields.column("broken_fraction").unwrap(),
        fields.column("intact_fraction").unwrap(),
    );
    let fib = Fib::paper();
    let s_star = 0.069 / 2.8;
    for i in 0..cells {
        let z = (i as f64 + 0.5) / cells as f64;
        let beta = 0.5 * z;
        // Row 0 is Z = 0, then the cell centres.
        assert!((broken[i + 1] - beta).abs() < 1e-15 && (intact[i + 1] - (1.0 - beta)).abs() < 1e-15, "cell {i}");
        let law = |p: f64| {
            let c = fib.components(p).unwrap();
            (1.0 - beta) * c.s_f + c.s_m - s_star
        };
        let (mut lo, mut hi) = (0.0, 1.0);
        for _ in 0..200 {
            let mid = 0.5 * (lo + hi);
            if law(mid) < 0.0 {
                lo = mid
            } else {
                hi = mid
            }
        }
        let exact = 0.5 * (lo + hi);
        assert!((phi[i + 1] - exact).abs() < 1e-6 * exact, "cell {i}: phi {} vs {exact}", phi[i + 1]);
    }
    // The intact tendon's steady state, for scale: the damaged end stretches further.
    let intact_ss = invert_stress(&fib, s_star).unwrap();
    assert!(phi[cells] > intact_ss * 1.05, "{} vs {intact_ss}", phi[cells]);
}

/// A scene is its resolved content: the paper's scenes keep the identity they had before fibril keys
/// existed (no `fibrils` in run.json's material), and a table's rows, not its file name, identify it.
#[test]
fn fibril_keys_enter_the_scene_content_only_when_given() {
    let material =
        |text: &str| tendon::output::scene_content(&scene(text), &Default::default(), false)["material"].clone();
    assert!(material(LOAD_UNLOAD).get("fibrils").is_none());
    let dir = common::scene_dir("recruitment");
    std::fs::write(dir.join("f.csv"), "critical_stretch,fraction\n1.0,0.0\n1.02,0.4\n1.05,1.0\n").unwrap();
    let table = material(&LOAD_UNLOAD.replacen(
        "[load]",
        "[material.recruitment]\ndistribution = \"table\"\nfile = \"f.csv\"\n[load]",
        1,
    ));
    assert_eq!(table["fibrils"]["recruitment"]["rows"], serde_json::json!([[1.0, 0.0], [1.02, 0.4], [1.05, 1.0]]));
    let stiff = material(&LOAD_UNLOAD.replacen("[load]", "[material]\ncrimped_stiffness = 0.01\n[load]", 1));
    assert_eq!(stiff["fibrils"]["crimped_stiffness"], 0.01);
}
