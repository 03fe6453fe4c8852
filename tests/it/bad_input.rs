//! Bad input gets one clear line naming the file and key, exit status 2, and no panic; a solver
//! failure keeps what was computed and exits 1.

use crate::common;

use std::path::PathBuf;
use std::process::Command;

/// The base scene, on 50 cells with nu = 0.3 (its `[material]` line, where cases add keys), after a
/// blank first line (the corpus' messages below give line numbers counting it).
static GOOD: std::sync::LazyLock<String> =
    std::sync::LazyLock::new(|| format!("\n{}", common::load_unload(50, "nu = 0.3")));

/// A protocol for the load-unload of `GOOD`, with a misspelt key in its second phase.
const PROTOCOL: &str = "kind = \"protocol\"\n[[load.phases]]\ncontrol = \"stress\"\nduration = 3.0\nshape = \"constant\"\nvalue = 0.069\n[[load.phases]]\ncontrol = \"stress\"\nduration = 3.0\nshape = \"constant\"\nvaleu = 0.0";

fn scratch(name: &str) -> PathBuf {
    common::scratch("bad", name)
}

fn run_text(name: &str, text: &str) -> (i32, String, PathBuf) {
    let dir = scratch(name);
    let file = dir.join("scene.toml");
    std::fs::write(&file, text).unwrap();
    let out = crate::common::limited(Command::new(env!("CARGO_BIN_EXE_tendon")).args([
        "run",
        file.to_str().unwrap(),
        "--out",
        dir.join("out").to_str().unwrap(),
    ]));
    (out.status.code().unwrap_or(-1), String::from_utf8_lossy(&out.stderr).into_owned(), dir)
}

#[test]
fn every_bad_input_is_one_clear_line_with_status_2() {
    // (what, replace this, with this, the message must contain)
    let cases: &[(&str, &str, &str, &str)] = &[
        ("unknown key", "nu = 0.3", "nu = 0.3\ncolour = 1", "[material] colour: unknown key"),
        ("wrong type", "nu = 0.3", "nu = \"a\"", "[material] nu: expected a number, found the string \"a\""),
        ("nu too large", "nu = 0.3", "nu = 0.5", "[material] nu"),
        ("nu negative", "nu = 0.3", "nu = -0.1", "[material] nu"),
        ("theta_0 zero", "nu = 0.3", "theta_0 = 0.0", "[material] theta_0"),
        ("theta_0 too large", "nu = 0.3", "theta_0 = 1.6", "[0.001, pi/2)"),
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
        ("target nan", "[mesh]\ncells = 50", "[solver]\ntarget = nan", "[solver] target: NaN is not allowed"),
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
    let missing =
        crate::common::limited(Command::new(env!("CARGO_BIN_EXE_tendon")).args(["run", "/nonexistent/scene.toml"]));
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
    let advice = model["advice"].as_str().unwrap();
    assert!(advice.contains("max_steps"));
    // One line says where and why, with the advice.
    let line = stderr.lines().find(|l| l.contains("solver failed")).unwrap_or_default();
    assert!(line.starts_with(&format!("FIB: solver failed at t = {t_reached}: ")), "{stderr}");
    assert!(line.ends_with(&format!("({advice})")), "{stderr}");
    // The rows before the failure are there: t = 0 and t = 1e-6, not the later ones.
    let probes = std::fs::read_to_string(dir.join("out/fib_probes.csv")).unwrap();
    let times: Vec<&str> = probes.lines().skip(1).map(|l| l.split(',').next().unwrap()).collect();
    assert_eq!(times, ["0.0", "1e-6"]);
}

#[test]
fn another_scenes_results_are_not_overwritten() {
    let (code, _, dir) = run_text("occupied", &GOOD);
    assert_eq!(code, 0);
    // A scene is its resolved content: the same text under another name is the same scene.
    let other = dir.join("other.toml");
    std::fs::write(&other, GOOD.replace("cells = 50", "cells = 60")).unwrap();
    let out = dir.join("out");
    let before = std::fs::read_to_string(out.join("run.json")).unwrap();
    let second = crate::common::limited(Command::new(env!("CARGO_BIN_EXE_tendon")).args([
        "run",
        other.to_str().unwrap(),
        "--out",
        out.to_str().unwrap(),
    ]));
    assert_eq!(second.status.code(), Some(3));
    assert!(String::from_utf8_lossy(&second.stderr).contains("--force"));
    assert_eq!(std::fs::read_to_string(out.join("run.json")).unwrap(), before);
    let forced = crate::common::limited(Command::new(env!("CARGO_BIN_EXE_tendon")).args([
        "run",
        other.to_str().unwrap(),
        "--out",
        out.to_str().unwrap(),
        "--force",
    ]));
    assert_eq!(forced.status.code(), Some(0));
    // No temporary files are left behind.
    assert!(std::fs::read_dir(&out).unwrap().all(|e| !e.unwrap().file_name().to_string_lossy().ends_with(".tmp")));
}

/// How a corpus message is checked: the whole line, or its start where the rest is another
/// library's words (toml's syntax errors, serde_json's) or numbers of a law.
enum Expect {
    Line(&'static str),
    Starts(&'static str),
}

/// Run `tendon ARGS` in `dir`, with `SCENE` in the arguments standing for `dir/scene.toml`; stderr has
/// the folder written as `DIR`.
fn tendon_in(dir: &std::path::Path, args: &[&str]) -> (i32, String) {
    let scene = dir.join("scene.toml");
    let args: Vec<String> = args
        .iter()
        .map(|a| a.replace("SCENE", scene.to_str().unwrap()).replace("DIR", dir.to_str().unwrap()))
        .collect();
    let out = crate::common::limited(Command::new(env!("CARGO_BIN_EXE_tendon")).args(&args).current_dir(dir));
    let stderr = String::from_utf8_lossy(&out.stderr).replace(dir.to_str().unwrap(), "DIR");
    (out.status.code().unwrap_or(-1), stderr)
}

/// The corpus of bad inputs, with the cases above, each with its one-line message and exit
/// status 2, and nothing written.
#[test]
fn bad_input_corpus_messages() {
    use Expect::{Line, Starts};
    let nh_r_c = GOOD.replacen("[\"FIB\"]", "[\"NH\"]", 1).replacen(
        "probes = [1.0]",
        "probes = [1.0]\nprobe_fields = [\"R_c\"]",
        1,
    );
    let edit = |from: &str, to: &str| {
        assert!(GOOD.contains(from), "the template has no {from}");
        GOOD.replacen(from, to, 1)
    };
    // A laws scene: its `[laws]` keys, a FIB set "a" and a second set.
    let laws = |keys: &str, second: &str| {
        format!("[laws]\n{keys}\n[[laws.sets]]\nlabel = \"a\"\nmodel = \"FIB\"\n[[laws.sets]]\n{second}\n")
    };
    // (scene text, arguments, expected message)
    let cases: Vec<(String, Vec<&str>, Expect)> = vec![
        (edit("cells = 50", "cells = \"fifty\""), vec![], Line("DIR/scene.toml:11: [mesh] cells: expected a positive integer, found the string \"fifty\"")),
        (edit("cells = 50", "cells = 5.5"), vec![], Line("DIR/scene.toml:11: [mesh] cells: expected a positive integer, found the number 5.5")),
        (edit("[material]\nnu = 0.3", "material = 5"), vec![], Line("DIR/scene.toml:3: material: expected a table, found the integer 5")),
        (edit("nu = 0.3", "nu = \"a\""), vec![], Line("DIR/scene.toml:4: [material] nu: expected a number, found the string \"a\"")),
        (edit("probes = [1.0]", "probes = 1.0"), vec![], Line("DIR/scene.toml:14: [output] probes: expected a list, found the number 1.0")),
        (edit("times = [1.0, 6.0]", "times = [1.0, \"six\"]"), vec![], Line("DIR/scene.toml:13: [output] times[1]: expected a number, found the string \"six\"")),
        (edit("probes = [1.0]", "probes = [1.0]\naverages = \"yes\""), vec![], Line("DIR/scene.toml:15: [output] averages: expected true or false, found the string \"yes\"")),
        (edit("cells = 50", "cells = 50\nsize = 3"), vec![], Line("DIR/scene.toml:12: [mesh] size: unknown key: allowed here: cells")),
        (edit("kind = \"load-unload\"\n", ""), vec![], Line("DIR/scene.toml:5: [load] kind: missing")),
        (edit("nu = 0.3", "nu = 0.5"), vec![], Line("DIR/scene.toml:4: [material] nu: 0.5 is not allowed: must be in [0, 0.5)")),
        (edit("nu = 0.3", "nu = -0.1"), vec![], Line("DIR/scene.toml:4: [material] nu: -0.1 is not allowed: must be in [0, 0.5)")),
        (edit("nu = 0.3", "theta_0 = 0.0"), vec![], Line("DIR/scene.toml:4: [material] theta_0: 0 is not allowed: must be in [0.001, pi/2) radians (below that, the fibril law's crimp terms lose their digits to round-off)")),
        (edit("nu = 0.3", "theta_0 = 1e-300"), vec![], Line("DIR/scene.toml:4: [material] theta_0: 1e-300 is not allowed: must be in [0.001, pi/2) radians (below that, the fibril law's crimp terms lose their digits to round-off)")),
        (edit("nu = 0.3", "theta_0 = 1.6"), vec![], Line("DIR/scene.toml:4: [material] theta_0: 1.6 is not allowed: must be in [0.001, pi/2) radians (below that, the fibril law's crimp terms lose their digits to round-off)")),
        (edit("nu = 0.3", "Phi_0 = 1e-300"), vec![], Line("DIR/scene.toml:4: [material] Phi_0: 1e-300 is not allowed: must be in [0.001, 1) (below that, the pore space leaves no room to compress and the permeability grows as Phi_0^-3)")),
        (edit("nu = 0.3", "Phi_0 = 1.0"), vec![], Line("DIR/scene.toml:4: [material] Phi_0: 1 is not allowed: must be in [0.001, 1) (below that, the pore space leaves no room to compress and the permeability grows as Phi_0^-3)")),
        (edit("nu = 0.3", "c_f = 1.2"), vec![], Line("DIR/scene.toml:4: [material] c_f: 1.2 is not allowed: must be in [0, 1]")),
        (edit("nu = 0.3", "E_m = 0.0"), vec![], Line("DIR/scene.toml:4: [material] E_m: 0 is not allowed: must be a positive modulus in GPa")),
        (edit("nu = 0.3", "E_f = -1.0"), vec![], Line("DIR/scene.toml:4: [material] E_f: -1 is not allowed: must be a positive modulus in GPa")),
        (edit("nu = 0.3", "E_T = 0.0"), vec![], Line("DIR/scene.toml:4: [material] E_T: 0 is not allowed: must be a positive modulus in GPa")),
        (edit("cells = 50", "cells = 1"), vec![], Line("DIR/scene.toml:11: [mesh] cells: 1 is not allowed: must be an integer >= 2")),
        (edit("cells = 50", "cells = 50\n[solver]\nrtol = 0.0"), vec![], Line("DIR/scene.toml:13: [solver] rtol: 0 is not allowed: must be a relative tolerance in (0, 1)")),
        (edit("cells = 50", "cells = 50\n[solver]\nrtol = 2.0"), vec![], Line("DIR/scene.toml:13: [solver] rtol: 2 is not allowed: must be a relative tolerance in (0, 1)")),
        (edit("cells = 50", "cells = 50\n[solver]\natol = -1e-9"), vec![], Line("DIR/scene.toml:13: [solver] atol: -1e-9 is not allowed: must be a positive number")),
        (edit("cells = 50", "cells = 50\n[solver]\nmethod = \"rk4\""), vec![], Line("DIR/scene.toml:13: [solver] method: \"rk4\" is not allowed: must be \"ida\" or \"cvode\"")),
        (edit("[mesh]\ncells = 50", "[solver]\ntarget = 0.0"), vec![], Line("DIR/scene.toml:11: [solver] target: 0 is not allowed: must be a fraction in (0, 1) of each output column's range over the run")),
        (edit("[mesh]\ncells = 50", "[solver]\ntarget = 1.0"), vec![], Line("DIR/scene.toml:11: [solver] target: 1 is not allowed: must be a fraction in (0, 1) of each output column's range over the run")),
        (edit("[mesh]\ncells = 50", "[solver]\ntarget = -1e-3"), vec![], Line("DIR/scene.toml:11: [solver] target: -0.001 is not allowed: must be a fraction in (0, 1) of each output column's range over the run")),
        (edit("[mesh]\ncells = 50", "[solver]\ntarget = \"fine\""), vec![], Line("DIR/scene.toml:11: [solver] target: expected a number, found the string \"fine\"")),
        (edit("cells = 50", "cells = 50\n[solver]\ntarget = 1e-3"), vec![], Line("DIR/scene.toml:11: [mesh] cells: not used with [solver] target, which chooses the mesh: remove one of them (or give --cells / --rtol to run without the target)")),
        (edit("[mesh]\ncells = 50", "[solver]\nrtol = 1e-6\ntarget = 1e-3"), vec![], Line("DIR/scene.toml:11: [solver] rtol: not used with [solver] target, which chooses rtol: remove one of them (or give --cells / --rtol to run without the target)")),
        (edit("[mesh]\ncells = 50", "[solver]\ntarget = 1e-3"), vec!["run", "SCENE", "--reference"], Line("DIR/scene.toml: [solver] target: --reference runs at a mesh you give: add --cells N (which sets the target aside)")),
        // Lines of nested keys, of list elements and of a protocol's phases, from the parse itself.
        (edit("probes = [1.0]", "probes = [1.0]\n[laws]\n[[laws.sets]]\nlabel = \"a\"\nmodel = \"FIB\"\n[[laws.sets]]\nlabel = \"b\"\nmodel = \"NH\"\n\nE_m = \"soft\""), vec![], Line("DIR/scene.toml:23: [laws.sets[1]] E_m: expected a number, found the string \"soft\"")),
        (edit("probes = [1.0]", "probes = [1.0]\n[laws]\n[[laws.sets]]\nlabel = \"a\"\nmodel = \"FIB\"\n[[laws.sets]]\nmodel = \"NH\""), vec![], Line("DIR/scene.toml:19: [laws.sets[1]] label: missing")),
        (edit("kind = \"load-unload\"\ns_star = 0.069\nt1 = 3.0\nt2 = 6.0", PROTOCOL), vec![], Line("DIR/scene.toml:16: [load.phases[1]] valeu: unknown key: allowed here: control, duration, shape, value, from, to, amplitude, omega, points")),
        (edit("kind = \"load-unload\"\ns_star = 0.069\nt1 = 3.0\nt2 = 6.0", &PROTOCOL.replace("duration = 3.0\nshape = \"constant\"\nvaleu", "duration = [3.0]\nshape = \"constant\"\nvalue")), vec![], Line("DIR/scene.toml:14: [load.phases[1]] duration: expected a number, found a list")),
        // Values the TOML parser refuses name their key; a date-time is not a table.
        (edit("cells = 50", "cells = 18446744073709551616"), vec![], Line("DIR/scene.toml:11: [mesh] cells: 18446744073709551616 is not allowed: must be an integer in [-2^63, 2^63)")),
        (edit("nu = 0.3", "E_m = 1e400"), vec![], Line("DIR/scene.toml:4: [material] E_m: 1e400 is not allowed: must be a finite number")),
        (edit("nu = 0.3", "nu = 1979-05-27T07:32:00Z"), vec![], Line("DIR/scene.toml:4: [material] nu: expected a number, found the date-time 1979-05-27T07:32:00Z")),
        // Keys of the fibril and heterogeneity sections, inline tables included, name their lines.
        (edit("nu = 0.3", "nu = 0.3\n[material.breaking]\nbroken = { fraction = 0.2, which = \"nope\" }"), vec![], Line("DIR/scene.toml:6: [material.breaking] broken.which: \"nope\" is not allowed: must be \"first-recruited\", \"last-recruited\" or \"uniform\"")),
        (edit("nu = 0.3", "nu = 0.3\n[material.recruitment]\ndistribution = \"weibull\"\nshape = \"x\""), vec![], Line("DIR/scene.toml:7: [material.recruitment] shape: \"x\" is not allowed: must be a number")),
        (edit("[mesh]", "[heterogeneity]\nstiffness = { shape = \"linear\", at_0 = 1.0, at_9 = 0.5 }\n[mesh]"), vec![], Line("DIR/scene.toml:11: [heterogeneity] stiffness: at_9: not used by shape \"linear\" (which takes at_0, at_1)")),
        // A profile or a distribution written as a table of its own: the line of the key below it.
        (edit("[mesh]", "[heterogeneity.c_f]\nshape = \"gaussian\"\nlocation = 0.5\ndepth = inf\nwidth = 0.1\n[mesh]"), vec![], Line("DIR/scene.toml:13: [heterogeneity] c_f: depth: inf is not allowed: must be a finite number")),
        (edit("nu = 0.3", "nu = 0.3\n[material.breaking.failure_strain]\ndistribution = \"uniform\"\n\nlambda_max = 1.05"), vec![], Line("DIR/scene.toml:8: [material.breaking] failure_strain.lambda_max: not used by distribution \"uniform\" (which takes max)")),
        (edit("nu = 0.3", "nu = 0.3\n[material.breaking.broken]\nfraction = 0.2\nwhich = 3"), vec![], Line("DIR/scene.toml:7: [material.breaking] broken.which: 3 is not allowed: must be \"first-recruited\", \"last-recruited\" or \"uniform\"")),
        (edit("cells = 50", "cells = 50\n[solver]\ndelta_cj = 1.0"), vec![], Line("DIR/scene.toml:13: [solver] delta_cj: 1 is not allowed: must be a fraction in [0, 1)")),
        (edit("probes = [1.0]", "probes = [1.5]"), vec![], Line("DIR/scene.toml:14: [output] probes: 1.5 is not allowed: probe positions must lie in [0, 1]")),
        (edit("probes = [1.0]", "probes = [1.0, 0.5, 1.0]"), vec![], Line("DIR/scene.toml:14: [output] probes: 1 is listed twice")),
        (edit("probes = [1.0]", "probes = [1.0]\nfields = [\"phi\", \"phi\"]"), vec![], Line("DIR/scene.toml:15: [output] fields: \"phi\" is listed twice")),
        (nh_r_c, vec![], Line("DIR/scene.toml:15: [output] probe_fields: \"R_c\" is not a quantity of the NH model: only laws with fibrils have it")),
        (edit("times = [1.0, 6.0]", "times = [1.0, 7.0]"), vec![], Line("DIR/scene.toml:13: [output] times: 7 is not allowed: times must lie in [0, 6], the load's time span")),
        (edit("times = [1.0, 6.0]", "times = [6.0, 1.0]"), vec![], Line("DIR/scene.toml:13: [output] times: must be strictly increasing")),
        // s* / E_f = 1e10 / 2.8; the bound's numbers are the law's.
        (edit("s_star = 0.069", "s_star = 1e10"), vec![], Starts("DIR/scene.toml:5: [load]: the FIB law cannot reach s* = 3.571e9 E_f in tension: its stress is at most ")),
        (edit("s_star = 0.069", "s_star = -1e10"), vec![], Starts("DIR/scene.toml:5: [load]: the FIB law cannot reach s* = -3.571e9 E_f in compression: its stress is bounded below by ")),
        (edit("nu = 0.3", "nu = = 0.3"), vec![], Starts("DIR/scene.toml:4: ")),
        // [plot]: every key validated like the rest of the scene.
        (edit("probes = [1.0]", "probes = [1.0]\n[plot.probes]\nt = [3.0, 1.0]"), vec![], Line("DIR/scene.toml:16: [plot.probes] t: [3.0, 1.0] is not allowed: must be [low, high] with low < high")),
        (edit("probes = [1.0]", "probes = [1.0]\n[plot.probes]\nZ = [2.0]"), vec![], Line("DIR/scene.toml:16: [plot.probes] Z: [2.0] is not allowed: must be positions in [0, 1]")),
        (edit("probes = [1.0]", "probes = [1.0]\n[plot.probes]\nunits = \"MPa\""), vec![], Line("DIR/scene.toml:16: [plot.probes] units: \"MPa\" is not allowed: must be \"E_f\" or \"GPa\"")),
        (edit("probes = [1.0]", "probes = [1.0]\n[plot.probes]\ninset = { model = \"XX\" }"), vec![], Starts("DIR/scene.toml:16: [plot.probes] inset.model: \"XX\" is not allowed: must be ")),
        (edit("probes = [1.0]", "probes = [1.0]\n[plot.hysteresis]\nwidth = 2"), vec![], Starts("DIR/scene.toml:16: [plot.hysteresis] width: unknown key: expected t, Z, models, units, panels, titles, inset, runs or an axis (")),
        (edit("probes = [1.0]", "probes = [1.0]\n[plot]\nfigures = [\"pie\"]"), vec![], Starts("DIR/scene.toml:16: [plot] figures: unknown figure 'pie' (expected one of: profiles, ")),
        (edit("probes = [1.0]", "probes = [1.0]\n[plot]\ncolour = 1"), vec![], Starts("DIR/scene.toml:16: [plot] colour: unknown key: expected figures or a figure's table")),
        (edit("probes = [1.0]", "probes = [1.0]\n[plot.probes]\nphi = [0.1]"), vec![], Line("DIR/scene.toml:16: [plot.probes] phi: [0.1] is not allowed: must be [low, high] with low < high")),
        // What the scene alone shows to be impossible or ignored, before the solve.
        (edit("probes = [1.0]", "probes = [1.0]\n[plot]\nfigures = [\"profiles\"]"), vec![], Line("DIR/scene.toml:16: [plot] figures: \"profiles\" needs [output] fields, which this scene does not ask for: add it or leave the figure out")),
        (edit("probes = [1.0]", "probes = [1.0]\n[plot]\nfigures = [\"reaction\"]"), vec![], Line("DIR/scene.toml:16: [plot] figures: \"reaction\" needs [output] boundary = true, which this scene does not ask for: add it or leave the figure out")),
        (edit("kind = \"load-unload\"\ns_star = 0.069\nt1 = 3.0\nt2 = 6.0", "kind = \"ramp-hold-displacement\"\nextension = -0.6\nramp_time = 1.0\nt_end = 6.0"), vec![], Line("DIR/scene.toml:7: [load] extension: -0.6 is not allowed: must be greater than -Phi_0 = -0.55 (the extension is the integral of phi, and phi > -Phi_0 keeps the porosity positive)")),
        (edit("probes = [1.0]", "probes = []\nprobe_fields = [\"phi\"]\nfields = [\"phi\"]"), vec![], Line("DIR/scene.toml:15: [output] probe_fields: given without probe positions ([output] probes is empty or missing), so no probes file would be written: list the positions or leave probe_fields out")),
        (edit("probes = [1.0]", "probes = [1.0]\nprobe_fields = []"), vec![], Line("DIR/scene.toml:15: [output] probe_fields: empty, so the probes at [output] probes would write nothing: name the quantities (e.g. [\"phi\"]) or leave the key out for phi")),
        (edit("probes = [1.0]", "probes = [1.0]\n[plot.probes]\nmodels = [\"linear\"]"), vec![], Line("DIR/scene.toml:16: [plot.probes] models: \"linear\" is not a model this scene runs (models = [\"FIB\"])")),
        (laws("phi_min = -0.6", "label = \"b\"\nmodel = \"NH\""), vec!["laws", "SCENE", "--out", "DIR/out"], Line("DIR/scene.toml:2: [laws] phi_min: -0.6 is not allowed: must be greater than -Phi_0 = -0.55 (set \"a\"): below it the porosity is negative")),
        (laws("", "label = \"a\"\nmodel = \"NH\""), vec!["laws", "SCENE", "--out", "DIR/out"], Line("DIR/scene.toml:7: [laws.sets[1]] label: \"a\" is the label of [laws.sets[0]] too: each set's rows are told apart by it")),
        (laws("", "label = \"b\"\nmodel = \"NH\"\n[laws.sets.recruitment]\ndistribution = \"uniform\"\nlambda_max = 1.05"), vec!["laws", "SCENE", "--out", "DIR/out"], Line("DIR/scene.toml:9: [laws.sets[1]] recruitment: not used: the NH law has no fibrils (only FIB has)")),
        (laws("", "label = \"b\"\nmodel = \"NH\""), vec!["run", "SCENE", "--out", "DIR/out"], Line("DIR/scene.toml: models: this scenario has no models to run (it tabulates laws: use `tendon laws`)")),
        (GOOD.clone(), vec!["plot", "DIR", "DIR"], Line("--out: needed to overlay several folders (where the figures go)")),
        // Command-line values.
        (GOOD.clone(), vec!["run", "SCENE", "--cells", "-1"], Line("DIR/scene.toml: [mesh] cells (from --cells): -1 is not allowed: must be an integer >= 2")),
        (GOOD.clone(), vec!["run", "SCENE", "--rtol", "2"], Line("DIR/scene.toml: [solver] rtol (from --rtol): 2 is not allowed: must be a relative tolerance in (0, 1)")),
        (GOOD.clone(), vec!["run", "SCENE", "--target", "0"], Line("DIR/scene.toml: [solver] target (from --target): 0 is not allowed: must be a fraction in (0, 1) of each output column's range over the run")),
        (GOOD.clone(), vec!["run", "SCENE", "--target", "1e-3", "--cells", "50"], Line("DIR/scene.toml: [solver] target (from --target): chooses the mesh and rtol: give --target, or --cells and --rtol, not both")),
        (GOOD.clone(), vec!["crosscheck", "SCENE", "--factor", "0"], Line("--factor: 0 is not allowed: must be a positive, finite multiple of the tolerances")),
        (GOOD.clone(), vec!["crosscheck", "SCENE", "--tol", "nan"], Line("--tol: NaN is not allowed: must be a positive, finite absolute difference")),
        (GOOD.clone(), vec!["converge", "SCENE", "--cells", "50"], Line("--cells: 50 is not allowed: give at least 2 different meshes (the errors and orders come from comparing meshes)")),
        (GOOD.clone(), vec!["converge", "SCENE", "--cells", "50,50"], Line("--cells: 50,50 is not allowed: give at least 2 different meshes (the errors and orders come from comparing meshes)")),
        (GOOD.clone(), vec!["converge", "SCENE", "--cells", "-3,50"], Line("--cells: -3 is not allowed: every mesh needs at least 2 cells")),
        (GOOD.clone(), vec!["converge", "SCENE", "--rtol", "-1e-6"], Line("--rtol: -0.000001 is not allowed: a relative tolerance must be in (0, 1)")),
        (GOOD.clone(), vec!["bench", "SCENE", "--repeat", "0", "--no-peers", "--out", "DIR/out"], Line("--repeat: 0 is not allowed: run each configuration at least once")),
        (GOOD.clone(), vec!["stress", "DIR", "--max-cells", "1"], Line("--max-cells: 1 is not allowed: a mesh needs at least 2 cells")),
        (GOOD.clone(), vec!["run", "SCENE", "--colour"], Line("unexpected argument '--colour' found (see --help)")),
        (GOOD.clone(), vec!["sweep", "SCENE", "--keep", "bogus"], Line("invalid value 'bogus' for '--keep <KEEP>': allowed: metrics, all (see --help)")),
        (GOOD.clone(), vec!["run", "SCENE", "--method", "rk4"], Line("invalid value 'rk4' for '--method <METHOD>': allowed: ida, cvode (see --help)")),
    ];
    for (k, (text, args, expected)) in cases.iter().enumerate() {
        let dir = scratch(&format!("corpus{k}"));
        std::fs::write(dir.join("scene.toml"), text).unwrap();
        let args = if args.is_empty() { vec!["run", "SCENE", "--out", "DIR/out"] } else { args.clone() };
        let (code, stderr) = tendon_in(&dir, &args);
        let line = stderr.trim_end().strip_prefix("tendon: ").unwrap_or(&stderr);
        assert_eq!(code, 2, "case {k} {args:?}: {stderr}");
        assert_eq!(stderr.trim_end().lines().count(), 1, "case {k}: one line: {stderr:?}");
        match expected {
            Line(expected) => assert_eq!(line, *expected, "case {k}"),
            Starts(expected) => {
                assert!(line.starts_with(expected), "case {k}: {line:?} does not start with {expected:?}")
            }
        }
        assert!(!dir.join("out").exists(), "case {k}: nothing is written");
    }
}

/// `plot` on a corrupt CSV or run.json is bad input (2), not an output error.
#[test]
fn plot_of_corrupt_files_exits_2() {
    for (file, text, expected) in [
        ("fib_fields.csv", "t,Z,phi\n0,0,x\n", "DIR/fib_fields.csv: line 2: column 'phi': 'x' is not a number"),
        ("run.json", "{ not json", "DIR/run.json: "),
    ] {
        let dir = scratch(&format!("plot-{file}"));
        std::fs::write(dir.join(file), text).unwrap();
        let (code, stderr) = tendon_in(&dir, &["plot", "DIR"]);
        assert_eq!(code, 2, "{file}: {stderr}");
        assert!(stderr.starts_with(&format!("tendon: {expected}")), "{file}: {stderr}");
        assert_eq!(stderr.trim_end().lines().count(), 1, "{stderr:?}");
    }
}

/// `plot` on a folder it cannot draw from says why, in one line, with exit status 2: an empty
/// folder, an empty model table, a run.json without models, a sweep folder kept without its scenes.
#[test]
fn plot_of_a_folder_with_nothing_to_draw_exits_2() {
    // (case, files as (name, text), expected line)
    type Files<'a> = &'a [(&'a str, &'a str)];
    let cases: [(&str, Files, &str); 4] = [
        ("empty", &[], "DIR: nothing to draw: no result tables, run.json or laws.csv a figure is drawn from"),
        (
            "empty-table",
            &[("run.json", r#"{"models": [{"name": "FIB"}]}"#), ("fib_probes_dense.csv", ""), ("fib_probes.csv", "t,Z,phi\n0,1,0\n")],
            "DIR/fib_probes_dense.csv: empty: not even a header row (remove it or run again)",
        ),
        ("no-models", &[("run.json", "{}"), ("fib_probes.csv", "t,Z,phi\n0,1,0\n")], "DIR/run.json: no \"models\" list: not the run.json of a tendon run"),
        (
            "sweep",
            &[("sweep.json", "{}"), ("sweep.csv", "index,status\n0,completed\n")],
            "DIR: a sweep folder without per-scene results (scenes/): rerun the sweep with --keep all to draw its scenes",
        ),
    ];
    for (name, files, expected) in cases {
        let dir = scratch(&format!("plot-nothing-{name}"));
        for (file, text) in files {
            std::fs::write(dir.join(file), text).unwrap();
        }
        let (code, stderr) = tendon_in(&dir, &["plot", "DIR"]);
        assert_eq!(code, 2, "{name}: {stderr}");
        assert_eq!(stderr.trim_end(), format!("tendon: {expected}"), "{name}");
        assert!(!dir.join("figures").exists(), "{name}: nothing drawn");
    }
}

/// `[material.recruitment]`, `[material.breaking]` and `crimped_stiffness`: every key checked, one line
/// naming it, exit 2.
#[test]
fn bad_fibril_keys_are_one_clear_line_with_status_2() {
    let with = |section: &str| GOOD.replacen("nu = 0.3", &format!("nu = 0.3\n{section}"), 1);
    let recruitment = |body: &str| with(&format!("[material.recruitment]\n{body}"));
    let cases: Vec<(&str, String, &str)> = vec![
        (
            "no distribution",
            recruitment("shape = 2.0"),
            "[material.recruitment] distribution: missing: must be \"paper\"",
        ),
        (
            "unknown distribution",
            recruitment("distribution = \"beta\""),
            "[material.recruitment] distribution: \"beta\" is not allowed",
        ),
        (
            "another distribution's key",
            recruitment("distribution = \"uniform\"\nlambda_max = 1.05\nshape = 2.0"),
            "[material.recruitment] shape: not used by distribution \"uniform\" (which takes lambda_max)",
        ),
        ("paper takes nothing", recruitment("distribution = \"paper\"\nscale = 1.1"), "which takes no parameters"),
        ("missing lambda_max", recruitment("distribution = \"uniform\""), "[material.recruitment] lambda_max: missing"),
        (
            "lambda_max below 1",
            recruitment("distribution = \"uniform\"\nlambda_max = 0.9"),
            "[material.recruitment] lambda_max: 0.9 is not allowed",
        ),
        (
            "zero shape",
            recruitment("distribution = \"weibull\"\nshape = 0.0\nscale = 1.03"),
            "[material.recruitment] shape: 0 is not allowed",
        ),
        (
            "text scale",
            recruitment("distribution = \"gamma\"\nshape = 2.0\nscale = \"big\""),
            "[material.recruitment] scale: \"big\" is not allowed: must be a number",
        ),
        (
            "scale at 1",
            recruitment("distribution = \"lognormal\"\nshape = 0.3\nscale = 1.0"),
            "[material.recruitment] scale: 1 is not allowed",
        ),
        (
            "mode beyond",
            recruitment("distribution = \"triangular\"\nlambda_max = 1.05\nmode = 1.07"),
            "[material.recruitment] mode",
        ),
        ("no table file", recruitment("distribution = \"table\""), "[material.recruitment] file: missing"),
        (
            "unreadable table",
            recruitment("distribution = \"table\"\nfile = \"none.csv\""),
            "[material.recruitment] file: cannot read none.csv",
        ),
        (
            "bad header",
            recruitment("distribution = \"table\"\nfile = \"header.csv\""),
            "the columns must be critical_stretch,fraction",
        ),
        (
            "table short of 1",
            recruitment("distribution = \"table\"\nfile = \"short.csv\""),
            "[material.recruitment] file: short.csv: the first row must",
        ),
        (
            "table decreasing",
            recruitment("distribution = \"table\"\nfile = \"down.csv\""),
            "[material.recruitment] file: down.csv: line 4: fraction must not decrease",
        ),
        (
            "negative crimped stiffness",
            GOOD.replacen("nu = 0.3", "nu = 0.3\ncrimped_stiffness = -0.1", 1),
            "[material] crimped_stiffness: -0.1 is not allowed",
        ),
        (
            "broken fraction 1",
            with("[material.breaking]\nbroken = { fraction = 1.0, which = \"uniform\" }"),
            "[material.breaking] broken.fraction: 1.0 is not allowed",
        ),
        (
            "broken which",
            with("[material.breaking]\nbroken = { fraction = 0.2, which = \"random\" }"),
            "[material.breaking] broken.which: \"random\" is not allowed: must be \"first-recruited\"",
        ),
        (
            "broken key",
            with("[material.breaking]\nbroken = { fraction = 0.2, which = \"uniform\", where = 1 }"),
            "[material.breaking] broken.where: unknown key",
        ),
        (
            "failure strain not positive",
            with("[material.breaking]\nfailure_strain = 0.0"),
            "[material.breaking] failure_strain: 0.0 is not allowed: must be a finite strain > 0",
        ),
        (
            "failure strain a crimp-profile law",
            with("[material.breaking]\nfailure_strain = { distribution = \"paper\" }"),
            "[material.breaking] failure_strain.distribution: \"paper\" is not allowed: must be \"uniform\", \"triangular\", \"weibull\", \"lognormal\", \"gamma\" or \"table\"",
        ),
        (
            "failure strain's lambda_max",
            with("[material.breaking]\nfailure_strain = { distribution = \"uniform\", lambda_max = 1.05 }"),
            "[material.breaking] failure_strain.lambda_max: not used by distribution \"uniform\" (which takes max)",
        ),
        (
            "failure strain's scale a stretch",
            with("[material.breaking]\nfailure_strain = { distribution = \"weibull\", shape = 4.0, scale = -0.03 }"),
            "[material.breaking] failure_strain.scale: -0.03 is not allowed: must be a strain above 0",
        ),
        (
            "failure strain's mode above max",
            with("[material.breaking]\nfailure_strain = { distribution = \"triangular\", max = 0.05, mode = 0.06 }"),
            "[material.breaking] failure_strain.mode: 0.06 is not allowed: must be in [0, max = 0.05]",
        ),
        (
            "failure strain's table in stretches",
            with("[material.breaking]\nfailure_strain = { distribution = \"table\", file = \"short.csv\" }"),
            "[material.breaking] failure_strain.file: short.csv: the columns must be failure_strain,fraction (found critical_stretch,fraction)",
        ),
        (
            "progressive with static damage",
            with("[material.breaking]\nfailure_strain = 0.04\nbroken = { fraction = 0.2, which = \"uniform\" }"),
            "[material.breaking] failure_strain: not available with broken",
        ),
        (
            "progressive under a displacement",
            with("[material.breaking]\nfailure_strain = 0.04").replace(
                "kind = \"load-unload\"\ns_star = 0.069\nt1 = 3.0\nt2 = 6.0",
                "kind = \"ramp-hold-displacement\"\nextension = 0.01\nramp_time = 0.1\nt_end = 6.0",
            ),
            "[material.breaking] failure_strain: not available under an applied displacement",
        ),
        (
            "broken profile above 1",
            with("[material.breaking]\nbroken = { fraction = { shape = \"linear\", at_0 = 0.0, at_1 = 1.2 }, which = \"uniform\" }"),
            "[material.breaking] broken.fraction: is 1.2 at Z = 1: a broken fraction must stay in [0, 1)",
        ),
        (
            "no fibrils",
            recruitment("distribution = \"uniform\"\nlambda_max = 1.05").replacen("[\"FIB\"]", "[\"NH\"]", 1),
            "[material.recruitment]: not used: only the FIB model has fibrils",
        ),
    ];
    for (k, (what, text, expected)) in cases.iter().enumerate() {
        let dir = scratch(&format!("fibrils{k}"));
        std::fs::write(dir.join("header.csv"), "stretch,F\n1.0,0.0\n1.05,1.0\n").unwrap();
        std::fs::write(dir.join("short.csv"), "critical_stretch,fraction\n1.0,0.0\n1.05,0.9\n").unwrap();
        std::fs::write(dir.join("down.csv"), "critical_stretch,fraction\n1.0,0.0\n1.02,0.5\n1.03,0.4\n1.05,1.0\n")
            .unwrap();
        std::fs::write(dir.join("scene.toml"), text).unwrap();
        let (code, stderr) = tendon_in(&dir, &["run", "SCENE", "--out", "DIR/out"]);
        assert_eq!(code, 2, "{what}: exit {code}, stderr {stderr}");
        assert!(stderr.contains(expected), "{what}: {stderr:?} lacks {expected:?}");
        assert!(stderr.contains("scene.toml"), "{what}: the message names the file: {stderr:?}");
        assert_eq!(stderr.trim_end().lines().count(), 1, "{what}: one line: {stderr:?}");
        assert!(!dir.join("out").exists(), "{what}: nothing written");
    }
}

/// A sweep file's bad keys name the sweep file's line of the key, exit 2, and run nothing.
#[test]
fn bad_sweep_keys_name_their_lines() {
    let sweep = |body: &str| {
        format!("base = \"scene.toml\"\n\n{body}\n[metrics]\nphi_end = {{ field = \"phi\", Z = 1.0, t = 3.0 }}\n")
    };
    let cases = [
        (
            "[vary]\n\"material.nu\" = [0.3]\n\"material.colour\" = [1.0]",
            "DIR/sweep.toml:5: material.colour = 1.0: scene 0: in DIR/scene.toml: [material] colour: unknown key",
        ),
        (
            "[sample]\n\"material.nu\" = [0.2, 0.3]\nn = \"four\"",
            "DIR/sweep.toml:5: [sample] n: expected a positive integer, found the string \"four\"",
        ),
        (
            "[vary]\n\"material.nu\" = [0.3]\n[metrics.bad]\nfield = \"strain\"",
            "DIR/sweep.toml:6: [metrics.bad] field: \"strain\" is not allowed: must be one of stress, phi,",
        ),
        (
            "[vary]\n\"material.nu\" = { lin = [0.2, 0.3, 2] }",
            "DIR/sweep.toml:4: [vary.\"material.nu\"] lin: unknown key: allowed here: linspace, logspace",
        ),
        (
            "[sample]\nn = 2\n\"material.nu\" = [0.2, 0.3, 0.4]",
            "DIR/sweep.toml:5: [sample] material.nu: must be [a, b]",
        ),
        (
            "[vary]\n\"material.nu\" = [0.3]\n[metrics.bad]\nintegral = \"abs_phi\"\nZ = 1.0",
            "DIR/sweep.toml:7: [metrics.bad] Z: not taken here: this metric takes integral (and model)",
        ),
    ];
    for (k, (body, expected)) in cases.iter().enumerate() {
        let dir = scratch(&format!("sweep{k}"));
        std::fs::write(dir.join("scene.toml"), GOOD.as_str()).unwrap();
        std::fs::write(dir.join("sweep.toml"), sweep(body)).unwrap();
        let (code, stderr) = tendon_in(&dir, &["sweep", "DIR/sweep.toml", "--out", "DIR/out"]);
        assert_eq!(code, 2, "case {k}: {stderr}");
        assert_eq!(stderr.trim_end().lines().count(), 1, "case {k}: one line: {stderr:?}");
        assert!(stderr.trim_start_matches("tendon: ").starts_with(expected), "case {k}: {stderr:?}");
        assert!(!dir.join("out").exists(), "case {k}: nothing written");
    }
}
