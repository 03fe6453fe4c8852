//! A fit's figure for one experiment: the data and the fitted curve, and the weighted residuals
//! below them.

use super::style::{category, ensure_font, write_scene, Dash, LegendEntry, LineFigure, Panel, Scene, Series};
use super::{Format, PlotError};
use std::path::Path;

/// One experiment's data and fitted model, for [`fit_figure`].
pub struct FitCurves<'a> {
    /// The upper panel's title.
    pub title: &'a str,
    /// The time axis' label (both panels).
    pub x_label: &'a str,
    /// The observable's axis label.
    pub y_label: &'a str,
    /// (t, measured value).
    pub data: &'a [(f64, f64)],
    /// (t, model value) along the run.
    pub model: &'a [(f64, f64)],
    /// (t, (data - model) / sigma).
    pub residuals: &'a [(f64, f64)],
}

/// Draw the figure at `path`: data as dots, the model as a line, the weighted residuals below with
/// the zero line.
pub fn fit_figure(path: &Path, format: Format, c: &FitCurves) -> Result<(), PlotError> {
    ensure_font()?;
    let (data_colour, model_colour) = (category(0), category(1));
    let mut top = Panel::new(c.title, c.x_label, c.y_label);
    top.series.push(Series { points: c.model.to_vec(), colour: model_colour, dash: Dash::Solid, width: 2 });
    top.markers = c.data.iter().map(|&q| (q, data_colour)).collect();
    let mut bottom = Panel::new("residuals", c.x_label, "(data - model) / sigma");
    let span = c.data.iter().map(|q| q.0).fold((f64::INFINITY, f64::NEG_INFINITY), |(a, b), t| (a.min(t), b.max(t)));
    let zero = vec![(span.0, 0.0), (span.1, 0.0)];
    bottom.series.push(Series { points: zero, colour: model_colour, dash: Dash::Dashed, width: 1 });
    bottom.markers = c.residuals.iter().map(|&q| (q, data_colour)).collect();
    let figure = LineFigure {
        panels: vec![top, bottom],
        legend: vec![
            LegendEntry::line(data_colour, Dash::Dotted, "data"),
            LegendEntry::line(model_colour, Dash::Solid, "fit"),
        ],
        cols: 2,
    };
    write_scene(path, format, &Scene::Lines(figure))
}
