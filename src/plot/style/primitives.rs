//! Drawing primitives: the font and text sizes, the supersampling scale, colours and line patterns,
//! and the text of numbers on axes and in legends.

use super::super::PlotError;
use plotters::coord::Shift;
use plotters::prelude::*;
use plotters::style::{register_font, FontStyle};
use std::path::PathBuf;
use std::sync::OnceLock;

/// Font family name the embedded font is registered under.
pub(crate) const FONT: &str = "sans-serif";
/// Tick label size in px: readable when a grid is shrunk to a paper column.
pub(crate) const TICK_PX: u32 = 17;
/// Axis title size in px.
pub(crate) const DESC_PX: u32 = 20;
/// Panel title size in px.
pub(crate) const TITLE_PX: u32 = 21;
/// Legend text size in px.
pub(crate) const LEGEND_PX: u32 = 18;

/// Multiplier for every pixel length when drawing on a supersampled canvas.
#[derive(Debug, Clone, Copy)]
pub(crate) struct Scale(pub(super) u32);

impl Scale {
    pub(super) fn u(self, v: u32) -> u32 {
        v * self.0
    }
    pub(super) fn i(self, v: i32) -> i32 {
        v * self.0 as i32
    }
    pub(super) fn font(self, px: u32) -> (&'static str, u32) {
        (FONT, self.u(px))
    }
    pub(super) fn stroke(self, c: RGBColor, w: u32) -> ShapeStyle {
        c.stroke_width(self.u(w))
    }
}

/// Registers the embedded DejaVu Sans once, so no system font is needed.
pub(crate) fn ensure_font() -> Result<(), PlotError> {
    static DONE: OnceLock<bool> = OnceLock::new();
    let ok = *DONE.get_or_init(|| register_font(FONT, FontStyle::Normal, dejavu::sans::regular()).is_ok());
    if ok {
        Ok(())
    } else {
        Err(PlotError::Draw {
            path: PathBuf::from("DejaVuSans.ttf"),
            message: "embedded font could not be loaded".to_string(),
        })
    }
}

/// Linear interpolation in a colour table at `x` in [0, 1].
fn table_colour(table: &[(u8, u8, u8)], x: f64) -> RGBColor {
    let n = table.len();
    if n == 0 {
        return BLACK;
    }
    let x = if x.is_finite() { x.clamp(0.0, 1.0) } else { 0.0 };
    let pos = x * (n - 1) as f64;
    let i = (pos.floor() as usize).min(n - 1);
    let j = (i + 1).min(n - 1);
    let f = pos - i as f64;
    let (a, b) = (table.get(i), table.get(j));
    match (a, b) {
        (Some(a), Some(b)) => {
            let mix = |p: u8, q: u8| (p as f64 + (q as f64 - p as f64) * f).round() as u8;
            RGBColor(mix(a.0, b.0), mix(a.1, b.1), mix(a.2, b.2))
        }
        _ => BLACK,
    }
}

/// Viridis at nine stops: perceptually uniform and colour-blind safe.
const VIRIDIS: [(u8, u8, u8); 9] = [
    (68, 1, 84),
    (72, 40, 120),
    (62, 73, 137),
    (49, 104, 142),
    (38, 130, 142),
    (31, 158, 137),
    (53, 183, 121),
    (110, 206, 88),
    (253, 231, 37),
];

/// Viridis colour map for the heat map.
pub(super) fn viridis(x: f64) -> RGBColor {
    table_colour(&VIRIDIS, x)
}

/// Light-to-dark ramp (yellow-green-blue, as ColorBrewer YlGnBu): the hue shift
/// keeps ten lines apart better than one hue; the lightest stays visible on white.
const RAMP: [(u8, u8, u8); 6] =
    [(127, 205, 187), (65, 182, 196), (29, 145, 192), (34, 94, 168), (37, 52, 148), (8, 29, 88)];

/// Colour `i` of `n` along the light-to-dark ramp (times, probe positions).
pub(crate) fn ramp(i: usize, n: usize) -> RGBColor {
    let x = if n <= 1 { 1.0 } else { i as f64 / (n - 1) as f64 };
    table_colour(&RAMP, x)
}

/// Categorical colours (Tableau 10) for labels and models.
const CATEGORY: [(u8, u8, u8); 10] = [
    (31, 119, 180),
    (214, 39, 40),
    (44, 160, 44),
    (255, 127, 14),
    (148, 103, 189),
    (140, 86, 75),
    (227, 119, 194),
    (127, 127, 127),
    (188, 189, 34),
    (23, 190, 207),
];

/// Categorical colour `i` (cycles).
pub(crate) fn category(i: usize) -> RGBColor {
    let c = CATEGORY.get(i % CATEGORY.len()).copied().unwrap_or((0, 0, 0));
    RGBColor(c.0, c.1, c.2)
}

/// A lighter shade of `c` (mixed with white by `f`), for threshold marks.
pub(crate) fn lighter(c: RGBColor, f: f64) -> RGBColor {
    let m = |v: u8| (v as f64 + (255.0 - v as f64) * f).round() as u8;
    RGBColor(m(c.0), m(c.1), m(c.2))
}

pub use crate::scene::Dash;

/// The model registry's pattern for a model's name or file prefix (the paper's convention: FIB
/// solid, NH dashed); long dashes for models the registry does not know.
pub(crate) fn model_dash(key: &str) -> Dash {
    crate::scene::Model::from_key(key).map_or(Dash::Long, |m| m.spec().dash)
}

pub(super) fn dashed_path<DB: DrawingBackend>(
    area: &DrawingArea<DB, Shift>,
    pts: Vec<(i32, i32)>,
    colour: RGBColor,
    dash: Dash,
    width: u32,
) -> Result<(), String> {
    let style = colour.stroke_width(width);
    let (on, off) = pattern(dash, width);
    match dash {
        Dash::Solid => area.draw(&PathElement::new(pts, style)),
        _ => area.draw(&plotters::element::DashedPathElement::new(pts, on, off, style)),
    }
    .map_err(|e| e.to_string())
}

/// Dash and gap lengths in px, scaled with the stroke so patterns stay legible.
pub(super) fn pattern(dash: Dash, width: u32) -> (u32, u32) {
    let w = width.max(1);
    match dash {
        Dash::Solid => (1, 0),
        Dash::Dashed => (5 * w + 2, 3 * w + 1),
        Dash::Dotted => (w + 1, 2 * w + 1),
        Dash::Long => (8 * w, 2 * w + 2),
    }
}

pub(super) fn text_width(text: &str, px: u32) -> i32 {
    let font: FontDesc = (FONT, px).into_font();
    font.box_size(text).map_or_else(|_| (text.chars().count() as f64 * px as f64 * 0.6) as i32, |(w, _)| w as i32)
}

/// Tick label with as many decimals as the axis span needs, no trailing zeros.
pub(crate) fn tick_label(v: f64, span: f64) -> String {
    let span = span.abs();
    if !v.is_finite() {
        return String::new();
    }
    if span > 0.0 && v.abs() < span * 1e-9 {
        return "0".to_string();
    }
    if span > 0.0 && !(1e-3..1e5).contains(&span) {
        let s = format!("{v:.1e}");
        return s.replace(".0e", "e");
    }
    let decimals = if span > 0.0 { (-(span / 10.0).log10().floor()).max(0.0) as usize + 1 } else { 3 };
    trim_zeros(format!("{v:.decimals$}"))
}

/// A value for a legend (times, positions): up to 4 significant digits.
pub(crate) fn short_number(v: f64) -> String {
    if v == 0.0 || !v.is_finite() {
        return format!("{v}");
    }
    let mag = v.abs().log10().floor();
    if !(-4.0..6.0).contains(&mag) {
        return format!("{v:.2e}");
    }
    let decimals = (3.0 - mag).max(0.0) as usize;
    trim_zeros(format!("{v:.decimals$}"))
}

fn trim_zeros(s: String) -> String {
    if s.contains('.') {
        let t = s.trim_end_matches('0').trim_end_matches('.');
        if t == "-0" {
            "0".to_string()
        } else {
            t.to_string()
        }
    } else {
        s
    }
}

/// The finite min and max of an iterator, if any.
pub(crate) fn finite_range(values: impl Iterator<Item = f64>) -> Option<(f64, f64)> {
    values.filter(|v| v.is_finite()).fold(None, |acc, v| match acc {
        None => Some((v, v)),
        Some((a, b)) => Some((a.min(v), b.max(v))),
    })
}

/// Widens a zero-width range so the chart has a scale.
pub(super) fn nonempty(r: (f64, f64)) -> (f64, f64) {
    let (a, b) = r;
    if b > a {
        return (a, b);
    }
    let d = if a == 0.0 { 1.0 } else { a.abs() * 0.1 };
    (a - d, b + d)
}

pub(super) fn pad(r: (f64, f64), f: f64) -> (f64, f64) {
    let (a, b) = nonempty(r);
    let d = (b - a) * f;
    (a - d, b + d)
}
