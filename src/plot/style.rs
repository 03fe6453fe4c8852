//! Shared look: font, colours, tick labels, legends, line panels, file writing.

use super::{Format, PlotError};
use plotters::coord::Shift;
use plotters::prelude::*;
use plotters::style::{register_font, FontStyle};
use std::path::{Path, PathBuf};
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
/// One panel of a grid, in px.
pub(crate) const PANEL_W: u32 = 500;
/// One panel of a grid, in px.
pub(crate) const PANEL_H: u32 = 380;
/// A figure with a single panel, in px.
pub(crate) const SINGLE: (u32, u32) = (800, 600);
/// PNGs are drawn this many times larger and averaged down: the bitmap
/// backend does not anti-alias lines, so supersampling smooths them.
const PNG_SUPERSAMPLE: u32 = 2;

/// Multiplier for every pixel length when drawing on a supersampled canvas.
#[derive(Debug, Clone, Copy)]
pub(crate) struct Scale(u32);

impl Scale {
    fn u(self, v: u32) -> u32 {
        v * self.0
    }
    fn i(self, v: i32) -> i32 {
        v * self.0 as i32
    }
    fn font(self, px: u32) -> (&'static str, u32) {
        (FONT, self.u(px))
    }
    fn stroke(self, c: RGBColor, w: u32) -> ShapeStyle {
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
pub(crate) fn viridis(x: f64) -> RGBColor {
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

/// A polyline; non-finite points split it into pieces.
#[derive(Debug, Clone)]
pub(crate) struct Series {
    pub points: Vec<(f64, f64)>,
    pub colour: RGBColor,
    pub dash: Dash,
    pub width: u32,
}

/// One set of axes with its lines.
#[derive(Debug, Clone)]
pub(crate) struct Panel {
    pub title: String,
    pub x_label: String,
    pub y_label: String,
    pub series: Vec<Series>,
    /// Fixed x range; else the data's range.
    pub x_range: Option<(f64, f64)>,
    /// Fixed y range; else the data's range, padded.
    pub y_range: Option<(f64, f64)>,
    /// A smaller second axis in the panel's lower right (paper figure 6a).
    pub inset: Option<Box<Panel>>,
}

impl Panel {
    /// A panel without an inset.
    pub fn new(title: impl Into<String>, x_label: impl Into<String>, y_label: impl Into<String>) -> Panel {
        Panel {
            title: title.into(),
            x_label: x_label.into(),
            y_label: y_label.into(),
            series: Vec::new(),
            x_range: None,
            y_range: None,
            inset: None,
        }
    }
}

/// A legend item: a line sample (or none, for a heading) and its text.
#[derive(Debug, Clone)]
pub(crate) struct LegendEntry {
    pub key: Option<(RGBColor, Dash)>,
    pub label: String,
}

impl LegendEntry {
    pub fn line(colour: RGBColor, dash: Dash, label: impl Into<String>) -> LegendEntry {
        LegendEntry { key: Some((colour, dash)), label: label.into() }
    }
    pub fn heading(label: impl Into<String>) -> LegendEntry {
        LegendEntry { key: None, label: label.into() }
    }
}

/// Panels in a grid under a legend strip.
#[derive(Debug, Clone)]
pub(crate) struct LineFigure {
    pub panels: Vec<Panel>,
    pub legend: Vec<LegendEntry>,
    pub cols: usize,
}

/// One heat map over `x_range` x `y_range`.
#[derive(Debug, Clone)]
pub(crate) struct HeatPanel {
    pub title: String,
    pub x_range: (f64, f64),
    pub y_range: (f64, f64),
    /// Samples value(x, y) at plot pixel centres.
    pub sampler: super::figures::GridSampler,
}

/// Heat maps side by side (one per run) sharing one colour bar.
#[derive(Debug, Clone)]
pub(crate) struct HeatFigure {
    pub panels: Vec<HeatPanel>,
    pub x_label: String,
    pub y_label: String,
    pub bar_label: String,
    pub value_range: (f64, f64),
}

/// Anything that can be drawn: the two figure shapes.
#[derive(Debug, Clone)]
pub(crate) enum Scene {
    Lines(LineFigure),
    Heat(HeatFigure),
}

const LEGEND_KEY_W: i32 = 44;
const LEGEND_ROW_H: i32 = 30;

fn text_width(text: &str, px: u32) -> i32 {
    let font: FontDesc = (FONT, px).into_font();
    font.box_size(text).map_or_else(|_| (text.chars().count() as f64 * px as f64 * 0.6) as i32, |(w, _)| w as i32)
}

/// Flows legend entries into rows of at most `width` px; returns (x, row) per entry.
fn legend_layout(entries: &[LegendEntry], width: i32) -> (Vec<(i32, i32)>, i32) {
    let mut pos = Vec::with_capacity(entries.len());
    let (mut x, mut row) = (16, 0);
    for e in entries {
        let key_w = if e.key.is_some() { LEGEND_KEY_W + 8 } else { 0 };
        let w = key_w + text_width(&e.label, LEGEND_PX) + 22;
        if x + w > width - 8 && x > 16 {
            x = 16;
            row += 1;
        }
        pos.push((x, row));
        x += w;
    }
    let rows = if entries.is_empty() { 0 } else { row + 1 };
    (pos, rows)
}

/// Legend strip height in px for a figure `width` px wide.
fn legend_height(entries: &[LegendEntry], width: u32) -> u32 {
    let (_, rows) = legend_layout(entries, width as i32);
    if rows == 0 {
        0
    } else {
        (rows * LEGEND_ROW_H + 16) as u32
    }
}

fn dashed_path<DB: DrawingBackend>(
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
fn pattern(dash: Dash, width: u32) -> (u32, u32) {
    let w = width.max(1);
    match dash {
        Dash::Solid => (1, 0),
        Dash::Dashed => (5 * w + 2, 3 * w + 1),
        Dash::Dotted => (w + 1, 2 * w + 1),
        Dash::Long => (8 * w, 2 * w + 2),
    }
}

fn draw_legend<DB: DrawingBackend>(
    area: &DrawingArea<DB, Shift>,
    entries: &[LegendEntry],
    k: Scale,
) -> Result<(), String> {
    let (w, _) = area.dim_in_pixel();
    // Lay out at unit scale so the rows match the height reserved by `size`.
    let (pos, _) = legend_layout(entries, (w / k.0.max(1)) as i32);
    let font = k.font(LEGEND_PX).into_font().color(&BLACK);
    for (e, (x, row)) in entries.iter().zip(pos) {
        let x = k.i(x);
        let y = k.i(8 + row * LEGEND_ROW_H + LEGEND_ROW_H / 2);
        let mut tx = x;
        if let Some((c, d)) = e.key {
            dashed_path(area, vec![(x, y), (x + k.i(LEGEND_KEY_W), y)], c, d, k.u(3))?;
            tx += k.i(LEGEND_KEY_W + 8);
        }
        area.draw(&Text::new(
            e.label.clone(),
            (tx, y),
            font.pos(plotters::style::text_anchor::Pos::new(
                plotters::style::text_anchor::HPos::Left,
                plotters::style::text_anchor::VPos::Center,
            )),
        ))
        .map_err(|e| e.to_string())?;
    }
    Ok(())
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
fn nonempty(r: (f64, f64)) -> (f64, f64) {
    let (a, b) = r;
    if b > a {
        return (a, b);
    }
    let d = if a == 0.0 { 1.0 } else { a.abs() * 0.1 };
    (a - d, b + d)
}

fn pad(r: (f64, f64), f: f64) -> (f64, f64) {
    let (a, b) = nonempty(r);
    let d = (b - a) * f;
    (a - d, b + d)
}

/// Maps a data point to canvas pixels.
type ToPixel<'a> = dyn Fn(&(f64, f64)) -> (i32, i32) + 'a;

/// Thins a polyline to points at least `min_step` px apart and splits it at sharp
/// turns: the bitmap backend joins thick lines with unlimited mitres, which
/// would draw long spikes at corners such as a step in the load.
fn pixel_runs(points: &[(f64, f64)], to_px: &ToPixel, min_step: f64) -> Vec<Vec<(f64, f64)>> {
    const MAX_TURN_COS: f64 = 0.7;
    let mut runs = Vec::new();
    let mut run: Vec<(f64, f64)> = Vec::new();
    let mut last: Option<(f64, f64)> = None;
    let mut dir: Option<(f64, f64)> = None;
    let n = points.len();
    for (k, q) in points.iter().enumerate() {
        let (px, py) = to_px(q);
        let here = (px as f64, py as f64);
        let Some(prev) = last else {
            run.push(*q);
            last = Some(here);
            continue;
        };
        let (dx, dy) = (here.0 - prev.0, here.1 - prev.1);
        let d = dx.hypot(dy);
        if d < min_step && k + 1 < n {
            continue;
        }
        if d == 0.0 {
            continue;
        }
        let nd = (dx / d, dy / d);
        if let Some(od) = dir {
            if od.0 * nd.0 + od.1 * nd.1 < MAX_TURN_COS {
                if let Some(&corner) = run.last() {
                    runs.push(std::mem::take(&mut run));
                    run.push(corner);
                }
            }
        }
        run.push(*q);
        dir = Some(nd);
        last = Some(here);
    }
    runs.push(run);
    runs
}

impl Panel {
    /// The axes' ranges as drawn: the fixed ones, else the data's (y padded by 5%).
    pub fn axes(&self) -> ((f64, f64), (f64, f64)) {
        let pts = || self.series.iter().flat_map(|s| s.points.iter());
        let x = self.x_range.or_else(|| finite_range(pts().map(|q| q.0))).map(nonempty).unwrap_or((0.0, 1.0));
        let y = self
            .y_range
            .map(nonempty)
            .or_else(|| finite_range(pts().map(|q| q.1)).map(|r| pad(r, 0.05)))
            .unwrap_or((0.0, 1.0));
        (x, y)
    }
}

/// Sizes of a panel's text and margins: a grid panel's, or an inset's.
struct Look {
    title_px: u32,
    tick_px: u32,
    ticks: usize,
    tick_mark: u32,
    /// Margins: top, left, right, bottom; label areas: x, y.
    margins: (u32, u32, u32, u32),
    label_areas: (u32, u32),
    /// Axis titles and grid lines (an inset has neither).
    full: bool,
}

const MAIN: Look = Look {
    title_px: TITLE_PX,
    tick_px: TICK_PX,
    ticks: 6,
    tick_mark: 5,
    margins: (6, 8, 30, 6),
    label_areas: (58, 96),
    full: true,
};
const INSET: Look = Look {
    title_px: TICK_PX - 2,
    tick_px: TICK_PX - 4,
    ticks: 4,
    tick_mark: 3,
    margins: (4, 4, 4, 4),
    label_areas: (24, 56),
    full: false,
};

fn draw_panel<DB: DrawingBackend>(
    area: &DrawingArea<DB, Shift>,
    p: &Panel,
    k: Scale,
    look: &Look,
) -> Result<(), String> {
    let (x, y) = p.axes();
    let (xs, ys) = (x.1 - x.0, y.1 - y.0);
    let (top, left, right, bottom) = look.margins;
    let mut chart = ChartBuilder::on(area)
        .caption(&p.title, k.font(look.title_px))
        .margin_top(k.u(top))
        .margin_left(k.u(left))
        .margin_right(k.u(right))
        .margin_bottom(k.u(bottom))
        .x_label_area_size(k.u(look.label_areas.0))
        .y_label_area_size(k.u(look.label_areas.1))
        .build_cartesian_2d(x.0..x.1, y.0..y.1)
        .map_err(|e| e.to_string())?;
    let xf = move |v: &f64| tick_label(*v, xs);
    let yf = move |v: &f64| tick_label(*v, ys);
    let mut mesh = chart.configure_mesh();
    mesh.x_labels(look.ticks)
        .y_labels(look.ticks)
        .label_style(k.font(look.tick_px))
        .x_label_formatter(&xf)
        .y_label_formatter(&yf)
        .set_all_tick_mark_size(k.u(look.tick_mark))
        .axis_style(k.stroke(RGBColor(60, 60, 60), 1));
    if look.full {
        mesh.x_desc(p.x_label.as_str())
            .y_desc(p.y_label.as_str())
            .axis_desc_style(k.font(DESC_PX))
            .bold_line_style(k.stroke(RGBColor(228, 228, 228), 1))
            .light_line_style(WHITE);
    } else {
        mesh.disable_mesh();
    }
    mesh.draw().map_err(|e| e.to_string())?;
    for s in &p.series {
        let width = k.u(s.width);
        let style = s.colour.stroke_width(width);
        let (on, off) = pattern(s.dash, width);
        let step = 2.5 * k.0 as f64;
        let runs: Vec<Vec<(f64, f64)>> = s
            .points
            .split(|q| !(q.0.is_finite() && q.1.is_finite()))
            .flat_map(|piece| pixel_runs(piece, &|q| chart.backend_coord(q), step))
            .filter(|run| run.len() >= 2)
            .collect();
        for run in runs {
            let pts = run.into_iter();
            match s.dash {
                Dash::Solid => chart.draw_series(LineSeries::new(pts, style)).map(|_| ()),
                _ => chart.draw_series(DashedLineSeries::new(pts, on, off, style)).map(|_| ()),
            }
            .map_err(|e| e.to_string())?;
        }
    }
    Ok(())
}

/// A panel, with its inset (if any) as a smaller axis at its right, half the height, so it hides
/// none of the panel's lines.
fn draw_cell<DB: DrawingBackend>(area: &DrawingArea<DB, Shift>, p: &Panel, k: Scale) -> Result<(), String> {
    let Some(inset) = &p.inset else { return draw_panel(area, p, k, &MAIN) };
    let (w, h) = area.dim_in_pixel();
    let (main, side) = area.split_horizontally(w * 3 / 5);
    draw_panel(&main, p, k, &MAIN)?;
    let side = side.margin(h / 4, h / 4, 0, k.u(8));
    draw_panel(&side, inset, k, &INSET)
}

/// Panels per row: the requested columns, but a last row that would leave empty slots is
/// split into fewer, wider panels instead.
pub(crate) fn rows_of(n: usize, cols: usize) -> Vec<usize> {
    let cols = cols.clamp(1, n.max(1));
    let mut rows = vec![cols; n / cols];
    if !n.is_multiple_of(cols) {
        rows.push(n % cols);
    }
    rows
}

impl LineFigure {
    fn grid(&self) -> (usize, usize) {
        let n = self.panels.len().max(1);
        let cols = self.cols.clamp(1, n);
        (n.div_ceil(cols), cols)
    }

    fn size(&self) -> (u32, u32) {
        let (rows, cols) = self.grid();
        let (w, h) = if rows * cols == 1 { SINGLE } else { (PANEL_W * cols as u32, PANEL_H * rows as u32) };
        // A panel with an inset beside it takes half as much width again.
        let w = if self.panels.iter().any(|p| p.inset.is_some()) { w * 3 / 2 } else { w };
        (w, h + legend_height(&self.legend, w))
    }

    fn draw<DB: DrawingBackend>(&self, root: &DrawingArea<DB, Shift>, k: Scale) -> Result<(), String> {
        let (w, _) = self.size();
        let lh = k.u(legend_height(&self.legend, w));
        let (top, body) = root.split_vertically(lh);
        draw_legend(&top, &self.legend, k)?;
        let (rows, cols) = self.grid();
        let mut panels = self.panels.iter();
        for (row, n) in body.split_evenly((rows, 1)).iter().zip(rows_of(self.panels.len(), cols)) {
            for (p, cell) in panels.by_ref().take(n).zip(row.split_evenly((1, n)).iter()) {
                draw_cell(cell, p, k)?;
            }
        }
        Ok(())
    }
}

impl HeatFigure {
    fn size(&self) -> (u32, u32) {
        match self.panels.len() {
            0 | 1 => (900, 620),
            n => (150 + 560 * n as u32, 560),
        }
    }

    fn draw<DB: DrawingBackend>(&self, root: &DrawingArea<DB, Shift>, k: Scale) -> Result<(), String> {
        let (w, _) = root.dim_in_pixel();
        let (maps, bar) = root.split_horizontally(w.saturating_sub(k.u(150)));
        let n = self.panels.len().max(1);
        for (p, cell) in self.panels.iter().zip(maps.split_evenly((1, n)).iter()) {
            self.draw_map(cell, p, k)?;
        }
        self.draw_bar(&bar, k)
    }

    fn draw_map<DB: DrawingBackend>(
        &self,
        main: &DrawingArea<DB, Shift>,
        p: &HeatPanel,
        k: Scale,
    ) -> Result<(), String> {
        let err = |e: &dyn std::fmt::Display| e.to_string();
        let (x, y) = (nonempty(p.x_range), nonempty(p.y_range));
        let (xs, ys) = (x.1 - x.0, y.1 - y.0);
        let mut chart = ChartBuilder::on(main)
            .caption(&p.title, k.font(TITLE_PX))
            .margin(k.u(12))
            .margin_right(k.u(8))
            .x_label_area_size(k.u(58))
            .y_label_area_size(k.u(80))
            .build_cartesian_2d(x.0..x.1, y.0..y.1)
            .map_err(|e| err(&e))?;
        let (pw, ph) = chart.plotting_area().dim_in_pixel();
        let (v0, v1) = nonempty(self.value_range);
        let mut buf = Vec::with_capacity(pw as usize * ph as usize * 3);
        for row in 0..ph {
            let yv = y.1 - (row as f64 + 0.5) / ph.max(1) as f64 * ys;
            for col in 0..pw {
                let xv = x.0 + (col as f64 + 0.5) / pw.max(1) as f64 * xs;
                let c = match p.sampler.sample(xv, yv) {
                    Some(v) => viridis((v - v0) / (v1 - v0)),
                    None => RGBColor(255, 255, 255),
                };
                buf.extend_from_slice(&[c.0, c.1, c.2]);
            }
        }
        if let Some(img) = BitMapElement::with_owned_buffer((x.0, y.1), (pw, ph), buf) {
            chart.draw_series(std::iter::once(img)).map_err(|e| err(&e))?;
        }
        let xf = move |v: &f64| tick_label(*v, xs);
        let yf = move |v: &f64| tick_label(*v, ys);
        chart
            .configure_mesh()
            .disable_mesh()
            .x_labels(8)
            .y_labels(6)
            .x_desc(self.x_label.as_str())
            .y_desc(self.y_label.as_str())
            .label_style(k.font(TICK_PX))
            .axis_desc_style(k.font(DESC_PX))
            .x_label_formatter(&xf)
            .y_label_formatter(&yf)
            .set_all_tick_mark_size(k.u(5))
            .axis_style(k.stroke(RGBColor(60, 60, 60), 1))
            .draw()
            .map_err(|e| err(&e))?;
        Ok(())
    }

    /// Colour bar: same vertical extent as the maps, ticks on the right.
    fn draw_bar<DB: DrawingBackend>(&self, bar: &DrawingArea<DB, Shift>, k: Scale) -> Result<(), String> {
        let err = |e: &dyn std::fmt::Display| e.to_string();
        let (v0, v1) = nonempty(self.value_range);
        let vs = v1 - v0;
        let mut cb = ChartBuilder::on(bar)
            .caption(" ", k.font(TITLE_PX))
            .margin(k.u(12))
            .margin_left(k.u(4))
            .margin_right(k.u(6))
            .x_label_area_size(k.u(58))
            .right_y_label_area_size(k.u(86))
            .build_cartesian_2d(0.0..1.0, v0..v1)
            .map_err(|e| err(&e))?;
        let (bw, bh) = cb.plotting_area().dim_in_pixel();
        let mut bbuf = Vec::with_capacity(bw as usize * bh as usize * 3);
        for row in 0..bh {
            let f = 1.0 - (row as f64 + 0.5) / bh.max(1) as f64;
            let c = viridis(f);
            for _ in 0..bw {
                bbuf.extend_from_slice(&[c.0, c.1, c.2]);
            }
        }
        if let Some(img) = BitMapElement::with_owned_buffer((0.0, v1), (bw, bh), bbuf) {
            cb.draw_series(std::iter::once(img)).map_err(|e| err(&e))?;
        }
        let vf = move |v: &f64| tick_label(*v, vs);
        cb.configure_mesh()
            .disable_mesh()
            .disable_x_axis()
            .y_labels(6)
            .y_desc(self.bar_label.as_str())
            .label_style(k.font(TICK_PX))
            .axis_desc_style(k.font(DESC_PX))
            .y_label_formatter(&vf)
            .set_all_tick_mark_size(k.u(5))
            .axis_style(k.stroke(RGBColor(60, 60, 60), 1))
            .draw()
            .map_err(|e| err(&e))?;
        Ok(())
    }
}

impl Scene {
    fn size(&self) -> (u32, u32) {
        match self {
            Scene::Lines(f) => f.size(),
            Scene::Heat(f) => f.size(),
        }
    }

    fn draw<DB: DrawingBackend>(&self, root: &DrawingArea<DB, Shift>, k: Scale) -> Result<(), String> {
        root.fill(&WHITE).map_err(|e| e.to_string())?;
        match self {
            Scene::Lines(f) => f.draw(root, k),
            Scene::Heat(f) => f.draw(root, k),
        }?;
        root.present().map_err(|e| e.to_string())
    }
}

/// Averages each `k` x `k` block of an RGB image `width` px wide.
pub(crate) fn box_filter(big: &[u8], width: usize, k: usize) -> Vec<u8> {
    let row_bytes = width * 3;
    let out_w = width / k.max(1);
    let kk = (k * k) as u32;
    let mut small = Vec::with_capacity(big.len() / (k * k).max(1));
    let mut acc = vec![0u32; out_w * 3];
    for block in big.chunks_exact(row_bytes * k.max(1)) {
        acc.fill(0);
        for row in block.chunks_exact(row_bytes) {
            for (a, px) in acc.chunks_exact_mut(3).zip(row.chunks_exact(3 * k.max(1))) {
                for p in px.chunks_exact(3) {
                    for (s, &v) in a.iter_mut().zip(p) {
                        *s += v as u32;
                    }
                }
            }
        }
        small.extend(acc.iter().map(|&s| ((s + kk / 2) / kk.max(1)) as u8));
    }
    small
}

/// Draws at `PNG_SUPERSAMPLE` times the size, box-filters down, and encodes the PNG into `out`.
fn render_png(out: &mut impl std::io::Write, (w, h): (u32, u32), scene: &Scene) -> Result<(), String> {
    use image::ImageEncoder;
    let k = PNG_SUPERSAMPLE;
    let (bw, bh) = (w * k, h * k);
    let mut big = vec![255u8; (bw as usize) * (bh as usize) * 3];
    {
        let root = BitMapBackend::with_buffer(&mut big, (bw, bh)).into_drawing_area();
        scene.draw(&root, Scale(k))?;
    }
    let small = box_filter(&big, bw as usize, k as usize);
    image::codecs::png::PngEncoder::new(out)
        .write_image(&small, w, h, image::ColorType::Rgb8)
        .map_err(|e| e.to_string())
}

/// Renders `scene` into `path` through the one atomic writer.
pub(crate) fn write_scene(path: &Path, format: Format, scene: &Scene) -> Result<(), PlotError> {
    // Drawing errors are kept apart from the writer's I/O errors, to be reported as such.
    let mut drawing = None;
    let written = crate::table::write_atomic(path, |w| {
        let drawn = match format {
            Format::Svg => {
                let mut svg = String::new();
                let r = {
                    let root = SVGBackend::with_string(&mut svg, scene.size()).into_drawing_area();
                    scene.draw(&root, Scale(1))
                };
                r.map(|()| std::io::Write::write_all(w, svg.as_bytes()))
            }
            Format::Png => render_png(w, scene.size(), scene).map(Ok),
        };
        drawn.unwrap_or_else(|message| {
            drawing = Some(message);
            Err(std::io::Error::other("drawing failed"))
        })
    });
    match (drawing, written) {
        (Some(message), _) => Err(PlotError::Draw { path: path.to_path_buf(), message }),
        (None, written) => written.map_err(|source| PlotError::Io { path: path.to_path_buf(), source }),
    }
}

/// One panel as data: what a reader of the figure sees, without the pixels.
#[derive(Debug, Clone, PartialEq)]
pub struct PanelSummary {
    pub title: String,
    pub x_label: String,
    pub y_label: String,
    /// The axes' ranges as drawn.
    pub x_range: (f64, f64),
    pub y_range: (f64, f64),
    /// Per line: its colour (`#rrggbb`) and number of points.
    pub series: Vec<(String, usize)>,
    pub inset: Option<Box<PanelSummary>>,
}

/// One figure file as data: its stem, panels and legend (text and swatch colour).
#[derive(Debug, Clone, PartialEq)]
pub struct FigureSummary {
    pub stem: String,
    pub panels: Vec<PanelSummary>,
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
