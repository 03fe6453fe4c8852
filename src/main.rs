//! The `tendon` command line: a thin layer over the library.

use clap::{Args, Parser, Subcommand};
use std::path::{Path, PathBuf};
use std::process::ExitCode;
use tendon::analysis::convergence;
use tendon::drive::{self, Cancel, FailureKind, Status};
use tendon::output;
use tendon::scenario::Scenario;
use tendon::scene::{Overrides, Scene};

/// Exit statuses, documented in the README.
const EXIT_SOLVER: u8 = 1;
const EXIT_INPUT: u8 = 2;
const EXIT_OUTPUT: u8 = 3;

#[derive(Parser)]
#[command(name = "tendon", version, about = "Non-linear poroelastic tendon model (FIB and NH) on SUNDIALS IDA/CVODE")]
struct Cli {
    #[command(subcommand)]
    command: Command,
}

#[derive(Subcommand)]
enum Command {
    /// Run a scenario and write its CSVs and run.json.
    #[command(after_help = "Example:\n  tendon run scenarios/fig6b_load_unload_long.toml --cells 800 --rtol 1e-8")]
    Run(RunArgs),
    /// Compare a result CSV against a reference CSV (matching rows by t and Z, interpolating where
    /// the grids differ): per-column max abs / max rel / RMS errors and where the largest sits.
    #[command(
        after_help = "Example:\n  tendon compare out/ref/fib_probes.csv my_solver_probes.csv --columns phi,R_c --tol 1e-6\n\n\
Fails (exit 1) when a column's max abs error exceeds --tol, when a compared value is NaN or inf in\n\
either file, or when OTHER lacks reference points (times, Z outside its range) or columns of the\n\
reference (unless --allow-partial: then they are listed only). Exit 2 when a file cannot be read."
    )]
    Compare(CompareArgs),
    /// Solve a scene by every solver path (IDA/CVODE x band/sparse) and print how far apart they are.
    #[command(
        after_help = "Example:\n  tendon crosscheck scenarios/fig6b_load_unload_long.toml --rtol 1e-8 --atol 1e-11\n\n\
Each output column of each path is compared with the first path; the allowed difference is\n\
FACTOR * (rtol * max|column| + atol), or --tol. Exit status 1 when a difference is larger."
    )]
    Crosscheck(CrosscheckArgs),
    /// Convergence study: run a scene on several meshes (and tolerances) and tabulate the error of every
    /// output against the finest mesh, or against the exact solution when there is one.
    #[command(
        after_help = "Example:\n  tendon converge scenarios/fig6b_load_unload_long.toml --cells 50,100,200,400,800,1600 --rtol 1e-8\n\n\
The exact solution (the consolidation series) is used for the linear law with constant permeability\n\
under a constant load. Writes converge.csv into --out (default out/<stem>/)."
    )]
    Converge(ConvergeArgs),
    /// Run the stress suite (scenarios/stress/ by default) and print a pass/fail table of invariants.
    #[command(after_help = "Example:\n  tendon stress\n  tendon stress scenarios/stress --max-cells 4000\n\n\
Each scene runs at its tolerances and at ten times them; the invariants: the run ends at the requested\n\
time, every value finite, phi >= -1e-9 under tension, J > 1 - Phi_0, R_c in [0, 1] and non-increasing\n\
while unloading, the fluid volume balance within the tolerance, the two tolerances agree.\n\
Exit status 1 when a scene fails.")]
    Stress(StressArgs),
    /// Work-precision benchmark: every solver path over meshes and tolerances, the C CVODE and SciPy
    /// peers side by side, total and time-integration errors; table, CSV and SVG.
    #[command(
        after_help = "Example:\n  tendon bench\n  tendon bench --optimised-peer\n  tendon bench scenarios/fig6b_load_unload_long.toml --cells 100,400,1600 --rtol 1e-4,1e-6,1e-8 --repeat 5\n\n\
Writes bench.csv, bench_phases.csv (the counters per load phase), work_precision_<model>.svg (the\n\
total error, against the continuum value: a reference run, Richardson from the finest mesh and its\n\
halvings at a hundredth of the tightest rtol) and work_precision_<model>_time.svg (the time-integration\n\
error, against the same mesh at a hundredth of the tightest rtol) into --out (default out/bench/).\n\
The references are cached there, keyed by the scene's content.\n\
Peers that cannot run (no C compiler, no SciPy, no cmake) are reported as skipped. The C program runs\n\
against Debian's SUNDIALS and against SUNDIALS built -O3 from the sundials-sys crate's source\n\
(target/sundials-opt/, built once by --optimised-peer)."
    )]
    Bench(BenchArgs),
    /// Draw the paper's figures from the CSVs in an output folder into DIR/figures/, or overlay several runs.
    #[command(after_help = format!("Example:\n  tendon plot out/fig7_three_loads_s0.25 --format svg\n  \
tendon plot out/fig7_three_loads --format svg   (a sweep folder kept with --keep all)\n  \
tendon plot out/a out/b --out out/a_and_b\n\n{}", tendon::plot::figures_help()))]
    Plot(PlotArgs),
    /// Tabulate the stress laws of a scenario's [laws] section into laws.csv.
    #[command(after_help = "Example:\n  tendon laws scenarios/fig2_stress_laws_nu03.toml")]
    Laws(LawsArgs),
    /// Parameter sweep: many scenes from one base scenario, reduced to metrics, on all cores or as a
    /// SLURM job array; `tendon sweep merge DIR` gathers the shards.
    #[command(
        args_conflicts_with_subcommands = true,
        subcommand_negates_reqs = true,
        after_help = "Examples:\n  tendon sweep scenarios/sweeps/fig7_three_loads.toml --jobs 2\n  \
tendon sweep scenarios/sweeps/fig7_three_loads.toml --keep all --plot --format svg   (figure 7)\n  \
tendon sweep scenarios/sweeps/lhs_1000.toml --sbatch --array-size 20 --time 00:30:00 > lhs.sh && sbatch lhs.sh\n  \
tendon sweep merge out/lhs_1000\n\n\
Writes DIR/sweep.csv (one row per scene: index, the varied keys, status, steps, wall_seconds, the\n\
metrics) and DIR/sweep.json; DIR/results/ keeps each scene's outcome by the hash of its content, so a\n\
rerun runs only what is missing. Inside a SLURM array task the shard comes from SLURM_ARRAY_TASK_ID\n\
and SLURM_ARRAY_TASK_COUNT. Exit status 1 when a scene failed (the others still run), 2 for a bad\n\
sweep file (before anything runs), 3 when the results cannot be written."
    )]
    Sweep(SweepArgs),
}

#[derive(Subcommand)]
enum SweepAction {
    /// Gather the shards of DIR/shards/ into DIR/sweep.csv and DIR/sweep.json; report missing or
    /// failed scenes (exit status 1 when there are any).
    #[command(after_help = "Example:\n  tendon sweep merge out/lhs_1000")]
    Merge {
        /// The sweep's output folder.
        dir: PathBuf,
    },
}

#[derive(Clone, Copy, clap::ValueEnum)]
enum Keep {
    /// Only the metrics (the default).
    Metrics,
    /// Also each scene's usual output folder, under DIR/scenes/<index>/.
    All,
}

#[derive(Args)]
struct SweepArgs {
    #[command(subcommand)]
    action: Option<SweepAction>,
    /// The sweep file (TOML): base, [vary], [zip], [sample], [metrics].
    #[arg(required = true)]
    sweep: Option<PathBuf>,
    /// Output folder (default out/<sweep file stem>/).
    #[arg(long)]
    out: Option<PathBuf>,
    /// Threads (default: SLURM_CPUS_PER_TASK inside a SLURM job, else the number of cores).
    #[arg(long)]
    jobs: Option<usize>,
    /// Run the K-th of N parts (1 <= K <= N), e.g. 3/10.
    #[arg(long)]
    shard: Option<tendon::sweep::Shard>,
    /// What to keep of each scene.
    #[arg(long, value_enum, default_value = "metrics")]
    keep: Keep,
    /// Print an sbatch job-array script for this sweep instead of running it.
    #[arg(long)]
    sbatch: bool,
    /// Array tasks for --sbatch (default: the number of scenes, at most 100).
    #[arg(long, requires = "sbatch")]
    array_size: Option<usize>,
    /// Time limit per task for --sbatch.
    #[arg(long, requires = "sbatch", default_value = "01:00:00")]
    time: String,
    /// CPUs per task for --sbatch (the task runs that many threads).
    #[arg(long, requires = "sbatch", default_value_t = 1)]
    cpus_per_task: usize,
    /// Draw the metrics against the varied key (a sweep over one key) into DIR/figures/sweep.svg, and
    /// the sweep file's [plot] figures overlaying its scenes (with --keep all) into DIR/figures/.
    #[arg(long)]
    plot: bool,
    /// Image format of the [plot] figures.
    #[arg(long, default_value = "png")]
    format: tendon::plot::Format,
}

#[derive(Args)]
struct SolverFlags {
    /// Number of cells (overrides [mesh] cells).
    #[arg(long, allow_negative_numbers = true)]
    cells: Option<i64>,
    /// Relative tolerance (overrides [solver] rtol).
    #[arg(long, allow_negative_numbers = true)]
    rtol: Option<f64>,
    /// Absolute tolerance (overrides [solver] atol).
    #[arg(long, allow_negative_numbers = true)]
    atol: Option<f64>,
    /// Integrator: ida or cvode (overrides [solver] method).
    #[arg(long)]
    method: Option<String>,
    /// Jacobian storage and linear solver: band or sparse (overrides [solver] jacobian).
    #[arg(long)]
    jacobian: Option<String>,
}

impl SolverFlags {
    fn overrides(&self) -> Overrides {
        Overrides {
            cells: self.cells,
            rtol: self.rtol,
            atol: self.atol,
            method: self.method.clone(),
            jacobian: self.jacobian.clone(),
        }
    }
}

#[derive(Args)]
struct RunArgs {
    /// The scenario file (TOML).
    scenario: PathBuf,
    /// Output folder (default out/<scenario file stem>/).
    #[arg(long)]
    out: Option<PathBuf>,
    #[command(flatten)]
    solver: SolverFlags,
    /// Replace another scene's results in the output folder (as a whole: none of its files stay).
    #[arg(long)]
    force: bool,
    /// Reference run: solve at N/8, N/4, N/2 and N cells (N a multiple of 8) and at rtol and 10 rtol,
    /// write the Richardson-extrapolated solution at the N-cell points with an error bar `<q>_err`
    /// beside every output column (e.g. --reference --cells 1600 --rtol 1e-10 --atol 1e-13).
    #[arg(long)]
    reference: bool,
    /// Draw the scene's figures ([plot] figures) into OUT/figures/ after the run.
    #[arg(long)]
    plot: bool,
    /// Image format for --plot.
    #[arg(long, default_value = "png")]
    format: tendon::plot::Format,
}

#[derive(Args)]
struct CompareArgs {
    /// The reference CSV (e.g. from `tendon run --reference`).
    reference: PathBuf,
    /// The CSV to check, with the same column names (`t`, optionally `Z`, quantities).
    other: PathBuf,
    /// Columns to compare (default: every numeric column of the reference; those OTHER lacks fail).
    #[arg(long, value_delimiter = ',')]
    columns: Option<Vec<String>>,
    /// Fail (exit 1) when any column's max absolute error exceeds this.
    #[arg(long, allow_negative_numbers = true)]
    tol: Option<f64>,
    /// List reference points and columns missing from OTHER without failing on them.
    #[arg(long)]
    allow_partial: bool,
}

#[derive(Args)]
struct LawsArgs {
    /// The scenario file with a [laws] section.
    scenario: PathBuf,
    /// Output folder (default out/<scenario file stem>/).
    #[arg(long)]
    out: Option<PathBuf>,
    /// Draw the scene's figures into OUT/figures/ afterwards.
    #[arg(long)]
    plot: bool,
    /// Image format for --plot.
    #[arg(long, default_value = "png")]
    format: tendon::plot::Format,
}

#[derive(Args)]
struct CrosscheckArgs {
    /// The scenario file.
    scenario: PathBuf,
    #[command(flatten)]
    solver: SolverFlags,
    /// Allowed difference as a multiple of rtol * max|value| + atol.
    #[arg(long, default_value_t = 10.0, allow_negative_numbers = true)]
    factor: f64,
    /// Allowed absolute difference (replaces the factor rule).
    #[arg(long, allow_negative_numbers = true)]
    tol: Option<f64>,
}

#[derive(Args)]
struct ConvergeArgs {
    /// The scenario file.
    scenario: PathBuf,
    /// Meshes to run (at least two different ones).
    #[arg(long, value_delimiter = ',', default_value = "50,100,200,400,800,1600", allow_hyphen_values = true)]
    cells: Vec<i64>,
    /// Relative tolerances to run (default: the scenario's).
    #[arg(long, value_delimiter = ',', allow_hyphen_values = true)]
    rtol: Option<Vec<f64>>,
    /// Absolute tolerance (overrides [solver] atol).
    #[arg(long, allow_negative_numbers = true)]
    atol: Option<f64>,
    /// Output folder for converge.csv (default out/<scenario file stem>/).
    #[arg(long)]
    out: Option<PathBuf>,
}

#[derive(Args)]
struct StressArgs {
    /// A folder of stress scenes.
    #[arg(default_value = "scenarios/stress")]
    dir: PathBuf,
    /// Cap every scene's mesh at this many cells (for a quicker pass).
    #[arg(long, allow_negative_numbers = true)]
    max_cells: Option<i64>,
}

#[derive(Args)]
struct BenchArgs {
    /// The scene to benchmark.
    #[arg(default_value = "scenarios/fig6b_load_unload_long.toml")]
    scenario: PathBuf,
    /// Meshes.
    #[arg(long, value_delimiter = ',', default_value = "100,400,1600", allow_hyphen_values = true)]
    cells: Vec<i64>,
    /// Relative tolerances (atol keeps the scene's atol/rtol ratio).
    #[arg(long, value_delimiter = ',', default_value = "1e-4,1e-5,1e-6,1e-7,1e-8", allow_hyphen_values = true)]
    rtol: Vec<f64>,
    /// Repeats per configuration (the median time is reported).
    #[arg(long, default_value_t = 3, allow_negative_numbers = true)]
    repeat: i64,
    /// The error in R_c(1, t_end) at which times are compared.
    #[arg(long, default_value_t = 1e-6, allow_negative_numbers = true)]
    target: f64,
    /// Skip the C and SciPy peers.
    #[arg(long)]
    no_peers: bool,
    /// Build the C peer's optimised SUNDIALS (cmake, Release -O3, from the sundials-sys crate's source)
    /// into target/sundials-opt/ if it is not there yet; a build already there is used without this.
    #[arg(long)]
    optimised_peer: bool,
    /// Output folder.
    #[arg(long, default_value = "out/bench")]
    out: PathBuf,
}

#[derive(Args)]
struct PlotArgs {
    /// Folders written by `tendon run` or `tendon laws`, or a sweep folder kept with `--keep all`;
    /// several runs are overlaid, each named by what differs in its run.json.
    #[arg(required = true)]
    dirs: Vec<PathBuf>,
    /// Where the figures go (default DIR/figures/; needed with several folders).
    #[arg(long)]
    out: Option<PathBuf>,
    /// Image format.
    #[arg(long, default_value = "png")]
    format: tendon::plot::Format,
    /// Only these figures (default: every figure the folder's files allow).
    #[arg(long, value_delimiter = ',')]
    figures: Option<Vec<tendon::plot::Figure>>,
}

/// Print a line to stdout; a closed pipe (e.g. `| head`) must not stop a run before it writes its files.
macro_rules! say {
    ($($arg:tt)*) => {{
        use std::io::Write;
        let _ = writeln!(std::io::stdout().lock(), $($arg)*);
    }};
}

/// A failure of the command, with its exit status.
struct Failure {
    code: u8,
    message: String,
}

impl Failure {
    fn input(e: impl std::fmt::Display) -> Self {
        Self { code: EXIT_INPUT, message: e.to_string() }
    }
    fn output(e: impl std::fmt::Display) -> Self {
        Self { code: EXIT_OUTPUT, message: e.to_string() }
    }
}

/// The meshes of `--cells`: each at least 2 cells, and at least `distinct` different ones.
fn meshes(cells: &[i64], distinct: usize, why: &str) -> Result<Vec<usize>, Failure> {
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
fn rtols(values: &[f64]) -> Result<(), Failure> {
    match values.iter().find(|r| !(**r > 0.0 && **r < 1.0)) {
        Some(r) => Err(Failure::input(format!("--rtol: {r} is not allowed: a relative tolerance must be in (0, 1)"))),
        None if values.is_empty() => Err(Failure::input("--rtol: empty: give at least one relative tolerance")),
        None => Ok(()),
    }
}

/// A command-line number that must be positive and finite.
fn positive(flag: &str, value: f64, what: &str) -> Result<f64, Failure> {
    if value.is_finite() && value > 0.0 {
        Ok(value)
    } else {
        Err(Failure::input(format!("{flag}: {value} is not allowed: must be a positive, finite {what}")))
    }
}

/// Plot errors: a missing or malformed input is bad input (2), a failed write an output error (3).
fn plot_failure(e: tendon::plot::PlotError) -> Failure {
    use tendon::plot::PlotError;
    match e {
        PlotError::Io { .. } | PlotError::Draw { .. } => Failure::output(e),
        PlotError::Parse { .. } | PlotError::Unavailable { .. } | PlotError::UnknownName { .. } => Failure::input(e),
    }
}

fn out_dir(out: &Option<PathBuf>, scene: &Scene) -> PathBuf {
    out.clone().unwrap_or_else(|| Path::new("out").join(&scene.name))
}

fn run(args: RunArgs) -> Result<(), Failure> {
    let scenario = Scenario::from_file(&args.scenario, &args.solver.overrides()).map_err(Failure::input)?;
    let scene = &scenario.scene;
    if scene.models.is_empty() {
        return Err(Failure::input(format!(
            "{}: models: this scenario has no models to run (it tabulates laws: use `tendon laws`)",
            args.scenario.display()
        )));
    }
    if args.reference && scene.output.times.is_none() {
        return Err(Failure::input(format!(
            "{}: [output] times: --reference compares runs at the same output times: list them",
            args.scenario.display()
        )));
    }
    if let Some(why) = args.reference.then(|| convergence::reference_cells_invalid(scene.cells)).flatten() {
        return Err(Failure::input(format!("{}: --cells / [mesh] cells: {why}", args.scenario.display())));
    }
    // From here on SIGINT and SIGTERM stop the solve and write what it computed.
    let cancel = Cancel::new();
    tendon::stop::install(&cancel).map_err(|e| Failure::output(format!("cannot handle signals: {e}")))?;
    let options = scenario.run_options(cancel.clone());
    let dir = out_dir(&args.out, scene);
    let content = output::scene_content(scene, &options, args.reference);
    let mut set = output::ResultSet::claim(&dir, &content, &output::content_hash(&content), args.force)
        .map_err(Failure::output)?;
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
        let meshes = convergence::reference_meshes(scene.cells);
        (
            results,
            serde_json::json!({"reference": {"note": convergence::REFERENCE_NOTE, "meshes": meshes, "cells_written": scene.cells, "error_estimates": estimates}}),
        )
    } else {
        // The models are independent: on two threads (the same results, in the scene's order).
        use rayon::prelude::*;
        let models = scene.models.par_iter().map(|&m| drive::run_model(scene, m, &options)).collect();
        (drive::Results { models }, serde_json::Value::Null)
    };
    for m in &results.models {
        let s = &m.total;
        say!(
            "{:<6} {} cells: {} steps, {} residual evals, {} Jacobian evals, {} linear setups, {:.3} s",
            m.model.name(),
            scene.cells,
            s.steps,
            s.rhs_evals,
            s.jac_evals,
            s.lin_setups,
            m.wall_seconds
        );
        if m.phases.len() > 1 {
            for p in &m.phases {
                let s = &p.statistics;
                say!(
                    "         phase t = {}..{}: {} steps, {} residual evals, {} Jacobian evals, {} setups, {} Newton iterations ({} failed), {} error-test failures, last order {} step {:.2e}, {:.3} s",
                    p.t_start, p.t_end, s.steps, s.rhs_evals, s.jac_evals, s.lin_setups, s.nonlin_iters, s.nonlin_conv_fails, s.err_test_fails, s.last_order, s.last_step, p.wall_seconds
                );
            }
        }
        if let Status::Failed { t_reached, error } = &m.status {
            eprintln!("{}", error.report(m.model.name(), *t_reached))
        }
    }
    let written = output::write_results_with(set.staging(), scene, &options, &results, extra)
        .and_then(|written| set.commit().map(|()| written))
        .map_err(|e| Failure::output(format!("{}; {} keeps what it held before", set.in_target(e), dir.display())))?;
    say!("wrote {} files to {}", written.len(), dir.display());
    if args.plot {
        draw(&dir, args.format, &scenario.plot)?;
    }
    drop(set);
    if let Some(signal) = cancel.requested() {
        let name = drive::signal_name(signal);
        let stopped = results.models.iter().find_map(|m| match &m.status {
            Status::Failed { t_reached, error } if error.kind() == FailureKind::Interrupted => {
                Some(format!("{} at t = {t_reached}", m.model.name()))
            }
            _ => None,
        });
        let message = match stopped {
            Some(at) => format!("stopped by {name} ({at}); what was computed is in {}", dir.display()),
            None => format!("{name} arrived after the solve; the results in {} are complete", dir.display()),
        };
        return Err(Failure { code: tendon::stop::exit_status(signal), message });
    }
    if !results.completed() {
        Err(Failure {
            code: EXIT_SOLVER,
            message: format!("the run did not complete; what was computed is in {}", dir.display()),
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

fn laws(args: LawsArgs) -> Result<(), Failure> {
    let scenario = Scenario::from_file(&args.scenario, &Overrides::default()).map_err(Failure::input)?;
    let scene = &scenario.scene;
    let Some(laws) = &scene.laws else {
        return Err(Failure::input(format!(
            "{}: [laws]: missing: this scenario has no [laws] section to tabulate",
            args.scenario.display()
        )));
    };
    let dir = out_dir(&args.out, scene);
    std::fs::create_dir_all(&dir).map_err(|e| Failure::output(format!("cannot create {}: {e}", dir.display())))?;
    let path = dir.join("laws.csv");
    let rows = output::write_laws(laws, &path)
        .map_err(|e| Failure::output(format!("cannot write {}: {e}", path.display())))?;
    say!("wrote {rows} rows for {} parameter sets to {}", laws.sets.len(), path.display());
    if args.plot {
        draw(&dir, args.format, &scenario.plot)?;
    }
    Ok(())
}

/// Draw the scene's `[plot] figures` (or, when it names none, every figure the folder allows).
fn draw(dir: &Path, format: tendon::plot::Format, options: &tendon::plot::PlotOptions) -> Result<(), Failure> {
    let only = (!options.figures.is_empty()).then_some(options.figures.as_slice());
    let written = tendon::plot::plot_dir(dir, format, only, Some(options)).map_err(plot_failure)?;
    say!("drew {} figures in {}", written.len(), dir.join("figures").display());
    Ok(())
}

fn plot(args: PlotArgs) -> Result<(), Failure> {
    if let Some(dir) = args.dirs.iter().find(|d| !d.is_dir()) {
        return Err(Failure::input(format!("{}: not a folder of results", dir.display())));
    }
    let Some(out) = args.out.clone().or_else(|| tendon::plot::default_out(&args.dirs)) else {
        return Err(Failure::input("--out: needed to overlay several folders (where the figures go)".to_string()));
    };
    let written =
        tendon::plot::plot_runs(&args.dirs, &out, args.format, args.figures.as_deref(), None).map_err(plot_failure)?;
    say!("drew {} figures in {}", written.len(), out.display());
    Ok(())
}

fn compare(args: CompareArgs) -> Result<(), Failure> {
    use tendon::analysis::compare::{compare_files, format_report, CompareOptions};
    let opts = CompareOptions { columns: args.columns, tol: args.tol, allow_partial: args.allow_partial };
    let comparison = compare_files(&args.reference, &args.other, &opts).map_err(Failure::input)?;
    say!("{}", format_report(&comparison).trim_end());
    let failures = comparison.failures();
    match failures.first() {
        None => Ok(()),
        Some(first) => Err(Failure {
            code: EXIT_SOLVER,
            message: format!(
                "{} fails against {}: {first}{}",
                args.other.display(),
                args.reference.display(),
                match failures.len() {
                    1 => String::new(),
                    2 => " (and 1 more failure, listed above)".to_string(),
                    n => format!(" (and {} more failures, listed above)", n - 1),
                }
            ),
        }),
    }
}

/// Progress for long commands: on a terminal only, so pipes and CI stay quiet.
fn progress(message: &str) {
    use std::io::IsTerminal;
    if std::io::stderr().is_terminal() {
        eprintln!("  done: {message}");
    }
}

/// Refuse meshes of a study that would not fit in memory (before anything is allocated).
fn fits_in_memory(scene: &Scene, file: &Path, cells: &[usize]) -> Result<(), Failure> {
    let mut largest = scene.clone();
    largest.cells = cells.iter().copied().max().unwrap_or(scene.cells);
    tendon::scene::memory::check(&largest, &file.display().to_string(), true).map_err(Failure::input)
}

fn converge(args: ConvergeArgs) -> Result<(), Failure> {
    let overrides = Overrides { atol: args.atol, ..Default::default() };
    let scene = Scenario::from_file(&args.scenario, &overrides).map_err(Failure::input)?.scene;
    if scene.models.is_empty() {
        return Err(Failure::input(format!("{}: models: nothing to run", args.scenario.display())));
    }
    let cells = meshes(&args.cells, 2, "the errors and orders come from comparing meshes")?;
    let rtol_list = args.rtol.unwrap_or_else(|| vec![scene.solver.tolerances.rtol]);
    rtols(&rtol_list)?;
    fits_in_memory(&scene, &args.scenario, &cells)?;
    let rows = tendon::analysis::convergence::converge(&scene, &cells, &rtol_list, progress);
    say!("{}", tendon::analysis::convergence::format_rows(&rows).trim_end());
    let dir = out_dir(&args.out, &scene);
    std::fs::create_dir_all(&dir).map_err(|e| Failure::output(format!("cannot create {}: {e}", dir.display())))?;
    let path = dir.join("converge.csv");
    tendon::analysis::convergence::write_rows(&rows, &path)
        .map_err(|e| Failure::output(format!("cannot write {}: {e}", path.display())))?;
    say!("wrote {}", path.display());
    Ok(())
}

fn stress(args: StressArgs) -> Result<(), Failure> {
    let mut files: Vec<PathBuf> = std::fs::read_dir(&args.dir)
        .map_err(|e| Failure::input(format!("{}: cannot read the folder: {e}", args.dir.display())))?
        .filter_map(|e| e.ok().map(|e| e.path()))
        .filter(|p| p.extension().is_some_and(|x| x == "toml"))
        .collect();
    files.sort();
    if files.is_empty() {
        return Err(Failure::input(format!("{}: no .toml scenes", args.dir.display())));
    }
    if let Some(cap) = args.max_cells.filter(|&n| n < 2) {
        return Err(Failure::input(format!("--max-cells: {cap} is not allowed: a mesh needs at least 2 cells")));
    }
    let mut reports = Vec::new();
    for file in &files {
        let mut scene = Scenario::from_file(file, &Overrides::default()).map_err(Failure::input)?.scene;
        if let Some(cap) = args.max_cells {
            scene.cells = scene.cells.min(cap as usize);
        }
        let report = tendon::analysis::stress::stress_scene(&scene);
        progress(&format!("{} {}", report.scene, if report.passed() { "pass" } else { "FAIL" }));
        reports.push(report);
    }
    say!("{}", tendon::analysis::stress::format_reports(&reports).trim_end());
    if reports.iter().all(|r| r.passed()) {
        Ok(())
    } else {
        Err(Failure { code: EXIT_SOLVER, message: "some stress scenes failed".into() })
    }
}

fn bench(args: BenchArgs) -> Result<(), Failure> {
    use tendon::analysis::bench::{self as b, Peer};
    let scene = Scenario::from_file(&args.scenario, &Overrides::default()).map_err(Failure::input)?.scene;
    if scene.models.is_empty() {
        return Err(Failure::input(format!("{}: models: nothing to run", args.scenario.display())));
    }
    let cells = meshes(&args.cells, 1, "a mesh to run")?;
    fits_in_memory(&scene, &args.scenario, &cells)?;
    rtols(&args.rtol)?;
    if args.repeat < 1 {
        return Err(Failure::input(format!(
            "--repeat: {} is not allowed: run each configuration at least once",
            args.repeat
        )));
    }
    let repeat = args.repeat as usize;
    positive("--target", args.target, "error")?;
    std::fs::create_dir_all(&args.out)
        .map_err(|e| Failure::output(format!("cannot create {}: {e}", args.out.display())))?;
    let (finest, tightest) =
        (*cells.iter().max().unwrap_or(&400), args.rtol.iter().copied().fold(f64::INFINITY, f64::min));
    let mut rows = Vec::new();
    let peers = match (args.no_peers, b::peers_unsupported(&scene)) {
        (true, _) => Vec::new(),
        (false, Some(reason)) => {
            say!("peers skipped: {reason}");
            Vec::new()
        }
        (false, None) => {
            let optimised = b::OptimisedPeer { cache: Path::new("target/sundials-opt"), build: args.optimised_peer };
            b::prepare_peers(Path::new("bench/peers"), &args.out, &optimised, progress)
        }
    };
    for &model in &scene.models {
        let failed = |what: &str| Failure { code: EXIT_SOLVER, message: format!("the {} {what} failed", model.name()) };
        let continuum = b::continuum(&scene, model, finest, tightest / 100.0, &args.out)
            .ok_or_else(|| failed("continuum reference run"))?;
        progress(&format!("{} continuum reference", model.name()));
        let meshes = cells
            .iter()
            .map(|&n| {
                b::reference(&scene, model, n, tightest / 100.0, &args.out).ok_or_else(|| failed("reference run"))
            })
            .collect::<Result<Vec<_>, _>>()?;
        say!(
            "{} continuum (reference run at {} cells, rtol {:e}): R_c(1, t_end) = {} +- {}, phi within {}",
            model.name(),
            continuum.cells,
            continuum.rtol,
            continuum.r_c_end.map_or("-".into(), |v| format!("{v:.10}")),
            continuum.r_c_end_err.map_or("-".into(), |v| format!("{v:.1e}")),
            continuum.phi_err.map_or("-".into(), |v| format!("{v:.1e}"))
        );
        let references = b::References { continuum: &continuum, meshes: &meshes };
        rows.extend(b::bench_paths(&scene, model, &cells, &args.rtol, repeat, &references, progress));
        if !model.spec().bench_peers {
            continue;
        }
        let ratio = scene.solver.tolerances.atol / scene.solver.tolerances.rtol;
        for peer in &peers {
            match peer {
                Peer::Skipped { name, reason } => say!("peer skipped: {name}: {reason}"),
                Peer::Ready { name, prefix, suffix, profile_flag } => {
                    for &n in &cells {
                        for &rtol in &args.rtol {
                            let spec = (prefix.as_slice(), suffix.as_slice(), *profile_flag);
                            match b::bench_peer(name, spec, n, rtol, rtol * ratio, repeat, &references, &args.out) {
                                Ok(row) => rows.push(row),
                                Err(message) => say!("peer run skipped: {message}"),
                            }
                            progress(&format!("{name} {n} cells rtol {rtol:e}"));
                        }
                    }
                }
            }
        }
    }
    // The floor: each kernel of a step timed alone, at the bench's meshes and at 400 and 6,400 cells.
    let mut floor_cells = cells.clone();
    floor_cells.extend([400, 6400]);
    floor_cells.sort_unstable();
    floor_cells.dedup();
    for &model in &scene.models {
        let mut floors = Vec::new();
        for &n in &floor_cells {
            match b::floor(&scene, model, n) {
                Ok(f) => floors.push(f),
                Err(message) => say!("{} floor at {n} cells skipped: {message}", model.name()),
            }
            progress(&format!("{} floor {n} cells", model.name()));
        }
        for row in rows.iter_mut().filter(|r| r.model == model.name()) {
            row.floor_per_step = floors.iter().find(|f| f.cells == row.cells).and_then(|f| f.per_step(row));
        }
        say!("{} floor: the kernels of one step, each timed alone (microseconds, fastest of 5 batches):", model.name());
        say!("{}\n", b::format_floors(&floors).trim_end());
    }
    say!("{}", b::format_rows(&rows).trim_end());
    for measure in b::Measure::ALL {
        say!("\nby the {}:", measure.describe());
        say!("{}", b::target_report(&rows, &cells, args.target, measure).trim_end());
    }
    say!("\nwhat outputs cost (median of {repeat}):");
    for (label, wall, steps) in b::output_cost(&scene, repeat) {
        say!("  {label}: {wall:.4} s, {steps} steps");
    }
    let csv = args.out.join("bench.csv");
    b::write_rows(&rows, &csv).map_err(|e| Failure::output(format!("cannot write {}: {e}", csv.display())))?;
    let phases_csv = args.out.join("bench_phases.csv");
    b::write_phases(&rows, &phases_csv)
        .map_err(|e| Failure::output(format!("cannot write {}: {e}", phases_csv.display())))?;
    for (&model, measure) in scene.models.iter().flat_map(|m| b::Measure::ALL.map(|measure| (m, measure))) {
        let series = b::work_precision_series(&rows, model, &scene.material, measure);
        let what = match (model.has_fibrils(&scene.material), measure) {
            (true, b::Measure::Total) => "error in R_c(1, t_end) against the continuum",
            (true, b::Measure::Time) => "time error in R_c(1, t_end) (same mesh, tight rtol)",
            (false, b::Measure::Total) => "max error in phi(Z, t_end) against the continuum",
            (false, b::Measure::Time) => "max time error in phi(Z, t_end) (same mesh, tight rtol)",
        };
        let svg = args.out.join(format!("work_precision_{}{}.svg", model.file_prefix(), measure.file_suffix()));
        tendon::plot::work_precision_svg(&svg, &format!("{}: {}", model.name(), scene.name), what, &series)
            .map_err(Failure::output)?;
    }
    say!(
        "\nwrote {}, {} and work_precision_*.svg (command: tendon bench {})",
        csv.display(),
        phases_csv.display(),
        std::env::args().skip(2).collect::<Vec<_>>().join(" ")
    );
    Ok(())
}

fn sweep(args: SweepArgs) -> Result<(), Failure> {
    use tendon::sweep::{self as sw, slurm};
    if let Some(SweepAction::Merge { dir }) = args.action {
        let (report, absent) = sw::merge(&dir).map_err(sweep_failure)?;
        say!("merged {} of {} scenes into {}", report.rows.len(), report.scenes.len(), dir.join("sweep.csv").display());
        return sweep_outcome(&report, &absent);
    }
    let file = args.sweep.expect("clap requires the sweep file");
    let read_started = std::time::Instant::now();
    let plan = sw::read(&file).map_err(Failure::input)?;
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
        let array_size = args.array_size.unwrap_or(plan.scenes.len().min(100)).max(1);
        say!(
            "{}",
            slurm::sbatch_script(&slurm::ScriptOptions {
                executable: &exe,
                sweep: &plan.file,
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
    let overlays = args.plot && plan.plot.is_some() && keep_all;
    if args.plot && plan.columns.len() != 1 && !overlays {
        return Err(Failure::input(format!(
            "--plot: draws a sweep over one key, or with --keep all the figures of its [plot]; {} varies {}{}",
            file.display(),
            plan.columns.join(", "),
            if plan.plot.is_some() { "" } else { " and has no [plot]" }
        )));
    }
    let shard = match args.shard {
        Some(s) => Some(s),
        None => sw::Shard::from_env(|k| std::env::var(k).ok()).map_err(Failure::input)?,
    };
    let jobs = args
        .jobs
        .or_else(|| std::env::var("SLURM_CPUS_PER_TASK").ok().and_then(|v| v.parse().ok()))
        .unwrap_or_else(|| std::thread::available_parallelism().map_or(1, |n| n.get()));
    if jobs == 0 {
        return Err(Failure::input("--jobs: 0 is not allowed: give at least one thread"));
    }
    use std::io::IsTerminal;
    let options = sw::Options {
        out: out.clone(),
        jobs,
        shard,
        keep_all,
        progress: std::io::stderr().is_terminal() && std::env::var_os("CI").is_none(),
    };
    let (report, summary) = sw::run(&plan, &options).map_err(sweep_failure)?;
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
        1e3 * read_seconds / plan.scenes.len().max(1) as f64,
        per_scene(summary.setup_seconds),
        per_scene(summary.solve_seconds),
        per_scene(summary.metrics_seconds),
        per_scene(summary.write_seconds)
    );
    let table = if shard.is_some() { "shards/" } else { "sweep.csv" };
    say!("wrote {}", out.join(table).display());
    if args.plot && plan.columns.len() == 1 {
        let svg = out.join("figures").join("sweep.svg");
        sw::figure::draw(&report, &format!("{stem}: metrics against {}", plan.columns.join(", ")), &svg)
            .map_err(Failure::output)?;
        say!("drew {}", svg.display());
    }
    if args.plot && plan.plot.is_some() && !keep_all {
        say!("the [plot] figures overlay the scenes' own results: add --keep all to draw them");
    }
    if overlays && shard.is_none() {
        let figures = out.join("figures");
        let written = tendon::plot::plot_runs(std::slice::from_ref(&out), &figures, args.format, None, None)
            .map_err(plot_failure)?;
        say!("drew {} figures in {}", written.len(), figures.display());
    }
    sweep_outcome(&report, &[])
}

fn sweep_failure(e: tendon::sweep::run::RunError) -> Failure {
    match e {
        tendon::sweep::run::RunError::Input(m) => Failure::input(m),
        tendon::sweep::run::RunError::Output(m) => Failure::output(m),
    }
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

fn crosscheck(args: CrosscheckArgs) -> Result<(), Failure> {
    let scene = Scenario::from_file(&args.scenario, &args.solver.overrides()).map_err(Failure::input)?.scene;
    if scene.models.is_empty() {
        return Err(Failure::input(format!("{}: models: nothing to run", args.scenario.display())));
    }
    positive("--factor", args.factor, "multiple of the tolerances")?;
    if let Some(tol) = args.tol {
        positive("--tol", tol, "absolute difference")?;
    }
    let check = tendon::analysis::crosscheck::crosscheck(&scene, args.factor, args.tol, progress);
    say!("{}", tendon::analysis::crosscheck::format_report(&check).trim_end());
    if check.passes() {
        Ok(())
    } else {
        Err(Failure { code: EXIT_SOLVER, message: "the solver paths disagree (or one failed)".into() })
    }
}

fn main() -> ExitCode {
    // Panics are caught below and reported in one line; the default hook would print a backtrace hint.
    std::panic::set_hook(Box::new(|_| {}));
    let cli = match Cli::try_parse() {
        Ok(cli) => cli,
        Err(e) if !e.use_stderr() => e.exit(),
        Err(e) => {
            // clap's own error in one line, with the status of every other bad input.
            let text = e.render().to_string();
            let first = text.lines().next().unwrap_or_default().trim_start_matches("error: ");
            eprintln!("tendon: {first} (see --help)");
            return ExitCode::from(EXIT_INPUT);
        }
    };
    if let Err(e) = tendon::stop::catch_file_size_signal() {
        eprintln!("tendon: cannot handle SIGXFSZ: {e}");
        return ExitCode::from(EXIT_OUTPUT);
    }
    let outcome = std::panic::catch_unwind(|| match cli.command {
        Command::Run(args) => run(args),
        Command::Laws(args) => laws(args),
        Command::Compare(args) => compare(args),
        Command::Plot(args) => plot(args),
        Command::Crosscheck(args) => crosscheck(args),
        Command::Converge(args) => converge(args),
        Command::Stress(args) => stress(args),
        Command::Bench(args) => bench(args),
        Command::Sweep(args) => sweep(args),
    });
    match outcome {
        Ok(Ok(())) => ExitCode::SUCCESS,
        Ok(Err(failure)) => {
            eprintln!("tendon: {}", failure.message);
            ExitCode::from(failure.code)
        }
        Err(payload) => {
            let message = payload
                .downcast_ref::<&str>()
                .map(|s| s.to_string())
                .or_else(|| payload.downcast_ref::<String>().cloned())
                .unwrap_or_default();
            eprintln!("tendon: internal error: {message} (please report this)");
            ExitCode::from(101)
        }
    }
}
