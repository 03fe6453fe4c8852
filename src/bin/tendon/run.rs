//! `tendon run`.

use crate::args::RunArgs;
use crate::common::*;
use tendon::analysis::{convergence, target};
use tendon::drive::{self, Cancel, FailureKind, Status};
use tendon::output;
use tendon::scenario::Scenario;
use tendon::scene::{number, Overrides};

pub fn run(args: RunArgs) -> Result<(), Failure> {
    let overrides = Overrides { target: args.target, ..args.solver.overrides() };
    let scenario = Scenario::from_file(&args.scenario, &overrides).map_err(Failure::of)?;
    let scene = scenario.scene();
    if scene.models().is_empty() {
        return Err(Failure::input(format!(
            "{}: models: this scenario has no models to run (it tabulates laws: use `tendon laws`)",
            args.scenario.display()
        )));
    }
    if args.reference && scene.solver().target().is_some() {
        return Err(Failure::input(format!(
            "{}: [solver] target: --reference runs at a mesh you give: add --cells N (which sets the target aside)",
            args.scenario.display()
        )));
    }
    if args.reference && scene.output().times().is_none() {
        return Err(Failure::input(format!(
            "{}: [output] times: --reference compares runs at the same output times: list them",
            args.scenario.display()
        )));
    }
    if let Some(why) = args.reference.then(|| convergence::reference_cells_invalid(scene.cells())).flatten() {
        return Err(Failure::input(format!("{}: --cells / [mesh] cells: {why}", args.scenario.display())));
    }
    if args.reference {
        let meshes = convergence::reference_meshes(scene.cells());
        tendon::scene::memory::check_reference(scene, &meshes, &args.scenario.display().to_string())
            .map_err(Failure::of)?;
    }
    // From here on SIGINT and SIGTERM stop the solve and write what it computed.
    let cancel = Cancel::new();
    tendon::stop::install(&cancel).map_err(|e| Failure::output(format!("cannot handle signals: {e}")))?;
    let options = scenario.run_options(cancel.clone());
    let choice = match scene.solver().target() {
        Some(_) => Some(target::choose(scene, &options, &progress).map_err(|e| match cancel.requested() {
            Some(signal) => Failure {
                code: tendon::stop::exit_status(signal),
                message: format!(
                    "stopped by {} during the target's pilot; nothing was written",
                    drive::signal_name(signal)
                ),
            },
            None => Failure::of(e),
        })?),
        None => None,
    };
    if let Some(c) = &choice {
        let t = c.scene.solver().tolerances();
        let worst = c.largest().map_or(String::new(), |e| {
            format!(
                "; largest estimate {:.2} of the target ({} {} {})",
                e.fraction / c.target,
                e.model,
                e.file,
                e.column
            )
        });
        say!(
            "target {}: {} cells, rtol {:e}, atol {:e}, from {} pilot runs{worst}",
            number(c.target),
            c.scene.cells(),
            t.rtol,
            t.atol,
            c.pilot.len()
        );
    }
    let scene = choice.as_ref().map_or(scene, |c| &c.scene);
    let dir = out_dir(&args.out, scene);
    let content = output::scene_content(scene, &options, args.reference);
    let writes = output::planned_files(scene, &options);
    if args.plot {
        tendon::plot::check_not_drawn(&dir, args.format, scenario.plot().figures()).map_err(Failure::of)?;
    }
    let mut set = output::ResultSet::claim(&dir, &content, &output::content_hash(&content), &writes, args.force)
        .map_err(Failure::of)?
        .with_durability(args.durability);
    let mut reference_failed = false;
    let (results, extra) = if args.reference {
        let (results, estimates, failed) = convergence::reference(scene, &options, progress);
        for run in &failed {
            eprintln!("reference: the run of {run} failed: that model has no error estimate");
        }
        reference_failed = !failed.is_empty();
        for e in &estimates {
            say!(
                "{:<6} {:<9} {:<8} estimated max error {:.2e} (space {:.2e}, time {:.2e}; {} of {} points extrapolated)",
                e.model,
                e.file,
                e.column,
                e.max_estimate,
                e.max_space,
                e.max_time,
                e.extrapolated,
                e.points
            );
        }
        let meshes = convergence::reference_meshes(scene.cells());
        (
            results,
            serde_json::json!({"reference": {"note": convergence::REFERENCE_NOTE, "meshes": meshes, "cells_written": scene.cells(), "error_estimates": estimates}}),
        )
    } else {
        // The models are independent: on two threads (the same results, in the scene's order).
        use rayon::prelude::*;
        let models = match choice.as_ref().and_then(|c| c.run.clone()) {
            Some(pilot) => pilot,
            None => scene.models().par_iter().map(|&m| drive::run_model(scene, m, &options)).collect(),
        };
        let extra = choice.as_ref().map_or(serde_json::Value::Null, |c| serde_json::json!({"target": c.record()}));
        (drive::Results { models }, extra)
    };
    for m in &results.models {
        say!("{}", output::model_report(m, scene.cells()));
        if let Status::Failed { t_reached, error } = &m.status {
            eprintln!("{}", error.report(m.model.name(), *t_reached))
        }
    }
    let (written, place) = output::write_results_with(set.staging(), scene, &options, &results, extra)
        .and_then(|written| set.commit(results.completed()).map(|place| (written, place)))
        .map_err(|e| Failure::output(format!("{}; {} keeps what it held before", set.in_target(e), dir.display())))?;
    say!("wrote {} files to {}", written.len(), place.display());
    // An incomplete rerun of a complete set went beside it: say so, and where.
    let beside = (place != dir).then(|| format!(" ({} keeps its complete set of this scene)", dir.display()));
    let beside = beside.unwrap_or_default();
    let dir = place;
    if args.plot {
        draw(&dir, args.format, scenario.plot())?;
    }
    drop(set);
    if let Some(signal) = cancel.requested() {
        let name = drive::signal_name(signal);
        let stopped = results.models.iter().find_map(|m| match &m.status {
            Status::Failed { t_reached, error } if error.kind() == FailureKind::Interrupted => {
                Some(format!("{} at t = {}", m.model.name(), number(*t_reached)))
            }
            _ => None,
        });
        let message = match stopped {
            Some(at) => format!("stopped by {name} ({at}); what was computed is in {}{beside}", dir.display()),
            None => format!("{name} arrived after the solve; the results in {} are complete", dir.display()),
        };
        return Err(Failure { code: tendon::stop::exit_status(signal), message });
    }
    if !results.completed() {
        Err(Failure {
            code: EXIT_SOLVER,
            message: format!("the run did not complete; what was computed is in {}{beside}", dir.display()),
        })
    } else if reference_failed {
        Err(Failure {
            code: EXIT_SOLVER,
            message: format!(
                "the reference is incomplete (a run failed, above); what was computed is in {}",
                dir.display()
            ),
        })
    } else {
        Ok(())
    }
}
