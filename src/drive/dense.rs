//! Dense output for time-course figures: the figure times and their sampler.

use super::{RunOptions, Sampler};
use crate::scene::Scene;
use crate::table::Table;

/// Output points the scene's time-course figures are drawn from, when its `[output] times` alone
/// would draw polylines: 401 evenly spaced (400 intervals) over the run and the phase switches, served by dense
/// interpolation (they never shorten a step). `None` when the scene asks for no time-course figure,
/// records every step anyway, or has no time course to record.
pub fn figure_times(scene: &Scene, options: &RunOptions) -> Option<Vec<f64>> {
    const POINTS: usize = 400;
    let o = &scene.output;
    let recorded = !o.probes.is_empty() || o.averages || o.boundary;
    let phases = scene.load.as_ref()?.phases();
    let (first, last) = (phases.first()?, phases.last()?);
    if !options.figure_courses || !recorded || o.times.is_none() {
        return None;
    }
    let (a, b) = (first.t_start, last.t_end);
    let mut times: Vec<f64> = (0..=POINTS).map(|k| a + (b - a) * k as f64 / POINTS as f64).collect();
    times.extend(phases.iter().map(|p| p.t_start));
    times.sort_by(f64::total_cmp);
    times.dedup();
    Some(times)
}

/// The sampler of a scene's figure times and how far it has been served.
pub(super) struct Dense {
    pub(super) sampler: Sampler,
    pub(super) times: Vec<f64>,
    pub(super) next: usize,
}

impl Dense {
    pub(super) fn tables(self) -> Vec<(&'static str, Table)> {
        let s = self.sampler;
        [("probes_dense", s.probes_table), ("averages_dense", s.averages_table), ("boundary_dense", s.boundary_table)]
            .into_iter()
            .filter_map(|(name, t)| Some((name, t?)))
            .collect()
    }
}
