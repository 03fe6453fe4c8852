//! Writing a run's results into its output folder: the CSVs and run.json, each atomically.

use crate::drive::{FailureKind, ModelRun, Results, RunOptions, Status};
use crate::scene::Scene;
use crate::table::{write_atomic_unsynced, Table};
use serde_json::{json, Value};
use std::path::{Path, PathBuf};

/// Why results could not be written.
#[derive(Debug, thiserror::Error)]
pub enum WriteError {
    /// The folder holds another scene's results and `force` was not given.
    #[error(
        "{} holds the results of another scene (\"{other}\"{}); choose another --out or pass --force to replace them",
        dir.display(),
        if differs.is_empty() { String::new() } else { format!(", different in {}", differs.join(", ")) }
    )]
    Occupied {
        /// The folder.
        dir: PathBuf,
        /// The name of the scene whose results it holds.
        other: String,
        /// The keys of the resolved content that differ.
        differs: Vec<String>,
    },
    /// Another run holds the folder's lock.
    #[error(
        "{} is being written by another tendon run{}; wait for it to end or choose another --out",
        dir.display(),
        pid.map_or_else(String::new, |p| format!(" (pid {p})"))
    )]
    Busy {
        /// The folder.
        dir: PathBuf,
        /// The lock holder's process, if known.
        pid: Option<u32>,
    },
    /// The folder cannot take a result set (not a folder, a mount point, holds other folders).
    #[error("cannot write results to {}: {why}", dir.display())]
    Unusable {
        /// The folder.
        dir: PathBuf,
        /// Why.
        why: String,
    },
    /// A file or folder could not be written.
    #[error("cannot write {}: {error}{}", path.display(), hint(error))]
    Io {
        /// The file or folder.
        path: PathBuf,
        /// Why.
        #[source]
        error: std::io::Error,
    },
}

/// The plain reason behind the I/O errors whose system message does not name it.
fn hint(error: &std::io::Error) -> &'static str {
    match error.kind() {
        std::io::ErrorKind::StorageFull => " (the disk is full)",
        std::io::ErrorKind::FileTooLarge => " (the file size limit, ulimit -f)",
        _ => "",
    }
}

/// Every failure to claim or write a result set is an output error (exit status 3), a busy or
/// occupied folder included: the scene itself was fine.
impl crate::exit::Classified for WriteError {
    fn class(&self) -> crate::exit::ErrorClass {
        crate::exit::ErrorClass::Output
    }
}

fn io(path: &Path) -> impl FnOnce(std::io::Error) -> WriteError + '_ {
    move |error| WriteError::Io { path: path.to_path_buf(), error }
}

/// FNV-1a, 64 bits: a stable hash of text (the same on every machine and version).
pub fn fnv1a(text: &str) -> u64 {
    text.bytes().fold(0xcbf29ce484222325, |h, b| (h ^ b as u64).wrapping_mul(0x100000001b3))
}

/// What a run's results depend on, resolved (after defaults and command-line overrides): the
/// models, material, load, mesh, solver and outputs, and whether it is a reference run (which writes
/// other columns), and the dense time courses the run `options` ask for. run.json records these
/// keys; not the file name, comments or figures.
pub fn scene_content(scene: &Scene, options: &RunOptions, reference: bool) -> Value {
    let m = &scene.material;
    let mut content = json!({
        "models": scene.models.iter().map(|m| m.name()).collect::<Vec<_>>(),
        "material": m,
        "load": scene.load.as_ref().map(|l| l.describe(m.e_f_gpa)),
        "mesh": {"cells": scene.cells},
        "solver": scene.solver,
        "output": {
            "times": scene.output.times,
            "fields": scene.output.fields.iter().map(|q| q.name()).collect::<Vec<_>>(),
            "probes": scene.output.probes,
            "probe_fields": scene.output.probe_fields.iter().map(|q| q.name()).collect::<Vec<_>>(),
            "averages": scene.output.averages,
            "steps": scene.output.steps,
            "boundary": scene.output.boundary,
            "U_sign": "U(Z,t) = -integral from Z to 1 of phi, so U <= 0 under tension and e_avg = -U(0,t)",
        },
    });
    // Only when asked for, so that other scenes keep their identity.
    if !scene.output.sensitivities.is_empty() {
        let parameters: Vec<Value> = scene
            .output
            .sensitivities
            .iter()
            .map(|s| json!({"path": s.path, "value": s.value, "step": s.step()}))
            .collect();
        content["output"]["sensitivities"] = json!(parameters);
    }
    // Only when present, so that a homogeneous scene keeps the identity it had before profiles existed.
    if !scene.heterogeneity.is_uniform() {
        content["heterogeneity"] = json!(scene.heterogeneity);
    }
    // The dense time courses a time-course figure asks for are outputs too: only when written, so
    // that other scenes keep their identity.
    if let Some(times) = crate::drive::figure_times(scene, options) {
        content["output"]["figure_times"] = json!(times.len());
    }
    if reference {
        content["reference"] = json!(true);
    }
    content
}

/// The names of the files a run of `scene` with `options` may write (a model whose columns a file
/// lacks does not write it), run.json included.
pub fn planned_files(scene: &Scene, options: &RunOptions) -> Vec<String> {
    let o = &scene.output;
    let dense = crate::drive::figure_times(scene, options).is_some();
    let kinds = [
        ("fields", !o.fields.is_empty()),
        ("probes", !o.probes.is_empty()),
        ("averages", o.averages),
        ("steps", o.steps),
        ("boundary", o.boundary),
        ("sensitivities", !o.sensitivities.is_empty() && !o.probes.is_empty()),
        ("boundary_sensitivities", !o.sensitivities.is_empty() && o.boundary),
        ("probes_dense", dense),
        ("averages_dense", dense),
        ("boundary_dense", dense),
    ];
    let mut names = vec!["run.json".to_string()];
    for model in &scene.models {
        names.extend(kinds.iter().filter(|k| k.1).map(|(kind, _)| format!("{}_{kind}.csv", model.file_prefix())));
    }
    names
}

/// The identity of a scene's results: the hash of its resolved content (16 hex digits), recorded
/// in run.json as `scene_hash`.
pub fn content_hash(content: &Value) -> String {
    format!("{:016x}", fnv1a(&content.to_string()))
}

/// The tables a model's run writes, with their file names (`FIB_probes.csv`, ...), in run.json's order.
fn model_tables(run: &ModelRun) -> Vec<(String, &Table)> {
    let prefix = run.model.file_prefix();
    let tables = run.tables();
    let dense = run.dense.iter().map(|(kind, table)| (*kind, Some(table)));
    tables
        .into_iter()
        .map(|(k, t)| (k, t.as_ref()))
        .chain(dense)
        .filter_map(|(kind, table)| Some((format!("{prefix}_{kind}.csv"), table?)))
        .collect()
}

/// run.json's content for the results of running `scene` with `options`, with `extra` (a JSON
/// object) merged in: what [`write_results_with`] writes beside the tables.
pub fn run_record(scene: &Scene, options: &RunOptions, results: &Results, extra: Value) -> Value {
    let models: Vec<Value> = results
        .models
        .iter()
        .map(|run| model_json(run, &model_tables(run).into_iter().map(|(name, _)| name).collect::<Vec<_>>()))
        .collect();
    let (runtime, headers) = crate::sundials::sundials_version();
    let mut run_json = scene_content(scene, options, extra.get("reference").is_some());
    let status = results.models.iter().map(|m| status_name(&m.status)).find(|s| *s != "completed");
    let more = json!({
        "scene": scene.name,
        "scene_hash": content_hash(&run_json),
        "status": status.unwrap_or("completed"),
        "tendon_version": env!("CARGO_PKG_VERSION"),
        "sundials": {"runtime": runtime, "headers": headers},
        "units": "non-dimensional: stresses over E_f, Z over L_0, t over L_0^2/(k_0 E_f); *_gpa keys in GPa",
        "models": models,
        "scenario": scene.source,
    });
    if let (Value::Object(more), Some(object)) = (more, run_json.as_object_mut()) {
        object.extend(more);
    }
    if let (Value::Object(extra), Some(object)) = (extra, run_json.as_object_mut()) {
        object.extend(extra);
    }
    run_json
}

fn model_json(run: &ModelRun, files: &[String]) -> Value {
    let mut v = json!({
        "name": run.model.name(),
        "status": status_name(&run.status),
        "phi_ss": run.phi_ss,
        "s_star_max": run.s_star_max,
        "wall_seconds": run.wall_seconds,
        "statistics": run.total,
        "volume_balance": run.volume_balance,
        "files": files,
    });
    // A load of many points is as many phases: those between the first and last few are summed.
    let (first, between, last) = super::report::phases_listed(&run.phases);
    v["phases"] = json!(first.iter().chain(last).collect::<Vec<_>>());
    if let Some((count, sum)) = between {
        v["phases_omitted"] = json!({"count": count, "after": first.len(), "sum": sum});
    }
    if let Some(counters) = &run.sensitivity_total {
        v["sensitivity_statistics"] = json!(counters);
    }
    if let Status::Failed { t_reached, error } = &run.status {
        v["t_reached"] = json!(t_reached);
        v["flag"] = json!(error.flag_name());
        v["message"] = json!(error.message(*t_reached));
        v["advice"] = json!(error.advice());
    }
    v
}

/// How a model's run ended, in run.json's words.
fn status_name(status: &Status) -> &'static str {
    match status {
        Status::Completed => "completed",
        Status::Failed { error, .. } if error.kind() == FailureKind::Interrupted => "interrupted",
        Status::Failed { .. } => "failed",
    }
}

/// Write every table of every model and run.json into `dir` (a [`super::ResultSet`]'s staging
/// folder, whose commit flushes them to the disk), the results of running `scene` with `options`;
/// returns the paths.
pub fn write_results(
    dir: &Path,
    scene: &Scene,
    options: &RunOptions,
    results: &Results,
) -> Result<Vec<PathBuf>, WriteError> {
    write_results_with(dir, scene, options, results, Value::Null)
}

/// As [`write_results`], with `extra` (a JSON object) merged into run.json.
pub fn write_results_with(
    dir: &Path,
    scene: &Scene,
    options: &RunOptions,
    results: &Results,
    extra: Value,
) -> Result<Vec<PathBuf>, WriteError> {
    let mut written = Vec::new();
    for run in &results.models {
        for (name, table) in model_tables(run) {
            let path = dir.join(&name);
            write_atomic_unsynced(&path, |w| table.to_csv(w)).map_err(io(&path))?;
            written.push(path);
        }
    }
    let run_json = run_record(scene, options, results, extra);
    let path = dir.join("run.json");
    write_atomic_unsynced(&path, |w| serde_json::to_writer_pretty(&mut *w, &run_json).map_err(std::io::Error::from))
        .map_err(io(&path))?;
    written.push(path);
    Ok(written)
}
