//! Several result folders in one figure: which folders are runs, and what tells them apart.

use super::data::{Loader, Survey};
use super::style::short_number;
use super::PlotError;
use serde_json::Value;
use std::path::{Path, PathBuf};

/// One result folder, read lazily.
pub(crate) struct Run {
    /// Its scene index in a sweep folder, else its position among the folders given.
    pub index: usize,
    pub survey: Survey,
    pub loader: Loader,
    /// What distinguishes this run from the others in the figure (empty for a single run).
    pub label: String,
}

impl Run {
    pub fn open(index: usize, dir: &Path) -> Result<Run, PlotError> {
        let survey = Survey::new(dir, true)?;
        let loader = Loader::new(&survey);
        Ok(Run { index, survey, loader, label: String::new() })
    }
}

/// The run folders behind `dirs`, each with its index: a folder with `run.json` is one run (its
/// position among `dirs`); a sweep folder kept with `--keep all` stands for its `scenes/<index>/`
/// folders, in index order.
pub(crate) fn expand(dirs: &[PathBuf]) -> Result<Vec<(usize, PathBuf)>, PlotError> {
    let mut out = Vec::new();
    for (position, dir) in dirs.iter().enumerate() {
        let scenes = dir.join("scenes");
        if dir.join("run.json").is_file() || !scenes.is_dir() {
            out.push((position, dir.clone()));
            continue;
        }
        let entries = std::fs::read_dir(&scenes).map_err(|source| PlotError::Io { path: scenes.clone(), source })?;
        let mut found: Vec<(usize, PathBuf)> = entries
            .filter_map(Result::ok)
            .filter_map(|e| {
                let index = e.file_name().to_str()?.parse::<usize>().ok()?;
                e.path().join("run.json").is_file().then(|| (index, e.path()))
            })
            .collect();
        if found.is_empty() {
            return Err(PlotError::Parse {
                path: scenes,
                message: "no scene folders with a run.json (run the sweep with --keep all)".to_string(),
            });
        }
        found.sort();
        out.extend(found);
    }
    Ok(out)
}

/// The sections of run.json that describe a run's inputs.
const SECTIONS: [&str; 5] = ["load", "material", "heterogeneity", "mesh", "solver"];
/// Keys that follow from others (the load in GPa, E_T and M from E_m and c_f).
const DERIVED: [&str; 3] = ["load.s_star_gpa", "material.E_T", "material.M"];

fn flatten(prefix: &str, v: &Value, out: &mut Vec<(String, Value)>) {
    match v {
        Value::Object(map) => {
            for (k, x) in map {
                flatten(&format!("{prefix}.{k}"), x, out);
            }
        }
        _ => out.push((prefix.to_string(), v.clone())),
    }
}

/// A key and value in the paper's words: `s* = 0.0025 E_f`, `θ₀ = 0.29`.
fn describe(key: &str, v: &Value) -> String {
    let (name, unit) = match key {
        "load.s_star" => ("s*", " E_f"),
        "material.E_m" => ("E_m", " E_f"),
        "material.theta_0" => ("θ₀", ""),
        "material.nu" => ("ν", ""),
        "material.Phi_0" => ("Φ₀", ""),
        "mesh.cells" => ("N", ""),
        _ => (key.rsplit('.').next().unwrap_or(key), ""),
    };
    let value = match v {
        Value::Number(n) => n.as_f64().map_or_else(|| n.to_string(), short_number),
        Value::String(s) => s.clone(),
        other => other.to_string(),
    };
    format!("{name} = {value}{unit}")
}

/// Labels naming what differs between the runs' run.json (`s* = 0.0025 E_f`); the folder name
/// where nothing in the inputs differs.
pub(crate) fn labels(runs: &[(PathBuf, Option<&Value>)]) -> Vec<String> {
    let flat: Vec<Vec<(String, Value)>> = runs
        .iter()
        .map(|(_, json)| {
            let mut out = Vec::new();
            for s in SECTIONS {
                if let Some(v) = json.and_then(|j| j.get(s)) {
                    flatten(s, v, &mut out);
                }
            }
            out
        })
        .collect();
    let mut keys: Vec<&String> = flat.iter().flatten().map(|(k, _)| k).collect();
    keys.dedup();
    let mut differing: Vec<String> = Vec::new();
    for key in keys {
        if DERIVED.contains(&key.as_str()) || differing.contains(key) {
            continue;
        }
        let values: Vec<Option<&Value>> = flat.iter().map(|f| f.iter().find(|(k, _)| k == key).map(|p| &p.1)).collect();
        if values.windows(2).any(|w| w[0] != w[1]) {
            differing.push(key.clone());
        }
    }
    runs.iter()
        .zip(&flat)
        .map(|((dir, _), f)| {
            let parts: Vec<String> = differing
                .iter()
                .filter_map(|key| f.iter().find(|(k, _)| k == key).map(|(k, v)| describe(k, v)))
                .collect();
            if parts.is_empty() {
                dir.file_name().map_or_else(|| dir.display().to_string(), |n| n.to_string_lossy().into_owned())
            } else {
                parts.join(", ")
            }
        })
        .collect()
}
