//! Reading the run folder: CSV tables, `run.json`, and which files exist.

use super::PlotError;
pub(crate) use crate::table::Table;
use crate::table::{BadCell, ColumnError, Empty, ReadError};
use std::collections::HashMap;
use std::ops::Range;
use std::path::{Path, PathBuf};
use std::rc::Rc;

/// How the figures read a run's tables: a column that is missing or holds a cell that is not a
/// number is an error naming the file; an empty cell is a missing value (NaN), as `laws.csv` writes
/// the parts a law does not have.
pub(crate) trait Columns {
    /// A numeric column.
    fn num(&self, name: &str) -> Result<&[f64], PlotError>;
    /// A column read as text (named when the table was loaded).
    fn labels(&self, name: &str) -> Result<&[String], PlotError>;
}

impl Columns for Table {
    fn num(&self, name: &str) -> Result<&[f64], PlotError> {
        let message = match self.numbers(name, Empty::IsNan) {
            Ok(values) => return Ok(values),
            Err(ColumnError::Missing { .. }) => format!("no numeric column '{name}'"),
            Err(ColumnError::Duplicate { .. }) => format!("column '{name}' appears more than once"),
            Err(ColumnError::NotANumber { cell, .. }) => not_a_number(name, &cell),
        };
        Err(PlotError::Parse { path: self.source().into(), message })
    }

    fn labels(&self, name: &str) -> Result<&[String], PlotError> {
        self.text(name)
            .ok_or_else(|| PlotError::Parse { path: self.source().into(), message: format!("no column '{name}'") })
    }
}

fn not_a_number(column: &str, cell: &BadCell) -> String {
    format!("line {}: column '{column}': '{}' is not a number", cell.line, cell.text)
}

fn read_error(path: &Path, e: ReadError) -> PlotError {
    let message = match e {
        ReadError::Unreadable { source, .. } => return PlotError::Io { path: path.to_path_buf(), source },
        ReadError::Malformed { line: Some(line), message, .. } => format!("line {line}: {message}"),
        ReadError::Malformed { line: None, message, .. } => message,
    };
    PlotError::Parse { path: path.to_path_buf(), message }
}

/// Consecutive row ranges sharing one value (rows grouped by `t`).
pub(crate) fn blocks(t: &[f64]) -> Vec<Range<usize>> {
    let mut start = 0;
    t.chunk_by(|a, b| a.to_bits() == b.to_bits())
        .map(|chunk| {
            let r = start..start + chunk.len();
            start = r.end;
            r
        })
        .collect()
}

/// One model's entry in `run.json`.
#[derive(Debug, Clone, Default)]
pub(crate) struct ModelInfo {
    pub name: String,
    pub phi_ss: Option<f64>,
    pub s_star_max: Option<f64>,
}

/// The parts of `run.json` the figures use; other keys are ignored.
#[derive(Debug, Clone, Default)]
pub(crate) struct RunInfo {
    pub models: Vec<ModelInfo>,
    pub t1: Option<f64>,
    /// The whole file: runs are told apart by what differs in it.
    pub json: serde_json::Value,
}

impl RunInfo {
    fn read(path: &Path) -> Result<RunInfo, PlotError> {
        let text =
            std::fs::read_to_string(path).map_err(|source| PlotError::Io { path: path.to_path_buf(), source })?;
        let v: serde_json::Value = serde_json::from_str(&text)
            .map_err(|e| PlotError::Parse { path: path.to_path_buf(), message: e.to_string() })?;
        let num = |v: &serde_json::Value, k: &str| v.get(k).and_then(serde_json::Value::as_f64);
        let Some(listed) = v.get("models").and_then(serde_json::Value::as_array) else {
            let message = "no \"models\" list: not the run.json of a tendon run".to_string();
            return Err(PlotError::Parse { path: path.to_path_buf(), message });
        };
        let models = listed
            .iter()
            .filter_map(|m| {
                Some(ModelInfo {
                    name: m.get("name")?.as_str()?.to_string(),
                    phi_ss: num(m, "phi_ss").filter(|x| x.is_finite() && *x != 0.0),
                    s_star_max: num(m, "s_star_max").filter(|x| x.is_finite() && *x != 0.0),
                })
            })
            .collect();
        let t1 = v.get("load").and_then(|l| {
            let kind = l.get("kind").and_then(serde_json::Value::as_str);
            // Only load-unload has a single switch time worth splitting at.
            if kind.is_none_or(|k| k == "load-unload") {
                num(l, "t1").filter(|x| x.is_finite())
            } else {
                None
            }
        });
        Ok(RunInfo { models, t1, json: v })
    }

    /// E_f in GPa, the stress scale.
    pub fn e_f_gpa(&self) -> Option<f64> {
        self.json.pointer("/material/E_f_GPa").and_then(serde_json::Value::as_f64)
    }

    /// The load's s* over E_f.
    pub fn s_star(&self) -> Option<f64> {
        self.json.pointer("/load/s_star").and_then(serde_json::Value::as_f64)
    }

    /// The scenario text the run was made from.
    pub fn scenario(&self) -> Option<&str> {
        self.json.get("scenario").and_then(serde_json::Value::as_str)
    }

    /// The entry for a model prefix (case-insensitive name match).
    pub fn model(&self, key: &str) -> Option<&ModelInfo> {
        self.models.iter().find(|m| m.name.eq_ignore_ascii_case(key))
    }
}

/// The files present for one model, with their headers.
#[derive(Debug, Clone)]
pub(crate) struct ModelFiles {
    /// Lower-case file prefix, e.g. `fib`.
    pub key: String,
    /// Name shown in legends, e.g. `FIB`.
    pub name: String,
    pub fields: Option<Vec<String>>,
    pub probes: Option<Vec<String>>,
    pub averages: Option<Vec<String>>,
    pub boundary: Option<Vec<String>>,
}

impl ModelFiles {
    pub fn fields_path(&self, dir: &Path) -> PathBuf {
        dir.join(format!("{}_fields.csv", self.key))
    }
    pub fn probes_path(&self, dir: &Path) -> PathBuf {
        self.time_course(dir, "probes")
    }
    pub fn averages_path(&self, dir: &Path) -> PathBuf {
        self.time_course(dir, "averages")
    }
    pub fn boundary_path(&self, dir: &Path) -> PathBuf {
        self.time_course(dir, "boundary")
    }

    /// A time course: its `_dense` file (sampled at the figure times) when the run wrote one.
    fn time_course(&self, dir: &Path, kind: &str) -> PathBuf {
        let dense = dir.join(format!("{}_{kind}_dense.csv", self.key));
        if dense.is_file() {
            dense
        } else {
            dir.join(format!("{}_{kind}.csv", self.key))
        }
    }
}

/// What the run folder holds, from headers only (cheap enough to call often).
#[derive(Debug, Clone)]
pub(crate) struct Survey {
    pub dir: PathBuf,
    pub models: Vec<ModelFiles>,
    pub laws: Option<Vec<String>>,
    pub run: Option<RunInfo>,
}

fn has_cols(header: &Option<Vec<String>>, cols: &[&str]) -> bool {
    header.as_ref().is_some_and(|h| cols.iter().all(|c| h.iter().any(|x| x == c)))
}

/// Columns other than `t` and `Z`.
pub(crate) fn data_columns(header: &[String]) -> Vec<String> {
    header.iter().filter(|c| c.as_str() != "t" && c.as_str() != "Z").cloned().collect()
}

impl Survey {
    /// A survey of nothing, for folders that cannot be read at all.
    pub fn empty(dir: &Path) -> Survey {
        Survey { dir: dir.to_path_buf(), models: Vec::new(), laws: None, run: None }
    }

    /// Looks at `dir`; with `strict`, unreadable files are errors, else absent.
    pub fn new(dir: &Path, strict: bool) -> Result<Survey, PlotError> {
        let run_path = dir.join("run.json");
        let run = if run_path.is_file() {
            match RunInfo::read(&run_path) {
                Ok(r) => Some(r),
                Err(e) if strict => return Err(e),
                Err(_) => None,
            }
        } else {
            None
        };
        // The registry's file prefixes are tried even when `run.json` does not list them.
        let mut keys: Vec<String> = crate::scene::Model::all().map(|m| m.file_prefix().to_string()).collect();
        if let Some(r) = &run {
            for m in &r.models {
                let k = m.name.to_ascii_lowercase();
                if !keys.contains(&k) && !k.is_empty() && !k.contains(['/', '\\', '.']) {
                    keys.push(k);
                }
            }
        }
        let header = |path: PathBuf| -> Result<Option<Vec<String>>, PlotError> {
            if !path.is_file() {
                return Ok(None);
            }
            match read_header(&path) {
                // An empty table is a damaged one: drawing without it would drop its model silently.
                Ok(h) if h.is_empty() && strict => Err(PlotError::Parse {
                    path,
                    message: "empty: not even a header row (remove it or run again)".into(),
                }),
                Ok(h) => Ok(Some(h)),
                Err(e) if strict => Err(e),
                Err(_) => Ok(None),
            }
        };
        let mut models = Vec::new();
        for key in keys {
            let name = run.as_ref().and_then(|r| r.model(&key)).map(|m| m.name.clone()).unwrap_or_else(|| {
                crate::scene::Model::from_key(&key).map_or_else(|| key.clone(), |m| m.name().to_string())
            });
            let mut m = ModelFiles { key, name, fields: None, probes: None, averages: None, boundary: None };
            m.fields = header(m.fields_path(dir))?;
            m.probes = header(m.probes_path(dir))?;
            m.averages = header(m.averages_path(dir))?;
            m.boundary = header(m.boundary_path(dir))?;
            if m.fields.is_some() || m.probes.is_some() || m.averages.is_some() || m.boundary.is_some() {
                models.push(m);
            }
        }
        let laws = header(dir.join("laws.csv"))?;
        Ok(Survey { dir: dir.to_path_buf(), models, laws, run })
    }

    fn info(&self, key: &str) -> Option<&ModelInfo> {
        self.run.as_ref().and_then(|r| r.model(key))
    }

    /// phi_ss for a model from run.json.
    pub fn phi_ss(&self, key: &str) -> Option<f64> {
        self.info(key).and_then(|m| m.phi_ss)
    }

    /// s_star_max for a model from run.json.
    pub fn s_star_max(&self, key: &str) -> Option<f64> {
        self.info(key).and_then(|m| m.s_star_max)
    }

    /// The switch time of a load-unload run.
    pub fn t1(&self) -> Option<f64> {
        self.run.as_ref().and_then(|r| r.t1)
    }

    /// Models whose fields file has `t`, `Z` and at least one field.
    pub fn profile_models(&self) -> Vec<&ModelFiles> {
        self.models
            .iter()
            .filter(|m| {
                has_cols(&m.fields, &["t", "Z"]) && m.fields.as_ref().is_some_and(|h| !data_columns(h).is_empty())
            })
            .collect()
    }

    /// Models whose probes file has `t`, `Z` and at least one field.
    pub fn probe_models(&self) -> Vec<&ModelFiles> {
        self.models
            .iter()
            .filter(|m| {
                has_cols(&m.probes, &["t", "Z"]) && m.probes.as_ref().is_some_and(|h| !data_columns(h).is_empty())
            })
            .collect()
    }

    /// Models with phi at the bone end available, and phi_ss known.
    pub fn relative_porosity_models(&self) -> Vec<&ModelFiles> {
        self.models
            .iter()
            .filter(|m| {
                self.phi_ss(&m.key).is_some()
                    && (has_cols(&m.probes, &["t", "Z", "phi"]) || has_cols(&m.fields, &["t", "Z", "phi"]))
            })
            .collect()
    }

    /// Models with averages and both normalisations known.
    pub fn hysteresis_models(&self) -> Vec<&ModelFiles> {
        self.models
            .iter()
            .filter(|m| {
                has_cols(&m.averages, &["t", "s_avg", "e_avg"])
                    && self.phi_ss(&m.key).is_some()
                    && self.s_star_max(&m.key).is_some()
            })
            .collect()
    }

    /// Models with a boundary file (total stress, extension, inflow at the muscle end).
    pub fn boundary_models(&self) -> Vec<&ModelFiles> {
        self.models.iter().filter(|m| has_cols(&m.boundary, &["t", "s_total", "extension"])).collect()
    }

    /// Models whose fields include `field` (a heat map's quantity).
    pub fn heatmap_models(&self, field: &str) -> Vec<&ModelFiles> {
        self.models.iter().filter(|m| has_cols(&m.fields, &["t", "Z", field])).collect()
    }

    /// Whether `laws.csv` has these columns.
    pub fn laws_with(&self, cols: &[&str]) -> bool {
        has_cols(&self.laws, cols)
    }
}

fn read_header(path: &Path) -> Result<Vec<String>, PlotError> {
    Table::read_header(path).map_err(|e| read_error(path, e))
}

/// Reads each table at most once per `plot_dir` call (fields files can be large).
pub(crate) struct Loader {
    dir: PathBuf,
    cache: HashMap<PathBuf, Rc<Table>>,
}

impl Loader {
    pub fn new(survey: &Survey) -> Loader {
        Loader { dir: survey.dir.clone(), cache: HashMap::new() }
    }

    fn load(&mut self, path: PathBuf, text: &[&str]) -> Result<Rc<Table>, PlotError> {
        if let Some(t) = self.cache.get(&path) {
            return Ok(Rc::clone(t));
        }
        let t = Rc::new(Table::from_path(&path, text).map_err(|e| read_error(&path, e))?);
        // Strict at once, for every column: a figure leaves out a panel whose column is absent, never
        // one whose file is damaged.
        if let Some((column, cell)) = t.first_bad_cell(text, Empty::IsNan) {
            return Err(PlotError::Parse { path, message: not_a_number(column, cell) });
        }
        self.cache.insert(path, Rc::clone(&t));
        Ok(t)
    }

    pub fn fields(&mut self, m: &ModelFiles) -> Result<Rc<Table>, PlotError> {
        let p = m.fields_path(&self.dir);
        self.load(p, &[])
    }

    pub fn probes(&mut self, m: &ModelFiles) -> Result<Rc<Table>, PlotError> {
        let p = m.probes_path(&self.dir);
        self.load(p, &[])
    }

    pub fn averages(&mut self, m: &ModelFiles) -> Result<Rc<Table>, PlotError> {
        let p = m.averages_path(&self.dir);
        self.load(p, &[])
    }

    pub fn boundary(&mut self, m: &ModelFiles) -> Result<Rc<Table>, PlotError> {
        let p = m.boundary_path(&self.dir);
        self.load(p, &[])
    }

    pub fn laws(&mut self) -> Result<Rc<Table>, PlotError> {
        let p = self.dir.join("laws.csv");
        self.load(p, &["label", "law"])
    }
}
