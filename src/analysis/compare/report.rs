//! The comparison as an aligned text table.

use super::Comparison;

/// A readable, aligned table of the comparison, one line per quantity.
pub fn format_report(comparison: &Comparison) -> String {
    let mut out = String::new();
    out.push_str(&format!(
        "reference: {}\nother:     {}\ncompared at {} reference points",
        comparison.reference, comparison.other, comparison.points
    ));
    if comparison.skipped > 0 {
        let in_gaps: usize = comparison.in_gaps.iter().map(|g| g.points).sum();
        let outside = comparison.skipped - in_gaps;
        let why = match (outside, in_gaps) {
            (_, 0) => "outside the other file's t or Z range".to_string(),
            (0, _) => "in gaps of the other file".to_string(),
            (outside, in_gaps) => format!("{outside} outside the other file's t or Z range, {in_gaps} in its gaps"),
        };
        out.push_str(&format!("; {} skipped ({why})", comparison.skipped));
    }
    out.push('\n');
    out.push_str("error = other - reference; max rel = max abs / max |reference|; RMS over the points\n\n");

    let has_z = comparison.columns.iter().any(|c| c.at_z.is_some());
    let mut header = vec!["column", "max abs", "max rel", "RMS", "at t"];
    if has_z {
        header.push("at Z");
    }
    header.extend(["reference", "other"]);
    if comparison.tol.is_some() {
        header.push("verdict");
    }
    let mut rows: Vec<Vec<String>> = vec![header.iter().map(|h| h.to_string()).collect()];
    for c in &comparison.columns {
        let mut row = vec![
            c.column.clone(),
            scientific(c.max_abs, 3),
            scientific(c.max_rel, 3),
            scientific(c.l2, 3),
            general(c.at_t),
        ];
        if has_z {
            row.push(c.at_z.map_or_else(|| "-".to_string(), general));
        }
        row.push(scientific(c.reference_value, 6));
        row.push(scientific(c.other_value, 6));
        if let Some(tol) = comparison.tol {
            row.push(if c.max_abs <= tol { "ok" } else { "FAIL" }.to_string());
        }
        rows.push(row);
    }
    let widths: Vec<usize> =
        (0..rows[0].len()).map(|i| rows.iter().map(|r| r[i].chars().count()).max().unwrap_or(0)).collect();
    for row in &rows {
        let cells: Vec<String> = row
            .iter()
            .zip(&widths)
            .enumerate()
            .map(|(i, (cell, &width))| if i == 0 { format!("{cell:<width$}") } else { format!("{cell:>width$}") })
            .collect();
        out.push_str(&cells.join("  "));
        out.push('\n');
    }
    out.push('\n');
    let failures = comparison.failures();
    for failure in &failures {
        out.push_str(&format!("FAIL: {failure}\n"));
    }
    if comparison.allow_partial {
        for gap in comparison.gaps() {
            out.push_str(&format!("partial (allowed): {gap}\n"));
        }
    }
    match comparison.tol {
        _ if !failures.is_empty() => {}
        Some(tol) => out.push_str(&format!("PASS: every max abs <= tol {}\n", scientific(tol, 3))),
        None => out.push_str("no tolerance given: the errors are reported, not judged\n"),
    }
    out
}

pub(super) fn scientific(value: f64, digits: usize) -> String {
    format!("{value:.digits$e}")
}

/// Six significant digits, without an exponent for ordinary magnitudes.
pub(super) fn general(value: f64) -> String {
    let rounded: f64 = format!("{value:.5e}").parse().unwrap_or(value);
    if rounded == 0.0 || (1e-4..1e6).contains(&rounded.abs()) {
        rounded.to_string()
    } else {
        format!("{rounded:e}")
    }
}
