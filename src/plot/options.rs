//! The scenario's `[plot]` table: which figures, and per figure its window, positions, axis ranges,
//! units, panels and inset. Validated like the rest of the scene: a wrong key is one message naming it.
//!
//! ```toml
//! [plot]
//! figures = ["probes", "relative-porosity"]
//! [plot.relative-porosity]
//! t = [3, 21]          # time window (time-course figures; profiles: the times shown)
//! Z = [1.0]            # positions shown (probes)
//! models = ["FIB"]     # models shown
//! phi = [0, 0.004]     # an axis range, named by the quantity on that axis
//! units = "GPa"        # stresses in GPa (E_f from run.json) instead of over E_f
//! panels = [["theta_0 = 0.23", "theta_0 = 0.29"], ["E_m = 1e-5 E_f"]]   # law sets per panel
//! titles = ["theta_0 varied", "E_m varied"]                             # their titles
//! inset = { model = "NH", t = [0, 3], mirror = true }   # probes: a small second axis
//! runs = [0, 2]        # overlays: which runs (a sweep's scene indices; folders by position from 0)
//! ```
//!
//! A sweep file may carry a `[plot]` table of its own: `tendon plot` on the sweep's folder (kept with
//! `--keep all`) uses it instead of the base scenario's, so the overlays have options (figure 7c's
//! porosity zoom) that the single-load figures drawn from the base scene do not.

use super::Figure;
use crate::toml_read::Node;
use std::collections::BTreeMap;

/// How stresses are shown.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub enum Units {
    /// Over E_f, as the solver works.
    #[default]
    NonDimensional,
    /// In GPa, with the E_f the run recorded.
    Gpa,
}

/// A smaller second axis inside each panel of the probes figure (paper figure 6a): one model's
/// curves over a window; with `mirror`, the unloading curves drawn as `s* - f(t - t1)` over the
/// loading ones, which shows whether loading and unloading are symmetric.
#[derive(Debug, Clone, PartialEq, Default)]
pub struct Inset {
    /// The model the inset draws (default: the figure's first).
    pub model: Option<String>,
    /// The inset's time range.
    pub t: Option<(f64, f64)>,
    /// Whether the inset is drawn mirrored.
    pub mirror: bool,
}

/// One figure's options; absent keys keep the defaults.
#[derive(Debug, Clone, PartialEq, Default)]
pub struct FigureOptions {
    /// The time range drawn.
    pub t: Option<(f64, f64)>,
    /// The positions Z drawn.
    pub z: Option<Vec<f64>>,
    /// The models drawn (default: all).
    pub models: Option<Vec<String>>,
    /// Axis ranges by quantity name (`phi`, `stress`, `R_c`, `relative` for phi/phi_ss, ...).
    pub ranges: BTreeMap<String, (f64, f64)>,
    /// The stress units of the axes.
    pub units: Units,
    /// The law-set labels of each panel.
    pub panels: Option<Vec<Vec<String>>>,
    /// Panel titles, in panel order (the stress laws' panels).
    pub titles: Option<Vec<String>>,
    /// An inset, if asked for.
    pub inset: Option<Inset>,
    /// The runs an overlay shows: scene indices of a sweep folder, else positions among the folders.
    pub runs: Option<Vec<usize>>,
    /// E_f in GPa from the scene, for folders without a run.json (`tendon laws`).
    pub e_f_gpa: Option<f64>,
}

impl FigureOptions {
    /// The axis range set for a quantity.
    pub fn range(&self, quantity: &str) -> Option<(f64, f64)> {
        self.ranges.get(quantity).copied()
    }

    /// Whether a model (by name or file prefix) is shown.
    pub fn shows(&self, model: &str) -> bool {
        self.models.as_ref().is_none_or(|m| m.iter().any(|n| n.eq_ignore_ascii_case(model)))
    }

    /// Whether the run with this index is shown.
    pub fn shows_run(&self, index: usize) -> bool {
        self.runs.as_ref().is_none_or(|r| r.contains(&index))
    }

    /// Whether a time lies in the window.
    pub fn in_window(&self, t: f64) -> bool {
        self.t.is_none_or(|(a, b)| t >= a && t <= b)
    }
}

/// The whole `[plot]` table.
#[derive(Debug, Clone, PartialEq, Default)]
pub struct PlotOptions {
    /// The figures `--plot` draws (empty: every figure the outputs allow).
    pub(crate) figures: Vec<Figure>,
    /// The options of each figure that has some.
    pub(crate) per_figure: BTreeMap<Figure, FigureOptions>,
    /// E_f in GPa, the scale of stresses shown in GPa (the scene's material).
    pub(crate) e_f_gpa: Option<f64>,
}

/// Read-only: made by [`PlotOptions::from_node`], which validated every key.
impl PlotOptions {
    /// The figures `--plot` draws (empty: every figure the outputs allow).
    pub fn figures(&self) -> &[Figure] {
        &self.figures
    }

    /// The options of each figure that has some.
    pub fn per_figure(&self) -> &BTreeMap<Figure, FigureOptions> {
        &self.per_figure
    }

    /// E_f in GPa, the scale of stresses shown in GPa (the scene's material).
    pub fn e_f_gpa(&self) -> Option<f64> {
        self.e_f_gpa
    }

    /// The options of one figure (defaults when the table has none).
    pub fn of(&self, figure: Figure) -> FigureOptions {
        let mut o = self.per_figure.get(&figure).cloned().unwrap_or_default();
        o.e_f_gpa = self.e_f_gpa;
        o
    }

    /// Reads a `[plot]` table; an error is (key, message), the key as `[plot.<figure>] <key>`.
    pub fn from_node(table: Option<&Node>) -> Result<PlotOptions, (String, String)> {
        let mut out = PlotOptions::default();
        let Some(value) = table else { return Ok(out) };
        let table = value.entries().ok_or_else(|| ("[plot]".to_string(), "must be a table".to_string()))?;
        for (key, v) in table {
            if key == "figures" {
                let at = "[plot] figures".to_string();
                let names = v.as_array().ok_or_else(|| (at.clone(), "must be a list of figure names".to_string()))?;
                for n in names {
                    let name = n.as_str().ok_or_else(|| (at.clone(), format!("{n} is not a figure name")))?;
                    out.figures.push(name.parse().map_err(|e: super::PlotError| (at.clone(), e.to_string()))?);
                }
                continue;
            }
            let figure: Figure = key.parse().map_err(|e: super::PlotError| {
                (format!("[plot] {key}"), format!("unknown key: expected figures or a figure's table ({e})"))
            })?;
            let section = format!("[plot.{}]", figure.name());
            let t = v.entries().ok_or_else(|| (section.clone(), "must be a table of options".to_string()))?;
            out.per_figure.insert(figure, figure_options(t, &section)?);
        }
        Ok(out)
    }
}

fn number(v: &Node) -> Option<f64> {
    v.as_number().filter(|x| x.is_finite())
}

fn numbers(v: &Node) -> Option<Vec<f64>> {
    v.as_array()?.iter().map(number).collect()
}

/// `[a, b]` with a < b.
fn window(v: &Node, key: &str) -> Result<(f64, f64), (String, String)> {
    match numbers(v).as_deref() {
        Some(&[a, b]) if a < b => Ok((a, b)),
        _ => Err((key.to_string(), format!("{v} is not allowed: must be [low, high] with low < high"))),
    }
}

fn strings(v: &Node, key: &str, what: &str) -> Result<Vec<String>, (String, String)> {
    v.as_array()
        .and_then(|a| a.iter().map(|s| s.as_str().map(str::to_string)).collect::<Option<Vec<_>>>())
        .ok_or_else(|| (key.to_string(), format!("{v} is not allowed: must be a list of {what}")))
}
/// The names an axis range may take: the output quantities, then the figures' own axes (`relative`
/// for phi / phi_ss, ...), in the registry's order.
fn axis_names() -> Vec<&'static str> {
    let mut names: Vec<&'static str> = crate::scene::QUANTITIES.iter().map(|q| q.name).collect();
    for axis in Figure::all().flat_map(|f| f.spec().axes) {
        if !names.contains(axis) {
            names.push(axis);
        }
    }
    names
}

fn figure_options(table: &[(String, Node)], section: &str) -> Result<FigureOptions, (String, String)> {
    let mut o = FigureOptions::default();
    for (key, v) in table {
        let at = format!("{section} {key}");
        match key.as_str() {
            "t" => o.t = Some(window(v, &at)?),
            "Z" => {
                let z = numbers(v).filter(|z| !z.is_empty() && z.iter().all(|q| (0.0..=1.0).contains(q)));
                o.z = Some(z.ok_or_else(|| (at.clone(), format!("{v} is not allowed: must be positions in [0, 1]")))?);
            }
            "models" => {
                let names = strings(v, &at, "model names")?;
                for n in &names {
                    if crate::scene::Model::from_key(n).is_none() {
                        return Err((
                            at,
                            format!("\"{n}\" is not allowed: must be {}", crate::scene::Model::choices()),
                        ));
                    }
                }
                o.models = Some(names);
            }
            "units" => {
                o.units = match v.as_str() {
                    Some("GPa") => Units::Gpa,
                    Some("E_f") => Units::NonDimensional,
                    _ => return Err((at, format!("{v} is not allowed: must be \"E_f\" or \"GPa\""))),
                }
            }
            "panels" => {
                let groups = v.as_array().and_then(|a| {
                    a.iter()
                        .map(|g| {
                            g.as_array()?.iter().map(|s| s.as_str().map(str::to_string)).collect::<Option<Vec<_>>>()
                        })
                        .collect::<Option<Vec<_>>>()
                });
                match groups {
                    Some(g) if !g.is_empty() && g.iter().all(|p| !p.is_empty()) => o.panels = Some(g),
                    _ => return Err((at, format!("{v} is not allowed: must be a list of lists of law-set labels"))),
                }
            }
            "titles" => o.titles = Some(strings(v, &at, "panel titles")?),
            "runs" => {
                let runs = v.as_array().and_then(|a| {
                    a.iter().map(|i| i.as_integer().and_then(|i| usize::try_from(i).ok())).collect::<Option<Vec<_>>>()
                });
                match runs {
                    Some(r) if !r.is_empty() => o.runs = Some(r),
                    _ => return Err((at, format!("{v} is not allowed: must be a list of run indices (0, 1, ...)"))),
                }
            }
            "inset" => {
                let t = v.entries().ok_or_else(|| (at.clone(), "must be a table: { model, t, mirror }".to_string()))?;
                let mut inset = Inset::default();
                for (k, iv) in t {
                    let ik = format!("{section} inset.{k}");
                    match k.as_str() {
                        "t" => inset.t = Some(window(iv, &ik)?),
                        "model" => {
                            let name = iv.as_str().filter(|n| crate::scene::Model::from_key(n).is_some());
                            let name = name.ok_or_else(|| {
                                (ik.clone(), format!("{iv} is not allowed: must be {}", crate::scene::Model::choices()))
                            })?;
                            inset.model = Some(name.to_string());
                        }
                        "mirror" => {
                            inset.mirror = iv.as_bool().ok_or_else(|| (ik.clone(), format!("{iv} is not a boolean")))?
                        }
                        _ => return Err((ik, "unknown key: expected model, t, mirror".to_string())),
                    }
                }
                o.inset = Some(inset);
            }
            name if axis_names().contains(&name) => {
                o.ranges.insert(name.to_string(), window(v, &at)?);
            }
            _ => {
                return Err((
                    at,
                    format!(
                        "unknown key: expected t, Z, models, units, panels, titles, inset, runs or an axis ({})",
                        axis_names().join(", ")
                    ),
                ))
            }
        }
    }
    Ok(o)
}
