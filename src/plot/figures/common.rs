//! What the figure families share: panel titles and axis labels of fields, stress units, the run's
//! load and E_f, and the guide colours.

use super::super::data::{blocks, data_columns};
use super::super::options::{FigureOptions, Units};
use super::super::runs::Run;
use super::super::style::short_number;
use super::super::PlotError;
use crate::scene::QUANTITIES;
use plotters::style::RGBColor;

/// Panels per row in grids.
pub(super) const COLS: usize = 3;
/// Positions closer than this are the same probe.
pub(super) const Z_TOL: f64 = 1e-9;
/// Grey for reference lines (steady state, switch time).
pub(super) const GUIDE: RGBColor = RGBColor(150, 150, 150);
/// Near-black for legend samples of line styles and the NH law.
pub(super) const INK: RGBColor = RGBColor(40, 40, 40);

/// Panel title and axis label of a field, from the output quantities' list (unknown: its name).
pub(super) fn field_text(field: &str) -> (String, String) {
    let (title, symbol) = QUANTITIES.iter().find(|q| q.name == field).map_or((field, field), |q| (q.title, q.symbol));
    (title.to_string(), symbol.to_string())
}

pub(super) fn panel_title(i: usize, text: &str) -> String {
    let letter = char::from_u32('a' as u32 + (i % 26) as u32).unwrap_or('?');
    format!("({letter}) {text}")
}

/// Fields in canonical order, then unknown ones in header order.
pub(super) fn ordered_fields(headers: &[&[String]]) -> Vec<String> {
    let mut all: Vec<String> = Vec::new();
    for h in headers {
        for c in data_columns(h) {
            if !all.contains(&c) {
                all.push(c);
            }
        }
    }
    // The quantities' list is in the paper's panel order; unknown fields follow.
    let mut out: Vec<String> =
        QUANTITIES.iter().filter(|q| all.iter().any(|c| c == q.name)).map(|q| q.name.to_string()).collect();
    for c in all {
        if !out.contains(&c) {
            out.push(c);
        }
    }
    out
}

/// Distinct t values of a table (rows grouped by t).
pub(super) fn block_times(t: &[f64]) -> Vec<(f64, std::ops::Range<usize>)> {
    blocks(t).into_iter().filter_map(|r| t.get(r.start).map(|&v| (v, r))).collect()
}

/// The one run a single-run figure draws.
pub(super) fn single(runs: &mut [Run]) -> Result<&mut Run, PlotError> {
    runs.first_mut().ok_or_else(|| PlotError::Parse { path: ".".into(), message: "no run folder".to_string() })
}

/// Fields that carry a stress (scaled by E_f when the figure is in GPa).
fn is_stress(field: &str) -> bool {
    matches!(field, "stress" | "P" | "s_f" | "s_m" | "s_total" | "s_avg")
}

/// The factor stresses are multiplied by and the axis symbol's unit for a figure's units.
pub(super) struct StressUnits {
    scale: f64,
    gpa: bool,
}

impl StressUnits {
    pub(super) fn new(o: &FigureOptions, e_f_gpa: Option<f64>) -> StressUnits {
        match (o.units, e_f_gpa) {
            (Units::Gpa, Some(e)) => StressUnits { scale: e, gpa: true },
            _ => StressUnits { scale: 1.0, gpa: false },
        }
    }

    /// The value factor for a field.
    pub(super) fn of(&self, field: &str) -> f64 {
        if is_stress(field) {
            self.scale
        } else {
            1.0
        }
    }

    /// An axis symbol: `s′/E_f` becomes `s′ (GPa)`.
    pub(super) fn symbol(&self, field: &str, symbol: &str) -> String {
        if self.gpa && is_stress(field) {
            format!("{} (GPa)", symbol.trim_end_matches("/E_f"))
        } else {
            symbol.to_string()
        }
    }
}

/// The E_f a figure's GPa axes use: the run's record, else the scene's.
pub(super) fn e_f(run: &Run, o: &FigureOptions) -> Option<f64> {
    run.survey.run.as_ref().and_then(|r| r.e_f_gpa()).or(o.e_f_gpa)
}

/// `s* = 0.0025 E_f` for a run's load, when recorded.
pub(super) fn load_text(run: &Run) -> Option<String> {
    run.survey.run.as_ref().and_then(|r| r.s_star()).map(|s| format!("s* = {} E_f", short_number(s)))
}

/// Linear interpolation of `ys(xs)` at `x` (xs ascending).
pub(super) fn interp(xs: &[f64], ys: &[f64], x: f64) -> Option<f64> {
    let k = xs.partition_point(|&q| q < x);
    match (k.checked_sub(1).and_then(|j| xs.get(j).zip(ys.get(j))), xs.get(k).zip(ys.get(k))) {
        (Some((&x0, &y0)), Some((&x1, &y1))) if x1 > x0 => Some(y0 + (y1 - y0) * (x - x0) / (x1 - x0)),
        (_, Some((&x1, &y1))) if x1 == x => Some(y1),
        (Some((_, &y0)), None) => Some(y0),
        (None, Some((_, &y1))) => Some(y1),
        _ => None,
    }
}
