//! Fitting a scene's parameters to measured data: the fit file ([`spec`]), the model's residuals
//! and their Jacobian ([`model`]), a bounded Levenberg-Marquardt method ([`lm`]) started from a
//! Latin hypercube, the covariance and identifiability at the optimum ([`stats`]), a profile
//! likelihood, and the outputs ([`mod@write`]).

mod dense;
pub mod lm;
pub mod model;
pub mod spec;
pub mod stats;
pub mod write;

pub use lm::Accuracy;
pub use model::{jacobian, Derivative, Evaluator};
pub use spec::{read, Experiment, FitFile, Observable, Parameter, Scale, TIME_SCALE};
pub use stats::Statistics;

use rayon::prelude::*;

/// A fit file that cannot be fitted: the file (and line), the key and what is allowed.
#[derive(Debug, Clone, PartialEq)]
pub struct FitError {
    /// The file at fault (the fit file, a scene or a data file).
    pub file: String,
    /// The line of the key, where known.
    pub line: Option<usize>,
    /// The key, as the file writes it (empty for the file as a whole).
    pub key: String,
    /// What is wrong and what is allowed.
    pub message: String,
}

impl std::fmt::Display for FitError {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        write!(f, "{}", self.file)?;
        if let Some(line) = self.line {
            write!(f, ":{line}")?;
        }
        if !self.key.is_empty() {
            write!(f, ": {}", self.key)?;
        }
        write!(f, ": {}", self.message)
    }
}

impl std::error::Error for FitError {}

impl crate::exit::Classified for FitError {
    fn class(&self) -> crate::exit::ErrorClass {
        crate::exit::ErrorClass::Input
    }
}

/// The method's tolerances for a fit: the model's values carry the solver's error (about rtol), so
/// reductions of chi2 and steps far below the parameters' uncertainty are noise.
fn options(fit: &FitFile) -> lm::Options {
    // chi2 is converged well below what a profile or a second start can tell apart (1e-6 relative):
    // the step and gradient tests end the iterations where the model's own noise stops the reduction.
    lm::Options { max_iterations: fit.settings.max_iterations, ftol: 1e-10, xtol: 1e-6, gtol: 1e-6 }
}

/// One start of a multistart, and where it ended.
#[derive(Debug, Clone, serde::Serialize)]
pub struct Start {
    /// The start, in the parameters' own units.
    pub initial: Vec<f64>,
    /// Where it ended, in the parameters' own units.
    pub estimate: Vec<f64>,
    /// chi2 there.
    pub chi2: f64,
    /// Its trial steps.
    pub iterations: usize,
    /// "converged", or why it stopped.
    pub status: String,
}

/// What a fit found.
#[derive(Debug, Clone)]
pub struct Fit {
    /// The best start's outcome (internal variables).
    pub outcome: lm::Outcome,
    /// The best start's estimate, in the parameters' own units.
    pub estimate: Vec<f64>,
    /// The uncertainty and identifiability at the estimate.
    pub statistics: Statistics,
    /// Every start, in order.
    pub starts: Vec<Start>,
    /// Model runs made, over every start.
    pub runs: usize,
    /// How each parameter's Jacobian column was had, in the file's order.
    pub derivatives: Vec<Derivative>,
}

impl Fit {
    /// Whether the best start converged.
    pub fn converged(&self) -> bool {
        self.outcome.stop.converged()
    }
}

/// The internal starts: the file's, then a Latin hypercube over the bounds (in the internal
/// variables, so a log parameter is sampled evenly in its logarithm).
fn starts(fit: &FitFile) -> Vec<Vec<f64>> {
    let p = &fit.parameters;
    let first: Vec<f64> = p.iter().map(|p| p.internal(p.initial)).collect();
    let more = fit.settings.starts - 1;
    let sample = crate::sweep::spec::latin_hypercube(more, p.len(), fit.settings.seed);
    std::iter::once(first)
        .chain(sample.into_iter().map(|u| {
            u.iter()
                .zip(p)
                .map(|(x, p)| {
                    let (lo, hi) = (p.internal(p.bounds.0), p.internal(p.bounds.1));
                    lo + x * (hi - lo)
                })
                .collect()
        }))
        .collect()
}

/// The internal bounds of the parameters.
pub fn internal_bounds(fit: &FitFile) -> (Vec<f64>, Vec<f64>) {
    fit.parameters.iter().map(|p| (p.internal(p.bounds.0), p.internal(p.bounds.1))).unzip()
}

/// Fit the parameters: every start on the current thread pool, the best (converged first, then the
/// least chi2) wins.
pub fn fit(file: &FitFile) -> Fit {
    let evaluator = Evaluator::new(file);
    let (lo, hi) = internal_bounds(file);
    let options = options(file);
    let outcomes: Vec<lm::Outcome> =
        starts(file).par_iter().map(|u0| lm::minimise(&evaluator, u0, &lo, &hi, &options)).collect();
    let values = |u: &[f64]| -> Vec<f64> { u.iter().zip(&file.parameters).map(|(u, p)| p.value(*u)).collect() };
    let summary: Vec<Start> = outcomes
        .iter()
        .zip(starts(file))
        .map(|(o, u0)| Start {
            initial: values(&u0),
            estimate: values(&o.x),
            chi2: o.sum_of_squares,
            iterations: o.iterations,
            status: o.stop.describe(),
        })
        .collect();
    let best = outcomes
        .into_iter()
        .min_by(|a, b| {
            let key = |o: &lm::Outcome| {
                (!o.stop.converged(), if o.sum_of_squares.is_nan() { f64::INFINITY } else { o.sum_of_squares })
            };
            key(a).partial_cmp(&key(b)).unwrap_or(std::cmp::Ordering::Equal)
        })
        .expect("at least one start");
    let statistics = Statistics::at(file, &best);
    Fit {
        estimate: values(&best.x),
        outcome: best,
        statistics,
        starts: summary,
        runs: evaluator.runs(),
        derivatives: evaluator.derivatives.clone(),
    }
}

/// A profile likelihood of parameter `k`: chi2 re-optimised over the others at `points` values
/// across its 95% interval widened twice (within its bounds), each optimisation starting from its
/// neighbour's. Rows: (value, chi2, converged), in increasing value.
pub fn profile(file: &FitFile, best: &Fit, k: usize) -> (Vec<(f64, f64, bool)>, usize) {
    let evaluator = Evaluator::new(file);
    let (lo, hi) = internal_bounds(file);
    let options = options(file);
    let u_best = best.outcome.x[k];
    let half = 2.0 * 1.96 * best.statistics.internal_std_error[k];
    let half = if half.is_finite() && half > 0.0 { half } else { hi[k] - lo[k] };
    let (a, b) = ((u_best - half).max(lo[k]), (u_best + half).min(hi[k]));
    let n = file.settings.profile_points;
    let grid: Vec<f64> = (0..n).map(|i| a + (b - a) * i as f64 / (n - 1) as f64).collect();
    let split = grid.partition_point(|&u| u < u_best);
    let walk = |values: Vec<f64>| {
        let mut from = best.outcome.x.clone();
        let mut rows = Vec::new();
        for u in values {
            let (mut lo, mut hi) = (lo.clone(), hi.clone());
            (lo[k], hi[k]) = (u, u);
            from[k] = u;
            let o = lm::minimise(&evaluator, &from, &lo, &hi, &options);
            rows.push((file.parameters[k].value(u), o.sum_of_squares, o.stop.converged()));
            if o.sum_of_squares.is_finite() {
                from = o.x;
            }
        }
        rows
    };
    let (mut down, up) =
        rayon::join(|| walk(grid[..split].iter().rev().copied().collect()), || walk(grid[split..].to_vec()));
    down.reverse();
    down.extend(up);
    (down, evaluator.runs())
}
