//! Shared look: font, colours, tick labels, legends, line panels, heat maps, file writing.
//!
//! `primitives` holds what every figure shares (font, colours, line patterns, number text);
//! `layout` draws line figures (grid, legend, panels, insets), `heat_map` heat maps and their colour
//! bar; `summary` describes a scene as data. This file picks the shape and writes the file.

mod heat_map;
mod layout;
mod primitives;
mod summary;

pub(crate) use heat_map::{HeatFigure, HeatPanel};
pub(crate) use layout::{LegendEntry, LineFigure, Panel, Series};
#[cfg(test)]
pub(crate) use primitives::tick_label;
pub use primitives::Dash;
pub(crate) use primitives::{
    category, ensure_font, finite_range, lighter, model_dash, ramp, short_number, Scale, FONT,
};
pub(crate) use summary::summary;
pub use summary::{FigureSummary, PanelSummary};

use super::{Format, PlotError};
use plotters::coord::Shift;
use plotters::prelude::*;
use std::path::Path;

/// PNGs are drawn this many times larger and averaged down: the bitmap
/// backend does not anti-alias lines, so supersampling smooths them.
const PNG_SUPERSAMPLE: u32 = 2;

/// Anything that can be drawn: the two figure shapes.
#[derive(Debug, Clone)]
pub(crate) enum Scene {
    Lines(LineFigure),
    Heat(HeatFigure),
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
