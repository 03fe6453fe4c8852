//! `tendon stress DIR` on a folder holding a laws-only scenario (no models, no load: a scenario for
//! `tendon laws`) refuses it as bad input, in one line naming the file, with exit status 2, before
//! any scene runs; it used to run the scenes before it and then end with "internal error: stress
//! scenes have a load" (status 101).

use crate::common;

use common::{scratch, tendon};
use std::path::{Path, PathBuf};
use std::process::ExitStatus;
use std::time::Duration;

/// Far above what these runs take (a refusal is a parse; the runnable scene is 20 cells).
const TIME_LIMIT: Duration = Duration::from_secs(120);

fn scenario(name: &str) -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).join("scenarios").join(name)
}

/// `tendon stress` with `args`, killed and failed if it outlives [`TIME_LIMIT`]: its status, stdout
/// and stderr.
fn stress(args: &[&Path]) -> (ExitStatus, String, String) {
    let o = common::output_within(tendon().arg("stress").args(args), TIME_LIMIT);
    (o.status, String::from_utf8_lossy(&o.stdout).into_owned(), String::from_utf8_lossy(&o.stderr).into_owned())
}

/// A folder `name` holding copies of `files` (scenario paths relative to scenarios/) under new names.
fn folder(name: &str, files: &[(&str, &str)]) -> PathBuf {
    let root = scratch("stress-laws-only", name);
    let dir = root.join("scenes");
    std::fs::create_dir_all(&dir).unwrap();
    for (from, to) in files {
        std::fs::copy(scenario(from), dir.join(to)).unwrap();
    }
    root
}

/// A refusal: status 2, one line on stderr naming the laws-only file and `tendon laws`, nothing run.
fn assert_refused(status: ExitStatus, stdout: &str, stderr: &str, file: &str) {
    assert_eq!(status.code(), Some(2), "status {status}; stderr:\n{stderr}");
    let lines: Vec<&str> = stderr.lines().collect();
    assert_eq!(lines.len(), 1, "one line:\n{stderr}");
    assert!(lines[0].contains(file), "names {file}: {}", lines[0]);
    assert!(lines[0].contains("no models") && lines[0].contains("tendon laws"), "says why: {}", lines[0]);
    assert!(!lines[0].contains("internal error"), "{}", lines[0]);
    assert!(stdout.trim().is_empty(), "nothing ran, no table:\n{stdout}");
}

#[test]
fn a_laws_only_scenario_is_refused_as_bad_input() {
    let root = folder("alone", &[("fig2_stress_laws_nu0.toml", "fig2_stress_laws_nu0.toml")]);
    let (status, stdout, stderr) = stress(&[&root.join("scenes")]);
    assert_refused(status, &stdout, &stderr, "fig2_stress_laws_nu0.toml");
}

/// The laws-only file sorts after a runnable scene: the refusal still comes before that scene runs.
#[test]
fn a_laws_only_scenario_is_refused_before_any_scene_runs() {
    let root = folder(
        "after",
        &[("stress/load_1e-4_constant.toml", "a_load.toml"), ("fig2_stress_laws_nu0.toml", "b_laws.toml")],
    );
    let (status, stdout, stderr) = stress(&[&root.join("scenes"), Path::new("--max-cells"), Path::new("20")]);
    assert_refused(status, &stdout, &stderr, "b_laws.toml");
}

/// The control: the same runnable scene alone is run and reported (so the refusal above is the
/// laws-only file's, not the folder's).
#[test]
fn the_runnable_scene_alone_is_run() {
    let root = folder("control", &[("stress/load_1e-4_constant.toml", "a_load.toml")]);
    let (status, stdout, stderr) = stress(&[&root.join("scenes"), Path::new("--max-cells"), Path::new("20")]);
    assert!(status.success(), "status {status}; stderr:\n{stderr}");
    assert!(stdout.lines().any(|l| l.starts_with("a_load") && l.contains(" 20 ")), "the table:\n{stdout}");
}

/// The example of the report: the scenarios/ folder itself starts with the figure 2 laws.
#[test]
fn the_scenarios_folder_itself_is_refused() {
    let (status, stdout, stderr) = stress(&[&Path::new(env!("CARGO_MANIFEST_DIR")).join("scenarios")]);
    assert_refused(status, &stdout, &stderr, "fig2_stress_laws_nu0.toml");
}
