//! The model side of a fit: each experiment's scene run at the parameters' values, its observable
//! read from the run's own tables at the data times, the weighted residuals, and their Jacobian.

use super::dense::Matrix;
use super::lm::{Accuracy, Problem};
use super::spec::{Experiment, FitFile, Observable, TIME_SCALE};
use rayon::prelude::*;
use std::sync::atomic::{AtomicUsize, Ordering};
use toml::Value;

/// How a parameter's column of the Jacobian is had.
#[derive(Debug, Clone, Copy, PartialEq, Eq, serde::Serialize)]
#[serde(rename_all = "lowercase")]
pub enum Derivative {
    /// From the run's forward sensitivities (`[output] sensitivities`): one run per experiment.
    Sensitivities,
    /// By central differences: of whole runs, or for `time_scale` of the run's own observable at
    /// the data times mapped through the perturbed scales (the scene does not depend on it).
    Differences,
}

/// Evaluates a fit file's model at internal parameter values; counts its runs.
pub struct Evaluator<'a> {
    /// The fit file whose model this evaluates.
    pub file: &'a FitFile,
    runs: AtomicUsize,
    /// The finite-difference step in the internal variables.
    step: f64,
    /// How each parameter's Jacobian column is had, in the file's order.
    pub derivatives: Vec<Derivative>,
}

/// One run of an experiment: its observable at the asked model times, and the observable's
/// derivative with respect to each asked sensitivity parameter (per unit of the parameter).
struct Recorded {
    values: Vec<f64>,
    derivatives: Vec<Vec<f64>>,
}

impl<'a> Evaluator<'a> {
    /// The evaluator of `file`; a parameter's Jacobian column comes from sensitivities when every
    /// experiment's scene accepts it in `[output] sensitivities` at the start, else by differences.
    pub fn new(file: &'a FitFile) -> Self {
        let rtol = file.experiments.iter().map(|e| e.scene.solver.tolerances.rtol).fold(0.0, f64::max);
        let accepted = |path: &str| {
            path != TIME_SCALE
                && file.experiments.iter().all(|e| {
                    let list = Value::Array(vec![Value::String(path.into())]);
                    e.scene.replace(&[("output.sensitivities", list)]).is_ok()
                })
        };
        let derivatives = file
            .parameters
            .iter()
            .map(|p| if accepted(&p.path) { Derivative::Sensitivities } else { Derivative::Differences })
            .collect();
        // Central differences balance truncation (h^2) against the solver's error over h (rtol / h).
        Evaluator { file, runs: AtomicUsize::new(0), step: rtol.cbrt(), derivatives }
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
        Ok(self.record(experiment, u, &model_times, &[], Accuracy::Final)?.values)
    }

    /// Run `experiment` at internal values `u`, recording its observable at the scene's `model_times`
    /// and, for each of `sensitivities` (parameter paths), its derivative: outside the error test
    /// for a steering Jacobian (the plain run's steps), as the scene says for a final one.
    fn record(
        &self,
        experiment: &Experiment,
        u: &[f64],
        model_times: &[f64],
        sensitivities: &[&str],
        accuracy: Accuracy,
    ) -> Result<Recorded, String> {
        let mut unique = model_times.to_vec();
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
        if !sensitivities.is_empty() {
            let list = sensitivities.iter().map(|p| Value::String(p.to_string())).collect();
            values.push(("output.sensitivities", Value::Array(list)));
            if accuracy == Accuracy::Steering {
                values.push(("solver.sensitivity_error_control", Value::Boolean(false)));
            }
        }
        let scene = experiment.scene.replace(&values).map_err(|e| e.to_string())?;
        self.runs.fetch_add(1, Ordering::Relaxed);
        let run = crate::drive::run_model(&scene, experiment.model, &crate::drive::RunOptions::default());
        if let crate::drive::Status::Failed { t_reached, error } = &run.status {
            return Err(error.report(experiment.model.name(), *t_reached));
        }
        let (table, derivative_table, column) = match &experiment.observable {
            Observable::Boundary(column) => (run.boundary.as_ref(), run.boundary_sensitivities.as_ref(), *column),
            Observable::Field { quantity, .. } => (run.probes.as_ref(), run.sensitivities.as_ref(), quantity.name()),
        };
        let at_times = |v: &[f64]| -> Vec<f64> {
            model_times
                .iter()
                .map(|t| v[unique.binary_search_by(|x| x.total_cmp(t)).expect("every time is listed")])
                .collect()
        };
        let values = table.and_then(|t| t.column(column)).filter(|v| v.len() == unique.len());
        let values = values.ok_or_else(|| format!("the run did not record {column} at the data times"))?;
        let derivatives = sensitivities
            .iter()
            .map(|path| {
                let block = derivative_table.and_then(|t| {
                    let labels = t.text("parameter")?;
                    let d = t.column(&format!("d{column}"))?;
                    let rows: Vec<f64> = labels.iter().zip(d).filter(|(l, _)| l == path).map(|(_, d)| *d).collect();
                    Some(rows).filter(|r| r.len() == unique.len())
                });
                let block =
                    block.ok_or_else(|| format!("the run did not record d{column}/d{path} at the data times"))?;
                Ok(at_times(&block))
            })
            .collect::<Result<Vec<_>, String>>()?;
        Ok(Recorded { values: at_times(values), derivatives })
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

    fn jacobian(&self, u: &[f64], r: &[f64], accuracy: Accuracy) -> Option<(Matrix, Accuracy)> {
        // Without sensitivities in the error test, a steering Jacobian is the final one.
        let controlled = self.derivatives.contains(&Derivative::Sensitivities)
            && self.file.experiments.iter().any(|e| e.scene.solver.sensitivity_error_control());
        let accuracy = if controlled { accuracy } else { Accuracy::Final };
        Some((jacobian(self, u, r, accuracy).ok()?, accuracy))
    }
}

/// The Jacobian of the weighted residuals in the internal variables at `u` (residuals `r`). The
/// one place that knows how derivatives are had: the columns of [`Derivative::Sensitivities`]
/// parameters from one run per experiment with `[output] sensitivities` (chain rule: per unit of
/// the parameter, times dp/du, over sigma); in the same run, `time_scale`'s from the observable at
/// the data times mapped through the perturbed scales; the others' by central differences of whole
/// runs. Every step in an internal variable is kept within its bounds (one-sided at a bound). A
/// [`Accuracy::Steering`] Jacobian takes the sensitivities out of the runs' error test.
pub fn jacobian(ev: &Evaluator, u: &[f64], r: &[f64], accuracy: Accuracy) -> Result<Matrix, String> {
    let (lo, hi) = super::internal_bounds(ev.file);
    let parameters = &ev.file.parameters;
    let bracket = |j: usize| ((u[j] - ev.step).max(lo[j]), (u[j] + ev.step).min(hi[j]));
    let time_scale = parameters.iter().position(|p| p.path == TIME_SCALE);
    let sensed: Vec<usize> = (0..u.len()).filter(|&j| ev.derivatives[j] == Derivative::Sensitivities).collect();
    let differenced: Vec<usize> =
        (0..u.len()).filter(|&j| j != time_scale.unwrap_or(usize::MAX)).filter(|j| !sensed.contains(j)).collect();
    let from_differences = || -> Result<Vec<Vec<f64>>, String> {
        let points: Vec<(usize, f64)> =
            differenced.iter().flat_map(|&j| [(j, bracket(j).0), (j, bracket(j).1)]).collect();
        let evaluated: Vec<Vec<f64>> = points
            .par_iter()
            .map(|&(j, x)| {
                if x == u[j] {
                    return Ok(r.to_vec());
                }
                let mut at = u.to_vec();
                at[j] = x;
                ev.residuals_at(&at)
            })
            .collect::<Result<_, String>>()?;
        Ok(evaluated
            .chunks(2)
            .zip(points.chunks(2))
            .map(|(pair, at)| pair[1].iter().zip(&pair[0]).map(|(a, b)| (a - b) / (at[1].1 - at[0].1)).collect())
            .collect())
    };
    // Per experiment: the sensitivity columns, then time_scale's, over that experiment's data.
    let from_one_run = || -> Result<Vec<Vec<Vec<f64>>>, String> {
        if sensed.is_empty() && time_scale.is_none() {
            return Ok(Vec::new());
        }
        let paths: Vec<&str> = sensed.iter().map(|&j| parameters[j].path.as_str()).collect();
        let scale = ev.time_scale(u);
        ev.file
            .experiments
            .par_iter()
            .map(|e| {
                let m = e.t.len();
                let mut times: Vec<f64> = e.t.iter().map(|t| t / scale).collect();
                let scales = time_scale.map(|j| {
                    let (a, b) = bracket(j);
                    (a, b, parameters[j].value(a), parameters[j].value(b))
                });
                if let Some((_, _, down, up)) = scales {
                    times.extend(e.t.iter().map(|t| t / down).chain(e.t.iter().map(|t| t / up)));
                }
                let recorded = ev.record(e, u, &times, &paths, accuracy)?;
                let mut columns: Vec<Vec<f64>> = sensed
                    .iter()
                    .zip(&recorded.derivatives)
                    .map(|(&j, d)| {
                        let dp_du = parameters[j].derivative(u[j]);
                        d[..m].iter().zip(&e.sigma).map(|(d, s)| d * dp_du / s).collect()
                    })
                    .collect();
                if let Some((a, b, _, _)) = scales {
                    let (down, up) = (&recorded.values[m..2 * m], &recorded.values[2 * m..]);
                    columns.push(
                        up.iter().zip(down).zip(&e.sigma).map(|((y1, y0), s)| (y1 - y0) / ((b - a) * s)).collect(),
                    );
                }
                Ok(columns)
            })
            .collect()
    };
    let (differences, one_run) = rayon::join(from_differences, from_one_run);
    let (differences, one_run) = (differences?, one_run?);
    let mut columns = vec![Vec::new(); u.len()];
    for (&j, column) in differenced.iter().zip(differences) {
        columns[j] = column;
    }
    for experiment in one_run {
        for (&j, part) in sensed.iter().chain(time_scale.as_ref()).zip(experiment) {
            columns[j].extend(part);
        }
    }
    Ok(Matrix::from_columns(&columns))
}
