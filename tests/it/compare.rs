//! `tendon compare` never passes what it did not compare: the reproducers by exit status.

use std::process::Command;

const REFERENCE: &str = "t,Z,phi,R_c\n0,0,0,0\n0,0.5,0,0\n0,1,0,0\n1,0,0.1,0.2\n1,0.5,0.05,0.1\n1,1,0.01,0.3\n\
    2,0,0.2,0.4\n2,0.5,0.1,0.2\n2,1,0.02,0.6\n3,0,0.3,0.6\n3,0.5,0.15,0.3\n3,1,0.03,0.9\n";

/// Exit status, stdout and stderr of `tendon compare ref.csv other.csv ARGS`.
fn compare(name: &str, other: &str, args: &[&str]) -> (i32, String, String) {
    let dir = std::env::temp_dir().join(format!("tendon-compare-{}-{name}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    std::fs::write(dir.join("ref.csv"), REFERENCE).unwrap();
    std::fs::write(dir.join("other.csv"), other).unwrap();
    let out = Command::new(env!("CARGO_BIN_EXE_tendon"))
        .args(["compare", "ref.csv", "other.csv"])
        .args(args)
        .current_dir(&dir)
        .output()
        .unwrap();
    std::fs::remove_dir_all(&dir).unwrap();
    let text = |b: &[u8]| String::from_utf8_lossy(b).into_owned();
    (out.status.code().unwrap_or(-1), text(&out.stdout), text(&out.stderr))
}

#[test]
fn identical_files_pass() {
    let (code, stdout, stderr) = compare("same", REFERENCE, &["--tol", "0"]);
    assert_eq!(code, 0, "{stderr}");
    assert!(stdout.contains("PASS"), "{stdout}");
}

#[test]
fn only_the_first_time_fails_unless_partial_is_allowed() {
    let first = "t,Z,phi,R_c\n0,0,0,0\n0,0.5,0,0\n0,1,0,0\n";
    let (code, stdout, stderr) = compare("first", first, &[]);
    assert_eq!(code, 1, "{stdout}");
    let missing = "9 of 12 reference points are missing from other.csv (outside its t or Z range): \
                   t = 1 (3 points), 2 (3 points), 3 (3 points)";
    assert!(stdout.contains(&format!("FAIL: {missing}")), "{stdout}");
    assert_eq!(stderr.trim_end(), format!("tendon: other.csv fails against ref.csv: {missing}"));
    let (code, stdout, _) = compare("first-partial", first, &["--allow-partial", "--tol", "0"]);
    assert_eq!(code, 0, "{stdout}");
    assert!(stdout.contains(&format!("partial (allowed): {missing}")), "{stdout}");
}

#[test]
fn nan_fails_without_a_tolerance() {
    let nan = REFERENCE.replacen("1,0.5,0.05,0.1", "1,0.5,NaN,0.1", 1);
    let (code, stdout, stderr) = compare("nan", &nan, &["--allow-partial"]);
    assert_eq!(code, 1, "{stdout}");
    assert_eq!(
        stderr.trim_end(),
        "tendon: other.csv fails against ref.csv: not finite: other.csv, line 6, column `phi`: NaN at t = 1, Z = 0.5"
    );
}

#[test]
fn a_missing_reference_column_fails() {
    let phi_only: String = REFERENCE.lines().map(|l| l.rsplit_once(',').unwrap().0.to_string() + "\n").collect();
    let (code, stdout, stderr) = compare("phi-only", &phi_only, &["--tol", "1"]);
    assert_eq!(code, 1, "{stdout}");
    assert!(stderr.contains("other.csv lacks the reference's column `R_c`"), "{stderr}");
}

#[test]
fn bad_input_exits_2() {
    for (name, other, args) in [
        ("tol", REFERENCE, &["--tol", "-1"][..]),
        ("unreadable", "t,Z\n0,x\n", &[][..]),
        ("key", REFERENCE, &["--columns", "Z"][..]),
    ] {
        let (code, _, stderr) = compare(name, other, args);
        assert_eq!(code, 2, "{name}: {stderr}");
        assert_eq!(stderr.trim_end().lines().count(), 1, "{name}: {stderr}");
    }
}
