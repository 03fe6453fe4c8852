//! The benchmark's tables: printed, written as CSV, and the ratios at a target error.

use super::*;

/// Rows as an aligned table.
pub fn format_rows(rows: &[BenchRow]) -> String {
    let mut out = format!(
        "{:<36} {:<5} {:>6} {:>7} {:>9} {:>7} {:>7} {:>5} {:>6} {:>10} {:>10} {:>10} {:>10} {:>7}\n",
        "solver",
        "model",
        "cells",
        "rtol",
        "wall s",
        "steps",
        "rhs",
        "jac",
        "setups",
        "err phi",
        "err R_c(1)",
        "t.err phi",
        "t.err R_c",
        "x floor"
    );
    for r in rows {
        out.push_str(&format!(
            "{:<36} {:<5} {:>6} {:>7.0e} {:>9.4} {:>7} {:>7} {:>5} {:>6} {:>10.2e} {:>10} {:>10.2e} {:>10} {:>7}\n",
            r.solver,
            r.model,
            r.cells,
            r.rtol,
            r.wall_seconds,
            r.steps,
            r.rhs_evals,
            r.jac_evals,
            r.lin_setups,
            r.error_phi,
            r.error_r_c.map_or("-".into(), |e| format!("{e:.2e}")),
            r.time_error_phi,
            r.time_error_r_c.map_or("-".into(), |e| format!("{e:.2e}")),
            r.floor_per_step.map_or("-".into(), |f| format!("{:.2}", r.wall_seconds / r.steps.max(1) as f64 / f))
        ));
    }
    out
}

/// Write the rows as `bench.csv`.
pub fn write_rows(rows: &[BenchRow], path: &Path) -> std::io::Result<()> {
    crate::table::write_atomic(path, |w| {
        let mut csv = csv::Writer::from_writer(w);
        for r in rows {
            csv.serialize(r).map_err(std::io::Error::other)?;
        }
        csv.flush()
    })
}

/// One line per load phase of every row: solver, model, cells, rtol, then the phase's counters.
pub fn write_phases(rows: &[BenchRow], path: &Path) -> std::io::Result<()> {
    crate::table::write_atomic(path, |w| {
        let mut csv = csv::Writer::from_writer(w);
        let header =
            ["solver", "model", "cells", "rtol", "t_start", "t_end", "steps", "rhs_evals", "jac_evals", "lin_setups"];
        csv.write_record(header)?;
        for r in rows {
            for p in &r.phases {
                let counts = [p.steps, p.rhs_evals, p.jac_evals, p.lin_setups].map(|c| c.to_string());
                let (cells, rtol, t0, t1) =
                    (r.cells.to_string(), r.rtol.to_string(), p.t_start.to_string(), p.t_end.to_string());
                csv.write_record(
                    [r.solver.as_str(), r.model, &cells, &rtol, &t0, &t1]
                        .into_iter()
                        .chain(counts.iter().map(String::as_str)),
                )?;
            }
        }
        csv.flush()
    })
}

/// The time each solver needs for `target` error in R_c(1, t_end), per mesh (along each curve, and
/// the cheapest run that meets it, with its counters per load phase): tendon's fastest path against
/// each peer, as `tendon bench` prints it.
pub fn target_report(rows: &[BenchRow], cells: &[usize], target: f64, measure: Measure) -> String {
    use std::fmt::Write;
    let mut out = String::new();
    for &n in cells {
        let curve = |solver: &str| -> Vec<&BenchRow> {
            rows.iter().filter(|r| r.solver == solver && r.cells == n && r.model == "FIB").collect()
        };
        let mut solvers: Vec<&str> = rows.iter().filter(|r| r.model == "FIB").map(|r| r.solver.as_str()).collect();
        solvers.dedup();
        let timed: Vec<(&str, Option<f64>)> =
            solvers.iter().map(|&s| (s, time_at_error(&curve(s), target, measure))).collect();
        let ours = timed
            .iter()
            .filter(|(s, _)| s.starts_with("tendon"))
            .filter_map(|(s, t)| t.map(|t| (*s, t)))
            .min_by(|a, b| a.1.total_cmp(&b.1));
        let Some((best, t_best)) = ours else { continue };
        let what = if measure == Measure::Total { "error" } else { "time error" };
        _ = writeln!(out, "\nFIB, {n} cells, {what} {:.0e} in R_c(1, t_end), time interpolated along each curve: fastest {best} {t_best:.4} s", target);
        for (s, t) in &timed {
            if !s.starts_with("tendon") {
                match t {
                    Some(t) => _ = writeln!(out, "  {s}: {t:.4} s, {:.1}x the time of {best}", t / t_best),
                    None => _ = writeln!(out, "  {s}: does not reach the error on this grid of tolerances"),
                }
            }
        }
        // The same question without interpolation: the cheapest run that meets the target, and what
        // each of those runs cost per load phase.
        let cheapest: Vec<(&str, Option<&BenchRow>)> =
            solvers.iter().map(|&s| (s, cheapest_within(&curve(s), target, measure))).collect();
        if let Some((ours, mine)) = cheapest
            .iter()
            .filter(|(s, _)| s.starts_with("tendon"))
            .filter_map(|(s, c)| c.map(|c| (*s, c)))
            .min_by(|a, b| a.1.wall_seconds.total_cmp(&b.1.wall_seconds))
        {
            _ = writeln!(
                out,
                "  cheapest run within {:.0e}: {ours} {:.4} s (rtol {:.0e})",
                target, mine.wall_seconds, mine.rtol
            );
            per_phase(&mut out, mine);
            for (s, c) in cheapest.iter().filter(|(s, _)| !s.starts_with("tendon")) {
                match c {
                    Some(r) => {
                        _ = writeln!(
                            out,
                            "    {s}: {:.4} s (rtol {:.0e}), {:.1}x",
                            r.wall_seconds,
                            r.rtol,
                            r.wall_seconds / mine.wall_seconds
                        );
                        per_phase(&mut out, r);
                    }
                    None => _ = writeln!(out, "    {s}: no run within the target"),
                }
            }
        }
    }
    out
}

/// A run's counters per load phase, one line each.
fn per_phase(out: &mut String, row: &BenchRow) {
    use std::fmt::Write;
    for phase in &row.phases {
        _ = writeln!(out, "        {phase}");
    }
}
