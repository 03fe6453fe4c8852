//! The run report: what `tendon run` prints of each model's run (its counters and time, and each
//! phase's when there are several), and which phases run.json lists.

use crate::drive::{ModelRun, PhaseReport};
use crate::scene::number;

/// Phases listed at each end of a run with more than [`PHASES_IN_FULL`]; those between are summed
/// into one record, so that a load of many points (each a phase) keeps the report and run.json short.
pub const PHASES_AT_EACH_END: usize = 10;

/// The most phases listed one by one.
pub const PHASES_IN_FULL: usize = 30;

/// The phases listed one by one, and the sum of those between them when there are too many to list:
/// (the first ones, the sum, the last ones). The sum runs from the first omitted phase's start to
/// the last one's end, its counters and wall time added up (order and step the last one's).
pub fn phases_listed(phases: &[PhaseReport]) -> (&[PhaseReport], Option<(usize, PhaseReport)>, &[PhaseReport]) {
    if phases.len() <= PHASES_IN_FULL {
        return (phases, None, &[]);
    }
    let (first, rest) = phases.split_at(PHASES_AT_EACH_END);
    let (between, last) = rest.split_at(rest.len() - PHASES_AT_EACH_END);
    let mut sum = PhaseReport { t_end: between[between.len() - 1].t_end, wall_seconds: 0.0, ..between[0].clone() };
    sum.statistics = Default::default();
    sum.switches = between.iter().map(|p| p.switches).sum();
    for p in between {
        sum.statistics.accumulate(&p.statistics);
        sum.wall_seconds += p.wall_seconds;
    }
    (first, Some((between.len(), sum)), last)
}

/// The lines reporting `run` on `cells` cells, without a final newline: the model's totals, then
/// one line per phase if the run had more than one. A failure is reported apart, on stderr, by
/// [`crate::drive::Stop::report`].
pub fn model_report(run: &ModelRun, cells: usize) -> String {
    let s = &run.total;
    let mut lines = vec![format!(
        "{:<6} {cells} cells: {} steps, {} residual evals, {} Jacobian evals, {} linear setups, {:.3} s",
        run.model.name(),
        s.steps,
        s.rhs_evals,
        s.jac_evals,
        s.lin_setups,
        run.wall_seconds
    )];
    if run.phases.len() > 1 {
        let line = |what: String, p: &PhaseReport| {
            let s = &p.statistics;
            format!(
                "         {what} t = {}..{}: {} steps, {} residual evals, {} Jacobian evals, {} setups, {} Newton iterations ({} failed), {} error-test failures, last order {} step {:.2e}, {:.3} s",
                number(p.t_start), number(p.t_end), s.steps, s.rhs_evals, s.jac_evals, s.lin_setups, s.nonlin_iters, s.nonlin_conv_fails, s.err_test_fails, s.last_order, s.last_step, p.wall_seconds
            )
        };
        let (first, between, last) = phases_listed(&run.phases);
        lines.extend(first.iter().map(|p| line("phase".into(), p)));
        lines.extend(between.iter().map(|(count, sum)| line(format!("{count} phases"), sum)));
        lines.extend(last.iter().map(|p| line("phase".into(), p)));
    }
    lines.join("\n")
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::drive::{PhaseReport, Status, VolumeBalance};
    use crate::scene::Model;
    use crate::sundials::Statistics;

    fn counters(steps: u64, last_order: u32, last_step: f64) -> Statistics {
        Statistics {
            steps,
            rhs_evals: steps + 7,
            jac_evals: 3,
            lin_setups: 4,
            nonlin_iters: steps + 5,
            nonlin_conv_fails: 1,
            err_test_fails: 2,
            last_order,
            last_step,
        }
    }

    fn phase(t_start: f64, t_end: f64, statistics: Statistics, wall_seconds: f64) -> PhaseReport {
        PhaseReport { t_start, t_end, statistics, wall_seconds, switches: None, sensitivity: None }
    }

    fn run(phases: Vec<PhaseReport>, total: Statistics) -> ModelRun {
        ModelRun {
            model: Model::parse("FIB").unwrap(),
            status: Status::Completed,
            phases,
            total,
            wall_seconds: 1.23456,
            fields: None,
            probes: None,
            averages: None,
            steps: None,
            boundary: None,
            sensitivities: None,
            boundary_sensitivities: None,
            sensitivity_total: None,
            step_extremes: None,
            dense: Vec::new(),
            volume_balance: VolumeBalance::default(),
            phi_ss: None,
            s_star_max: 0.0,
        }
    }

    /// One phase: the totals' line alone, the name padded to six columns, the time to milliseconds.
    #[test]
    fn one_phase_is_one_line_of_totals() {
        let report = model_report(&run(vec![phase(0.0, 3.0, counters(40, 5, 0.5), 1.0)], counters(40, 5, 0.5)), 100);
        assert_eq!(report, "FIB    100 cells: 40 steps, 47 residual evals, 3 Jacobian evals, 4 linear setups, 1.235 s");
    }

    /// Several phases: the totals, then each phase with its interval, all its counters, the last
    /// order and step (three significant digits) and its time, in order.
    #[test]
    fn several_phases_each_get_their_line() {
        let phases =
            vec![phase(0.0, 3.0, counters(10, 2, 0.03456), 0.25), phase(3.0, 21.0, counters(20, 5, 3.84), 0.5)];
        let report = model_report(&run(phases, counters(30, 5, 3.84)), 400);
        let lines: Vec<&str> = report.lines().collect();
        assert_eq!(
            lines,
            [
                "FIB    400 cells: 30 steps, 37 residual evals, 3 Jacobian evals, 4 linear setups, 1.235 s",
                "         phase t = 0..3: 10 steps, 17 residual evals, 3 Jacobian evals, 4 setups, 15 Newton iterations (1 failed), 2 error-test failures, last order 2 step 3.46e-2, 0.250 s",
                "         phase t = 3..21: 20 steps, 27 residual evals, 3 Jacobian evals, 4 setups, 25 Newton iterations (1 failed), 2 error-test failures, last order 5 step 3.84e0, 0.500 s",
            ]
        );
        assert!(!report.ends_with('\n'));
    }
}
