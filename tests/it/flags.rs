//! Hostile flag values on the command line: negative numbers reach their validators (and get their
//! own one-line message), and a missing argument is named; exit status 2 for each.

use crate::common::tendon_within;
use std::time::Duration;

const SCENE: &str = "scenarios/fig6b_load_unload_long.toml";

/// Exit status and standard error of `tendon ARGS`, which must end within a minute.
fn refused(args: &[&str]) -> (i32, String) {
    let out = tendon_within(args, Duration::from_secs(60));
    (out.status.code().unwrap_or(-1), String::from_utf8_lossy(&out.stderr).into_owned())
}

#[test]
fn negative_numbers_reach_their_validators() {
    for (args, expected) in [
        (&["run", SCENE, "--rtol", "-1e-6"][..], "(from --rtol): -1e-6 is not allowed"),
        (&["run", SCENE, "--atol", "-1e-6"][..], "(from --atol): -1e-6 is not allowed"),
        (&["run", SCENE, "--cells", "-5"][..], "-5 is not allowed"),
        (&["crosscheck", SCENE, "--tol", "-1e-3"][..], "--tol: -0.001 is not allowed"),
        (&["crosscheck", SCENE, "--rtol", "-1E-8"][..], "is not allowed"),
        (&["converge", SCENE, "--rtol", "-1e-6"][..], "--rtol: -0.000001 is not allowed"),
        (&["converge", SCENE, "--atol", "-1e-6"][..], "is not allowed"),
        (&["compare", "a.csv", "b.csv", "--tol", "-1e-12"][..], "--tol: -0.000000000001 is not allowed"),
    ] {
        let (code, stderr) = refused(args);
        assert_eq!(code, 2, "{args:?}: {stderr}");
        assert_eq!(stderr.trim_end().lines().count(), 1, "{args:?}: {stderr}");
        assert!(!stderr.contains("unexpected argument"), "{args:?}: {stderr}");
        assert!(stderr.contains(expected), "{args:?}: {stderr}");
        let flag = args.iter().rev().nth(1).unwrap();
        assert!(stderr.contains(flag), "{args:?} does not name {flag}: {stderr}");
    }
}

#[test]
fn a_missing_argument_is_named() {
    for (args, missing) in [
        (&["run"][..], "<SCENARIO>"),
        (&["laws"][..], "<SCENARIO>"),
        (&["compare", "ref.csv"][..], "<OTHER>"),
        (&["sweep"][..], "<SWEEP>"),
    ] {
        let (code, stderr) = refused(args);
        assert_eq!(code, 2, "{args:?}: {stderr}");
        assert_eq!(stderr.trim_end().lines().count(), 1, "{args:?}: {stderr}");
        assert!(stderr.contains(missing), "{args:?} does not name {missing}: {stderr}");
    }
}
