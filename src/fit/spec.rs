//! The fit file: experiments (a scene, its data and what was measured), the parameters with their
//! starts, bounds and scales, and the `[fit]` settings; every key checked before any run.

use super::FitError;
use crate::scene::{Model, Overrides, Quantity, Scene};
use crate::table::{ColumnError, Empty, Table};
use serde::Deserialize;
use std::path::{Path, PathBuf};
use toml::Value;

/// The path of the one parameter that is not a scene key: seconds per unit of non-dimensional time.
pub const TIME_SCALE: &str = "time_scale";

/// The columns of the muscle end's table an observable may name.
pub const BOUNDARY_OBSERVABLES: [&str; 3] = ["extension", "s_total", "inflow"];

/// What an experiment measured.
#[derive(Debug, Clone, PartialEq)]
pub enum Observable {
    /// A column of the boundary table.
    Boundary(&'static str),
    /// A probe field at one Z.
    Field {
        /// The probe field.
        quantity: Quantity,
        /// Where, in [0, 1].
        z: f64,
    },
}

impl Observable {
    /// `"extension"`, `"s_total"`, `"inflow"` or `"<field>@<Z>"`.
    pub fn parse(name: &str) -> Option<Observable> {
        if let Some(&column) = BOUNDARY_OBSERVABLES.iter().find(|c| **c == name) {
            return Some(Observable::Boundary(column));
        }
        let (field, z) = name.split_once('@')?;
        let z: f64 = z.trim().parse().ok().filter(|z: &f64| (0.0..=1.0).contains(z))?;
        Some(Observable::Field { quantity: Quantity::parse(field.trim())?, z })
    }
}

/// How a parameter is varied: its internal variable is p / typical or ln p.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Deserialize, serde::Serialize)]
#[serde(rename_all = "lowercase")]
pub enum Scale {
    /// u = p / |initial| (or / the range, for a start at 0).
    Linear,
    /// u = ln p.
    Log,
}

/// A fitted parameter of `[parameters]`.
#[derive(Debug, Clone, PartialEq)]
pub struct Parameter {
    /// The scenes' dotted key path, or [`TIME_SCALE`].
    pub path: String,
    /// The start, in the parameter's own units.
    pub initial: f64,
    /// (lower, upper), in its own units.
    pub bounds: (f64, f64),
    /// Its internal variable.
    pub scale: Scale,
}

impl Parameter {
    /// The unit of a linear parameter's internal variable: its start, or its range if it starts at 0.
    fn typical(&self) -> f64 {
        if self.initial != 0.0 {
            self.initial.abs()
        } else {
            self.bounds.1 - self.bounds.0
        }
    }

    /// The internal (scaled) variable of value `p`.
    pub fn internal(&self, p: f64) -> f64 {
        match self.scale {
            Scale::Linear => p / self.typical(),
            Scale::Log => p.ln(),
        }
    }

    /// The value at the internal variable `u`.
    pub fn value(&self, u: f64) -> f64 {
        match self.scale {
            Scale::Linear => u * self.typical(),
            Scale::Log => u.exp(),
        }
    }

    /// dp/du at the internal variable u.
    pub fn derivative(&self, u: f64) -> f64 {
        match self.scale {
            Scale::Linear => self.typical(),
            Scale::Log => u.exp(),
        }
    }
}

/// One experiment: its scene (outputs set for the fit), its data, and the noise.
#[derive(Debug, Clone)]
pub struct Experiment {
    /// Its name in the file (it names the figure).
    pub name: String,
    /// The scene, with the parameters at their starts and only the outputs the observable needs.
    pub scene: Scene,
    /// The scene's one model.
    pub model: Model,
    /// What was measured.
    pub observable: Observable,
    /// The observable as the file names it (the data's column).
    pub observable_name: String,
    /// The data times as the file gives them (seconds when there is a time scale).
    pub t: Vec<f64>,
    /// The measured values at `t`.
    pub data: Vec<f64>,
    /// The noise standard deviation at each of `t`, in the observable's units.
    pub sigma: Vec<f64>,
}

/// The `[fit]` settings.
#[derive(Debug, Clone)]
pub struct Settings {
    /// Starts of the multistart.
    pub starts: usize,
    /// Trial steps per start.
    pub max_iterations: usize,
    /// A fixed time scale (seconds per unit of non-dimensional time), unless it is fitted.
    pub time_scale: Option<f64>,
    /// Of the starts' Latin hypercube.
    pub seed: u64,
    /// Points of a profile likelihood.
    pub profile_points: usize,
}

/// A fit file, read and checked.
#[derive(Debug, Clone)]
pub struct FitFile {
    /// Its path.
    pub file: PathBuf,
    /// The experiments, fitted jointly, in the file's order.
    pub experiments: Vec<Experiment>,
    /// The fitted parameters, in the file's order.
    pub parameters: Vec<Parameter>,
    /// `[fit]`.
    pub settings: Settings,
    /// The file's text (recorded in fit.json).
    pub source: String,
}

impl FitFile {
    /// Whether data times are in seconds (a fixed or fitted time scale).
    pub fn has_time_scale(&self) -> bool {
        self.settings.time_scale.is_some() || self.parameters.iter().any(|p| p.path == TIME_SCALE)
    }
}

#[derive(Deserialize)]
#[serde(deny_unknown_fields)]
struct RawExperiment {
    name: String,
    scene: String,
    data: String,
    observable: String,
    sigma: Option<f64>,
}

#[derive(Deserialize)]
#[serde(deny_unknown_fields)]
struct RawParameter {
    initial: f64,
    bounds: Vec<f64>,
    #[serde(default)]
    scale: Option<Scale>,
}

#[derive(Deserialize, Default)]
#[serde(deny_unknown_fields)]
struct RawSettings {
    starts: Option<i64>,
    max_iterations: Option<i64>,
    time_scale: Option<f64>,
    seed: Option<i64>,
    profile_points: Option<i64>,
}

/// Read and check a fit file: every experiment's scene and data, every parameter on every scene.
pub fn read(path: &Path) -> Result<FitFile, FitError> {
    let file = path.display().to_string();
    let err = |key: &str, line: Option<usize>, message: String| FitError {
        file: file.clone(),
        line,
        key: key.into(),
        message,
    };
    let text = crate::table::read_to_string_capped(path, crate::table::DATA_FILE_CAP)
        .map_err(|e| err("", None, format!("cannot read: {e}")))?;
    let toml_error = |e: crate::toml_read::Error| err(&e.path.to_string(), e.line, e.problem.to_string());
    let root = crate::toml_read::parse(&text).map_err(toml_error)?;
    for (key, node) in root.entries().unwrap_or_default() {
        if !["experiments", "parameters", "fit"].contains(&key.as_str()) {
            return Err(err(
                key,
                node.line(),
                "unknown key: a fit file has [[experiments]], [parameters] and [fit]".into(),
            ));
        }
    }
    let settings: RawSettings = root.get("fit").map(|n| n.read()).transpose().map_err(toml_error)?.unwrap_or_default();
    let line = |key: &str| root.line_of(key);
    let at_least = |key: &str, v: Option<i64>, least: i64, default: i64| match v.unwrap_or(default) {
        n if n >= least => Ok(n),
        n => Err(err(
            &format!("[fit] {key}"),
            line(&format!("fit.{key}")),
            format!("{n} is not allowed: must be an integer >= {least}"),
        )),
    };
    let starts = at_least("starts", settings.starts, 1, 1)? as usize;
    let max_iterations = at_least("max_iterations", settings.max_iterations, 1, 100)? as usize;
    let profile_points = at_least("profile_points", settings.profile_points, 3, 21)? as usize;
    let seed = at_least("seed", settings.seed, 0, 1)? as u64;
    if let Some(s) = settings.time_scale.filter(|s| !(s.is_finite() && *s > 0.0)) {
        return Err(err(
            "[fit] time_scale",
            line("fit.time_scale"),
            format!("{s} is not allowed: must be a positive number of seconds"),
        ));
    }

    let mut parameters = Vec::new();
    let entries = root.get("parameters").and_then(|n| n.entries()).unwrap_or_default();
    if entries.is_empty() {
        return Err(err("[parameters]", line("parameters"), "missing: name at least one parameter to fit".into()));
    }
    for (path, node) in entries {
        let key = format!("[parameters] \"{path}\"");
        let raw: RawParameter = node.read().map_err(toml_error)?;
        let bad = |message: String| err(&key, node.line(), message);
        let &[lo, hi] = raw.bounds.as_slice() else {
            return Err(bad(format!("bounds: {:?} is not allowed: must be [lower, upper]", raw.bounds)));
        };
        if !(lo.is_finite() && hi.is_finite() && lo < hi) {
            return Err(bad(format!("bounds: [{lo}, {hi}] is not allowed: must be finite with lower < upper")));
        }
        if !(lo..=hi).contains(&raw.initial) {
            return Err(bad(format!(
                "initial: {} is not allowed: must lie within the bounds [{lo}, {hi}]",
                raw.initial
            )));
        }
        let scale = raw.scale.unwrap_or(Scale::Linear);
        if scale == Scale::Log && lo <= 0.0 {
            return Err(bad(format!(
                "scale: \"log\" is not allowed with the lower bound {lo}: a log scale needs bounds > 0"
            )));
        }
        if path == TIME_SCALE && (settings.time_scale.is_some() || lo <= 0.0) {
            return Err(bad("a fitted time_scale needs bounds > 0 and no [fit] time_scale".into()));
        }
        parameters.push(Parameter { path: path.clone(), initial: raw.initial, bounds: (lo, hi), scale });
    }

    let list = root.get("experiments").and_then(|n| n.as_array()).unwrap_or_default();
    if list.is_empty() {
        return Err(err("[[experiments]]", None, "missing: give at least one experiment".into()));
    }
    let base = path.parent().unwrap_or(Path::new("."));
    let mut experiments: Vec<Experiment> = Vec::new();
    for (k, node) in list.iter().enumerate() {
        let raw: RawExperiment = node.read().map_err(toml_error)?;
        let key = |name: &str| format!("[experiments[{k}]] {name}");
        let bad = |name: &str, message: String| err(&key(name), node.line_of(name).or(node.line()), message);
        if raw.name.is_empty() || !raw.name.chars().all(|c| c.is_ascii_alphanumeric() || "_-.".contains(c)) {
            return Err(bad(
                "name",
                format!("{:?} is not allowed: must be letters, digits, _, - or . (it names files)", raw.name),
            ));
        }
        if experiments.iter().any(|e| e.name == raw.name) {
            return Err(bad("name", format!("{:?} is not allowed: another experiment has that name", raw.name)));
        }
        let observable = Observable::parse(&raw.observable).ok_or_else(|| {
            bad(
                "observable",
                format!(
                    "{:?} is not allowed: must be \"extension\", \"s_total\", \"inflow\" or \"<field>@<Z>\" (e.g. \"phi@1.0\", Z in [0, 1], a field of {})",
                    raw.observable,
                    Quantity::ALL.iter().map(|q| q.name()).collect::<Vec<_>>().join(", ")
                ),
            )
        })?;
        if let Some(s) = raw.sigma.filter(|s| !(s.is_finite() && *s > 0.0)) {
            return Err(bad("sigma", format!("{s} is not allowed: must be a positive noise standard deviation")));
        }
        let scene_path = base.join(&raw.scene);
        let scene = Scene::from_file(&scene_path, &Overrides::default())
            .map_err(|e| err(&key("scene"), node.line_of("scene"), e.to_string()))?;
        let [model] = scene.models.as_slice() else {
            return Err(bad(
                "scene",
                format!("{} solves {} models: a fit's scene solves one", raw.scene, scene.models.len()),
            ));
        };
        let data_path = base.join(&raw.data);
        let data_file = data_path.display().to_string();
        let table = Table::from_path(&data_path, &[]).map_err(|e| err(&key("data"), None, e.to_string()))?;
        let column = |name: &str| {
            table.numbers(name, Empty::IsError).map(<[f64]>::to_vec).map_err(|e| {
                let why = match e {
                    ColumnError::Missing { column } => {
                        format!("no column {column:?} (it has {})", table.columns().join(", "))
                    }
                    ColumnError::Duplicate { column } => format!("two columns {column:?}"),
                    ColumnError::NotANumber { column, cell } => {
                        format!("line {}: column {column:?}: {:?} is not a number", cell.line, cell.text)
                    }
                };
                FitError { file: data_file.clone(), line: None, key: key("data"), message: why }
            })
        };
        let t = column("t")?;
        let data = column(&raw.observable)?;
        if t.is_empty() {
            return Err(FitError { file: data_file, line: None, key: key("data"), message: "no rows".into() });
        }
        let sigma = match (raw.sigma, table.column("sigma").is_some()) {
            (Some(s), _) => vec![s; t.len()],
            (None, true) => column("sigma")?,
            (None, false) => return Err(bad("sigma", "missing: give sigma, or a column `sigma` in the data".into())),
        };
        if let Some(s) = sigma.iter().find(|s| !(s.is_finite() && **s > 0.0)) {
            return Err(FitError {
                file: data_file,
                line: None,
                key: key("data"),
                message: format!("column \"sigma\": {s} is not allowed: must be > 0"),
            });
        }
        let t_end = scene.load.as_ref().map_or(0.0, |l| l.t_end());
        // The largest data time in the scene's time: the smallest time scale maps it furthest.
        let least_scale = match parameters.iter().find(|p| p.path == TIME_SCALE) {
            Some(p) => Some(p.bounds.0),
            None => settings.time_scale,
        };
        if let Some(&bad_t) = t.iter().find(|&&t| !(t >= 0.0 && t / least_scale.unwrap_or(1.0) <= t_end)) {
            let unit = least_scale.map_or(String::new(), |s| format!(" (at the time scale {s} s)"));
            return Err(FitError {
                file: data_file,
                line: None,
                key: key("data"),
                message: format!("t = {bad_t} is not allowed: data times must lie in the scene's [0, {t_end}]{unit}"),
            });
        }
        let scene = prepare(&scene, &observable, &parameters).map_err(|e| match e {
            Unprepared::Observable(e) => {
                bad("observable", format!("{:?} cannot be recorded by {}: {e}", raw.observable, raw.scene))
            }
            Unprepared::Parameter(i, message) => {
                let path = &parameters[i].path;
                err(
                    &format!("[parameters] \"{path}\""),
                    root.get("parameters").and_then(|n| n.get(path)).and_then(|n| n.line()),
                    message,
                )
            }
        })?;
        experiments.push(Experiment {
            name: raw.name,
            scene,
            model: *model,
            observable,
            observable_name: raw.observable,
            t,
            data,
            sigma,
        });
    }
    let points: usize = experiments.iter().map(|e| e.t.len()).sum();
    if points <= parameters.len() {
        return Err(err(
            "[[experiments]]",
            None,
            format!("{points} data points cannot determine {} parameters", parameters.len()),
        ));
    }
    let settings = Settings { starts, max_iterations, time_scale: settings.time_scale, seed, profile_points };
    Ok(FitFile { file: path.to_path_buf(), experiments, parameters, settings, source: text })
}

/// Why an experiment's scene cannot be prepared: the outputs its observable needs, or a parameter.
enum Unprepared {
    Observable(crate::scene::SceneError),
    Parameter(usize, String),
}

/// The scene with only the outputs an observable needs, and every parameter set to its start
/// (which proves each path a numeric key of the scene, refused as the scene's file would be).
fn prepare(scene: &Scene, observable: &Observable, parameters: &[Parameter]) -> Result<Scene, Unprepared> {
    let mut values: Vec<(&str, Value)> = vec![
        ("output.fields", Value::Array(Vec::new())),
        ("output.averages", Value::Boolean(false)),
        ("output.steps", Value::Boolean(false)),
    ];
    match observable {
        Observable::Boundary(_) => {
            values.push(("output.boundary", Value::Boolean(true)));
            values.push(("output.probes", Value::Array(Vec::new())));
        }
        Observable::Field { quantity, z } => {
            values.push(("output.boundary", Value::Boolean(false)));
            values.push(("output.probes", Value::Array(vec![Value::Float(*z)])));
            values.push(("output.probe_fields", Value::Array(vec![Value::String(quantity.name().into())])));
        }
    }
    scene.replace(&values).map_err(Unprepared::Observable)?;
    let outputs = values.len();
    for (k, p) in parameters.iter().enumerate().filter(|(_, p)| p.path != TIME_SCALE) {
        let section = p.path.split('.').next().unwrap_or_default();
        if ["mesh", "solver", "output", "models", "plot"].contains(&section) {
            return Err(Unprepared::Parameter(
                k,
                format!("[{section}] is not a model parameter: fit keys of [material], [load] or [heterogeneity]"),
            ));
        }
        match scene.source_value(&p.path) {
            None | Some(Value::Float(_) | Value::Integer(_)) => {}
            Some(other) => {
                return Err(Unprepared::Parameter(
                    k,
                    format!("{}: a {} in the scene: a fitted key must be a number", scene.file, other.type_str()),
                ))
            }
        }
        values.truncate(outputs);
        values.push((&p.path, Value::Float(p.initial)));
        scene.replace(&values).map_err(|e| Unprepared::Parameter(k, format!("not a numeric key of the scene: {e}")))?;
    }
    values.truncate(outputs);
    values
        .extend(parameters.iter().filter(|p| p.path != TIME_SCALE).map(|p| (p.path.as_str(), Value::Float(p.initial))));
    scene.replace(&values).map_err(|e| Unprepared::Parameter(0, format!("the starts together are refused: {e}")))
}
