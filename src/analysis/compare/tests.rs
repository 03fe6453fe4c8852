//! Tests of reading, interpolation and the report.

use super::*;

/// Smooth test field with |f_ZZ| <= 4 and |f_tt| <= 2 for t >= 0, Z in [0, 1].
fn smooth(t: f64, z: f64) -> f64 {
    (2.0 * z + 0.3).sin() * (-t).exp() + 0.5 * t * t * z
}

const F_ZZ_MAX: f64 = 4.0;
const F_TT_MAX: f64 = 2.0;

/// Grid `start + i * step` covering `[lo, hi]`.
fn covering(start: f64, step: f64, hi: f64) -> Vec<f64> {
    let mut grid = Vec::new();
    let mut i = 0.0;
    loop {
        let x = start + i * step;
        grid.push(x);
        if x >= hi {
            return grid;
        }
        i += 1.0;
    }
}

/// A fields table `t, Z, phi` on the tensor grid.
fn field_table(source: &str, ts: &[f64], zs: &[f64], f: impl Fn(f64, f64) -> f64) -> KeyedTable {
    let (mut t, mut z, mut phi) = (Vec::new(), Vec::new(), Vec::new());
    for &ti in ts {
        for &zj in zs {
            t.push(ti);
            z.push(zj);
            phi.push(f(ti, zj));
        }
    }
    KeyedTable::from_columns(source, vec![("t".into(), t), ("Z".into(), z), ("phi".into(), phi)]).expect("valid table")
}

/// Reference grid: t = i/10 (11 times), Z = j/20 (21 points), exact decimals.
fn reference_grid() -> (Vec<f64>, Vec<f64>) {
    let ts = (0..=10).map(|i| f64::from(i) / 10.0).collect();
    let zs = (0..=20).map(|j| f64::from(j) / 20.0).collect();
    (ts, zs)
}

fn table_from_text(source: &str, text: &str) -> Result<KeyedTable, CompareError> {
    KeyedTable::read_csv(text.as_bytes(), source)
}

fn compare_text(reference: &str, other: &str, opts: &CompareOptions) -> Result<Comparison, CompareError> {
    compare_tables(&table_from_text("ref.csv", reference)?, &table_from_text("other.csv", other)?, opts)
}

fn only(comparison: &Comparison, column: &str) -> ColumnError {
    comparison.columns.iter().find(|c| c.column == column).cloned().expect("column compared")
}

#[test]
fn planted_bump_is_found_with_its_size_and_place() {
    let (ts, zs) = reference_grid();
    let reference = field_table("ref", &ts, &zs, smooth);
    // Finer, offset grid in both t and Z, and a Gaussian bump of height
    // 1e-3 centred on the reference node (t, Z) = (0.6, 0.35).
    let (ht, hz) = (0.0031, 0.0029);
    let other_t = covering(-0.0017, ht, 1.0);
    let other_z = covering(-0.0011, hz, 1.0);
    let (t0, z0, width) = (0.6, 0.35, 0.01);
    let bump = |t: f64, z: f64| 1e-3 * (-((t - t0) / width).powi(2) - ((z - z0) / width).powi(2)).exp();
    let other = field_table("other", &other_t, &other_z, |t, z| smooth(t, z) + bump(t, z));
    let result = compare_tables(&reference, &other, &CompareOptions::default()).unwrap();
    let phi = only(&result, "phi");

    // Interpolation error of the smooth part and of the bump (peak
    // curvature 2e-3 / width^2 = 20 in each direction).
    let smooth_bound = ht * ht / 8.0 * F_TT_MAX + hz * hz / 8.0 * F_ZZ_MAX;
    let bump_bound = (ht * ht + hz * hz) / 8.0 * 20.0;
    assert!((phi.max_abs - 1e-3).abs() <= smooth_bound + bump_bound, "max_abs {:e}", phi.max_abs);
    assert_eq!(phi.at_t, 0.6);
    assert_eq!(phi.at_z, Some(0.35));
    assert_eq!(phi.reference_value, smooth(0.6, 0.35));
    assert!((phi.other_value - phi.reference_value - phi.max_abs).abs() < 1e-15);
    assert_eq!(phi.points, 11 * 21);
    assert_eq!(result.points, 11 * 21);
    assert_eq!(result.skipped, 0);
    let max_reference = ts.iter().flat_map(|&t| zs.iter().map(move |&z| smooth(t, z).abs())).fold(0.0, f64::max);
    assert!((phi.max_rel - phi.max_abs / max_reference).abs() < 1e-18);
    // One point carries the bump: RMS ~ 1e-3 / sqrt(231).
    let rms_bump = 1e-3 / (231.0_f64).sqrt();
    assert!((phi.l2 - rms_bump).abs() < smooth_bound + bump_bound, "RMS {:e}", phi.l2);
    assert!(!result.within(1e-4));
    assert!(result.within(1.1e-3));
}

/// Largest error when the smooth field alone is sampled with steps (ht, hz).
fn interpolation_error(ht: f64, hz: f64) -> f64 {
    let (ts, zs) = reference_grid();
    let reference = field_table("ref", &ts, &zs, smooth);
    let other_t = covering(-0.37 * ht, ht, 1.0);
    let other_z = covering(-0.41 * hz, hz, 1.0);
    let other = field_table("other", &other_t, &other_z, smooth);
    compare_tables(&reference, &other, &CompareOptions::default()).unwrap().max_abs()
}

#[test]
fn interpolation_alone_is_second_order() {
    let (ht, hz) = (0.0131, 0.0137);
    let coarse = interpolation_error(ht, hz);
    let bound = ht * ht / 8.0 * F_TT_MAX + hz * hz / 8.0 * F_ZZ_MAX;
    assert!(coarse <= bound, "error {coarse:e} above bound {bound:e}");
    assert!(coarse > bound / 50.0, "suspiciously exact: {coarse:e}");
    let fine = interpolation_error(ht / 2.0, hz / 2.0);
    assert!(fine <= bound / 4.0);
    let ratio = coarse / fine;
    assert!((2.5..6.5).contains(&ratio), "halving the steps gave ratio {ratio}");
}

#[test]
fn identical_tables_agree_exactly() {
    let (ts, zs) = reference_grid();
    let a = field_table("a", &ts, &zs, smooth);
    let result = compare_tables(&a, &a.clone(), &CompareOptions::default()).unwrap();
    let phi = only(&result, "phi");
    assert_eq!((phi.max_abs, phi.max_rel, phi.l2), (0.0, 0.0, 0.0));
    assert!(result.within(0.0));
}

#[test]
fn averages_files_interpolate_in_time_only() {
    let reference_t: Vec<f64> = (0..=20).map(|i| f64::from(i) / 20.0).collect();
    let h = 0.013;
    let other_t = covering(-0.004, h, 1.0);
    let column = |ts: &[f64], f: fn(f64) -> f64| ts.iter().map(|&t| f(t)).collect::<Vec<_>>();
    let linear = |t: f64| 3.0 - 2.0 * t;
    let decay = |t: f64| (-t).exp();
    let reference = KeyedTable::from_columns(
        "ref",
        vec![
            ("t".into(), reference_t.clone()),
            ("s_avg".into(), column(&reference_t, linear)),
            ("R_c".into(), column(&reference_t, decay)),
        ],
    )
    .unwrap();
    let mut bumped = column(&other_t, decay);
    let k = other_t.iter().position(|&t| t > 0.5).unwrap();
    let other = KeyedTable::from_columns(
        "other",
        vec![("t".into(), other_t.clone()), ("R_c".into(), bumped.clone()), ("s_avg".into(), column(&other_t, linear))],
    )
    .unwrap();
    let result = compare_tables(&reference, &other, &CompareOptions::default()).unwrap();
    assert!(!reference.has_z());
    let s_avg = only(&result, "s_avg");
    assert!(s_avg.max_abs < 1e-14, "linear data must be reproduced");
    assert_eq!(s_avg.at_z, None);
    let r_c = only(&result, "R_c");
    assert!(r_c.max_abs <= h * h / 8.0);
    // Column order follows the reference file.
    let names: Vec<&str> = result.columns.iter().map(|c| c.column.as_str()).collect();
    assert_eq!(names, ["s_avg", "R_c"]);

    // A spike on the other file's node just after t = 0.5, seen by the
    // reference point t = 0.5 through the interpolation weight.
    bumped[k] += 1e-3;
    let other = KeyedTable::from_columns("other", vec![("t".into(), other_t.clone()), ("R_c".into(), bumped)]).unwrap();
    let opts = CompareOptions { columns: Some(vec!["R_c".into()]), tol: None, ..Default::default() };
    let r_c = only(&compare_tables(&reference, &other, &opts).unwrap(), "R_c");
    let weight = (0.5 - other_t[k - 1]) / (other_t[k] - other_t[k - 1]);
    assert_eq!(r_c.at_t, 0.5);
    assert!((r_c.max_abs - 1e-3 * weight).abs() <= h * h / 8.0);
}

const REFERENCE_CSV: &str = "t,Z,phi,stress\n\
    0,0,0.1,10\n0,1,0.2,20\n1,0,0.3,30\n1,1,0.4,40\n";

#[test]
fn column_order_and_header_whitespace_do_not_matter() {
    let other = " stress , phi ,Z,  t \n\
        40,0.4,1,1\n30,0.3,0,1\n20,0.2,1,0\n10,0.1,0,0\n";
    let result = compare_text(REFERENCE_CSV, other, &CompareOptions::default()).unwrap();
    let names: Vec<&str> = result.columns.iter().map(|c| c.column.as_str()).collect();
    assert_eq!(names, ["phi", "stress"]);
    assert_eq!(result.max_abs(), 0.0);
    assert_eq!(result.points, 4);
}

#[test]
fn only_common_or_requested_columns_are_compared() {
    let reference = "t,Z,phi,extra_ref,stress\n0,0,0.1,7,10\n0,1,0.2,7,20\n";
    let other = "t,Z,R_c,stress,phi,label\n0,0,5,11,0.1,a\n0,1,5,20,0.2,b\n";
    let result = compare_text(reference, other, &CompareOptions::default()).unwrap();
    let names: Vec<&str> = result.columns.iter().map(|c| c.column.as_str()).collect();
    assert_eq!(names, ["phi", "stress"]);
    // The reference's `extra_ref` is not in the other file: reported, and a failure.
    assert_eq!(result.missing_columns, ["extra_ref"]);
    assert!(!result.passes());
    let stress = only(&result, "stress");
    assert_eq!(stress.max_abs, 1.0);
    assert_eq!((stress.at_t, stress.at_z), (0.0, Some(0.0)));
    assert_eq!(stress.max_rel, 1.0 / 20.0);

    let opts =
        CompareOptions { columns: Some(vec![" phi ".into(), "phi".into()]), tol: Some(0.0), ..Default::default() };
    let result = compare_text(reference, other, &opts).unwrap();
    assert_eq!(result.columns.len(), 1);
    assert_eq!(result.columns[0].column, "phi");
    assert!(result.within(0.0));
    assert!(result.passes(), "{:?}", result.failures());
}

#[test]
fn a_quantity_of_the_reference_missing_from_the_other_fails() {
    // The reproducer: an other file holding only phi passed with R_c ignored.
    let reference = "t,Z,phi,R_c\n0,0,0.1,1\n0,1,0.2,1\n1,0,0.3,0.9\n1,1,0.4,0.8\n";
    let other = "t,Z,phi\n0,0,0.1\n0,1,0.2\n1,0,0.3\n1,1,0.4\n";
    let result = compare_text(reference, other, &CompareOptions::default()).unwrap();
    assert_eq!(result.missing_columns, ["R_c"]);
    assert_eq!(result.failures(), ["other.csv lacks the reference's column `R_c`"]);
    let report = format_report(&result);
    assert!(report.contains("FAIL: other.csv lacks the reference's column `R_c`"), "{report}");
    // Asked for by name, it is missing just the same.
    let opts = CompareOptions { columns: Some(vec!["phi".into(), "R_c".into()]), ..Default::default() };
    assert_eq!(compare_text(reference, other, &opts).unwrap().missing_columns, ["R_c"]);
    // Allowed: listed, not failed.
    let opts = CompareOptions { tol: Some(0.0), allow_partial: true, ..Default::default() };
    let result = compare_text(reference, other, &opts).unwrap();
    assert!(result.passes());
    let report = format_report(&result);
    assert!(report.contains("partial (allowed): other.csv lacks the reference's column `R_c`"), "{report}");
    assert!(report.contains("PASS"), "{report}");
}

#[test]
fn an_other_file_with_only_the_first_time_fails() {
    // The reproducer: "compared at 3 reference points; 9 skipped", exit 0.
    let reference = "t,Z,phi\n0,0,0\n0,0.5,0\n0,1,0\n1,0,1\n1,0.5,1\n1,1,1\n\
        2,0,2\n2,0.5,2\n2,1,2\n3,0,3\n3,0.5,3\n3,1,3\n";
    let other = "t,Z,phi\n0,0,0\n0,0.5,0\n0,1,0\n";
    let result = compare_text(reference, other, &CompareOptions::default()).unwrap();
    assert_eq!((result.points, result.skipped), (3, 9));
    assert_eq!(result.missing_times, [(1.0, 3), (2.0, 3), (3.0, 3)]);
    assert_eq!(
        result.failures(),
        ["9 of 12 reference points are missing from other.csv (outside its t or Z range): \
          t = 1 (3 points), 2 (3 points), 3 (3 points)"]
    );
    assert!(!result.passes());
    let opts = CompareOptions { allow_partial: true, ..Default::default() };
    assert!(compare_text(reference, other, &opts).unwrap().passes());
}

#[test]
fn reference_points_outside_the_other_range_are_skipped() {
    let (ts, zs) = reference_grid();
    let reference = field_table("ref", &ts, &zs, smooth);
    // Other covers t in [0, 0.55] and Z in [0.1, 1]: inside are
    // t = 0..0.5 (6 times) times Z = 0.1..1 (19 points).
    let other_t = covering(0.0, 0.005, 0.55);
    let other_z = covering(0.1, 0.01, 1.0);
    let other = field_table("other", &other_t, &other_z, smooth);
    let result = compare_tables(&reference, &other, &CompareOptions::default()).unwrap();
    assert_eq!(result.points, 6 * 19);
    assert_eq!(result.skipped, 11 * 21 - 6 * 19);
    assert!(format_report(&result).contains(&format!("{} skipped", result.skipped)));
    // Times 0..0.5 miss Z = 0 and 0.05; the later ones miss every point. The
    // list shows eight times and counts the rest.
    let expected: Vec<(f64, usize)> = ts.iter().map(|&t| (t, if t <= 0.5 { 2 } else { 21 })).collect();
    assert_eq!(result.missing_times, expected);
    let gaps = result.gaps();
    assert!(gaps[0].ends_with("0.7 (21 points), and 3 more times"), "{gaps:?}");
    assert!(!result.passes());
}

#[test]
fn nearly_equal_times_count_as_the_same_time() {
    // 0.1 + 0.2 != 0.3 in binary, but it is the same output time:
    // without matching, the reference point would fall outside the range.
    let reference = format!("t,phi\n0,1\n{},2\n", 0.1 + 0.2);
    let other = "t,phi\n0,1\n0.3,2.5\n";
    let result = compare_text(&reference, other, &CompareOptions::default()).unwrap();
    assert_eq!(result.skipped, 0);
    assert_eq!(result.points, 2);
    assert_eq!(only(&result, "phi").max_abs, 0.5);
}

#[test]
fn row_order_is_free() {
    let other = "t,Z,phi,stress\n0,1,0.2,20\n1,0,0.3,30\n0,0,0.1,10\n1,1,0.4,40\n";
    let result = compare_text(REFERENCE_CSV, other, &CompareOptions::default()).unwrap();
    assert_eq!(result.max_abs(), 0.0);
}

#[test]
fn duplicate_keys_in_either_file_are_refused_with_both_lines() {
    // The reproducer: phi = 0.5 beside 1.8e-15 at the same (t, Z) passed at 1e-12, the
    // last row winning.
    let reference = "t,Z,phi\n0,0,0\n0,1,1.8e-15\n";
    let doubled = "t,Z,phi\n0,0,0\n0,1,0.5\n0,1,1.8e-15\n";
    let opts = CompareOptions { tol: Some(1e-12), ..Default::default() };
    let error = compare_text(reference, doubled, &opts).unwrap_err();
    assert_eq!(
        error.to_string(),
        "other.csv, lines 3 and 4: two rows at t = 0, Z = 1 (each key may appear once: remove one of them)"
    );
    let error = compare_text(doubled, reference, &opts).unwrap_err();
    assert!(
        matches!(&error, CompareError::DuplicateKey { file, first_line: 3, second_line: 4, .. } if file == "ref.csv")
    );
    // Without Z the key is t alone; rows apart in the file, and keys equal to the matching precision.
    let error = compare_text("t,R_c\n0,1\n1,2\n", "t,R_c\n0,1\n1,2\n0.0,5\n", &opts).unwrap_err();
    assert_eq!(
        error.to_string(),
        "other.csv, lines 2 and 4: two rows at t = 0 (each key may appear once: remove one of them)"
    );
    let near = format!("t,R_c\n0,1\n0.3,2\n{},5\n", 0.1 + 0.2);
    assert!(matches!(compare_text("t,R_c\n0,1\n", &near, &opts), Err(CompareError::DuplicateKey { .. })));
    // The same Z at other times, or the same time at other Z, is no duplicate.
    assert!(compare_text(REFERENCE_CSV, REFERENCE_CSV, &opts).unwrap().passes());
}

#[test]
fn a_time_between_two_output_times_is_interpolated_not_missing() {
    // Other has t = 0, 1, 3 and the reference t = 2: interpolated between 1 and 3, by design.
    let result = compare_text("t,R_c\n2,2\n", "t,R_c\n0,0\n1,1\n3,3\n", &CompareOptions::default()).unwrap();
    assert_eq!((result.points, result.skipped), (1, 0));
    assert_eq!(result.max_abs(), 0.0);
}

#[test]
fn points_inside_the_other_range_that_it_does_not_reach_are_gaps() {
    // Other's rows at t = 1 stop at Z = 0.5 though its other times reach Z = 1: the reference
    // points (1, 1) and (0.5, 1) (bracketed by t = 1) lie inside its t and Z range, in a gap.
    let reference = "t,Z,phi\n0,0,0\n0,1,1\n0.5,0.8,1\n0.5,1,1\n1,1,1\n2,1,1\n5,1,1\n";
    let other = "t,Z,phi\n0,0,0\n0,1,1\n1,0,0\n1,0.5,0.5\n2,0,0\n2,1,1\n";
    let result = compare_text(reference, other, &CompareOptions::default()).unwrap();
    assert_eq!((result.points, result.skipped), (3, 4));
    assert_eq!(result.missing_times, [(5.0, 1)]);
    assert_eq!(result.in_gaps, [Gap { t: 0.5, z: (0.8, 1.0), points: 2 }, Gap { t: 1.0, z: (1.0, 1.0), points: 1 }]);
    assert_eq!(
        result.failures(),
        [
            "1 of 7 reference points are missing from other.csv (outside its t or Z range): t = 5 (1 point)",
            "3 of 7 reference points fall in gaps of other.csv (inside its t and Z range, but its rows at \
             the nearest times do not reach that Z): t = 0.5, Z in [0.8, 1] (2 points); t = 1, Z = 1 (1 point)"
        ]
    );
    let report = format_report(&result);
    assert!(report.contains("4 skipped (1 outside the other file's t or Z range, 3 in its gaps)"), "{report}");
    // Gaps are missing points: allowed with the rest by a partial comparison.
    let opts = CompareOptions { allow_partial: true, ..Default::default() };
    assert!(compare_text(reference, other, &opts).unwrap().passes());
}

#[test]
fn non_finite_values_fail_the_comparison() {
    let other = "t,Z,phi,stress\n0,0,0.1,10\n0,1,NaN,20\n1,0,0.3,30\n1,1,0.4,Inf\n";
    let result = compare_text(REFERENCE_CSV, other, &CompareOptions::default()).unwrap();
    let phi = only(&result, "phi");
    assert_eq!(phi.max_abs, f64::INFINITY);
    assert_eq!((phi.at_t, phi.at_z), (0.0, Some(1.0)));
    assert!(phi.other_value.is_nan());
    assert_eq!(only(&result, "stress").max_abs, f64::INFINITY);
    assert!(!result.within(1e300));
    assert_eq!(result.worst().map(|c| c.column.as_str()), Some("phi"));
    let at: Vec<(u64, &str, Option<f64>)> =
        result.non_finite.iter().map(|n| (n.line, n.column.as_str(), n.z)).collect();
    assert_eq!(at, [(3, "phi", Some(1.0)), (5, "stress", Some(1.0))]);
    let report = format_report(&result);
    assert!(report.contains("FAIL: not finite: other.csv, line 3, column `phi`: NaN at t = 0, Z = 1"), "{report}");
}

#[test]
fn files_from_other_programs_are_read() {
    // numpy.savetxt header, comments, BOM, CRLF, blank lines, trailing
    // commas, Fortran exponents, a text column that is not compared.
    let numpy = "\u{feff}# t,Z,phi,stress\r\n0,0,1.0D-01,10\r\n\r\n0,1,0.2,20\r\n\
        # restart\r\n1,0,0.3,30\r\n1,1,0.4,40\r\n";
    let result = compare_text(REFERENCE_CSV, numpy, &CompareOptions::default()).unwrap();
    assert_eq!(result.max_abs(), 0.0);
    assert_eq!(result.columns.len(), 2);

    let matlab = "# written by a MATLAB script\nt,Z,phi,stress,note,\n\
        0,0,0.1,10,ok,\n0,1,0.2,20,ok,\n1,0,0.3,30,bad,\n1,1,0.4,40,ok,\n";
    let result = compare_text(REFERENCE_CSV, matlab, &CompareOptions::default()).unwrap();
    assert_eq!(result.max_abs(), 0.0);
}

#[test]
fn compares_files_on_disk() {
    let dir = std::env::temp_dir().join(format!("tendon-compare-test-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    let reference = dir.join("reference.csv");
    let other = dir.join("other.csv");
    std::fs::write(&reference, REFERENCE_CSV).unwrap();
    std::fs::write(&other, "Z,t,phi,stress\n0,0,0.1,10\n1,0,0.2,20\n0,1,0.3,30\n1,1,0.45,40\n").unwrap();
    let opts = CompareOptions { columns: None, tol: Some(0.01), ..Default::default() };
    let result = compare_files(&reference, &other, &opts);
    let missing = compare_files(&dir.join("absent.csv"), &other, &opts);
    std::fs::remove_dir_all(&dir).unwrap();

    let result = result.unwrap();
    assert_eq!(result.reference, reference.display().to_string());
    let phi = only(&result, "phi");
    assert!((phi.max_abs - 0.05).abs() < 1e-15);
    assert_eq!((phi.at_t, phi.at_z), (1.0, Some(1.0)));
    assert!(!result.within(0.01));
    let report = format_report(&result);
    assert!(report.contains("FAIL"));

    let error = missing.unwrap_err();
    assert!(matches!(error, CompareError::Unreadable { .. }));
    assert!(error.to_string().contains("absent.csv"), "{error}");
    assert!(std::error::Error::source(&error).is_some());
}

#[test]
fn report_is_an_aligned_table() {
    let other = "t,Z,phi,stress\n0,0,0.1,10\n0,1,0.2,20.5\n1,0,0.3,30\n1,1,0.4003,40\n";
    let opts = CompareOptions { columns: None, tol: Some(1e-3), ..Default::default() };
    let result = compare_text(REFERENCE_CSV, other, &opts).unwrap();
    let report = format_report(&result);
    for word in ["column", "max abs", "max rel", "RMS", "at t", "at Z", "reference", "other", "phi", "stress"] {
        assert!(report.contains(word), "missing {word}:\n{report}");
    }
    let table: Vec<&str> = report.lines().skip_while(|l| !l.starts_with("column")).take(3).collect();
    assert_eq!(table.len(), 3, "{report}");
    assert!(table.iter().all(|l| l.len() == table[0].len()), "{report}");
    assert!(table[1].starts_with("phi ") && table[1].ends_with("ok"), "{report}");
    assert!(table[2].starts_with("stress ") && table[2].ends_with("FAIL"), "{report}");
    assert!(report.contains("5.000e-1"), "{report}");
    assert!(report.contains("FAIL: 1 of 2 columns"), "{report}");
    assert!(!report.contains("skipped"));

    let averages = "t,R_c\n0,1\n1,2\n";
    let result = compare_text(averages, averages, &CompareOptions::default()).unwrap();
    let report = format_report(&result);
    assert!(!report.contains("at Z") && !report.contains("verdict"), "{report}");
}

#[test]
fn error_missing_time_column_names_the_file() {
    let error = table_from_text("run.csv", "time,Z,phi\n0,0,1\n").unwrap_err();
    assert!(matches!(error, CompareError::MissingTimeColumn { .. }));
    let message = error.to_string();
    assert!(message.contains("run.csv") && message.contains("`t`"), "{message}");
    assert!(message.contains("time, Z, phi"), "{message}");
    let empty = table_from_text("empty.csv", "").unwrap_err();
    assert!(empty.to_string().contains("empty.csv"));
}

#[test]
fn error_requested_column_missing_names_column_and_file() {
    // Nothing requested is in the other file: nothing to compare.
    let opts = |c: &str| CompareOptions { columns: Some(vec![c.into()]), tol: None, ..Default::default() };
    let other = "t,Z,phi\n0,0,0.1\n";
    let error = compare_text(REFERENCE_CSV, other, &opts("stress")).unwrap_err();
    assert!(
        matches!(&error, CompareError::MissingColumn { column, file } if column == "stress" && file == "other.csv"),
        "{error}"
    );
    assert!(error.to_string().contains("`stress`") && error.to_string().contains("other.csv"));
    let error = compare_text(REFERENCE_CSV, other, &opts("sigma")).unwrap_err();
    assert!(matches!(&error, CompareError::MissingColumn { file, .. } if file == "ref.csv"));
}

#[test]
fn error_non_numeric_value_names_file_line_and_column() {
    let other = "t,Z,phi,stress\n0,0,0.1,10\n0,1,abc,20\n";
    let error = compare_text(REFERENCE_CSV, other, &CompareOptions::default()).unwrap_err();
    match &error {
        CompareError::NonNumeric { file, line, column, value } => {
            assert_eq!((file.as_str(), *line, column.as_str(), value.as_str()), ("other.csv", 3, "phi", "abc"))
        }
        other => panic!("unexpected {other}"),
    }
    let message = error.to_string();
    assert!(message.contains("other.csv, line 3, column `phi`"), "{message}");

    // Keys are checked when read, and must be finite.
    let error = table_from_text("k.csv", "t,phi\n0,1\n\nx,2\n").unwrap_err();
    assert!(error.to_string().contains("k.csv, line 4, column `t`"), "{error}");
    let error = table_from_text("k.csv", "t,Z,phi\n0,nan,1\n").unwrap_err();
    assert!(matches!(error, CompareError::NonNumeric { ref column, .. } if column == "Z"));
    // An empty cell is not a number either; lines count blank lines and CRLF.
    let other = "t,Z,phi\r\n\r\n0,0,1\r\n0,1,\r\n";
    let error = compare_text(REFERENCE_CSV, other, &CompareOptions::default()).unwrap_err();
    assert!(matches!(error, CompareError::NonNumeric { line: 4, .. }), "{error}");
}

#[test]
fn text_columns_are_left_out_unless_requested() {
    let reference = "t,phi,label\n0,1,start\n1,2,end\n";
    let other = "t,label,phi\n0,a,1\n1,b,2\n";
    let result = compare_text(reference, other, &CompareOptions::default()).unwrap();
    assert_eq!(result.columns.len(), 1);
    assert_eq!(result.columns[0].column, "phi");
    let opts = CompareOptions { columns: Some(vec!["label".into()]), tol: None, ..Default::default() };
    let error = compare_text(reference, other, &opts).unwrap_err();
    assert!(matches!(&error, CompareError::NonNumeric { file, line: 2, .. } if file == "ref.csv"), "{error}");
}

#[test]
fn non_finite_values_in_either_file_fail_with_their_location() {
    // NaN in both at the same point is no agreement: nothing was computed there.
    let reference = "t,R_c\n0,NaN\n1,2\n2,inf\n";
    let other = "t,R_c\n0,nan\n1,2\n2,3\n";
    let result = compare_text(reference, other, &CompareOptions::default()).unwrap();
    assert_eq!(result.max_abs(), f64::INFINITY);
    assert_eq!(result.non_finite.len(), 2);
    let first = &result.non_finite[0];
    assert_eq!((first.file.as_str(), first.line, first.t, first.count), ("ref.csv", 2, 0.0, 2));
    assert_eq!(
        result.failures()[0],
        "not finite: ref.csv, line 2, column `R_c`: NaN at t = 0 (2 values of the column are not finite)"
    );
    assert_eq!(result.failures()[1], "not finite: other.csv, line 2, column `R_c`: NaN at t = 0");
    // Allowing a partial comparison does not allow non-finite values.
    let opts = CompareOptions { allow_partial: true, ..Default::default() };
    assert!(!compare_text(reference, other, &opts).unwrap().passes());
    // Interpolating next to a NaN gives NaN, which fails against a number.
    let reference = "t,R_c\n0.5,1\n";
    let result = compare_text(reference, other, &CompareOptions::default()).unwrap();
    assert_eq!(result.max_abs(), f64::INFINITY);
    assert!(!result.passes());
}

#[test]
fn error_no_overlapping_points() {
    let other = "t,Z,phi\n5,0,1\n5,1,1\n6,0,1\n6,1,1\n";
    let error = compare_text(REFERENCE_CSV, other, &CompareOptions::default()).unwrap_err();
    assert!(matches!(error, CompareError::NoOverlap { skipped: 4, .. }), "{error}");
    assert!(error.to_string().contains("other.csv"));
    // A header-only file has no points either.
    let error = compare_text("t,phi\n", "t,phi\n0,1\n", &CompareOptions::default()).unwrap_err();
    assert!(matches!(error, CompareError::NoOverlap { skipped: 0, .. }), "{error}");
}

#[test]
fn error_no_common_columns_and_key_mismatch() {
    let error = compare_text("t,phi\n0,1\n", "t,stress\n0,1\n", &CompareOptions::default()).unwrap_err();
    assert!(matches!(error, CompareError::NoCommonColumns { .. }), "{error}");
    let error = compare_text(REFERENCE_CSV, "t,phi\n0,1\n", &CompareOptions::default()).unwrap_err();
    assert!(matches!(&error, CompareError::ZColumnMismatch { with_z, .. } if with_z == "ref.csv"), "{error}");
}

#[test]
fn error_malformed_rows_and_duplicate_columns() {
    let error = table_from_text("m.csv", "t,Z,phi\n0,0,1\n0,1\n").unwrap_err();
    assert!(matches!(error, CompareError::Malformed { line: Some(3), .. }), "{error}");
    assert!(error.to_string().starts_with("m.csv, line 3"), "{error}");
    let error = table_from_text("m.csv", "t,phi\n0,1,2\n").unwrap_err();
    assert!(matches!(error, CompareError::Malformed { line: Some(2), .. }));
    let error = compare_text(REFERENCE_CSV, "t,Z,phi,phi\n0,0,1,2\n", &CompareOptions::default()).unwrap_err();
    assert!(matches!(error, CompareError::DuplicateColumn { .. }), "{error}");
    let error = KeyedTable::from_columns("mem", vec![("t".into(), vec![0.0]), ("phi".into(), vec![])]).unwrap_err();
    assert!(error.to_string().contains("`phi`"), "{error}");
}

#[test]
fn error_invalid_options() {
    for opts in [
        CompareOptions { columns: None, tol: Some(-1.0), ..Default::default() },
        CompareOptions { columns: None, tol: Some(f64::NAN), ..Default::default() },
        CompareOptions { columns: Some(vec!["Z".into()]), tol: None, ..Default::default() },
        CompareOptions { columns: Some(vec![" ".into()]), tol: None, ..Default::default() },
    ] {
        let error = compare_text(REFERENCE_CSV, REFERENCE_CSV, &opts).unwrap_err();
        assert!(matches!(error, CompareError::InvalidOptions(_)), "{error}");
    }
}
