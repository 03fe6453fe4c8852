//! Turning tables into figures: which lines go in which panel. One file per family of figures.

mod boundary;
mod common;
mod heat_maps;
mod laws;
mod profiles;
mod time_courses;

pub(crate) use heat_maps::GridSampler;
#[cfg(test)]
pub(crate) use profiles::select_times;

use super::options::FigureOptions;
use super::runs::Run;
use super::style::Scene;
use super::{Figure, PlotError};
use common::single;

/// Builds the scenes of one figure kind, each with its file stem.
pub(crate) fn build(fig: Figure, runs: &mut [Run], o: &FigureOptions) -> Result<Vec<(String, Scene)>, PlotError> {
    let one = |s: Scene, stem: &str| vec![(stem.to_string(), s)];
    match fig {
        Figure::Profiles => profiles::profiles(single(runs)?, o),
        Figure::Probes => time_courses::probes(single(runs)?, o).map(|s| one(s, "probes")),
        Figure::RelativePorosity => time_courses::relative_porosity(runs, o).map(|s| one(s, "relative_porosity")),
        Figure::Diffusivity => laws::laws(single(runs)?, o, false).map(|s| one(s, "diffusivity")),
        Figure::StressLaws => laws::laws(single(runs)?, o, true).map(|s| one(s, "stress_laws")),
        Figure::Hysteresis => time_courses::hysteresis(runs, o).map(|s| one(s, "hysteresis")),
        Figure::RcHeatmap | Figure::BrokenHeatmap => heat_maps::heatmaps(fig, runs, o),
        Figure::Reaction => boundary::boundary_curves(single(runs)?, o, "t", "Total stress at the muscle end", "t")
            .map(|s| one(s, "reaction")),
        Figure::StressExtension => boundary::boundary_curves(
            single(runs)?,
            o,
            "extension",
            "Total stress against extension",
            "extension u = -U(0, t)",
        )
        .map(|s| one(s, "stress_extension")),
    }
}
