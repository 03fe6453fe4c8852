//! `tendon compare` never passes what it did not compare: the reproducers by exit status.

use crate::common::tendon_within_in;
use std::time::Duration;

const REFERENCE: &str = "t,Z,phi,R_c\n0,0,0,0\n0,0.5,0,0\n0,1,0,0\n1,0,0.1,0.2\n1,0.5,0.05,0.1\n1,1,0.01,0.3\n\
    2,0,0.2,0.4\n2,0.5,0.1,0.2\n2,1,0.02,0.6\n3,0,0.3,0.6\n3,0.5,0.15,0.3\n3,1,0.03,0.9\n";

/// Exit status, stdout and stderr of `tendon compare ref.csv other.csv ARGS`.
fn compare(name: &str, other: &str, args: &[&str]) -> (i32, String, String) {
    let dir = std::env::temp_dir().join(format!("tendon-compare-{}-{name}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    std::fs::write(dir.join("ref.csv"), REFERENCE).unwrap();
    std::fs::write(dir.join("other.csv"), other).unwrap();
    let args: Vec<&str> = ["compare", "ref.csv", "other.csv"].into_iter().chain(args.iter().copied()).collect();
    let out = tendon_within_in(&dir, &args, Duration::from_secs(60));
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

#[test]
fn a_duplicate_key_in_either_file_exits_2_naming_both_lines() {
    // The last row used to win: 0.5 beside 1.8e-15 at (t, Z) = (0, 1) passed at --tol 1e-12.
    let doubled = REFERENCE.replacen("0,1,0,0\n", "0,1,0.5,0\n0,1,0,0\n", 1);
    let (code, stdout, stderr) = compare("duplicate", &doubled, &["--tol", "1e-12"]);
    assert_eq!(code, 2, "{stdout}");
    assert_eq!(
        stderr.trim_end(),
        "tendon: other.csv, lines 4 and 5: two rows at t = 0, Z = 1 (each key may appear once: remove one of them)"
    );
}

#[test]
fn a_gap_inside_the_other_range_is_named_as_a_gap() {
    // Other's rows at t = 2 stop at Z = 0.5: the reference point (2, 1) is in a gap, not outside.
    let gapped = REFERENCE.replacen("2,1,0.02,0.6\n", "", 1);
    let (code, stdout, stderr) = compare("gap", &gapped, &[]);
    assert_eq!(code, 1, "{stdout}");
    assert_eq!(
        stderr.trim_end(),
        "tendon: other.csv fails against ref.csv: 1 of 12 reference points fall in gaps of other.csv (inside \
         its t and Z range, but its rows at the nearest times do not reach that Z): t = 2, Z = 1 (1 point)"
    );
    let (code, _, stderr) = compare("gap-partial", &gapped, &["--allow-partial"]);
    assert_eq!(code, 0, "{stderr}");
}
