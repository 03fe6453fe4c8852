//! A sweep over one key drawn: every metric against the varied value, log-log.

use super::Report;
use std::path::Path;

/// Draw `report`'s metrics against its one varied key into `path` (SVG); values <= 0 are left out.
pub fn draw(report: &Report, title: &str, path: &Path) -> Result<(), String> {
    let [column] = report.columns.as_slice() else {
        return Err(format!("--plot draws a sweep over one key; this one varies {}", report.columns.join(", ")));
    };
    let series: Vec<crate::plot::Series> = report
        .metrics
        .iter()
        .enumerate()
        .map(|(k, name)| {
            let mut points: Vec<(f64, f64)> = report
                .rows
                .iter()
                .filter_map(|r| Some((r.values.first()?.as_f64()?, r.metrics.get(k).copied().flatten()?)))
                .collect();
            points.sort_by(|a, b| a.0.total_cmp(&b.0));
            (name.clone(), points)
        })
        .collect();
    if let Some(dir) = path.parent() {
        std::fs::create_dir_all(dir).map_err(|e| format!("cannot create {}: {e}", dir.display()))?;
    }
    crate::plot::log_log_svg(path, title, column, "metric", &series).map_err(|e| e.to_string())
}
