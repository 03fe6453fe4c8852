//! Bad input gets one clear line naming the file and key, exit status 2, and no panic; a solver
//! failure keeps what was computed and exits 1.

use std::path::PathBuf;
use std::process::Command;

const GOOD: &str = r#"
models = ["FIB"]
[material]
nu = 0.3
[load]
kind = "load-unload"
s_star = 0.069
t1 = 3.0
t2 = 6.0
[mesh]
cells = 50
[output]
times = [1.0, 6.0]
probes = [1.0]
"#;

fn scratch(name: &str) -> PathBuf {
    let dir = std::env::temp_dir().join(format!("tendon-bad-{}-{name}", std::process::id()));
    let _ = std::fs::remove_dir_all(&dir);
    std::fs::create_dir_all(&dir).unwrap();
    dir
}

fn run_text(name: &str, text: &str) -> (i32, String, PathBuf) {
    let dir = scratch(name);
    let file = dir.join("scene.toml");
    std::fs::write(&file, text).unwrap();
    let out = Command::new(env!("CARGO_BIN_EXE_tendon"))
        .args(["run", file.to_str().unwrap(), "--out", dir.join("out").to_str().unwrap()])
        .output()
        .unwrap();
    (out.status.code().unwrap_or(-1), String::from_utf8_lossy(&out.stderr).into_owned(), dir)
}

#[test]
fn every_bad_input_is_one_clear_line_with_status_2() {
    // (what, replace this, with this, the message must contain)
    let cases: &[(&str, &str, &str, &str)] = &[
        ("unknown key", "nu = 0.3", "nu = 0.3\ncolour = 1", "unknown field `colour`"),
        ("wrong type", "nu = 0.3", "nu = \"a\"", "invalid type"),
        ("nu too large", "nu = 0.3", "nu = 0.5", "[material] nu"),
        ("nu negative", "nu = 0.3", "nu = -0.1", "[material] nu"),
        ("theta_0 zero", "nu = 0.3", "theta_0 = 0.0", "[material] theta_0"),
        ("theta_0 too large", "nu = 0.3", "theta_0 = 1.6", "(0, pi/2)"),
        ("c_f above 1", "nu = 0.3", "c_f = 1.2", "[material] c_f"),
        ("E_m zero", "nu = 0.3", "E_m = 0.0", "[material] E_m"),
        ("E_f negative", "nu = 0.3", "E_f = -1.0", "[material] E_f"),
        ("E_T zero", "nu = 0.3", "E_T = 0.0", "[material] E_T"),
        ("Phi_0 one", "nu = 0.3", "Phi_0 = 1.0", "[material] Phi_0"),
        ("permeability", "nu = 0.3", "permeability = \"darcy\"", "[material] permeability"),
        ("one cell", "cells = 50", "cells = 1", "[mesh] cells"),
        ("rtol zero", "cells = 50", "cells = 50\n[solver]\nrtol = 0.0", "[solver] rtol"),
        ("atol negative", "cells = 50", "cells = 50\n[solver]\natol = -1e-9", "[solver] atol"),
        ("method", "cells = 50", "cells = 50\n[solver]\nmethod = \"rk4\"", "[solver] method"),
        ("jacobian_every zero", "cells = 50", "cells = 50\n[solver]\njacobian_every = 0", "[solver] jacobian_every"),
        ("delta_cj one", "cells = 50", "cells = 50\n[solver]\ndelta_cj = 1.0", "[solver] delta_cj"),
        // Method-specific options given to the other method would be silently ignored.
        (
            "CVODE option for IDA",
            "cells = 50",
            "cells = 50\n[solver]\nmethod = \"ida\"\njacobian_every = 5",
            "[solver] jacobian_every: a CVODE option, not used by method \"ida\"",
        ),
        (
            "IDA option for CVODE",
            "cells = 50",
            "cells = 50\n[solver]\nmethod = \"cvode\"\ndelta_cj = 0.25",
            "[solver] delta_cj: an IDA option, not used by method \"cvode\"",
        ),
        ("t1 after t2", "t2 = 6.0", "t2 = 2.0", "[load] t2"),
        ("missing t2", "t2 = 6.0", "", "[load] t2: missing"),
        ("unknown kind", "kind = \"load-unload\"", "kind = \"ramp\"", "[load] kind"),
        ("key of another kind", "t2 = 6.0", "t2 = 6.0\nomega = 3.0", "[load] omega"),
        ("unreachable load", "s_star = 0.069", "s_star = -50.0", "[load]"),
        ("unknown model", "[\"FIB\"]", "[\"FIB\", \"HGO\"]", "models"),
        ("unknown field", "probes = [1.0]", "probes = [1.0]\nfields = [\"strain\"]", "[output] fields"),
        ("probe outside", "probes = [1.0]", "probes = [1.5]", "[output] probes"),
        ("time outside", "times = [1.0, 6.0]", "times = [1.0, 7.0]", "[output] times"),
        ("unsorted times", "times = [1.0, 6.0]", "times = [6.0, 1.0]", "[output] times"),
        ("syntax", "nu = 0.3", "nu = = 0.3", "scene.toml:"),
    ];
    for (k, (what, from, to, expected)) in cases.iter().enumerate() {
        assert!(GOOD.contains(from), "{what}: the template has no {from}");
        let (code, stderr, _) = run_text(&format!("case{k}"), &GOOD.replacen(from, to, 1));
        assert_eq!(code, 2, "{what}: exit {code}, stderr {stderr}");
        assert!(stderr.contains(expected), "{what}: {stderr:?} lacks {expected:?}");
        assert!(stderr.contains("scene.toml"), "{what}: the message names the file: {stderr:?}");
        assert_eq!(stderr.trim_end().lines().count(), 1, "{what}: one line: {stderr:?}");
        assert!(!stderr.contains("panicked"), "{what}: {stderr}");
    }
    let piecewise = |points: &str| {
        GOOD.replacen(
            "kind = \"load-unload\"\ns_star = 0.069\nt1 = 3.0\nt2 = 6.0",
            &format!("kind = \"piecewise\"\npoints = {points}"),
            1,
        )
    };
    for (what, points, expected) in [
        ("empty table", "[]", "at least two"),
        ("unsorted table", "[[0.0, 0.0], [4.0, 0.05], [2.0, 0.0], [6.0, 0.0]]", "strictly increasing"),
        ("late start", "[[1.0, 0.0], [6.0, 0.05]]", "t = 0"),
        ("bad pair", "[[0.0, 0.0], [6.0]]", "pair"),
    ] {
        let (code, stderr, _) = run_text(what.replace(' ', "_").as_str(), &piecewise(points));
        assert_eq!(code, 2, "{what}: {stderr}");
        assert!(stderr.contains("[load] points") && stderr.contains(expected), "{what}: {stderr}");
    }
    let missing = Command::new(env!("CARGO_BIN_EXE_tendon")).args(["run", "/nonexistent/scene.toml"]).output().unwrap();
    assert_eq!(missing.status.code(), Some(2));
    assert!(String::from_utf8_lossy(&missing.stderr).contains("/nonexistent/scene.toml: cannot read"));
}

#[test]
fn a_solver_failure_keeps_what_was_computed() {
    let text = GOOD.replacen("cells = 50", "cells = 50\n[solver]\nmax_steps = 60", 1).replacen(
        "times = [1.0, 6.0]",
        "times = [0.0, 1e-6, 1.0, 6.0]",
        1,
    );
    let (code, stderr, dir) = run_text("failure", &text);
    assert_eq!(code, 1, "{stderr}");
    assert!(stderr.contains("max_steps"), "{stderr}");
    let json: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(dir.join("out/run.json")).unwrap()).unwrap();
    assert_eq!(json["status"], "failed");
    let model = &json["models"][0];
    assert_eq!(model["flag"], "MAX_STEPS");
    let t_reached = model["t_reached"].as_f64().unwrap();
    assert!(t_reached > 1e-6 && t_reached < 1.0, "t_reached {t_reached}");
    assert!(model["advice"].as_str().unwrap().contains("max_steps"));
    // The rows before the failure are there: t = 0 and t = 1e-6, not the later ones.
    let probes = std::fs::read_to_string(dir.join("out/fib_probes.csv")).unwrap();
    let times: Vec<&str> = probes.lines().skip(1).map(|l| l.split(',').next().unwrap()).collect();
    assert_eq!(times, ["0.0", "1e-6"]);
}

#[test]
fn another_scenes_results_are_not_overwritten() {
    let (code, _, dir) = run_text("occupied", GOOD);
    assert_eq!(code, 0);
    let other = dir.join("other.toml");
    std::fs::write(&other, GOOD).unwrap();
    let out = dir.join("out");
    let before = std::fs::read_to_string(out.join("run.json")).unwrap();
    let second = Command::new(env!("CARGO_BIN_EXE_tendon"))
        .args(["run", other.to_str().unwrap(), "--out", out.to_str().unwrap()])
        .output()
        .unwrap();
    assert_eq!(second.status.code(), Some(3));
    assert!(String::from_utf8_lossy(&second.stderr).contains("--force"));
    assert_eq!(std::fs::read_to_string(out.join("run.json")).unwrap(), before);
    let forced = Command::new(env!("CARGO_BIN_EXE_tendon"))
        .args(["run", other.to_str().unwrap(), "--out", out.to_str().unwrap(), "--force"])
        .output()
        .unwrap();
    assert_eq!(forced.status.code(), Some(0));
    // No temporary files are left behind.
    assert!(std::fs::read_dir(&out).unwrap().all(|e| !e.unwrap().file_name().to_string_lossy().ends_with(".tmp")));
}
