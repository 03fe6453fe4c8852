//! The figure registry: one row per figure in [`FIGURES`]. A new figure is its builder (a file of this
//! folder, or a function in the file of its family) and a row; names, parsing, the command line's
//! list, the `[plot]` keys, what a folder must hold and the drawing all read the table.
//!
//! Families: `profiles` (fields against Z), `time_courses` (probes, relative porosity, hysteresis),
//! `laws` (laws.csv), `heat_maps` (a field over (Z, t)), `boundary` (the muscle end); `common` holds
//! what they share.

mod boundary;
mod common;
mod heat_maps;
mod laws;
mod profiles;
mod time_courses;

pub(crate) use heat_maps::{GridSampler, HeatMap};
#[cfg(test)]
pub(crate) use profiles::select_times;

use super::data::Survey;
use super::options::FigureOptions;
use super::runs::Run;
use super::style::Scene;
use super::PlotError;
use crate::scene::{Output, Quantity};
use std::fmt;
use std::str::FromStr;

/// The files a figure draws: each one's stem (the name without extension) and scene.
pub(crate) type Scenes = Result<Vec<(String, Scene)>, PlotError>;

/// Whether a scene's `[output]` asks for what a figure needs.
pub(crate) type Asked = fn(&Output) -> bool;

/// Everything the tool knows about one figure.
pub(crate) struct FigureSpec {
    /// Kebab-case name in scenario files (`[plot] figures`, `[plot.<name>]`) and on the command line.
    pub name: &'static str,
    /// Drawn against time: a scene asking for it gets dense output times for its time courses.
    pub time_course: bool,
    /// Overlays several runs (`tendon plot DIR DIR...`, a sweep folder), a line or panel per run.
    pub overlays_runs: bool,
    /// A heat map's field, title and colour bar.
    pub heat_map: Option<HeatMap>,
    /// Whether a run folder holds what the figure needs ...
    pub available: fn(Figure, &Survey) -> bool,
    /// ... and what that is, for the message when it does not.
    pub needs: &'static str,
    /// What a scene must ask `[output]` for so that its run writes what the figure needs, and the
    /// test of it (`None`: the figure reads laws.csv, which `tendon laws` writes).
    pub asks: Option<(&'static str, Asked)>,
    /// Draws the figure from its runs (one, unless it overlays runs).
    pub build: fn(Figure, &mut [Run], &FigureOptions) -> Scenes,
    /// Axis-range keys of `[plot.<name>]` beyond the output quantities' names, which are keys too.
    pub axes: &'static [&'static str],
}

/// Every figure, in the order they are drawn.
pub(crate) static FIGURES: &[FigureSpec] = &[
    // Fields against Z at selected times (paper figures 3 and 5).
    FigureSpec {
        name: "profiles",
        time_course: false,
        overlays_runs: false,
        heat_map: None,
        available: |_, s| !s.profile_models().is_empty(),
        needs: "a <model>_fields.csv with columns t,Z and a field",
        asks: Some(("[output] fields", |o| !o.fields.is_empty())),
        build: profiles::profiles,
        axes: &[],
    },
    // Probe time courses, one line per probe Z (paper figure 6a).
    FigureSpec {
        name: "probes",
        time_course: true,
        overlays_runs: false,
        heat_map: None,
        available: |_, s| !s.probe_models().is_empty(),
        needs: "a <model>_probes.csv with columns t,Z and a field",
        asks: Some(("[output] probes", |o| !o.probes.is_empty())),
        build: time_courses::probes,
        axes: &[],
    },
    // phi(Z=1,t)/phi_ss per model (paper figures 4a and 6b).
    FigureSpec {
        name: "relative-porosity",
        time_course: true,
        overlays_runs: true,
        heat_map: None,
        available: |_, s| !s.relative_porosity_models().is_empty(),
        needs: "phi in <model>_probes.csv or <model>_fields.csv, and that model's phi_ss in run.json",
        asks: Some(("phi in [output] probe_fields (with probes) or fields", |o| {
            (!o.probes.is_empty() && o.probe_fields.contains(&Quantity::Phi)) || o.fields.contains(&Quantity::Phi)
        })),
        build: time_courses::relative_porosity,
        axes: &["relative"],
    },
    // ds'/dphi against phi per law, from `laws.csv` (paper figure 4b).
    FigureSpec {
        name: "diffusivity",
        time_course: false,
        overlays_runs: false,
        heat_map: None,
        available: |_, s| s.laws_with(&["label", "phi", "dstress"]),
        needs: "laws.csv with columns label,phi,dstress",
        asks: None,
        build: laws::diffusivity,
        axes: &[],
    },
    // s' against phi per law with phi_c marked (paper figure 2).
    FigureSpec {
        name: "stress-laws",
        time_course: false,
        overlays_runs: false,
        heat_map: None,
        available: |_, s| s.laws_with(&["label", "phi", "stress"]),
        needs: "laws.csv with columns label,phi,stress",
        asks: None,
        build: laws::stress_laws,
        axes: &[],
    },
    // Normalised average stress against average strain (paper figure 7a).
    FigureSpec {
        name: "hysteresis",
        time_course: true,
        overlays_runs: true,
        heat_map: None,
        available: |_, s| !s.hysteresis_models().is_empty(),
        needs: "a <model>_averages.csv (t,s_avg,e_avg) and that model's phi_ss and s_star_max in run.json",
        asks: Some(("[output] averages = true", |o| o.averages)),
        build: time_courses::hysteresis,
        axes: &["s_avg", "e_avg"],
    },
    // R_c(Z,t) as a heat map with a colour bar (paper figure 7b).
    FigureSpec {
        name: "rc-heatmap",
        time_course: false,
        overlays_runs: true,
        heat_map: Some(HeatMap { field: "R_c", title: "Fraction of taut fibrils R_c(Z, t)", range: Some((0.0, 1.0)) }),
        available: heat_maps::available,
        needs: "a <model>_fields.csv with columns t,Z,R_c",
        asks: Some(("R_c in [output] fields", |o| o.fields.contains(&Quantity::RC))),
        build: heat_maps::heat_maps,
        axes: &[],
    },
    // The broken fibril fraction over (Z, t) as a heat map (fibril breaking).
    FigureSpec {
        name: "broken-heatmap",
        time_course: false,
        overlays_runs: true,
        heat_map: Some(HeatMap { field: "broken_fraction", title: "Broken fibril fraction (Z, t)", range: None }),
        available: heat_maps::available,
        needs: "a <model>_fields.csv with columns t,Z,broken_fraction",
        asks: Some(("broken_fraction in [output] fields", |o| o.fields.contains(&Quantity::Broken))),
        build: heat_maps::heat_maps,
        axes: &[],
    },
    // The total stress at the muscle end against time (the reaction under displacement control).
    FigureSpec {
        name: "reaction",
        time_course: true,
        overlays_runs: false,
        heat_map: None,
        available: |_, s| !s.boundary_models().is_empty(),
        needs: "a <model>_boundary.csv with columns t,s_total,extension ([output] boundary = true)",
        asks: Some(("[output] boundary = true", |o| o.boundary)),
        build: boundary::reaction,
        axes: &["s_total"],
    },
    // The total stress against the extension: the loop an experiment shows.
    FigureSpec {
        name: "stress-extension",
        time_course: true,
        overlays_runs: false,
        heat_map: None,
        available: |_, s| !s.boundary_models().is_empty(),
        needs: "a <model>_boundary.csv with columns t,s_total,extension ([output] boundary = true)",
        asks: Some(("[output] boundary = true", |o| o.boundary)),
        build: boundary::stress_extension,
        axes: &["s_total"],
    },
];

/// One kind of figure, a row of the registry; a kind may write several files (one per model).
#[derive(Clone, Copy)]
pub struct Figure(&'static FigureSpec);

impl Figure {
    /// Every figure, in the order they are drawn.
    pub fn all() -> impl Iterator<Item = Figure> {
        FIGURES.iter().map(Figure)
    }

    /// Kebab-case name used in scenario files and on the command line.
    pub fn name(self) -> &'static str {
        self.0.name
    }

    /// Whether the figure is drawn from a run's results (not from laws.csv).
    pub fn draws_runs(self) -> bool {
        self.0.asks.is_some()
    }

    /// What a scene's `[output]` lacks for its run to write what this figure needs (`None`: it asks
    /// for that, or the figure does not draw a run).
    pub fn lacking(self, output: &Output) -> Option<&'static str> {
        self.0.asks.filter(|(_, asked)| !asked(output)).map(|(what, _)| what)
    }

    /// Figures against time: a scene asking for one gets dense output times for its time courses.
    pub fn is_time_course(self) -> bool {
        self.0.time_course
    }

    /// Figures that overlay several runs (`tendon plot DIR DIR...`, a sweep folder).
    pub fn overlays_runs(self) -> bool {
        self.0.overlays_runs
    }

    /// The field a heat map shows (empty for other figures).
    pub fn heatmap_field(self) -> &'static str {
        self.0.heat_map.map_or("", |h| h.field)
    }

    /// The registry's row.
    pub(crate) fn spec(self) -> &'static FigureSpec {
        self.0
    }

    /// The stem of the figure's file (of each file, before the model's key, for several): its name
    /// with underscores, `stress_laws`.
    pub(crate) fn stem(self) -> String {
        self.0.name.replace('-', "_")
    }

    /// Ok if the folder `survey` describes holds what the figure needs, else what that is.
    pub(crate) fn check(self, survey: &Survey) -> Result<(), String> {
        if (self.0.available)(self, survey) {
            Ok(())
        } else {
            Err(self.0.needs.to_string())
        }
    }

    /// Draws the figure's files from its runs.
    pub(crate) fn build(self, runs: &mut [Run], o: &FigureOptions) -> Scenes {
        (self.0.build)(self, runs, o)
    }

    /// The place in the registry: figures sort, and are drawn, in this order.
    fn position(self) -> usize {
        FIGURES.iter().position(|s| s.name == self.0.name).unwrap_or(usize::MAX)
    }
}

/// A figure drawn into one file, named after the figure.
fn one(fig: Figure, scene: Scene) -> Vec<(String, Scene)> {
    vec![(fig.stem(), scene)]
}

impl PartialEq for Figure {
    fn eq(&self, other: &Self) -> bool {
        self.name() == other.name()
    }
}

impl Eq for Figure {}

impl std::hash::Hash for Figure {
    fn hash<H: std::hash::Hasher>(&self, state: &mut H) {
        self.name().hash(state)
    }
}

impl Ord for Figure {
    fn cmp(&self, other: &Self) -> std::cmp::Ordering {
        self.position().cmp(&other.position())
    }
}

impl PartialOrd for Figure {
    fn partial_cmp(&self, other: &Self) -> Option<std::cmp::Ordering> {
        Some(self.cmp(other))
    }
}

impl fmt::Debug for Figure {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        f.write_str(self.name())
    }
}

impl fmt::Display for Figure {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        f.write_str(self.name())
    }
}

impl FromStr for Figure {
    type Err = PlotError;
    fn from_str(s: &str) -> Result<Self, Self::Err> {
        let key = s.trim().to_ascii_lowercase().replace('_', "-");
        Figure::all().find(|f| f.name() == key).ok_or_else(|| PlotError::UnknownName {
            kind: "figure",
            name: s.to_string(),
            expected: figure_names().join(", "),
        })
    }
}

/// The registered figures' names, in the order they are drawn.
pub fn figure_names() -> Vec<&'static str> {
    Figure::all().map(Figure::name).collect()
}

/// The paragraph on figures of `tendon plot --help`, from the registry: every figure's name, and those
/// that overlay several runs.
pub fn figures_help() -> String {
    let overlays: Vec<&str> = Figure::all().filter(|f| f.overlays_runs()).map(Figure::name).collect();
    let overlays = match overlays.split_last() {
        Some((last, rest)) if !rest.is_empty() => format!("{} and {last}", rest.join(", ")),
        _ => overlays.join(""),
    };
    let text = format!(
        "Figures: {}. Several runs overlay {overlays}, each run named by what differs in its run.json \
         (s* = 0.0025 E_f). The [plot] options of the scenario in run.json apply; on a sweep folder, those \
         of the sweep file's [plot] if it has one.",
        figure_names().join(", ")
    );
    wrap(&text, 100)
}

/// Words flowed into lines of at most `width` characters (a longer word has a line of its own).
fn wrap(text: &str, width: usize) -> String {
    let mut lines: Vec<String> = Vec::new();
    for word in text.split(' ') {
        match lines.last_mut() {
            Some(line) if line.chars().count() + 1 + word.chars().count() <= width => {
                line.push(' ');
                line.push_str(word);
            }
            _ => lines.push(word.to_string()),
        }
    }
    lines.join("\n")
}
