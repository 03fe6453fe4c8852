//! Figures drawn from the output folder of a run.
//!
//! The solver writes plain CSV/JSON files (the contract below); this module only
//! reads them back, so figures can be redrawn without re-running a simulation.
//!
//! # Inputs (all optional; a missing piece disables only the figures needing it)
//! - `<model>_fields.csv` (`model` = a file prefix of the model registry, `scene::MODELS`, or a
//!   model `run.json` names): `t,Z,<fields>`, rows grouped by `t`.
//! - `<model>_probes.csv`: `t,Z,<fields>`, one row per (t, probe Z).
//! - `<model>_averages.csv`: `t,s_avg,e_avg`.
//! - `laws.csv`: `label,law,...,phi,stress,dstress,...`, one row per (label, phi).
//! - `run.json`: `models[].{name,phi_ss,s_star_max}` and `load.{kind,t1,t2}`.
//!
//! # Outputs, in `<dir>/figures/` (`<ext>` = `svg` or `png`, `<model>` lower-case)
//! | figure | files | needs |
//! |---|---|---|
//! | `profiles` | `<model>_profiles.<ext>` per model, plus `profiles.<ext>` overlaying all models when two or more exist | `<model>_fields.csv` |
//! | `probes` | `probes.<ext>` | `<model>_probes.csv` |
//! | `relative-porosity` | `relative_porosity.<ext>` | `phi` in `<model>_probes.csv` (else `<model>_fields.csv`), `phi_ss` in `run.json` |
//! | `diffusivity` | `diffusivity.<ext>` | `label,phi,dstress` in `laws.csv` |
//! | `stress-laws` | `stress_laws.<ext>` | `label,phi,stress` in `laws.csv` |
//! | `hysteresis` | `hysteresis.<ext>` | `<model>_averages.csv`, `phi_ss` and `s_star_max` in `run.json` |
//! | `rc-heatmap` | `rc_heatmap_<model>.<ext>` per model with `R_c` | `R_c` in `<model>_fields.csv` |
//! | `broken-heatmap` | `broken_heatmap_<model>.<ext>` per model with `broken_fraction` | `broken_fraction` in `<model>_fields.csv` |
//! | `reaction` | `reaction.<ext>` | `t,s_total` in `<model>_boundary.csv` |
//! | `stress-extension` | `stress_extension.<ext>` | `extension,s_total` in `<model>_boundary.csv` |
//!
//! Conventions (the paper's, from the registry): FIB solid, NH dashed, linear dotted; profile times and
//! probe positions run light to dark. Profiles show at most 10 times, nearest to
//! 0, 0.001, 0.002, 0.003, 0.005, 0.01, ... (always the first, the last and the
//! load-unload switch `t1`), so runs with thousands of outputs stay readable.
//! Grids are 500 x 380 px per panel, up to 3 columns; single panels 800 x 600;
//! heat maps 900 x 620; a legend strip sits on top. Text is 17-21 px.
//!
//! Text is rendered with DejaVu Sans embedded in the binary (crate `dejavu`), so
//! PNGs need no system fonts; SVGs name the `sans-serif` family. PNGs are drawn
//! at twice the size and averaged down, because the bitmap backend does not
//! anti-alias lines. Heat maps are embedded in SVGs as a PNG image.
//!
//! # Layout
//! Each figure is one row of the registry, `FIGURES` in `figures/mod.rs`: its name, whether it is a
//! time course, overlays runs or is a heat map, what it needs from the folder, its builder and its
//! axis keys. The builders live in `figures/` by family; `style/` draws scenes (primitives, line
//! layout and legends, heat maps) and writes the files; `data` and `runs` read the folders.

mod data;
mod figures;
mod fit;
mod options;
mod runs;
mod style;
#[cfg(test)]
mod tests;
mod work_precision;

pub use figures::{figure_names, figures_help, Figure};
pub use fit::{fit_figure, FitCurves};
pub use options::{FigureOptions, Inset, PlotOptions, Units};
pub use style::Dash;
pub use work_precision::{log_log_svg, work_precision_svg, Series};

use std::fmt;
use std::path::{Path, PathBuf};
use std::str::FromStr;

/// Output image format.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash)]
pub enum Format {
    /// Scalable vector graphics (for papers; text stays text).
    Svg,
    /// Portable network graphics (for quick looks and viewers without SVG).
    Png,
}

impl Format {
    /// File extension, also used to pick the encoder.
    pub fn extension(self) -> &'static str {
        match self {
            Format::Svg => "svg",
            Format::Png => "png",
        }
    }
}

impl fmt::Display for Format {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        f.write_str(self.extension())
    }
}

impl FromStr for Format {
    type Err = PlotError;
    fn from_str(s: &str) -> Result<Self, Self::Err> {
        match s.trim().to_ascii_lowercase().as_str() {
            "svg" => Ok(Format::Svg),
            "png" => Ok(Format::Png),
            _ => Err(PlotError::UnknownName { kind: "format", name: s.to_string(), expected: "svg, png".to_string() }),
        }
    }
}

/// Why a figure could not be drawn; file errors name the file.
#[derive(Debug, thiserror::Error)]
pub enum PlotError {
    /// Reading or writing a file failed.
    #[error("{}: {source}", path.display())]
    Io {
        /// The file concerned.
        path: PathBuf,
        /// The underlying error.
        source: std::io::Error,
    },
    /// A CSV or JSON input is malformed.
    #[error("{}: {message}", path.display())]
    Parse {
        /// The file concerned.
        path: PathBuf,
        /// What is wrong, with the line where known.
        message: String,
    },
    /// A requested figure lacks an input in the folder.
    #[error("{}: cannot draw figure {figure}: needs {needs}", dir.display())]
    Unavailable {
        /// The figure asked for.
        figure: Figure,
        /// The run folder.
        dir: PathBuf,
        /// Which inputs are missing.
        needs: String,
    },
    /// The drawing library failed while rendering a file.
    #[error("{}: drawing failed: {message}", path.display())]
    Draw {
        /// The figure file being drawn.
        path: PathBuf,
        /// The library's message.
        message: String,
    },
    /// A file at a figure's name that tendon did not draw (its folder's list does not name it, or
    /// the folder has none, from an older version): it is the user's.
    #[error("{}: not a figure tendon drew (its folder's list of drawn figures does not name it): move it away, or draw over it with `tendon plot --force`", path.display())]
    NotDrawn {
        /// The file.
        path: PathBuf,
    },
    /// A figure or format name did not parse.
    #[error("unknown {kind} '{name}' (expected one of: {expected})")]
    UnknownName {
        /// "figure" or "format".
        kind: &'static str,
        /// The name given.
        name: String,
        /// The accepted names.
        expected: String,
    },
}

/// A missing or malformed input is bad input; a failed write is an output error.
impl crate::exit::Classified for PlotError {
    fn class(&self) -> crate::exit::ErrorClass {
        match self {
            PlotError::Io { .. } | PlotError::Draw { .. } | PlotError::NotDrawn { .. } => {
                crate::exit::ErrorClass::Output
            }
            PlotError::Parse { .. } | PlotError::Unavailable { .. } | PlotError::UnknownName { .. } => {
                crate::exit::ErrorClass::Input
            }
        }
    }
}

/// Figures that the files in `dir` allow (unreadable files count as absent).
pub fn available_figures(dir: &Path) -> Vec<Figure> {
    let survey = data::Survey::new(dir, false).unwrap_or_else(|_| data::Survey::empty(dir));
    Figure::all().filter(|f| f.check(&survey).is_ok()).collect()
}

/// Draws figures from the run folder `dir` into `dir/figures/`, with the scene's `[plot]` options
/// (`None`: those of the scenario recorded in its run.json).
pub fn plot_dir(
    dir: &Path,
    format: Format,
    only: Option<&[Figure]>,
    options: Option<&PlotOptions>,
) -> Result<Vec<PathBuf>, PlotError> {
    plot_runs(&[dir.to_path_buf()], &dir.join("figures"), format, only, options, false)
}

/// Refuse, before a run that will draw into `dir/figures/`, a file there at the name of a figure it
/// may draw (one of `only`, else any) that tendon did not draw: the run would end refused after its
/// solve. Some of them the run's files may not allow; a user's file at their names is refused too.
pub fn check_not_drawn(dir: &Path, format: Format, only: &[Figure]) -> Result<(), PlotError> {
    let out_dir = dir.join("figures");
    let drawn = crate::output::drawn(&out_dir);
    let mut figures: Box<dyn Iterator<Item = Figure>> =
        if only.is_empty() { Box::new(Figure::all()) } else { Box::new(only.iter().copied()) };
    match figures.find_map(|f| {
        let name = format!("{}.{}", f.name(), format.extension());
        let path = out_dir.join(&name);
        (path.symlink_metadata().is_ok() && !drawn.contains(&name)).then_some(path)
    }) {
        Some(path) => Err(PlotError::NotDrawn { path }),
        None => Ok(()),
    }
}

/// The folder overlay figures go to by default: a sweep folder's `figures/`; `None` for several folders.
pub fn default_out(dirs: &[PathBuf]) -> Option<PathBuf> {
    match dirs {
        [one] => Some(one.join("figures")),
        _ => None,
    }
}

/// Draws figures from one or several run folders (or sweep folders kept with `--keep all`) into
/// `out_dir`. One run draws every figure its files allow; several runs draw the figures that
/// overlay runs, each run labelled by what differs in its run.json.
///
/// With `only == None` every available figure is drawn; a figure named in `only` that the folders
/// cannot support is an error (the scenario or the command line asked for it).
/// Each file is written to a temporary name and renamed into place, so a reader never sees a
/// half-written figure. A file at a figure's name that tendon did not draw is refused before any is
/// drawn, unless `force`. Returns the paths written.
pub fn plot_runs(
    dirs: &[PathBuf],
    out_dir: &Path,
    format: Format,
    only: Option<&[Figure]>,
    options: Option<&PlotOptions>,
    force: bool,
) -> Result<Vec<PathBuf>, PlotError> {
    let scenes = scenes(dirs, only, options)?;
    if scenes.is_empty() {
        return Ok(Vec::new());
    }
    let drawn = crate::output::drawn(out_dir);
    let file_name = |stem: &str| format!("{stem}.{}", format.extension());
    if let Some((stem, _)) = scenes.iter().find(|(stem, _)| {
        let path = out_dir.join(file_name(stem));
        !force && path.symlink_metadata().is_ok() && !drawn.contains(&file_name(stem))
    }) {
        return Err(PlotError::NotDrawn { path: out_dir.join(file_name(stem)) });
    }
    style::ensure_font()?;
    std::fs::create_dir_all(out_dir).map_err(|source| PlotError::Io { path: out_dir.to_path_buf(), source })?;
    let mut written = Vec::new();
    for (stem, scene) in scenes {
        let path = out_dir.join(file_name(&stem));
        style::write_scene(&path, format, &scene)?;
        written.push(path);
    }
    // What tendon drew is its own: a rerun of another scene removes it, a user's file beside it stays.
    let names: Vec<String> =
        written.iter().filter_map(|p| p.file_name()).map(|n| n.to_string_lossy().into_owned()).collect();
    crate::output::record_drawn(out_dir, &names)
        .map_err(|source| PlotError::Io { path: out_dir.join(crate::output::DRAWN), source })?;
    Ok(written)
}

/// What [`plot_runs`] would draw, as data: per file its panels (title, axis labels and ranges as
/// drawn, the lines' colours) and legend, so figures can be checked without reading pixels.
pub fn summarise(
    dirs: &[PathBuf],
    only: Option<&[Figure]>,
    options: Option<&PlotOptions>,
) -> Result<Vec<FigureSummary>, PlotError> {
    Ok(scenes(dirs, only, options)?.into_iter().map(|(stem, scene)| style::summary(stem, &scene)).collect())
}

pub use style::{FigureSummary, PanelSummary};

/// The runs of `folders`, each labelled by what differs between them when there are several.
fn open_runs(folders: &[(usize, PathBuf)]) -> Result<Vec<runs::Run>, PlotError> {
    let mut runs: Vec<runs::Run> = folders.iter().map(|(i, d)| runs::Run::open(*i, d)).collect::<Result<_, _>>()?;
    if runs.len() > 1 {
        let infos: Vec<(PathBuf, Option<&serde_json::Value>)> =
            runs.iter().map(|r| (r.survey.dir.clone(), r.survey.run.as_ref().map(|i| &i.json))).collect();
        let labels = runs::labels(&infos);
        for (r, l) in runs.iter_mut().zip(labels) {
            r.label = l;
        }
    }
    Ok(runs)
}

/// The figures of `dirs`, each with its file stem.
fn scenes(
    dirs: &[PathBuf],
    only: Option<&[Figure]>,
    options: Option<&PlotOptions>,
) -> Result<Vec<(String, style::Scene)>, PlotError> {
    let folders = runs::expand(dirs)?;
    let mut all = open_runs(&folders)?;
    let first = folders.first().map(|f| f.1.clone()).unwrap_or_default();
    // No options given: the sweep's own `[plot]`, else the scenario's the first run recorded.
    let sweep = match (options, dirs) {
        (None, [one]) if one.join("sweep.json").is_file() => sweep_options(one)?,
        _ => None,
    };
    // A sweep's `figures` are what its folder draws when the command line names none.
    let from_sweep = sweep.as_ref().map(|o| o.figures.clone()).filter(|f| !f.is_empty());
    let only = only.or(from_sweep.as_deref());
    let recorded = match (options, sweep) {
        (Some(_), _) => PlotOptions::default(),
        (None, Some(o)) => o,
        (None, None) => recorded_options(all.first().map(|r| &r.survey), &first)?,
    };
    let options = options.unwrap_or(&recorded);
    // A figure's runs: those its `runs` option names, else all of them.
    let chosen = |f: Figure| -> Result<Option<Vec<(usize, PathBuf)>>, PlotError> {
        let Some(wanted) = options.of(f).runs else { return Ok(None) };
        let picked: Vec<(usize, PathBuf)> = folders.iter().filter(|(i, _)| wanted.contains(i)).cloned().collect();
        if picked.len() < wanted.len() {
            let have: Vec<String> = folders.iter().map(|(i, _)| i.to_string()).collect();
            return Err(PlotError::Unavailable {
                figure: f,
                dir: first.clone(),
                needs: format!("the runs {wanted:?} of [plot.{f}] runs (the folders have runs {})", have.join(", ")),
            });
        }
        Ok(Some(picked))
    };
    let check = |f: Figure| -> Result<(), String> {
        let picked = chosen(f).map_err(|e| e.to_string())?;
        let runs: Vec<&runs::Run> = match &picked {
            Some(p) => all.iter().filter(|r| p.iter().any(|(i, _)| *i == r.index)).collect(),
            None => all.iter().collect(),
        };
        if runs.len() > 1 && !f.overlays_runs() {
            return Err("a single run folder (it does not overlay runs)".to_string());
        }
        runs.iter().try_for_each(|r| f.check(&r.survey))
    };
    let wanted: Vec<Figure> = match only {
        Some(list) => {
            let mut v: Vec<Figure> = Vec::new();
            for f in list {
                if !v.contains(f) {
                    chosen(*f)?;
                    check(*f).map_err(|needs| PlotError::Unavailable { figure: *f, dir: first.clone(), needs })?;
                    v.push(*f);
                }
            }
            v.sort();
            v
        }
        None => Figure::all().filter(|f| check(*f).is_ok()).collect(),
    };
    let mut out = Vec::new();
    for fig in wanted {
        let o = options.of(fig);
        match chosen(fig)? {
            // Opened again so that the labels name what differs among the runs shown.
            Some(picked) => out.extend(fig.build(&mut open_runs(&picked)?, &o)?),
            None => out.extend(fig.build(&mut all, &o)?),
        }
    }
    Ok(out)
}

/// The `[plot]` table a sweep file gave, as its folder's sweep.json recorded it (`None` if none).
fn sweep_options(dir: &Path) -> Result<Option<PlotOptions>, PlotError> {
    let path = dir.join("sweep.json");
    let parse = |message: String| PlotError::Parse { path: path.clone(), message };
    let text = std::fs::read_to_string(&path).map_err(|source| PlotError::Io { path: path.clone(), source })?;
    let json: serde_json::Value = serde_json::from_str(&text).map_err(|e| parse(e.to_string()))?;
    let Some(plot) = json.get("plot").and_then(|p| p.as_str()) else { return Ok(None) };
    let root = crate::toml_read::parse(plot).map_err(|e| parse(format!("plot: {e}")))?;
    PlotOptions::from_node(root.get("plot")).map(Some).map_err(|(key, m)| parse(format!("plot: {key}: {m}")))
}

/// The `[plot]` options of the scenario a run recorded (defaults when it recorded none).
fn recorded_options(survey: Option<&data::Survey>, dir: &Path) -> Result<PlotOptions, PlotError> {
    let Some(text) = survey.and_then(|s| s.run.as_ref()).and_then(|r| r.scenario()) else {
        return Ok(PlotOptions::default());
    };
    let parse = |message: String| PlotError::Parse { path: dir.join("run.json"), message };
    let root = crate::toml_read::parse(text).map_err(|e| parse(format!("scenario: {e}")))?;
    PlotOptions::from_node(root.get("plot")).map_err(|(key, m)| parse(format!("scenario: {key}: {m}")))
}
