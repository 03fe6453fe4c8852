//! The work-precision diagram of `tendon bench`: error against run time, log-log, one line a solver.

use super::style::{category, ensure_font, FONT};
use super::PlotError;
use plotters::prelude::*;
use std::path::Path;

/// One curve: a label and its (wall seconds, error) points.
pub type Series = (String, Vec<(f64, f64)>);

/// Draw the diagram as SVG at `path` (written to a temporary file, then renamed into place).
pub fn work_precision_svg(path: &Path, title: &str, error_label: &str, series: &[Series]) -> Result<(), PlotError> {
    log_log_svg(path, title, "wall time per run [s]", error_label, series)
}

/// Lines with markers on log-log axes (positive points only), as SVG at `path`: the work-precision
/// diagram, and a sweep's metrics against its varied key.
pub fn log_log_svg(path: &Path, title: &str, x_label: &str, y_label: &str, series: &[Series]) -> Result<(), PlotError> {
    ensure_font()?;
    let draw_error = |e: &dyn std::fmt::Display| PlotError::Draw { path: path.to_path_buf(), message: e.to_string() };
    let points: Vec<(f64, f64)> = series
        .iter()
        .flat_map(|(_, p)| p.iter().copied())
        .filter(|&(t, e)| t > 0.0 && e > 0.0 && e.is_finite())
        .collect();
    if points.is_empty() {
        return Err(PlotError::Draw { path: path.to_path_buf(), message: "no positive points to draw".into() });
    }
    let bounds = |v: &mut dyn Iterator<Item = f64>| {
        let (lo, hi) = v.fold((f64::INFINITY, 0.0_f64), |(a, b), x| (a.min(x), b.max(x)));
        (lo / 1.5, hi * 1.5)
    };
    let (t0, t1) = bounds(&mut points.iter().map(|p| p.0));
    let (e0, e1) = bounds(&mut points.iter().map(|p| p.1));
    let tmp = path.with_extension("svg.tmp");
    {
        let root = SVGBackend::new(&tmp, (960, 680)).into_drawing_area();
        root.fill(&WHITE).map_err(|e| draw_error(&e))?;
        let mut chart = ChartBuilder::on(&root)
            .caption(title, (FONT, 22))
            .margin(20)
            .x_label_area_size(55)
            .y_label_area_size(85)
            .build_cartesian_2d((t0..t1).log_scale(), (e0..e1).log_scale())
            .map_err(|e| draw_error(&e))?;
        chart
            .configure_mesh()
            .x_desc(x_label)
            .y_desc(y_label)
            .label_style((FONT, 16))
            .axis_desc_style((FONT, 18))
            .x_label_formatter(&|v| format!("{v:.0e}"))
            .y_label_formatter(&|v| format!("{v:.0e}"))
            .draw()
            .map_err(|e| draw_error(&e))?;
        for (i, (label, pts)) in series.iter().enumerate() {
            let colour = category(i);
            let pts: Vec<(f64, f64)> =
                pts.iter().copied().filter(|&(t, e)| t > 0.0 && e > 0.0 && e.is_finite()).collect();
            chart
                .draw_series(LineSeries::new(pts.clone(), colour.stroke_width(2)))
                .map_err(|e| draw_error(&e))?
                .label(label.as_str())
                .legend(move |(x, y)| PathElement::new(vec![(x, y), (x + 24, y)], colour.stroke_width(3)));
            chart.draw_series(pts.iter().map(|&p| Circle::new(p, 4, colour.filled()))).map_err(|e| draw_error(&e))?;
        }
        chart
            .configure_series_labels()
            .position(SeriesLabelPosition::LowerLeft)
            .background_style(WHITE.mix(0.85))
            .border_style(BLACK)
            .label_font((FONT, 15))
            .draw()
            .map_err(|e| draw_error(&e))?;
        root.present().map_err(|e| draw_error(&e))?;
    }
    std::fs::rename(&tmp, path).map_err(|e| draw_error(&e))
}
