//! The muscle end, from `<model>_boundary.csv`: the reaction against time and the stress-extension loop.

use super::super::data::Columns;
use super::super::options::FigureOptions;
use super::super::runs::Run;
use super::super::style::{category, finite_range, model_dash, LegendEntry, LineFigure, Panel, Scene, Series};
use super::super::PlotError;
use super::common::{e_f, single, StressUnits};
use super::{one, Figure, Scenes};

/// The total stress at the muscle end against time (the reaction under displacement control).
pub(super) fn reaction(fig: Figure, runs: &mut [Run], o: &FigureOptions) -> Scenes {
    Ok(one(fig, boundary_curves(single(runs)?, o, "t", "Total stress at the muscle end", "t")?))
}

/// The total stress against the extension: the loop an experiment shows.
pub(super) fn stress_extension(fig: Figure, runs: &mut [Run], o: &FigureOptions) -> Scenes {
    let title = "Total stress against extension";
    Ok(one(fig, boundary_curves(single(runs)?, o, "extension", title, "extension u = -U(0, t)")?))
}

/// s_total from `<model>_boundary.csv` against one of its columns, a line per model (FIB solid, NH
/// dashed): the reaction against time, or the stress-extension loop.
fn boundary_curves(
    run: &mut Run,
    o: &FigureOptions,
    x_column: &str,
    title: &str,
    x_label: &str,
) -> Result<Scene, PlotError> {
    let units = StressUnits::new(o, e_f(run, o));
    let scale = units.of("s_total");
    let mut series = Vec::new();
    let mut legend = Vec::new();
    for (i, m) in run.survey.boundary_models().into_iter().filter(|m| o.shows(&m.name)).enumerate() {
        let table = run.loader.boundary(m)?;
        let (t, x, s) = (table.num("t")?, table.num(x_column)?, table.num("s_total")?);
        let points = (0..t.len().min(x.len()).min(s.len()))
            .filter(|&k| o.in_window(t[k]))
            .map(|k| (x[k], s[k] * scale))
            .collect();
        let (colour, dash) = (category(i), model_dash(&m.key));
        legend.push(LegendEntry::line(colour, dash, m.name.clone()));
        series.push(Series { points, colour, dash, width: 3 });
    }
    let x = finite_range(series.iter().flat_map(|s| s.points.iter().map(|p| p.0)));
    let y = o.range("s_total").or_else(|| finite_range(series.iter().flat_map(|s| s.points.iter().map(|p| p.1))));
    let mut p = Panel::new(title, x_label, units.symbol("s_total", "s_total/E_f"));
    (p.series, p.x_range, p.y_range) = (series, x, y);
    Ok(Scene::Lines(LineFigure { panels: vec![p], legend, cols: 1 }))
}
