//! Line figures: panels in a grid under a legend strip, their axes, lines and insets.

use super::primitives::{dashed_path, finite_range, nonempty, pad, pattern, text_width, tick_label, Scale};
use super::primitives::{DESC_PX, LEGEND_PX, TICK_PX, TITLE_PX};
use super::Dash;
use plotters::coord::Shift;
use plotters::prelude::*;

/// One panel of a grid, in px.
pub(crate) const PANEL_W: u32 = 500;
/// One panel of a grid, in px.
pub(crate) const PANEL_H: u32 = 380;
/// A figure with a single panel, in px.
pub(crate) const SINGLE: (u32, u32) = (800, 600);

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
    /// Points drawn as dots over the lines (measured data).
    pub markers: Vec<((f64, f64), RGBColor)>,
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
            markers: Vec::new(),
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

const LEGEND_KEY_W: i32 = 44;
const LEGEND_ROW_H: i32 = 30;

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
        let pts = || self.series.iter().flat_map(|s| s.points.iter()).chain(self.markers.iter().map(|m| &m.0));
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
    let finite = p.markers.iter().filter(|(q, _)| q.0.is_finite() && q.1.is_finite());
    chart.draw_series(finite.map(|&(q, c)| Circle::new(q, k.u(3), c.filled()))).map_err(|e| e.to_string())?;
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
fn rows_of(n: usize, cols: usize) -> Vec<usize> {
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

    pub(super) fn size(&self) -> (u32, u32) {
        let (rows, cols) = self.grid();
        let (w, h) = if rows * cols == 1 { SINGLE } else { (PANEL_W * cols as u32, PANEL_H * rows as u32) };
        // A panel with an inset beside it takes half as much width again.
        let w = if self.panels.iter().any(|p| p.inset.is_some()) { w * 3 / 2 } else { w };
        (w, h + legend_height(&self.legend, w))
    }

    pub(super) fn draw<DB: DrawingBackend>(&self, root: &DrawingArea<DB, Shift>, k: Scale) -> Result<(), String> {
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
