//! The model side of a fit: each experiment's scene run at the parameters' values, its observable
//! read from the run's own tables at the data times, the weighted residuals, and their Jacobian.

use super::dense::Matrix;
use super::lm::Problem;
use super::spec::{Experiment, FitFile, Observable, TIME_SCALE};
use rayon::prelude::*;
use std::sync::atomic::{AtomicUsize, Ordering};
use toml::Value;

/// Evaluates a fit file's model at internal parameter values; counts its runs.
pub struct Evaluator<'a> {
    pub file: &'a FitFile,
    runs: AtomicUsize,
    /// The finite-difference step in the internal variables.
    step: f64,
}

impl<'a> Evaluator<'a> {
    pub fn new(file: &'a FitFile) -> Self {
        let rtol = file.experiments.iter().map(|e| e.scene.solver.tolerances.rtol).fold(0.0, f64::max);
        // Central differences balance truncation (h^2) against the solver's error over h (rtol / h).
        Evaluator { file, runs: AtomicUsize::new(0), step: rtol.cbrt() }
    }

    /// Model runs so far.
    pub fn runs(&self) -> usize {
        self.runs.load(Ordering::Relaxed)
    }

    /// Seconds per unit of the scene's time at internal values `u` (1 without a time scale).
    pub fn time_scale(&self, u: &[f64]) -> f64 {
        let fitted = self.file.parameters.iter().zip(u).find(|(p, _)| p.path == TIME_SCALE);
        fitted.map(|(p, u)| p.value(*u)).or(self.file.settings.time_scale).unwrap_or(1.0)
    }

    /// The observable of `experiment` at the data-unit `times` (its data times when `None`), with
    /// the parameters at internal values `u`; a scene that refuses the values or a failed run is an
    /// error, in words.
    pub fn simulate(&self, experiment: &Experiment, u: &[f64], times: Option<&[f64]>) -> Result<Vec<f64>, String> {
        let scale = self.time_scale(u);
        let model_times: Vec<f64> = times.unwrap_or(&experiment.t).iter().map(|t| t / scale).collect();
        let mut unique = model_times.clone();
        unique.sort_by(f64::total_cmp);
        unique.dedup();
        let mut values: Vec<(&str, Value)> = self
            .file
            .parameters
            .iter()
            .zip(u)
            .filter(|(p, _)| p.path != TIME_SCALE)
            .map(|(p, u)| (p.path.as_str(), Value::Float(p.value(*u))))
            .collect();
        values.push(("output.times", Value::Array(unique.iter().map(|t| Value::Float(*t)).collect())));
        let scene = experiment.scene.replace(&values).map_err(|e| e.to_string())?;
        self.runs.fetch_add(1, Ordering::Relaxed);
        let run = crate::drive::run_model(&scene, experiment.model, &crate::drive::RunOptions::default());
        if let crate::drive::Status::Failed { t_reached, error } = &run.status {
            return Err(error.report(experiment.model.name(), *t_reached));
        }
        let (table, column) = match &experiment.observable {
            Observable::Boundary(column) => (run.boundary.as_ref(), *column),
            Observable::Field { quantity, .. } => (run.probes.as_ref(), quantity.name()),
        };
        let values = table.and_then(|t| t.column(column)).filter(|v| v.len() == unique.len());
        let values = values.ok_or_else(|| format!("the run did not record {column} at the data times"))?;
        Ok(model_times
            .iter()
            .map(|t| values[unique.binary_search_by(|x| x.total_cmp(t)).expect("every time is listed")])
            .collect())
    }

    /// The weighted residuals (model - data) / sigma of every experiment, in order.
    pub fn residuals_at(&self, u: &[f64]) -> Result<Vec<f64>, String> {
        let parts: Result<Vec<Vec<f64>>, String> = self
            .file
            .experiments
            .par_iter()
            .map(|e| {
                let model = self.simulate(e, u, None)?;
                Ok(model.iter().zip(&e.data).zip(&e.sigma).map(|((m, d), s)| (m - d) / s).collect())
            })
            .collect();
        Ok(parts?.concat())
    }
}

impl Problem for Evaluator<'_> {
    fn residuals(&self, u: &[f64]) -> Option<Vec<f64>> {
        self.residuals_at(u).ok()
    }

    fn jacobian(&self, u: &[f64], r: &[f64]) -> Option<Matrix> {
        jacobian(self, u, r).ok()
    }
}

/// The Jacobian of the weighted residuals in the internal variables at `u` (residuals `r`), by
/// central differences of whole runs with the step in each variable kept within its bounds (one-sided
/// at a bound). The one place that knows how derivatives are had.
pub fn jacobian(ev: &Evaluator, u: &[f64], r: &[f64]) -> Result<Matrix, String> {
    let (lo, hi) = super::internal_bounds(ev.file);
    let points: Vec<(usize, f64)> =
        (0..u.len()).flat_map(|j| [(j, (u[j] - ev.step).max(lo[j])), (j, (u[j] + ev.step).min(hi[j]))]).collect();
    let evaluated: Result<Vec<Vec<f64>>, String> = points
        .par_iter()
        .map(|&(j, x)| {
            if x == u[j] {
                return Ok(r.to_vec());
            }
            let mut at = u.to_vec();
            at[j] = x;
            ev.residuals_at(&at)
        })
        .collect();
    let evaluated = evaluated?;
    let columns: Vec<Vec<f64>> = (0..u.len())
        .map(|j| {
            let (down, up) = (&evaluated[2 * j], &evaluated[2 * j + 1]);
            let h = points[2 * j + 1].1 - points[2 * j].1;
            up.iter().zip(down).map(|(a, b)| (a - b) / h).collect()
        })
        .collect();
    Ok(Matrix::from_columns(&columns))
}
