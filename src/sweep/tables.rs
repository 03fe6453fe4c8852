//! A sweep's tables: the tidy CSV of a report, and the merge of shards' reports into one.

use super::run::{write_json, Report, Row, RunError};
use crate::table::write_atomic;
use serde_json::Value as Json;
use std::path::{Path, PathBuf};

pub(super) fn failures(rows: &[Row]) -> Vec<Json> {
    rows.iter()
        .filter(|r| r.status != "completed")
        .map(|r| serde_json::json!({"index": r.index, "message": r.message}))
        .collect()
}

/// A value as the CSV shows it: numbers in shortest round-trip form, strings bare.
fn cell(v: &Json) -> String {
    match v {
        Json::Number(n) if n.is_f64() => format!("{:?}", n.as_f64().unwrap_or(f64::NAN)),
        Json::Number(n) => n.to_string(),
        Json::String(s) => s.clone(),
        other => other.to_string(),
    }
}

/// The tidy table: index, the varied keys, status, steps, wall seconds, the metrics.
pub(super) fn write_table(report: &Report, path: &Path) -> Result<(), RunError> {
    write_atomic(path, |w| {
        let mut csv = csv::Writer::from_writer(w);
        let header = ["index"]
            .into_iter()
            .map(String::from)
            .chain(report.columns.iter().cloned())
            .chain(["status", "steps", "wall_seconds"].map(String::from))
            .chain(report.metrics.iter().cloned());
        csv.write_record(header.collect::<Vec<_>>()).map_err(std::io::Error::other)?;
        for r in &report.rows {
            let record = [r.index.to_string()]
                .into_iter()
                .chain(r.values.iter().map(cell))
                .chain([r.status.clone(), r.steps.to_string(), format!("{:?}", r.wall_seconds)])
                .chain(r.metrics.iter().map(|m| m.map(|v| format!("{v:?}")).unwrap_or_default()));
            csv.write_record(record.collect::<Vec<_>>()).map_err(std::io::Error::other)?;
        }
        csv.flush()
    })
    .map_err(|source| RunError::Write { path: path.to_path_buf(), source })
}

/// Gather the shards in `dir/shards/` into `dir/sweep.csv` and `dir/sweep.json`; the report lists
/// the scenes no shard delivered (`missing`) and those that failed. Returns the merged report and the
/// shards (of N) that wrote nothing.
pub fn merge(dir: &Path) -> Result<(Report, Vec<usize>), RunError> {
    let shards = dir.join("shards");
    let mut files: Vec<PathBuf> = std::fs::read_dir(&shards)
        .map_err(|source| RunError::NoShards { dir: shards.clone(), source })?
        .filter_map(|e| e.ok().map(|e| e.path()))
        .filter(|p| p.extension().is_some_and(|x| x == "json"))
        .collect();
    files.sort();
    let mut reports = Vec::new();
    for f in &files {
        let text = std::fs::read_to_string(f).map_err(|source| RunError::Unreadable { path: f.clone(), source })?;
        let r: Report =
            serde_json::from_str(&text).map_err(|source| RunError::NotAReport { path: f.clone(), source })?;
        reports.push(r);
    }
    let Some(first) = reports.first() else {
        return Err(RunError::Unmergeable(format!("{}: no shard reports (shard-K-of-N.json)", shards.display())));
    };
    let n = first.shard.map_or(1, |s| s.n);
    for (r, f) in reports.iter().zip(&files) {
        if r.plan != first.plan || r.shard.map(|s| s.n) != Some(n) {
            return Err(RunError::Unmergeable(format!(
                "{}: a shard of another sweep (or another number of shards) than {}",
                f.display(),
                files[0].display()
            )));
        }
    }
    let mut rows: Vec<Row> = Vec::new();
    for r in &reports {
        for row in &r.rows {
            if !rows.iter().any(|x| x.index == row.index) {
                rows.push(row.clone());
            }
        }
    }
    rows.sort_by_key(|r| r.index);
    let absent: Vec<usize> = (1..=n).filter(|k| !reports.iter().any(|r| r.shard.is_some_and(|s| s.k == *k))).collect();
    let mut merged = first.clone();
    merged.shard = None;
    merged.missing = merged.scenes.iter().map(|s| s.index).filter(|i| !rows.iter().any(|r| r.index == *i)).collect();
    merged.failures = failures(&rows);
    merged.rows = rows;
    write_table(&merged, &dir.join("sweep.csv"))?;
    write_json(&dir.join("sweep.json"), &merged)?;
    Ok((merged, absent))
}
