//! A fit's outputs, as one result set: fit.json (the estimates, their uncertainty and
//! identifiability, and the files of the set), fit.csv (data, model and residual per point),
//! profile.csv (a profile likelihood, when asked) and a figure per experiment.

use super::model::Evaluator;
use super::{Fit, FitFile};
use crate::output::WriteError;
use crate::table::write_atomic_unsynced;
use serde_json::{json, Value};
use std::path::{Path, PathBuf};

/// What a fit's results depend on: the fit file, its scenes and data, the profile asked for.
pub fn content(file: &FitFile, profile: Option<&str>) -> Value {
    json!({
        "fit": file.source,
        "experiments": file.experiments.iter().map(|e| json!({
            "name": e.name,
            "scene": e.scene.source,
            "t": e.t,
            "data": e.data,
            "sigma": e.sigma,
        })).collect::<Vec<_>>(),
        "profile": profile,
        "tendon_version": env!("CARGO_PKG_VERSION"),
    })
}

/// The files a fit may write (figures aside: their folder keeps its own list).
pub fn planned_files(profile: bool) -> Vec<String> {
    let mut names = vec!["fit.json".to_string(), "fit.csv".to_string()];
    if profile {
        names.push("profile.csv".into());
    }
    names
}

fn io(path: &Path) -> impl FnOnce(std::io::Error) -> WriteError + '_ {
    move |error| WriteError::Io { path: path.to_path_buf(), error }
}

/// Write rows of text cells as CSV at `path` in a result set's staging folder (its commit flushes
/// them), atomically.
fn write_rows(path: &Path, header: &[&str], rows: &[Vec<String>]) -> Result<(), WriteError> {
    write_atomic_unsynced(path, |w| {
        let mut csv = csv::Writer::from_writer(w);
        csv.write_record(header).map_err(std::io::Error::other)?;
        for row in rows {
            csv.write_record(row).map_err(std::io::Error::other)?;
        }
        csv.flush()
    })
    .map_err(io(path))
}

/// The model values at the data of each experiment, from the best start's residuals.
fn model_values(file: &FitFile, fit: &Fit) -> Vec<Vec<f64>> {
    let mut at = 0;
    file.experiments
        .iter()
        .map(|e| {
            let r = fit.outcome.residuals.get(at..at + e.t.len());
            at += e.t.len();
            match r {
                Some(r) => r.iter().zip(&e.data).zip(&e.sigma).map(|((r, d), s)| d + r * s).collect(),
                None => vec![f64::NAN; e.t.len()],
            }
        })
        .collect()
}

/// fit.json as a value: status, parameters, correlation, singular values, identifiability, chi2.
pub fn fit_json(file: &FitFile, fit: &Fit, files: &[String], hash: &str, extra: Value) -> Value {
    let s = &fit.statistics;
    let mut parameters = serde_json::Map::new();
    for (k, p) in file.parameters.iter().enumerate() {
        parameters.insert(
            p.path.clone(),
            json!({
                "estimate": fit.estimate[k],
                "std_error": s.std_error[k],
                "ci95": [s.ci95[k].0, s.ci95[k].1],
                "initial": p.initial,
                "bounds": [p.bounds.0, p.bounds.1],
                "scale": p.scale,
                "jacobian": fit.derivatives[k],
            }),
        );
    }
    let mut v = json!({
        "status": fit.outcome.stop.describe(),
        "parameters": parameters,
        "correlation": s.correlation,
        "singular_values": s.singular_values,
        "unidentifiable": s.unidentifiable,
        "chi2": s.chi2,
        "dof": s.dof,
        "iterations": fit.outcome.iterations,
        "runs": fit.runs,
        "starts": fit.starts,
        "fit_file": file.file.display().to_string(),
        "fit_hash": hash,
        "tendon_version": env!("CARGO_PKG_VERSION"),
        "notes": "std_error from the covariance sigma^2 (J^T J)^-1 at the optimum; ci95 = estimate -+ 1.96 std_error in the parameter's scale (multiplicative for log); Jacobian per parameter as its `jacobian` says: from the forward sensitivities of one run per experiment, or by central differences",
        "files": files,
    });
    if let (Value::Object(extra), Some(object)) = (extra, v.as_object_mut()) {
        object.extend(extra);
    }
    v
}

/// A profile likelihood: the parameter's path and its rows (value, chi2, converged).
pub type Profile<'a> = (&'a str, &'a [(f64, f64, bool)]);

/// Write fit.csv, profile.csv (with `profile`: the path and its rows), then fit.json listing them,
/// into `dir` (a result set's staging folder).
pub fn write(
    dir: &Path,
    file: &FitFile,
    fit: &Fit,
    profile: Option<Profile>,
    hash: &str,
    extra: Value,
) -> Result<Vec<PathBuf>, WriteError> {
    let mut files = vec!["fit.csv".to_string()];
    let models = model_values(file, fit);
    let rows: Vec<Vec<String>> = file
        .experiments
        .iter()
        .zip(&models)
        .flat_map(|(e, m)| {
            (0..e.t.len()).map(move |i| {
                vec![
                    e.name.clone(),
                    format!("{:?}", e.t[i]),
                    format!("{:?}", e.data[i]),
                    format!("{:?}", m[i]),
                    format!("{:?}", e.data[i] - m[i]),
                ]
            })
        })
        .collect();
    write_rows(&dir.join("fit.csv"), &["experiment", "t", "data", "model", "residual"], &rows)?;
    if let Some((path, rows)) = profile {
        let rows: Vec<Vec<String>> =
            rows.iter().map(|(v, c, ok)| vec![format!("{v:?}"), format!("{c:?}"), ok.to_string()]).collect();
        write_rows(&dir.join("profile.csv"), &[path, "chi2", "converged"], &rows)?;
        files.push("profile.csv".into());
    }
    files.insert(0, "fit.json".into());
    let json = fit_json(file, fit, &files, hash, extra);
    let path = dir.join("fit.json");
    write_atomic_unsynced(&path, |w| serde_json::to_writer_pretty(&mut *w, &json).map_err(std::io::Error::from))
        .map_err(io(&path))?;
    Ok(files.iter().map(|f| dir.join(f)).collect())
}

/// A figure per experiment into `dir/figures/` (a committed fit's folder, as `tendon run` draws
/// after its commit): the data, the fitted model along the run (201 times over the data's span),
/// the weighted residuals. Returns the figures' paths.
pub fn draw(dir: &Path, file: &FitFile, fit: &Fit, format: crate::plot::Format) -> Result<Vec<PathBuf>, WriteError> {
    let models = model_values(file, fit);
    let figures = dir.join("figures");
    std::fs::create_dir_all(&figures).map_err(io(&figures))?;
    let evaluator = Evaluator::new(file);
    let unit = if file.has_time_scale() { "t [s]" } else { "t" };
    let mut names = Vec::new();
    for (e, model) in file.experiments.iter().zip(&models) {
        let last = e.t.iter().copied().fold(0.0, f64::max);
        let times: Vec<f64> = (0..=200).map(|i| last * i as f64 / 200.0).collect();
        // Without the curve (a failed run) the figure keeps the model at the data.
        let curve = evaluator.simulate(e, &fit.outcome.x, Some(&times)).map(|v| times.iter().copied().zip(v).collect());
        let curve: Vec<(f64, f64)> = curve.unwrap_or_else(|_| e.t.iter().copied().zip(model.iter().copied()).collect());
        let data: Vec<(f64, f64)> = e.t.iter().copied().zip(e.data.iter().copied()).collect();
        let residuals: Vec<(f64, f64)> =
            (0..e.t.len()).map(|i| (e.t[i], (e.data[i] - model[i]) / e.sigma[i])).collect();
        let name = format!("{}.{}", e.name, format.extension());
        let path = figures.join(&name);
        let title = format!("{}: {}", e.name, e.observable_name);
        let curves = crate::plot::FitCurves {
            title: &title,
            x_label: unit,
            y_label: &e.observable_name,
            data: &data,
            model: &curve,
            residuals: &residuals,
        };
        crate::plot::fit_figure(&path, format, &curves)
            .map_err(|e| WriteError::Io { path: path.clone(), error: std::io::Error::other(e.to_string()) })?;
        names.push(name);
    }
    crate::output::record_drawn(&figures, &names).map_err(io(&figures))?;
    Ok(names.iter().map(|n| figures.join(n)).collect())
}
