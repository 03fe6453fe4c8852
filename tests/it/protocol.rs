//! Protocols: phases of stress or displacement control one after another. Creep-recovery written as a
//! protocol is the load-unload scene; a displacement ramp starts from the extension the run reached;
//! bad phases are refused with messages that name them.

use std::path::Path;
use tendon::drive::{run, Status};
use tendon::scene::{Overrides, Scene};

fn scenario(name: &str, cells: i64) -> Scene {
    let path = Path::new(env!("CARGO_MANIFEST_DIR")).join("scenarios").join(name);
    Scene::from_file(&path, &Overrides { cells: Some(cells), ..Default::default() }).unwrap()
}

#[test]
fn creep_recovery_as_a_protocol_is_the_load_unload_scene_bitwise() {
    let protocol = run(&scenario("displacement/creep_recovery_protocol.toml", 100));
    let load_unload = run(&scenario("fig6b_load_unload_long.toml", 100));
    for (a, b) in protocol.models.iter().zip(&load_unload.models) {
        assert_eq!(a.status, Status::Completed);
        let (pa, pb) = (a.probes.as_ref().unwrap(), b.probes.as_ref().unwrap());
        let bits = |t: &tendon::table::Table| t.values().map(f64::to_bits).collect::<Vec<_>>();
        assert_eq!(bits(pa), bits(pb), "{}: probes differ", a.model.name());
        assert_eq!(a.total.steps, b.total.steps);
    }
}

/// Creep under s* = 0.069 GPa for t = 3, then shorten to u = 0.03 over t = 1 from wherever the creep
/// got, then hold: the extension is continuous at the switch and reaches 0.03 exactly.
#[test]
fn a_displacement_ramp_starts_from_the_extension_reached() {
    for method in ["ida", "cvode"] {
        let text = format!(
            r#"
models = ["FIB"]
[load]
kind = "protocol"
[[load.phases]]
control = "stress"
duration = 3.0
shape = "constant"
value = 0.069
[[load.phases]]
control = "displacement"
duration = 1.0
shape = "ramp"
to = 0.03
[[load.phases]]
control = "displacement"
duration = 2.0
shape = "constant"
[solver]
method = "{method}"
[output]
times = [2.9, 3.0, 3.5, 4.0, 6.0]
boundary = true
"#
        );
        let s = Scene::from_toml(&text, "p.toml", "p", &Overrides::default()).unwrap();
        let m = &run(&s).models[0];
        assert_eq!(m.status, Status::Completed, "{method}");
        let b = m.boundary.as_ref().unwrap();
        let (e, q) = (b.column("extension").unwrap(), b.column("inflow").unwrap());
        // The creep is near its steady strain at t = 3; the ramp's rate is (0.03 - e(3))/1.
        assert!(e[1] > 0.055 && e[1] < 0.06, "{method}: creep extension {}", e[1]);
        assert!((q[2] - (0.03 - e[1])).abs() < 1e-9, "{method}: ramp inflow {} from e(3) = {}", q[2], e[1]);
        assert!((e[3] - 0.03).abs() < 1e-9 && (e[4] - 0.03).abs() < 1e-9, "{method}: {e:?}");
        assert!((e[2] - 0.5 * (e[1] + 0.03)).abs() < 1e-9, "{method}: mid-ramp {}", e[2]);
    }
}

#[test]
fn bad_phases_are_refused_naming_the_phase_and_key() {
    let with = |phases: &str| {
        let text = format!("models = [\"FIB\"]\n[load]\nkind = \"protocol\"\n{phases}\n[output]\nprobes = [1.0]\n");
        Scene::from_toml(&text, "p.toml", "p", &Overrides::default()).unwrap_err()
    };
    let ok = "[[load.phases]]\ncontrol = \"stress\"\nduration = 1.0\nshape = \"constant\"\nvalue = 0.01\n";
    let e = with(&format!("{ok}[[load.phases]]\ncontrol = \"strain\"\nduration = 1.0\nshape = \"constant\"\n"));
    assert_eq!(e.key, "[load.phases[1]] control");
    assert!(e.message.contains("\"stress\" or \"displacement\""), "{e}");
    let e = with("[[load.phases]]\ncontrol = \"stress\"\nduration = 1.0\nshape = \"ramp\"\nto = 0.01\n");
    assert_eq!(e.key, "[load.phases[0]] from");
    assert!(e.message.contains("missing"), "{e}");
    let e = with("[[load.phases]]\ncontrol = \"displacement\"\nduration = 1.0\nshape = \"constant\"\nvalue = 0.01\n");
    assert_eq!(e.key, "[load.phases[0]] value");
    assert!(e.message.contains("not used"), "{e}");
    let e = with("[[load.phases]]\ncontrol = \"displacement\"\nduration = 2.0\nshape = \"piecewise\"\npoints = [[0, 0], [1, 0.01]]\n");
    assert_eq!(e.key, "[load.phases[0]] points");
    let e = with("[[load.phases]]\ncontrol = \"stress\"\nduration = -1.0\nshape = \"constant\"\nvalue = 0.0\n");
    assert_eq!(e.key, "[load.phases[0]] duration");
    let e = with("");
    assert_eq!(e.key, "[load] phases");
    // A stress the law cannot reach is refused before the run (the FIB law needs phi < -Phi_0).
    let e = with(&format!(
        "{ok}[[load.phases]]\ncontrol = \"stress\"\nduration = 1.0\nshape = \"constant\"\nvalue = -1.0\n"
    ));
    assert_eq!(e.key, "[load.phases[1]]");
    assert!(e.message.contains("FIB law"), "{e}");
}
