//! What the commands share: failures with their exit status, checks of flag values, the output
//! folder, progress on a terminal, drawing a folder's figures.

use std::path::{Path, PathBuf};
use tendon::exit::{Classified, ErrorClass};
use tendon::scene::Scene;

/// Exit statuses, documented in the README: the library's classes of errors.
pub const EXIT_SOLVER: u8 = ErrorClass::Solver.exit_status();

pub const EXIT_INPUT: u8 = ErrorClass::Input.exit_status();

pub const EXIT_OUTPUT: u8 = ErrorClass::Output.exit_status();

/// A failure of the command, with its exit status.
pub struct Failure {
    pub code: u8,
    pub message: String,
}

impl Failure {
    /// A library error, with the status of its class.
    pub fn of(e: impl Classified) -> Self {
        Self { code: e.class().exit_status(), message: e.to_string() }
    }
    /// The command line's own refusal of a flag or argument.
    pub fn input(e: impl std::fmt::Display) -> Self {
        Self { code: EXIT_INPUT, message: e.to_string() }
    }
    pub fn output(e: impl std::fmt::Display) -> Self {
        Self { code: EXIT_OUTPUT, message: e.to_string() }
    }
}

/// The meshes of `--cells`: each at least 2 cells, and at least `distinct` different ones.
pub fn meshes(cells: &[i64], distinct: usize, why: &str) -> Result<Vec<usize>, Failure> {
    if let Some(n) = cells.iter().find(|&&n| n < 2) {
        return Err(Failure::input(format!("--cells: {n} is not allowed: every mesh needs at least 2 cells")));
    }
    let meshes: Vec<usize> = cells.iter().map(|&n| n as usize).collect();
    let mut different = meshes.clone();
    different.sort_unstable();
    different.dedup();
    if different.len() < distinct {
        return Err(Failure::input(format!(
            "--cells: {} is not allowed: give at least {distinct} different meshes ({why})",
            cells.iter().map(|n| n.to_string()).collect::<Vec<_>>().join(",")
        )));
    }
    Ok(meshes)
}

/// Relative tolerances of `--rtol`: each in (0, 1), at least one.
pub fn rtols(values: &[f64]) -> Result<(), Failure> {
    match values.iter().find(|r| !(**r > 0.0 && **r < 1.0)) {
        Some(r) => Err(Failure::input(format!("--rtol: {r} is not allowed: a relative tolerance must be in (0, 1)"))),
        None if values.is_empty() => Err(Failure::input("--rtol: empty: give at least one relative tolerance")),
        None => Ok(()),
    }
}

/// A command-line number that must be positive and finite.
pub fn positive(flag: &str, value: f64, what: &str) -> Result<f64, Failure> {
    if value.is_finite() && value > 0.0 {
        Ok(value)
    } else {
        Err(Failure::input(format!("{flag}: {value} is not allowed: must be a positive, finite {what}")))
    }
}

pub fn out_dir(out: &Option<PathBuf>, scene: &Scene) -> PathBuf {
    out.clone().unwrap_or_else(|| Path::new("out").join(scene.name()))
}

/// Progress for long commands: on a terminal only, so pipes and CI stay quiet.
pub fn progress(message: &str) {
    use std::io::IsTerminal;
    if std::io::stderr().is_terminal() {
        eprintln!("  done: {message}");
    }
}

/// Refuse meshes of a study that would not fit in memory (before anything is allocated).
pub fn fits_in_memory(scene: &Scene, file: &Path, cells: &[usize]) -> Result<(), Failure> {
    let largest = cells.iter().copied().max().unwrap_or(scene.cells());
    tendon::scene::memory::check(scene, largest, &file.display().to_string(), true).map_err(Failure::of)
}

/// Draw the scene's `[plot] figures` (or, when it names none, every figure the folder allows).
pub fn draw(dir: &Path, format: tendon::plot::Format, options: &tendon::plot::PlotOptions) -> Result<(), Failure> {
    let only = (!options.figures().is_empty()).then_some(options.figures());
    let written = tendon::plot::plot_dir(dir, format, only, Some(options)).map_err(Failure::of)?;
    say!("drew {} figures in {}", written.len(), dir.join("figures").display());
    Ok(())
}

/// A command's threads (a sweep's, a fit's): `--jobs`, else SLURM's CPUs for the task, else the cores; at least one, and
/// at most 4 per core (more only share the cores, each with its own stack and solver memory).
pub fn threads(jobs: Option<usize>, slurm: Option<std::ffi::OsString>, cores: usize) -> Result<usize, String> {
    let most = 4 * cores;
    let (jobs, source) = match (jobs, slurm) {
        (Some(jobs), _) => (jobs, "--jobs".to_string()),
        (None, Some(value)) => match value.to_str().and_then(|v| v.trim().parse::<usize>().ok()) {
            Some(n) => (n, "the environment variable SLURM_CPUS_PER_TASK".to_string()),
            None => {
                return Err(format!(
                    "the environment variable SLURM_CPUS_PER_TASK: {:?} is not allowed: must be a positive \
                     integer (the CPUs of the SLURM task), or unset it",
                    value.to_string_lossy()
                ))
            }
        },
        (None, None) => return Ok(cores),
    };
    if jobs == 0 {
        return Err(format!("{source}: 0 is not allowed: give at least one thread"));
    }
    if jobs > most {
        return Err(format!("{source}: {jobs} is not allowed: at most {most} threads (4 per core, {cores} cores)"));
    }
    Ok(jobs)
}
