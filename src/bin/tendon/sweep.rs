//! `tendon sweep`.

use crate::args::{Keep, SweepAction, SweepArgs};
use crate::common::*;
use std::path::Path;

pub fn sweep(args: SweepArgs) -> Result<(), Failure> {
    use tendon::sweep::{self as sw, slurm};
    if let Some(SweepAction::Merge { dir }) = args.action {
        let (report, absent) = sw::merge(&dir).map_err(Failure::of)?;
        say!("merged {} of {} scenes into {}", report.rows.len(), report.scenes.len(), dir.join("sweep.csv").display());
        return sweep_outcome(&report, &absent);
    }
    if args.sbatch {
        if args.array_size == Some(0) {
            return Err(Failure::input("--array-size: 0 is not allowed: give at least 1 array task"));
        }
        if args.cpus_per_task == 0 {
            return Err(Failure::input("--cpus-per-task: 0 is not allowed: give at least 1 CPU per task"));
        }
        slurm::check_time(&args.time).map_err(Failure::input)?;
    }
    let file = args.sweep.expect("clap requires the sweep file");
    let read_started = std::time::Instant::now();
    let plan = sw::read(&file).map_err(Failure::of)?;
    let read_seconds = read_started.elapsed().as_secs_f64();
    let stem = file.file_stem().map(|s| s.to_string_lossy().into_owned()).unwrap_or_else(|| "sweep".into());
    let out = args.out.clone().unwrap_or_else(|| Path::new("out").join(&stem));
    if args.sbatch {
        let absolute = |p: &Path| std::path::absolute(p).map_err(|e| Failure::input(format!("{}: {e}", p.display())));
        let exe = std::env::current_exe().map_err(|e| Failure::input(format!("cannot find this executable: {e}")))?;
        let out = absolute(&out)?;
        // SLURM opens the tasks' log files before they start: their folder must exist.
        let logs = out.join("slurm");
        std::fs::create_dir_all(&logs)
            .map_err(|e| Failure::output(format!("cannot create {}: {e}", logs.display())))?;
        let array_size = args.array_size.unwrap_or(plan.scenes().len().min(100)).max(1);
        say!(
            "{}",
            slurm::sbatch_script(&slurm::ScriptOptions {
                executable: &exe,
                sweep: plan.file(),
                out: &out,
                array_size,
                time: &args.time,
                cpus_per_task: args.cpus_per_task,
                name: &stem,
            })
            .trim_end()
        );
        return Ok(());
    }
    let keep_all = matches!(args.keep, Keep::All);
    // The overlays of the sweep's [plot] need every scene's folder.
    let overlays = args.plot && plan.plot().is_some() && keep_all;
    if args.plot && plan.columns().len() != 1 && !overlays {
        return Err(Failure::input(format!(
            "--plot: draws a sweep over one key, or with --keep all the figures of its [plot]; {} varies {}{}",
            file.display(),
            plan.columns().join(", "),
            if plan.plot().is_some() { "" } else { " and has no [plot]" }
        )));
    }
    let shard = match args.shard {
        Some(s) => Some(s),
        None => sw::Shard::from_env(|k| std::env::var(k).ok()).map_err(Failure::input)?,
    };
    let cores = std::thread::available_parallelism().map_or(1, |n| n.get());
    let jobs = threads(args.jobs, std::env::var_os("SLURM_CPUS_PER_TASK"), cores).map_err(Failure::input)?;
    // Each scene was checked alone as it was read; `jobs` of them run at once (the first largest named).
    let memory = tendon::scene::memory::bytes_needed;
    if let Some(largest) = plan.scenes().iter().min_by_key(|p| std::cmp::Reverse(memory(p.scene(), p.scene().cells())))
    {
        let at_once = jobs.min(plan.scenes().len());
        tendon::scene::memory::check_sweep(largest.scene(), largest.index(), at_once, &file.display().to_string())
            .map_err(Failure::of)?;
    }
    // From here on SIGINT and SIGTERM stop the sweep: no scene starts, those running stop, and the
    // tables are written with the scenes done.
    let cancel = tendon::drive::Cancel::new();
    tendon::stop::install(&cancel).map_err(|e| Failure::output(format!("cannot handle signals: {e}")))?;
    use std::io::IsTerminal;
    let options = sw::Options {
        out: out.clone(),
        jobs,
        shard,
        keep_all,
        progress: std::io::stderr().is_terminal() && std::env::var_os("CI").is_none(),
        cancel: cancel.clone(),
    };
    let (report, summary) = sw::run(&plan, &options).map_err(Failure::of)?;
    let per_scene = |seconds: f64| 1e3 * seconds / summary.ran.max(1) as f64;
    say!(
        "{} scenes{}: {} run, {} reused, {} failed; {:.2} s on {jobs} threads",
        summary.rows,
        shard.map(|s| format!(" (shard {s})")).unwrap_or_default(),
        summary.ran,
        summary.reused,
        summary.failed,
        summary.wall_seconds
    );
    say!(
        "per scene run: read and validate {:.3} ms, set up and free {:.3} ms, solve {:.3} ms, metrics {:.3} ms, result file {:.3} ms",
        1e3 * read_seconds / plan.scenes().len().max(1) as f64,
        per_scene(summary.setup_seconds),
        per_scene(summary.solve_seconds),
        per_scene(summary.metrics_seconds),
        per_scene(summary.write_seconds)
    );
    let table = match shard {
        Some(s) => out.join("shards").join(format!("shard-{}-of-{}.csv", s.k, s.n)),
        None => out.join("sweep.csv"),
    };
    say!("wrote {}", table.display());
    if let Some(signal) = cancel.requested() {
        let (done, of) = (report.rows.len(), report.rows.len() + report.missing.len());
        let message = format!(
            "stopped by {}: {done} of {of} scenes{} are done, their rows in {} ({} failed); the other {} are listed as missing; \
             run the same command again to run them (the scenes done are reused from {})",
            tendon::drive::signal_name(signal),
            shard.map(|s| format!(" of shard {s}")).unwrap_or_default(),
            table.display(),
            report.failures.len(),
            report.missing.len(),
            out.join("results").display()
        );
        return Err(Failure { code: tendon::stop::exit_status(signal), message });
    }
    if args.plot && plan.columns().len() == 1 {
        let svg = out.join("figures").join("sweep.svg");
        sw::figure::draw(&report, &format!("{stem}: metrics against {}", plan.columns().join(", ")), &svg)
            .map_err(Failure::output)?;
        say!("drew {}", svg.display());
    }
    if args.plot && plan.plot().is_some() && !keep_all {
        say!("the [plot] figures overlay the scenes' own results: add --keep all to draw them");
    }
    if overlays && shard.is_none() {
        let figures = out.join("figures");
        let written = tendon::plot::plot_runs(std::slice::from_ref(&out), &figures, args.format, None, None, false)
            .map_err(Failure::of)?;
        say!("drew {} figures in {}", written.len(), figures.display());
    }
    sweep_outcome(&report, &[])
}

/// Exit status 1 when a scene failed or is missing; each named on standard error.
fn sweep_outcome(report: &tendon::sweep::Report, absent_shards: &[usize]) -> Result<(), Failure> {
    for f in &report.failures {
        eprintln!("scene {}: {}", f["index"], f["message"].as_str().unwrap_or("failed"));
    }
    if !absent_shards.is_empty() {
        let list: Vec<String> = absent_shards.iter().map(|k| k.to_string()).collect();
        eprintln!("shards that wrote nothing: {}", list.join(", "));
    }
    if !report.missing.is_empty() {
        let list: Vec<String> = report.missing.iter().map(|k| k.to_string()).collect();
        eprintln!("missing scenes: {}", list.join(", "));
    }
    if report.failures.is_empty() && report.missing.is_empty() {
        Ok(())
    } else {
        Err(Failure {
            code: EXIT_SOLVER,
            message: format!("{} scenes failed, {} missing", report.failures.len(), report.missing.len()),
        })
    }
}
