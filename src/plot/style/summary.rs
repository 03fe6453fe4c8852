//! Figures as data: what a reader sees in each file (titles, axes, lines' colours, legend), for
//! checks that do not read pixels.

use super::{Panel, Scene};
use plotters::style::RGBColor;

/// One panel as data: what a reader of the figure sees, without the pixels.
#[derive(Debug, Clone, PartialEq)]
pub struct PanelSummary {
    /// The panel's title.
    pub title: String,
    /// The x axis's label.
    pub x_label: String,
    /// The y axis's label.
    pub y_label: String,
    /// The axes' ranges as drawn.
    pub x_range: (f64, f64),
    /// The y axis's range.
    pub y_range: (f64, f64),
    /// Per line: its colour (`#rrggbb`) and number of points.
    pub series: Vec<(String, usize)>,
    /// Its inset, if any.
    pub inset: Option<Box<PanelSummary>>,
}

/// One figure file as data: its stem, panels and legend (text and swatch colour).
#[derive(Debug, Clone, PartialEq)]
pub struct FigureSummary {
    /// The file stem.
    pub stem: String,
    /// Its panels.
    pub panels: Vec<PanelSummary>,
    /// The legend's entries: a label and its line pattern.
    pub legend: Vec<(String, Option<String>)>,
    /// A heat map's colour bar: the values its ends stand for.
    pub colour_bar: Option<(f64, f64)>,
}

fn hex(c: RGBColor) -> String {
    format!("#{:02x}{:02x}{:02x}", c.0, c.1, c.2)
}

fn panel_summary(p: &Panel) -> PanelSummary {
    let (x_range, y_range) = p.axes();
    PanelSummary {
        title: p.title.clone(),
        x_label: p.x_label.clone(),
        y_label: p.y_label.clone(),
        x_range,
        y_range,
        series: p.series.iter().map(|s| (hex(s.colour), s.points.len())).collect(),
        inset: p.inset.as_deref().map(|i| Box::new(panel_summary(i))),
    }
}

/// The data a scene draws.
pub(crate) fn summary(stem: String, scene: &Scene) -> FigureSummary {
    match scene {
        Scene::Lines(f) => FigureSummary {
            stem,
            panels: f.panels.iter().map(panel_summary).collect(),
            legend: f.legend.iter().map(|e| (e.label.clone(), e.key.map(|k| hex(k.0)))).collect(),
            colour_bar: None,
        },
        Scene::Heat(f) => FigureSummary {
            stem,
            panels: f
                .panels
                .iter()
                .map(|p| PanelSummary {
                    title: p.title.clone(),
                    x_label: f.x_label.clone(),
                    y_label: f.y_label.clone(),
                    x_range: p.x_range,
                    y_range: p.y_range,
                    series: Vec::new(),
                    inset: None,
                })
                .collect(),
            legend: vec![(f.bar_label.clone(), None)],
            colour_bar: Some(f.value_range),
        },
    }
}
