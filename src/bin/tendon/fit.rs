//! `tendon fit`.

use crate::args::FitArgs;
use crate::common::*;
use std::path::Path;
use std::time::Instant;
use tendon::output;

pub fn fit(args: FitArgs) -> Result<(), Failure> {
    let file = tendon::fit::read(&args.file).map_err(Failure::of)?;
    let profile = match &args.profile {
        None => None,
        Some(path) => match file.parameters.iter().position(|p| &p.path == path) {
            Some(k) => Some(k),
            None => {
                let paths: Vec<&str> = file.parameters.iter().map(|p| p.path.as_str()).collect();
                return Err(Failure::input(format!(
                    "--profile: {path:?} is not allowed: must be a parameter of {} ({})",
                    args.file.display(),
                    paths.join(", ")
                )));
            }
        },
    };
    let cores = std::thread::available_parallelism().map_or(1, |n| n.get());
    let jobs = threads(args.jobs, std::env::var_os("SLURM_CPUS_PER_TASK"), cores).map_err(Failure::input)?;
    let stem = args.file.file_stem().map(|s| s.to_string_lossy().into_owned()).unwrap_or_else(|| "fit".into());
    let dir = args.out.clone().unwrap_or_else(|| Path::new("out").join(&stem));
    let content = tendon::fit::write::content(&file, args.profile.as_deref());
    let hash = output::content_hash(&content);
    let writes = tendon::fit::write::planned_files(profile.is_some());
    let mut set = output::ResultSet::claim(&dir, &content, &hash, &writes, args.force).map_err(Failure::of)?;
    let pool = rayon::ThreadPoolBuilder::new()
        .num_threads(jobs)
        .build()
        .map_err(|e| Failure::output(format!("cannot start {jobs} threads: {e}")))?;
    let started = Instant::now();
    let fit = pool.install(|| tendon::fit::fit(&file));
    let fit_seconds = started.elapsed().as_secs_f64();
    let s = &fit.statistics;
    for (k, p) in file.parameters.iter().enumerate() {
        say!(
            "{:<28} {:>12.6e} +- {:.2e}  (95%: {:.6e} .. {:.6e})",
            p.path,
            fit.estimate[k],
            s.std_error[k],
            s.ci95[k].0,
            s.ci95[k].1
        );
    }
    say!(
        "{}: chi2 {:.4} on {} degrees of freedom, {} iterations, {} runs, {:.2} s on {jobs} threads",
        fit.outcome.stop.describe(),
        s.chi2,
        s.dof,
        fit.outcome.iterations,
        fit.runs,
        fit_seconds
    );
    if !s.unidentifiable.is_empty() {
        eprintln!("warning: the data cannot determine {}", s.unidentifiable.join("; "));
    }
    let profile_rows = profile.filter(|_| fit.outcome.jacobian.rows > 0).map(|k| {
        let started = Instant::now();
        let (rows, runs) = pool.install(|| tendon::fit::profile(&file, &fit, k));
        say!(
            "profile of {}: {} points, {runs} runs, {:.2} s",
            file.parameters[k].path,
            rows.len(),
            started.elapsed().as_secs_f64()
        );
        rows
    });
    let profile_arg = profile.zip(profile_rows.as_deref()).map(|(k, rows)| (file.parameters[k].path.as_str(), rows));
    let extra = serde_json::json!({"wall_seconds": fit_seconds, "threads": jobs});
    let (written, place) = tendon::fit::write::write(set.staging(), &file, &fit, profile_arg, &hash, extra)
        .and_then(|written| set.commit(fit.converged()).map(|place| (written, place)))
        .map_err(|e| Failure::output(format!("{}; {} keeps what it held before", set.in_target(e), dir.display())))?;
    say!("wrote {} files to {}", written.len(), place.display());
    if args.plot {
        let drawn = pool.install(|| tendon::fit::write::draw(&place, &file, &fit, args.format)).map_err(Failure::of)?;
        say!("drew {} figures in {}", drawn.len(), place.join("figures").display());
    }
    drop(set);
    if !fit.converged() {
        return Err(Failure {
            code: EXIT_SOLVER,
            message: format!(
                "the fit did not converge ({}); what it found is in {}",
                fit.outcome.stop.describe(),
                place.display()
            ),
        });
    }
    Ok(())
}
