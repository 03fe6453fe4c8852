//! Running a sweep's scenes on a thread pool, resumably, and writing its tables; merging shards.
//!
//! Each scene's outcome is stored as `DIR/results/<hash>.json`, keyed by the hash of the scene's
//! resolved text, its metrics, the output mode and the tool version: a rerun (after a crash, a
//! cancelled job, with scenes added) runs only the scenes whose outcome is missing. A shard writes
//! `DIR/shards/shard-K-of-N.{csv,json}`, a whole run `DIR/sweep.{csv,json}`; no two shards write one
//! file.

use super::metrics::{evaluate, metrics_scene};
use super::tables::{failures, write_table};
use super::{Shard, Sweep};
use crate::table::{write_atomic, write_atomic_unsynced};
use rayon::prelude::*;
use serde::{Deserialize, Serialize};
use serde_json::Value as Json;
use std::path::{Path, PathBuf};
use std::sync::Mutex;
use std::time::Instant;

/// How to run a sweep.
#[derive(Debug, Clone)]
pub struct Options {
    /// The output folder.
    pub out: PathBuf,
    /// Scenes run at once.
    pub jobs: usize,
    /// The shard this run takes, if sharded.
    pub shard: Option<Shard>,
    /// Also write each scene's usual output folder under `DIR/scenes/<index>/`.
    pub keep_all: bool,
    /// Draw a progress bar (on a terminal only).
    pub progress: bool,
    /// Once set, no scene starts and those running stop; their outcomes are not stored, so a rerun
    /// runs them.
    pub cancel: crate::drive::Cancel,
}

/// One scene's outcome as stored in `results/<hash>.json`.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
struct Outcome {
    hash: String,
    status: String,
    #[serde(default, skip_serializing_if = "Option::is_none")]
    message: Option<String>,
    steps: u64,
    wall_seconds: f64,
    /// Seconds inside the solver's phases; in the rest of the runs (making and freeing the
    /// integrators, samplers and tables); in choosing the outputs and reducing them to the metrics.
    solve_seconds: f64,
    setup_seconds: f64,
    metrics_seconds: f64,
    metrics: Vec<Option<f64>>,
}

/// A row of `sweep.csv`.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct Row {
    /// The scene's index in the expansion.
    pub index: usize,
    /// Its content hash.
    pub hash: String,
    /// Its varied values, in column order.
    pub values: Vec<Json>,
    /// `completed` or `failed`.
    pub status: String,
    /// Why it failed.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub message: Option<String>,
    /// Internal steps.
    pub steps: u64,
    /// Wall time, seconds.
    pub wall_seconds: f64,
    /// The metrics, in order (`None` where not defined).
    pub metrics: Vec<Option<f64>>,
}

/// A scene as expanded: its index, content hash and varied values by path.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct SceneEntry {
    /// The scene's index.
    pub index: usize,
    /// Its content hash.
    pub hash: String,
    /// Its varied values by key path.
    pub values: serde_json::Map<String, Json>,
}

/// `sweep.json` (or a shard's json): what was expanded, what ran, what failed and why.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct Report {
    /// The version that ran it.
    pub tendon_version: String,
    /// The sweep file.
    pub sweep_file: String,
    /// The base scenario.
    pub base: String,
    /// Hash of the expanded sweep (every scene's hash, the columns and the metrics): shards of one
    /// sweep share it.
    pub plan: String,
    /// The varied keys.
    pub columns: Vec<String>,
    /// The metrics' names.
    pub metrics: Vec<String>,
    /// Which scenes' folders were kept.
    pub keep: String,
    /// The shard, for a shard's report.
    pub shard: Option<Shard>,
    /// Every scene expanded.
    pub scenes: Vec<SceneEntry>,
    /// The rows run.
    pub rows: Vec<Row>,
    /// The failures, with their reports.
    pub failures: Vec<Json>,
    /// The scenes not run (a shard's others, or cut off).
    pub missing: Vec<usize>,
    /// The sweep file's `[plot]` table as TOML (`tendon plot` on the folder draws with it).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub plot: Option<String>,
}

/// Counts and times of a run, for its summary line and the benchmark.
#[derive(Debug, Clone, Default, PartialEq)]
pub struct Summary {
    /// Rows in all.
    pub rows: usize,
    /// Scenes run now.
    pub ran: usize,
    /// Scenes whose outcome was reused.
    pub reused: usize,
    /// Scenes that failed.
    pub failed: usize,
    /// Scenes missing.
    pub missing: usize,
    /// Wall time, seconds.
    pub wall_seconds: f64,
    /// Sums over the scenes run now.
    pub solve_seconds: f64,
    /// In the rest of the runs (making and freeing the integrators, samplers and tables).
    pub setup_seconds: f64,
    /// In choosing the outputs and reducing them to the metrics.
    pub metrics_seconds: f64,
    /// Writing the outcome files.
    pub write_seconds: f64,
}

/// Why a sweep's results could not be written or read: a failed write, a folder that holds other
/// results or missing threads are output errors (exit status 3); shards that cannot be merged are
/// bad input (exit status 2).
#[derive(Debug, thiserror::Error)]
pub enum RunError {
    /// A file could not be written.
    #[error("cannot write {}: {source}", path.display())]
    Write {
        /// The file.
        path: PathBuf,
        /// Why.
        source: std::io::Error,
    },
    /// A folder could not be made.
    #[error("cannot create {}: {source}", dir.display())]
    Create {
        /// The folder.
        dir: PathBuf,
        /// Why.
        source: std::io::Error,
    },
    /// The thread pool could not be started.
    #[error("cannot start {jobs} threads: {source}")]
    Threads {
        /// The threads asked for.
        jobs: usize,
        /// Why.
        source: rayon::ThreadPoolBuildError,
    },
    /// The output folder holds results that are not this sweep's.
    #[error("{0}")]
    Occupied(String),
    /// The shards folder cannot be read.
    #[error("{}: no shards to merge ({source})", dir.display())]
    NoShards {
        /// The folder.
        dir: PathBuf,
        /// Why.
        source: std::io::Error,
    },
    /// A shard's report cannot be read.
    #[error("{}: {source}", path.display())]
    Unreadable {
        /// The file.
        path: PathBuf,
        /// Why.
        source: std::io::Error,
    },
    /// A file that is not a shard's report.
    #[error("{}: not a shard's report: {source}", path.display())]
    NotAReport {
        /// The file.
        path: PathBuf,
        /// Why.
        source: serde_json::Error,
    },
    /// No shard reports, or shards of different sweeps.
    #[error("{0}")]
    Unmergeable(String),
}

impl crate::exit::Classified for RunError {
    fn class(&self) -> crate::exit::ErrorClass {
        match self {
            RunError::Write { .. } | RunError::Create { .. } | RunError::Threads { .. } | RunError::Occupied(_) => {
                crate::exit::ErrorClass::Output
            }
            RunError::NoShards { .. }
            | RunError::Unreadable { .. }
            | RunError::NotAReport { .. }
            | RunError::Unmergeable(_) => crate::exit::ErrorClass::Input,
        }
    }
}

fn hex(text: &str) -> String {
    format!("{:016x}", crate::output::fnv1a(text))
}

/// The key of a scene's outcome: everything that decides it (the scene's resolved content as a
/// result set identifies it, the metrics, the output mode and the tool version).
fn scene_hash(sweep: &Sweep, planned: &super::Planned, keep_all: bool) -> String {
    crate::output::content_hash(&serde_json::json!({
        "scene": crate::output::scene_content(&planned.scene, &planned.options, false),
        "metrics": format!("{:?}", sweep.metrics),
        "keep": keep_all,
        "tendon_version": env!("CARGO_PKG_VERSION"),
    }))
}

/// The folder of a scene's usual output under `--keep all`.
pub fn scene_dir(out: &Path, index: usize) -> PathBuf {
    out.join("scenes").join(index.to_string())
}

/// `write_results` reads SUNDIALS' version from a static buffer: one thread at a time.
static VERSION_READ: Mutex<()> = Mutex::new(());

/// Whether a run of the scene was stopped by the cancellation handle.
fn interrupted(results: &crate::drive::Results) -> bool {
    results.models.iter().any(|m| {
        matches!(&m.status, crate::drive::Status::Failed { error, .. } if error.kind() == crate::drive::FailureKind::Interrupted)
    })
}

/// Run one scene's metrics (and, with `keep`, its usual output into those folders); `None` when
/// `cancel` stopped it.
fn run_scene(
    sweep: &Sweep,
    planned: &super::Planned,
    hash: &str,
    keep: &[PathBuf],
    cancel: &crate::drive::Cancel,
) -> Option<Outcome> {
    let started = Instant::now();
    let (scene, grid) = metrics_scene(&planned.scene, &sweep.metrics);
    let choosing = started.elapsed().as_secs_f64();
    let running = Instant::now();
    let results =
        crate::drive::run_with(&scene, &crate::drive::RunOptions { cancel: cancel.clone(), ..Default::default() });
    if interrupted(&results) {
        return None;
    }
    let solve: f64 = results.models.iter().flat_map(|m| &m.phases).map(|p| p.wall_seconds).sum();
    let setup = running.elapsed().as_secs_f64() - solve;
    let mut message = results.models.iter().find_map(|m| match &m.status {
        crate::drive::Status::Failed { t_reached, error } => Some(error.report(m.model.name(), *t_reached)),
        crate::drive::Status::Completed => None,
    });
    let reducing = Instant::now();
    let metrics = evaluate(&sweep.metrics, &scene, &results, &grid);
    let metrics_seconds = choosing + reducing.elapsed().as_secs_f64();
    if message.is_none() && !keep.is_empty() {
        let full = crate::drive::run_with(
            &planned.scene,
            &crate::drive::RunOptions { cancel: cancel.clone(), ..planned.options.clone() },
        );
        if interrupted(&full) {
            return None;
        }
        let content = crate::output::scene_content(&planned.scene, &planned.options, false);
        let hash = crate::output::content_hash(&content);
        let writes = crate::output::planned_files(&planned.scene, &planned.options);
        let mut kept = Vec::new();
        for dir in keep {
            let _one = VERSION_READ.lock().unwrap_or_else(|e| e.into_inner());
            let written = crate::output::ResultSet::claim(dir, &content, &hash, &writes, false).and_then(|mut set| {
                crate::output::write_results(set.staging(), &planned.scene, &planned.options, &full)?;
                set.commit(full.completed())
            });
            match written {
                Ok(place) => kept.push(place),
                Err(e) => message = Some(format!("cannot keep the scene's output: {e}")),
            }
        }
        if !full.completed() {
            let place = kept.first().map_or_else(|| keep[0].display().to_string(), |p| p.display().to_string());
            message = Some(format!("the full run did not complete; what was computed is in {place}"));
        }
    }
    Some(Outcome {
        hash: hash.to_string(),
        status: if message.is_none() { "completed" } else { "failed" }.into(),
        message,
        steps: results.models.iter().map(|m| m.total.steps).sum(),
        wall_seconds: started.elapsed().as_secs_f64(),
        solve_seconds: solve,
        setup_seconds: setup,
        metrics_seconds,
        metrics,
    })
}

fn read_outcome(path: &Path, hash: &str) -> Option<Outcome> {
    let outcome: Outcome = serde_json::from_str(&std::fs::read_to_string(path).ok()?).ok()?;
    (outcome.hash == hash).then_some(outcome)
}

/// A scene's outcome, a cache: unsynced (a torn file does not parse, and its scene reruns).
fn write_outcome(path: &Path, outcome: &Outcome) -> Result<(), RunError> {
    write_atomic_unsynced(path, |w| serde_json::to_writer_pretty(&mut *w, outcome).map_err(std::io::Error::other))
        .map_err(|source| RunError::Write { path: path.to_path_buf(), source })
}

pub(super) fn write_json(path: &Path, value: &impl Serialize) -> Result<(), RunError> {
    write_atomic(path, |w| serde_json::to_writer_pretty(&mut *w, value).map_err(std::io::Error::other))
        .map_err(|source| RunError::Write { path: path.to_path_buf(), source })
}

fn create(dir: &Path) -> Result<(), RunError> {
    std::fs::create_dir_all(dir).map_err(|source| RunError::Create { dir: dir.to_path_buf(), source })
}

fn progress_bar(len: usize, show: bool) -> indicatif::ProgressBar {
    if !show {
        return indicatif::ProgressBar::hidden();
    }
    let bar = indicatif::ProgressBar::new(len as u64);
    if let Ok(style) = indicatif::ProgressStyle::with_template(
        "{bar:40} {pos}/{len} scenes, {msg} failed, {elapsed} elapsed, about {eta} left",
    ) {
        bar.set_style(style);
    }
    bar.set_message("0");
    bar
}

/// Refuse a folder that holds a scene's results or another sweep's (by its sweep file): their tables
/// would be overwritten.
fn claim(dir: &Path, sweep: &Sweep) -> Result<(), RunError> {
    if dir.join("run.json").exists() {
        return Err(RunError::Occupied(format!(
            "{} holds a scene's results (run.json); choose another --out",
            dir.display()
        )));
    }
    let shards = std::fs::read_dir(dir.join("shards"))
        .into_iter()
        .flatten()
        .filter_map(|e| e.ok().map(|e| e.path()))
        .filter(|p| p.extension().is_some_and(|x| x == "json"));
    for report in std::iter::once(dir.join("sweep.json")).chain(shards) {
        let Ok(text) = std::fs::read_to_string(&report) else { continue };
        let other = serde_json::from_str::<Json>(&text).ok().and_then(|v| v["sweep_file"].as_str().map(String::from));
        let this = sweep.file.display().to_string();
        if other.as_deref() != Some(this.as_str()) {
            return Err(RunError::Occupied(format!(
                "{} holds the results of the sweep {}; choose another --out",
                dir.display(),
                other.unwrap_or_else(|| "unknown".into())
            )));
        }
    }
    Ok(())
}

/// Run the sweep's scenes (this shard's, if any) on `jobs` threads; a failed scene is recorded and
/// the others go on. Writes the outcomes, the table and the report; returns the report.
pub fn run(sweep: &Sweep, options: &Options) -> Result<(Report, Summary), RunError> {
    let started = Instant::now();
    claim(&options.out, sweep)?;
    let results_dir = options.out.join("results");
    create(&results_dir)?;
    let hashes: Vec<String> = sweep.scenes.iter().map(|p| scene_hash(sweep, p, options.keep_all)).collect();
    // Distinct scenes in index order, each with every index that holds it.
    let mut units: Vec<(usize, Vec<usize>)> = Vec::new();
    for (i, h) in hashes.iter().enumerate() {
        match units.iter_mut().find(|(first, _)| hashes[*first] == *h) {
            Some((_, indices)) => indices.push(i),
            None => units.push((i, vec![i])),
        }
    }
    let mine: Vec<(usize, Vec<usize>)> = units
        .into_iter()
        .enumerate()
        .filter(|(p, _)| options.shard.is_none_or(|s| s.owns(*p)))
        .map(|(_, u)| u)
        .collect();
    let keep_dirs = |indices: &[usize]| -> Vec<PathBuf> {
        if options.keep_all {
            indices.iter().map(|&i| scene_dir(&options.out, i)).collect()
        } else {
            Vec::new()
        }
    };
    let cached = |first: usize, indices: &[usize]| {
        read_outcome(&results_dir.join(format!("{}.json", hashes[first])), &hashes[first])
            .filter(|_| keep_dirs(indices).iter().all(|d| d.join("run.json").exists()))
    };
    let pool = rayon::ThreadPoolBuilder::new()
        .num_threads(options.jobs.max(1))
        .build()
        .map_err(|source| RunError::Threads { jobs: options.jobs, source })?;
    let todo: Vec<&(usize, Vec<usize>)> = mine.iter().filter(|(f, i)| cached(*f, i).is_none()).collect();
    let bar = progress_bar(todo.len(), options.progress);
    let failed = std::sync::atomic::AtomicUsize::new(0);
    let fresh: Vec<Result<(Outcome, f64), RunError>> = pool.install(|| {
        todo.par_iter()
            .filter_map(|(first, indices)| {
                if options.cancel.requested().is_some() {
                    return None;
                }
                let planned = &sweep.scenes[*first];
                let hash = &hashes[*first];
                let outcome = std::panic::catch_unwind(std::panic::AssertUnwindSafe(|| {
                    run_scene(sweep, planned, hash, &keep_dirs(indices), &options.cancel)
                }))
                .unwrap_or_else(|payload| {
                    let why = payload
                        .downcast_ref::<&str>()
                        .map(|s| s.to_string())
                        .or_else(|| payload.downcast_ref::<String>().cloned())
                        .unwrap_or_default();
                    Some(Outcome {
                        hash: hash.clone(),
                        status: "failed".into(),
                        message: Some(format!("internal error: {why} (please report this)")),
                        steps: 0,
                        wall_seconds: 0.0,
                        solve_seconds: 0.0,
                        setup_seconds: 0.0,
                        metrics_seconds: 0.0,
                        metrics: vec![None; sweep.metrics.len()],
                    })
                })?;
                // Internal errors are not stored, so a rerun tries those scenes again.
                let writing = Instant::now();
                if !outcome.message.as_deref().unwrap_or("").starts_with("internal error") {
                    if let Err(e) = write_outcome(&results_dir.join(format!("{hash}.json")), &outcome) {
                        return Some(Err(e));
                    }
                }
                if outcome.status != "completed" {
                    let n = failed.fetch_add(1, std::sync::atomic::Ordering::Relaxed) + 1;
                    bar.set_message(n.to_string());
                }
                bar.inc(1);
                Some(Ok((outcome, writing.elapsed().as_secs_f64())))
            })
            .collect()
    });
    bar.finish_and_clear();
    let mut summary = Summary { ran: fresh.len(), ..Default::default() };
    let mut outcomes: std::collections::HashMap<String, Outcome> = std::collections::HashMap::new();
    for o in fresh {
        let o = o?;
        let (o, write) = o;
        summary.solve_seconds += o.solve_seconds;
        summary.setup_seconds += o.setup_seconds;
        summary.metrics_seconds += o.metrics_seconds;
        summary.write_seconds += write;
        outcomes.insert(o.hash.clone(), o);
    }
    for (first, indices) in &mine {
        if !outcomes.contains_key(&hashes[*first]) {
            if let Some(o) = cached(*first, indices) {
                summary.reused += 1;
                outcomes.insert(o.hash.clone(), o);
            }
        }
    }
    let mut indices: Vec<usize> = mine.iter().flat_map(|(_, i)| i.iter().copied()).collect();
    indices.sort_unstable();
    let rows: Vec<Row> = indices
        .iter()
        .filter_map(|&i| {
            let o = outcomes.get(&hashes[i])?;
            Some(Row {
                index: i,
                hash: hashes[i].clone(),
                values: json_values(&sweep.scenes[i].values),
                status: o.status.clone(),
                message: o.message.clone(),
                steps: o.steps,
                wall_seconds: o.wall_seconds,
                metrics: o.metrics.clone(),
            })
        })
        .collect();
    let report = Report {
        tendon_version: env!("CARGO_PKG_VERSION").into(),
        sweep_file: sweep.file.display().to_string(),
        base: sweep.base.display().to_string(),
        plan: hex(&format!("{:?}\n{:?}\n{}", sweep.columns, sweep.metrics, hashes.join("\n"))),
        plot: sweep.plot.clone(),
        columns: sweep.columns.clone(),
        metrics: sweep.metrics.iter().map(|m| m.name.clone()).collect(),
        keep: if options.keep_all { "all" } else { "metrics" }.into(),
        shard: options.shard,
        scenes: sweep
            .scenes
            .iter()
            .zip(&hashes)
            .map(|(p, h)| SceneEntry {
                index: p.index,
                hash: h.clone(),
                values: sweep.columns.iter().cloned().zip(json_values(&p.values)).collect(),
            })
            .collect(),
        missing: indices.iter().copied().filter(|i| !rows.iter().any(|r| r.index == *i)).collect(),
        failures: failures(&rows),
        rows,
    };
    let (csv, json) = match options.shard {
        Some(s) => {
            let dir = options.out.join("shards");
            create(&dir)?;
            let stem = format!("shard-{}-of-{}", s.k, s.n);
            (dir.join(format!("{stem}.csv")), dir.join(format!("{stem}.json")))
        }
        None => (options.out.join("sweep.csv"), options.out.join("sweep.json")),
    };
    write_table(&report, &csv)?;
    write_json(&json, &report)?;
    summary.rows = report.rows.len();
    summary.failed = report.failures.len();
    summary.missing = report.missing.len();
    summary.wall_seconds = started.elapsed().as_secs_f64();
    Ok((report, summary))
}

fn json_values(values: &[toml::Value]) -> Vec<Json> {
    values.iter().map(|v| serde_json::to_value(v).unwrap_or(Json::Null)).collect()
}
