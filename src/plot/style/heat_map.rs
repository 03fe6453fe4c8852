//! Heat maps: a field over (Z, t) drawn as an image per run, beside one colour bar.

use super::primitives::{nonempty, tick_label, viridis, Scale, DESC_PX, TICK_PX, TITLE_PX};
use plotters::coord::Shift;
use plotters::prelude::*;

/// One heat map over `x_range` x `y_range`.
#[derive(Debug, Clone)]
pub(crate) struct HeatPanel {
    pub title: String,
    pub x_range: (f64, f64),
    pub y_range: (f64, f64),
    /// Samples value(x, y) at plot pixel centres.
    pub sampler: super::super::figures::GridSampler,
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

impl HeatFigure {
    pub(super) fn size(&self) -> (u32, u32) {
        match self.panels.len() {
            0 | 1 => (900, 620),
            n => (150 + 560 * n as u32, 560),
        }
    }

    pub(super) fn draw<DB: DrawingBackend>(&self, root: &DrawingArea<DB, Shift>, k: Scale) -> Result<(), String> {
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
