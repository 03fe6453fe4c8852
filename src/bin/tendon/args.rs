//! The command line's arguments (clap), one struct per command.

use clap::{Args, Parser, Subcommand};
use std::path::PathBuf;
use tendon::scene::{JacobianKind, Method, Overrides};

#[derive(Parser)]
#[command(name = "tendon", version, about = "Non-linear poroelastic tendon model (FIB and NH) on SUNDIALS IDA/CVODE")]
pub struct Cli {
    #[command(subcommand)]
    pub command: Command,
}

#[derive(Subcommand)]
pub enum Command {
    /// Run a scenario and write its CSVs and run.json.
    #[command(after_help = "Example:\n  tendon run scenarios/fig6b_load_unload_long.toml --cells 800 --rtol 1e-8")]
    Run(RunArgs),
    /// Compare a result CSV against a reference CSV (matching rows by t and Z, interpolating where
    /// the grids differ): per-column max abs / max rel / RMS errors and where the largest sits.
    #[command(
        after_help = "Example:\n  tendon compare out/ref/fib_probes.csv my_solver_probes.csv --columns phi,R_c --tol 1e-6\n\n\
Fails (exit 1) when a column's max abs error exceeds --tol, when a compared value is NaN or inf in\n\
either file, or when OTHER lacks reference points (outside its t or Z range, or in its gaps) or\n\
columns of the reference (unless --allow-partial: then they are listed only). Exit 2 when a file\n\
cannot be read or has two rows at the same t (or t and Z)."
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
The exact solution (the consolidation series) is used for the linear law with constant mobility\n\
(permeability = \"constant-mobility\") under a constant load. Writes converge.csv into --out (default out/<stem>/)."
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
    /// Fit a scene's parameters to measured data (one or several experiments jointly): bounded
    /// Levenberg-Marquardt from a Latin hypercube of starts, with standard errors, 95% intervals,
    /// correlations and identifiability.
    #[command(after_help = "Example:\n  tendon fit scenarios/fit/creep.toml --plot\n  \
tendon fit scenarios/fit/creep_relaxation.toml --profile material.theta_0 --jobs 2\n\n\
Writes OUT/fit.json (status, parameters with estimate, std_error and ci95, correlation,\n\
singular_values, unidentifiable, chi2, dof, iterations, runs), OUT/fit.csv (experiment, t, data,\n\
model, residual), with --profile OUT/profile.csv and with --plot a figure per experiment.\n\
Parameters the data cannot determine are named in one warning line on standard error. Exit\n\
status 1 when the fit did not converge (what it found is written), 2 for a bad fit file, scene\n\
or data file (before any run), 3 when the results cannot be written.")]
    Fit(FitArgs),
}

#[derive(Args)]
pub struct FitArgs {
    /// The fit file (TOML): [[experiments]], [parameters], [fit].
    pub file: PathBuf,
    /// Output folder (default out/<fit file stem>/).
    #[arg(long)]
    pub out: Option<PathBuf>,
    /// Draw a figure per experiment (data, fitted curve, residuals) into OUT/figures/.
    #[arg(long)]
    pub plot: bool,
    /// Image format for --plot.
    #[arg(long, default_value = "png")]
    pub format: tendon::plot::Format,
    /// Also a profile likelihood of this parameter (a path of [parameters]) into OUT/profile.csv.
    #[arg(long)]
    pub profile: Option<String>,
    /// Threads, at most 4 per core (default: SLURM_CPUS_PER_TASK inside a SLURM job, else the number of cores).
    #[arg(long)]
    pub jobs: Option<usize>,
    /// Replace another scene's or fit's results in the output folder.
    #[arg(long)]
    pub force: bool,
}

#[derive(Subcommand)]
pub enum SweepAction {
    /// Gather the shards of DIR/shards/ into DIR/sweep.csv and DIR/sweep.json; report missing or
    /// failed scenes (exit status 1 when there are any).
    #[command(after_help = "Example:\n  tendon sweep merge out/lhs_1000")]
    Merge {
        /// The sweep's output folder.
        dir: PathBuf,
    },
}

#[derive(Clone, Copy, clap::ValueEnum)]
pub enum Keep {
    /// Only the metrics (the default).
    Metrics,
    /// Also each scene's usual output folder, under DIR/scenes/<index>/.
    All,
}

#[derive(Args)]
pub struct SweepArgs {
    #[command(subcommand)]
    pub action: Option<SweepAction>,
    /// The sweep file (TOML): base, [vary], [zip], [sample], [metrics].
    #[arg(required = true)]
    pub sweep: Option<PathBuf>,
    /// Output folder (default out/<sweep file stem>/).
    #[arg(long)]
    pub out: Option<PathBuf>,
    /// Threads, at most 4 per core (default: SLURM_CPUS_PER_TASK inside a SLURM job, else the number of cores).
    #[arg(long)]
    pub jobs: Option<usize>,
    /// Run the K-th of N parts (1 <= K <= N), e.g. 3/10.
    #[arg(long)]
    pub shard: Option<tendon::sweep::Shard>,
    /// What to keep of each scene.
    #[arg(long, value_enum, default_value = "metrics")]
    pub keep: Keep,
    /// Print an sbatch job-array script for this sweep instead of running it.
    #[arg(long)]
    pub sbatch: bool,
    /// Array tasks for --sbatch (default: the number of scenes, at most 100).
    #[arg(long, requires = "sbatch")]
    pub array_size: Option<usize>,
    /// Time limit per task for --sbatch.
    #[arg(long, requires = "sbatch", default_value = "01:00:00")]
    pub time: String,
    /// CPUs per task for --sbatch (the task runs that many threads).
    #[arg(long, requires = "sbatch", default_value_t = 1)]
    pub cpus_per_task: usize,
    /// Draw the metrics against the varied key (a sweep over one key) into DIR/figures/sweep.svg, and
    /// the sweep file's [plot] figures overlaying its scenes (with --keep all) into DIR/figures/.
    #[arg(long)]
    pub plot: bool,
    /// Image format of the [plot] figures.
    #[arg(long, default_value = "png")]
    pub format: tendon::plot::Format,
}

// Numeric flags take `allow_hyphen_values`, not `allow_negative_numbers`: clap's test of a negative
// number refuses a signed exponent (`-1e-6`), which then read as an unknown argument; the value now
// reaches the flag's parser and validator, which name the flag.
#[derive(Args)]
pub struct SolverFlags {
    /// Number of cells (overrides [mesh] cells).
    #[arg(long, allow_hyphen_values = true)]
    pub cells: Option<i64>,
    /// Relative tolerance (overrides [solver] rtol).
    #[arg(long, allow_hyphen_values = true)]
    pub rtol: Option<f64>,
    /// Absolute tolerance (overrides [solver] atol).
    #[arg(long, allow_hyphen_values = true)]
    pub atol: Option<f64>,
    /// Integrator (overrides [solver] method).
    #[arg(long, value_enum)]
    pub method: Option<Method>,
    /// Jacobian storage and linear solver (overrides [solver] jacobian).
    #[arg(long, value_enum)]
    pub jacobian: Option<JacobianKind>,
}

impl SolverFlags {
    pub fn overrides(&self) -> Overrides {
        Overrides {
            cells: self.cells,
            rtol: self.rtol,
            atol: self.atol,
            method: self.method,
            jacobian: self.jacobian,
            target: None,
        }
    }
}

#[derive(Args)]
pub struct RunArgs {
    /// The scenario file (TOML).
    pub scenario: PathBuf,
    /// Output folder (default out/<scenario file stem>/).
    #[arg(long)]
    pub out: Option<PathBuf>,
    #[command(flatten)]
    pub solver: SolverFlags,
    /// Replace another scene's results in the output folder (as a whole: none of its own files stay;
    /// files tendon did not write are kept).
    #[arg(long)]
    pub force: bool,
    /// Accuracy wanted, as a fraction of each output column's range over the run (max - min; its
    /// largest |value| if constant): the mesh and rtol are chosen from a short pilot on coarse meshes
    /// (overrides [solver] target; sets aside the file's [mesh] cells and [solver] rtol; atol keeps
    /// the scene's atol/rtol ratio). Without it, --cells or --rtol set aside the file's target.
    #[arg(long, allow_hyphen_values = true)]
    pub target: Option<f64>,
    /// Reference run: solve at N/8, N/4, N/2 and N cells (N a multiple of 8) and at rtol and 10 rtol,
    /// write the Richardson-extrapolated solution at the N-cell points with an error bar `<q>_err`
    /// beside every output column (e.g. --reference --cells 1600 --rtol 1e-10 --atol 1e-13).
    #[arg(long)]
    pub reference: bool,
    /// Draw the scene's figures ([plot] figures) into OUT/figures/ after the run.
    #[arg(long)]
    pub plot: bool,
    /// Image format for --plot.
    #[arg(long, default_value = "png")]
    pub format: tendon::plot::Format,
    /// full: the results are on the disk before they replace the folder's earlier set (whole after
    /// a power cut); none: no waiting for the disk (whole after a killed run, not a power cut).
    #[arg(long, value_enum, default_value = "full")]
    pub durability: tendon::output::Durability,
}

#[derive(Args)]
pub struct CompareArgs {
    /// The reference CSV (e.g. from `tendon run --reference`).
    pub reference: PathBuf,
    /// The CSV to check, with the same column names (`t`, optionally `Z`, quantities).
    pub other: PathBuf,
    /// Columns to compare (default: every numeric column of the reference; those OTHER lacks fail).
    #[arg(long, value_delimiter = ',')]
    pub columns: Option<Vec<String>>,
    /// Fail (exit 1) when any column's max absolute error exceeds this.
    #[arg(long, allow_hyphen_values = true)]
    pub tol: Option<f64>,
    /// List reference points and columns missing from OTHER without failing on them.
    #[arg(long)]
    pub allow_partial: bool,
}

#[derive(Args)]
pub struct LawsArgs {
    /// The scenario file with a [laws] section.
    pub scenario: PathBuf,
    /// Output folder (default out/<scenario file stem>/).
    #[arg(long)]
    pub out: Option<PathBuf>,
    /// Draw the scene's figures into OUT/figures/ afterwards.
    #[arg(long)]
    pub plot: bool,
    /// Image format for --plot.
    #[arg(long, default_value = "png")]
    pub format: tendon::plot::Format,
}

#[derive(Args)]
pub struct CrosscheckArgs {
    /// The scenario file.
    pub scenario: PathBuf,
    #[command(flatten)]
    pub solver: SolverFlags,
    /// Allowed difference as a multiple of rtol * max|value| + atol.
    #[arg(long, default_value_t = 10.0, allow_hyphen_values = true)]
    pub factor: f64,
    /// Allowed absolute difference (replaces the factor rule).
    #[arg(long, allow_hyphen_values = true)]
    pub tol: Option<f64>,
}

#[derive(Args)]
pub struct ConvergeArgs {
    /// The scenario file.
    pub scenario: PathBuf,
    /// Meshes to run (at least two different ones).
    #[arg(long, value_delimiter = ',', default_value = "50,100,200,400,800,1600", allow_hyphen_values = true)]
    pub cells: Vec<i64>,
    /// Relative tolerances to run (default: the scenario's).
    #[arg(long, value_delimiter = ',', allow_hyphen_values = true)]
    pub rtol: Option<Vec<f64>>,
    /// Absolute tolerance (overrides [solver] atol).
    #[arg(long, allow_hyphen_values = true)]
    pub atol: Option<f64>,
    /// Output folder for converge.csv (default out/<scenario file stem>/).
    #[arg(long)]
    pub out: Option<PathBuf>,
}

#[derive(Args)]
pub struct StressArgs {
    /// A folder of stress scenes.
    #[arg(default_value = "scenarios/stress")]
    pub dir: PathBuf,
    /// Cap every scene's mesh at this many cells (for a quicker pass).
    #[arg(long, allow_hyphen_values = true)]
    pub max_cells: Option<i64>,
}

#[derive(Args)]
pub struct BenchArgs {
    /// The scene to benchmark.
    #[arg(default_value = "scenarios/fig6b_load_unload_long.toml")]
    pub scenario: PathBuf,
    /// Meshes.
    #[arg(long, value_delimiter = ',', default_value = "100,400,1600", allow_hyphen_values = true)]
    pub cells: Vec<i64>,
    /// Relative tolerances (atol keeps the scene's atol/rtol ratio).
    #[arg(long, value_delimiter = ',', default_value = "1e-4,1e-5,1e-6,1e-7,1e-8", allow_hyphen_values = true)]
    pub rtol: Vec<f64>,
    /// Repeats per configuration (the median time is reported).
    #[arg(long, default_value_t = 3, allow_hyphen_values = true)]
    pub repeat: i64,
    /// The error in R_c(1, t_end) at which times are compared.
    #[arg(long, default_value_t = 1e-6, allow_hyphen_values = true)]
    pub target: f64,
    /// Skip the C and SciPy peers.
    #[arg(long)]
    pub no_peers: bool,
    /// Build the C peer's optimised SUNDIALS (cmake, Release -O3, from the sundials-sys crate's source)
    /// into target/sundials-opt/ if it is not there yet; a build already there is used without this.
    #[arg(long)]
    pub optimised_peer: bool,
    /// Output folder.
    #[arg(long, default_value = "out/bench")]
    pub out: PathBuf,
}

#[derive(Args)]
pub struct PlotArgs {
    /// Folders written by `tendon run` or `tendon laws`, or a sweep folder kept with `--keep all`;
    /// several runs are overlaid, each named by what differs in its run.json.
    #[arg(required = true)]
    pub dirs: Vec<PathBuf>,
    /// Where the figures go (default DIR/figures/; needed with several folders).
    #[arg(long)]
    pub out: Option<PathBuf>,
    /// Image format.
    #[arg(long, default_value = "png")]
    pub format: tendon::plot::Format,
    /// Only these figures (default: every figure the folder's files allow).
    #[arg(long, value_delimiter = ',')]
    pub figures: Option<Vec<tendon::plot::Figure>>,
    /// Draw over files at the figures' names that tendon did not draw (by default they are refused).
    #[arg(long)]
    pub force: bool,
}
