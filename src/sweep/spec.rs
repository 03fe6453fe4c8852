//! Sweep files: a base scenario, what varies (`[vary]`, `[zip]`, `[sample]`) and the `[metrics]`,
//! expanded into validated scenes before anything runs.
//!
//! A varied key is a TOML path into the base scenario (`load.s_star`); each scene is the base's value
//! tree with its values set at their paths, validated by the scenario parser itself, so every key of
//! the scenario format can vary and is checked exactly as in a scenario file.

use super::file::{Bounds, SampleRange, SweepFile, Values};
use super::metrics::Metric;
use super::SweepError;
use crate::drive::{Cancel, RunOptions};
use crate::scenario::Scenario;
use crate::scene::{set_path, Overrides, Scene};
use crate::table::{read_to_string_capped, DATA_FILE_CAP};
use crate::toml_read::{Node, Problem};
use std::path::{Path, PathBuf};
use toml::{Table, Value};

/// One scene of the sweep: its index, the varied values (in [`Sweep::columns`] order), the scene
/// (whose `source` is the scenario text it was validated from) and how its usual output is run (the
/// time courses its own `[plot]` asks for).
#[derive(Debug, Clone)]
pub struct Planned {
    /// The scene's index in the expansion.
    pub(crate) index: usize,
    /// Its varied values, in column order.
    pub(crate) values: Vec<Value>,
    /// The scene.
    pub(crate) scene: Scene,
    /// How to run it.
    pub(crate) options: RunOptions,
}

/// An expanded, validated sweep.
#[derive(Debug, Clone)]
pub struct Sweep {
    /// The sweep file, as an absolute path.
    pub(crate) file: PathBuf,
    /// The base scenario, as an absolute path.
    pub(crate) base: PathBuf,
    /// The varied keys: `[vary]`, then `[zip]`, then `[sample]`, each in file order.
    pub(crate) columns: Vec<String>,
    /// The metrics each scene is reduced to.
    pub(crate) metrics: Vec<Metric>,
    /// Every scene of the expansion.
    pub(crate) scenes: Vec<Planned>,
    /// The `[plot]` table for figures overlaying the sweep's scenes, as TOML (validated).
    pub(crate) plot: Option<String>,
}

/// Read-only: a sweep is made by [`read`], which validated every scene and metric.
impl Planned {
    /// The scene's index in the expansion.
    pub fn index(&self) -> usize {
        self.index
    }

    /// Its varied values, in [`Sweep::columns`] order.
    pub fn values(&self) -> &[Value] {
        &self.values
    }

    /// The scene.
    pub fn scene(&self) -> &Scene {
        &self.scene
    }

    /// How its usual output is run.
    pub fn options(&self) -> &RunOptions {
        &self.options
    }
}

impl Sweep {
    /// The sweep file, as an absolute path.
    pub fn file(&self) -> &Path {
        &self.file
    }

    /// The base scenario, as an absolute path.
    pub fn base(&self) -> &Path {
        &self.base
    }

    /// The varied keys.
    pub fn columns(&self) -> &[String] {
        &self.columns
    }

    /// The metrics each scene is reduced to.
    pub fn metrics(&self) -> &[Metric] {
        &self.metrics
    }

    /// Every scene of the expansion.
    pub fn scenes(&self) -> &[Planned] {
        &self.scenes
    }

    /// The `[plot]` table for figures overlaying the sweep's scenes, as TOML.
    pub fn plot(&self) -> Option<&str> {
        self.plot.as_deref()
    }
}

/// splitmix64 (Steele, Lea & Flood 2014): a fixed generator, so a seed gives the same sample in
/// every version of the tool.
struct SplitMix(u64);

impl SplitMix {
    fn next(&mut self) -> u64 {
        self.0 = self.0.wrapping_add(0x9e3779b97f4a7c15);
        let mut z = self.0;
        z = (z ^ (z >> 30)).wrapping_mul(0xbf58476d1ce4e5b9);
        z = (z ^ (z >> 27)).wrapping_mul(0x94d049bb133111eb);
        z ^ (z >> 31)
    }

    /// Uniform in [0, 1) with 53 random bits.
    fn uniform(&mut self) -> f64 {
        (self.next() >> 11) as f64 / (1u64 << 53) as f64
    }

    /// Uniform in 0..n (n small: the modulo bias is below 2^-50).
    fn below(&mut self, n: usize) -> usize {
        (self.next() % n as u64) as usize
    }
}

/// A Latin hypercube of `n` points in [0, 1)^dims: in each dimension every one of the n strata
/// [k/n, (k+1)/n) holds exactly one point, at a uniform position within it.
pub fn latin_hypercube(n: usize, dims: usize, seed: u64) -> Vec<Vec<f64>> {
    let mut rng = SplitMix(seed);
    let mut points = vec![vec![0.0; dims]; n];
    for d in 0..dims {
        let mut strata: Vec<usize> = (0..n).collect();
        for i in (1..n).rev() {
            strata.swap(i, rng.below(i + 1));
        }
        for (point, &k) in points.iter_mut().zip(&strata) {
            point[d] = (k as f64 + rng.uniform()) / n as f64;
        }
    }
    points
}

/// `n` values from `a` to `b`, evenly spaced (in log when `log`), with both ends exact.
pub fn spaced(a: f64, b: f64, n: usize, log: bool) -> Vec<f64> {
    (0..n)
        .map(|k| match k {
            0 => a,
            k if k + 1 == n => b,
            k => {
                let u = k as f64 / (n - 1) as f64;
                if log {
                    (a.ln() + u * (b.ln() - a.ln())).exp()
                } else {
                    a + u * (b - a)
                }
            }
        })
        .collect()
}

/// The most scenes a sweep expands to: every one is built and validated before any runs, so a
/// product or a sample larger than this is refused before anything is allocated for it.
pub const MAX_SCENES: usize = 100_000;

/// Errors of a sweep file, each with the line of its key where the key is written.
struct Reader<'a> {
    file: &'a str,
    /// The sweep file's tree.
    root: Option<&'a Node>,
}

impl Reader<'_> {
    fn err(&self, key: &str, message: impl Into<String>) -> SweepError {
        self.with_line(SweepError {
            file: self.file.to_string(),
            key: key.to_string(),
            scene: None,
            message: message.into(),
        })
    }

    /// A serde error of the tree, at its key and line.
    fn located(&self, e: crate::toml_read::Error) -> SweepError {
        let file = e.line.map_or_else(|| self.file.to_string(), |line| format!("{}:{line}", self.file));
        SweepError { file, key: e.path.to_string(), scene: None, message: e.problem.to_string() }
    }

    /// The error with the line of its key in the sweep file, where the key is written there: a
    /// varied key or a metric is one quoted key of its section (`[vary] material.c_f`), the rest are
    /// scenario-style keys (`[plot.hysteresis] runs`, `base`).
    fn with_line(&self, mut e: SweepError) -> SweepError {
        let Some(root) = self.root else { return e };
        let line = match e.key.strip_prefix('[').and_then(|k| k.split_once("] ")) {
            Some((section @ ("vary" | "zip" | "sample" | "metrics"), key)) => {
                root.get(section).and_then(|s| s.get(key)).and_then(Node::line)
            }
            _ => root.line_of(&e.key),
        };
        if let (Some(line), true) = (line, e.file == self.file) {
            e.file = format!("{}:{line}", self.file);
        }
        e
    }

    fn at_most_max_scenes(&self, key: &str, n: usize) -> Result<(), SweepError> {
        if n <= MAX_SCENES {
            return Ok(());
        }
        Err(self.err(key, format!("{n} points are not allowed: a sweep runs at most {MAX_SCENES} scenes")))
    }

    fn positive_range(&self, key: &str, a: f64, b: f64) -> Result<(), SweepError> {
        if a > 0.0 && b > 0.0 {
            Ok(())
        } else {
            Err(self.err(key, format!("[{a}, {b}] is not allowed: a log range needs positive ends")))
        }
    }

    /// A `[vary]` entry's values.
    fn values(&self, key: &str, v: Values) -> Result<Vec<Value>, SweepError> {
        match v {
            Values::List(items) => Ok(items),
            Values::Spaced { a, b, n, log } => {
                self.at_most_max_scenes(key, n)?;
                if log {
                    self.positive_range(key, a, b)?;
                }
                Ok(spaced(a, b, n, log).into_iter().map(Value::Float).collect())
            }
        }
    }
}

/// The scenario key of a scene error (`[load] s_star`) as a TOML path (`load.s_star`).
fn error_path(key: &str) -> String {
    let key = key.split(" (from").next().unwrap_or(key);
    match key.strip_prefix('[').and_then(|k| k.split_once("] ")) {
        Some((section, name)) => format!("{section}.{name}"),
        None => key.trim_matches(|c| c == '[' || c == ']').to_string(),
    }
}

/// Read, expand and validate a sweep file: every scene and every metric is checked here.
pub fn read(path: &Path) -> Result<Sweep, SweepError> {
    let label = path.display().to_string();
    let unread = Reader { file: &label, root: None };
    let text = read_to_string_capped(path, DATA_FILE_CAP).map_err(|e| unread.err("", format!("cannot read: {e}")))?;
    let root = crate::toml_read::parse(&text).map_err(|e| unread.located(e))?;
    let r = Reader { file: &label, root: Some(&root) };
    let top: SweepFile = root.read().map_err(|e| match e.problem {
        Problem::MissingField("base") => {
            r.err("base", "missing: name the base scenario, e.g. base = \"../fig6b_load_unload_long.toml\"")
        }
        _ => r.located(e),
    })?;
    let file = std::path::absolute(path).map_err(|e| r.err("", format!("cannot resolve the path: {e}")))?;
    let base = file.parent().unwrap_or(Path::new("/")).join(&top.base);
    let base_text = read_to_string_capped(&base, DATA_FILE_CAP)
        .map_err(|e| r.err("base", format!("cannot read {}: {e}", base.display())))?;
    let base_table: Table = toml::from_str(&base_text)
        .map_err(|e| r.err("base", format!("{}: {}", base.display(), e.message().replace('\n', " "))))?;

    let mut columns: Vec<String> = Vec::new();
    let mut claim = |key: &str, sec: &str| -> Result<String, SweepError> {
        if columns.iter().any(|c| c == key) {
            return Err(r.err(&format!("[{sec}] {key}"), "varied twice: a key may appear in one place only"));
        }
        columns.push(key.to_string());
        Ok(format!("[{sec}] {key}"))
    };

    // Factors of the product, each a list of value rows over its own keys.
    let mut factors: Vec<Vec<Vec<Value>>> = Vec::new();
    for (key, v) in top.vary.0 {
        let k = claim(&key, "vary")?;
        factors.push(r.values(&k, v)?.into_iter().map(|x| vec![x]).collect());
    }
    if !top.zip.0.is_empty() {
        let mut lists = Vec::new();
        for (key, items) in top.zip.0 {
            let k = claim(&key, "zip")?;
            if items.is_empty() {
                return Err(r.err(&k, "an empty list is not allowed: must be a non-empty list"));
            }
            lists.push((k, items));
        }
        let n = lists[0].1.len();
        if let Some((k, l)) = lists.iter().find(|(_, l)| l.len() != n) {
            return Err(
                r.err(k, format!("has {} values, the first [zip] list {n}: zipped lists have one length", l.len()))
            );
        }
        factors.push((0..n).map(|i| lists.iter().map(|(_, l)| l[i].clone()).collect()).collect());
    }
    let sample = top.sample;
    if sample.n.is_some() || !sample.ranges.is_empty() {
        let n = match sample.n {
            Some(0) => return Err(r.err("[sample] n", "0 is not allowed: must be an integer >= 1")),
            Some(n) => {
                r.at_most_max_scenes("[sample] n", n)?;
                n
            }
            None => return Err(r.err("[sample] n", "missing: the number of sample points")),
        };
        let mut ranges = Vec::new();
        for (key, range) in sample.ranges {
            let k = claim(&key, "sample")?;
            ranges.push(match range {
                SampleRange::Log(Bounds(a, b, _)) => {
                    r.positive_range(&k, a, b)?;
                    (a, b, true)
                }
                SampleRange::Linear(Bounds(a, b, _)) => (a, b, false),
            });
        }
        if ranges.is_empty() {
            return Err(r.err("[sample]", "no keys to sample: give ranges, e.g. \"material.c_f\" = [0.5, 0.85]"));
        }
        let points = latin_hypercube(n, ranges.len(), sample.seed);
        factors.push(
            points
                .into_iter()
                .map(|u| {
                    u.iter()
                        .zip(&ranges)
                        .map(|(&u, &(a, b, log))| {
                            Value::Float(if log { (a.ln() + u * (b.ln() - a.ln())).exp() } else { a + u * (b - a) })
                        })
                        .collect()
                })
                .collect(),
        );
    }
    let metrics = match root.get("metrics") {
        Some(section) => super::metrics::parse(section, &label)?,
        None => Vec::new(),
    };
    if metrics.is_empty() {
        return Err(r.err(
            "[metrics]",
            "empty: name at least one metric, e.g. R_c_end = { field = \"R_c\", Z = 1.0, t = 21.0 }",
        ));
    }

    // The Cartesian product of the factors, the first varying slowest.
    let total = factors
        .iter()
        .try_fold(1usize, |p, f| p.checked_mul(f.len()).filter(|&p| p <= MAX_SCENES))
        .ok_or_else(|| {
            let sizes: Vec<String> = factors.iter().map(|f| f.len().to_string()).collect();
            r.err(
                "[vary]",
                format!(
                    "the product of {} values is more than a sweep runs, at most {MAX_SCENES} scenes",
                    sizes.join(" x ")
                ),
            )
        })?;
    let stem = path.file_stem().map(|s| s.to_string_lossy().into_owned()).unwrap_or_else(|| "sweep".into());
    let base_label = base.display().to_string();
    let mut scenes = Vec::with_capacity(total);
    for index in 0..total {
        let mut rest = index;
        let mut picks = vec![0; factors.len()];
        for (f, factor) in factors.iter().enumerate().rev() {
            picks[f] = rest % factor.len();
            rest /= factor.len();
        }
        let mut values: Vec<Value> = factors.iter().zip(&picks).flat_map(|(f, &p)| f[p].clone()).collect();
        let scene_err = |key: &str, message: String| SweepError {
            file: label.clone(),
            key: key.to_string(),
            scene: Some(index),
            message,
        };
        let mut table = base_table.clone();
        for (c, v) in columns.iter().zip(values.iter_mut()) {
            *v = set_path(&mut table, c, v).map_err(|m| scene_err(c, m))?;
        }
        let scene_text = toml::to_string(&table).map_err(|e| scene_err("", e.to_string()))?;
        let named = |c: &String, v: &Value| format!("{c} = {v}");
        let described = || columns.iter().zip(&values).map(|(c, v)| named(c, v)).collect::<Vec<_>>().join(", ");
        let scenario = Scenario::from_toml(&scene_text, &base_label, &format!("{stem}_{index}"), &Overrides::default())
            .map_err(|e| {
                let at = error_path(&e.key);
                let column = columns.iter().position(|c| *c == at);
                let key = match column {
                    Some(k) => named(&columns[k], &values[k]),
                    None => described(),
                };
                let where_ = if e.key.is_empty() { String::new() } else { format!("{}: ", e.key) };
                let file = e.file.split(':').next().unwrap_or(&e.file).to_string();
                let mut refused = scene_err(&key, format!("in {file}: {where_}{}", e.message));
                // The varied key's line in the sweep file.
                let line = column
                    .and_then(|k| ["vary", "zip", "sample"].iter().find_map(|s| root.get(s)?.get(&columns[k])?.line()));
                if let Some(line) = line {
                    refused.file = format!("{label}:{line}");
                }
                refused
            })?;
        let (options, scene) = (scenario.run_options(Cancel::default()), scenario.scene);
        if scene.models.is_empty() {
            return Err(scene_err("models", "the scene has no models to run".into()));
        }
        for m in &metrics {
            m.check(&scene).map_err(|message| r.with_line(scene_err(&format!("[metrics] {}", m.name), message)))?;
        }
        scenes.push(Planned { index, values, scene, options });
    }
    let base = std::path::absolute(&base).unwrap_or(base);
    let plot = match top.plot {
        None => None,
        Some(table) => {
            let mut wrapped = Table::new();
            wrapped.insert("plot".to_string(), table);
            let text = toml::to_string(&wrapped).map_err(|e| r.err("plot", e.to_string()))?;
            // Validated where it was written, so that its errors name their lines.
            let written = root.get("plot");
            let options = crate::plot::PlotOptions::from_node(written).map_err(|(key, m)| r.err(&key, m))?;
            for (figure, o) in &options.per_figure {
                if let Some(i) = o.runs.iter().flatten().find(|i| **i >= scenes.len()) {
                    let key = format!("[plot.{figure}] runs");
                    return Err(r.err(
                        &key,
                        format!("{i} is not allowed: the sweep's scenes are 0 to {}", scenes.len().saturating_sub(1)),
                    ));
                }
            }
            Some(text)
        }
    };
    Ok(Sweep { file, base, columns, metrics, scenes, plot })
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn spaced_values_hit_both_ends_and_are_even_in_value_or_in_log() {
        assert_eq!(spaced(0.23, 0.36, 1, false), vec![0.23]);
        let lin = spaced(0.23, 0.36, 5, false);
        assert_eq!((lin[0], lin[4]), (0.23, 0.36));
        assert!(lin.windows(2).all(|w| ((w[1] - w[0]) - 0.0325).abs() < 1e-15));
        let log = spaced(1e-4, 1.0, 5, true);
        assert_eq!((log[0], log[4]), (1e-4, 1.0));
        for (k, v) in log.iter().enumerate() {
            assert!((v / 10f64.powi(k as i32 - 4) - 1.0).abs() < 1e-14, "{v}");
        }
    }

    #[test]
    fn latin_hypercube_has_one_point_per_stratum_and_a_seed_reproduces_it() {
        let n = 50;
        let p = latin_hypercube(n, 3, 7);
        for d in 0..3 {
            let mut strata: Vec<usize> = p.iter().map(|x| (x[d] * n as f64).floor() as usize).collect();
            strata.sort_unstable();
            assert_eq!(strata, (0..n).collect::<Vec<_>>(), "dimension {d}");
        }
        assert_eq!(p, latin_hypercube(n, 3, 7));
        assert_ne!(p, latin_hypercube(n, 3, 8));
        // Uniform within strata: the mean of each coordinate is near 1/2 (the strata fix it to within 1/(2n)).
        for d in 0..3 {
            let mean = p.iter().map(|x| x[d]).sum::<f64>() / n as f64;
            assert!((mean - 0.5).abs() < 0.5 / n as f64, "{mean}");
        }
    }

    #[test]
    fn error_paths_are_toml_paths() {
        assert_eq!(error_path("[load] s_star"), "load.s_star");
        assert_eq!(error_path("[mesh] cells (from --cells)"), "mesh.cells");
        assert_eq!(error_path("models"), "models");
    }
}
