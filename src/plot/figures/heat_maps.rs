//! Heat maps of a field over (Z, t), one panel per run (paper figure 7b; the broken fibril fraction).

use super::super::data::{Columns, ModelFiles, Survey};
use super::super::options::FigureOptions;
use super::super::runs::Run;
use super::super::style::{finite_range, HeatFigure, HeatPanel, Scene};
use super::super::PlotError;
use super::common::{block_times, interp, load_text};
use super::{Figure, Scenes};

/// What a heat map shows: a field of `<model>_fields.csv` over (Z, t).
#[derive(Debug, Clone, Copy)]
pub(crate) struct HeatMap {
    /// The field (a column of the fields file), also the colour bar's label.
    pub field: &'static str,
    /// The panel title's words before the model's name.
    pub title: &'static str,
    /// The colour bar's range; `None`: from 0 to the largest value.
    pub range: Option<(f64, f64)>,
}

/// Whether some model's fields file has the heat map's field.
pub(super) fn available(fig: Figure, survey: &Survey) -> bool {
    fig.spec().heat_map.is_some_and(|h| !survey.heatmap_models(h.field).is_empty())
}

/// Values of a field on the (t, Z) grid of the fields file, sampled between its points.
#[derive(Debug, Clone)]
pub(crate) struct GridSampler {
    times: Vec<f64>,
    zs: Vec<Vec<f64>>,
    values: Vec<Vec<f64>>,
}

impl GridSampler {
    fn column(&self, k: usize, z: f64) -> Option<f64> {
        interp(self.zs.get(k)?, self.values.get(k)?, z).filter(|v| v.is_finite())
    }

    /// Value at (t, z), or None where there is no data.
    pub fn sample(&self, t: f64, z: f64) -> Option<f64> {
        let k = self.times.partition_point(|&q| q < t);
        let hi = k.min(self.times.len().checked_sub(1)?);
        let lo = k.saturating_sub(1).min(hi);
        let (t0, t1) = (*self.times.get(lo)?, *self.times.get(hi)?);
        let a = self.column(lo, z);
        let b = self.column(hi, z);
        match (a, b) {
            (Some(a), Some(b)) if t1 > t0 => {
                let f = ((t - t0) / (t1 - t0)).clamp(0.0, 1.0);
                Some(a + (b - a) * f)
            }
            (Some(a), _) => Some(a),
            (None, b) => b,
        }
    }
}

/// `field`(Z, t) of one model of one run, within the window, and the Z range.
fn field_sampler(
    run: &mut Run,
    m: &ModelFiles,
    field: &str,
    o: &FigureOptions,
) -> Result<(GridSampler, (f64, f64)), PlotError> {
    let table = run.loader.fields(m)?;
    let (t, z, values) = (table.num("t")?, table.num("Z")?, table.num(field)?);
    let mut sampler = GridSampler { times: Vec::new(), zs: Vec::new(), values: Vec::new() };
    for (tv, r) in block_times(t) {
        if !tv.is_finite() || !o.in_window(tv) {
            continue;
        }
        let mut col: Vec<(f64, f64)> =
            r.filter_map(|i| Some((*z.get(i)?, *values.get(i)?))).filter(|p| p.0.is_finite()).collect();
        col.sort_by(|a, b| a.0.total_cmp(&b.0));
        let (zs, vs): (Vec<f64>, Vec<f64>) = col.into_iter().unzip();
        sampler.times.push(tv);
        sampler.zs.push(zs);
        sampler.values.push(vs);
    }
    let y_range = finite_range(z.iter().copied()).unwrap_or((0.0, 1.0));
    Ok((sampler, y_range))
}

/// Paper figure 7b, and the broken fraction of fibril breaking: a heat map of the figure's field over
/// (Z, t) per model, one panel per run side by side. R_c's colour bar spans [0, 1]; the broken
/// fraction's spans 0 to its largest value (a few per cent may break).
pub(super) fn heat_maps(fig: Figure, runs: &mut [Run], o: &FigureOptions) -> Scenes {
    let Some(HeatMap { field, title: what, range }) = fig.spec().heat_map else { return Ok(Vec::new()) };
    let mut keys: Vec<(String, String)> = Vec::new();
    for run in runs.iter() {
        for m in run.survey.heatmap_models(field) {
            if o.shows(&m.name) && !keys.iter().any(|k| k.0 == m.key) {
                keys.push((m.key.clone(), m.name.clone()));
            }
        }
    }
    let nruns = runs.len();
    let mut out = Vec::new();
    for (key, name) in keys {
        let mut panels = Vec::new();
        let mut top: f64 = 0.0;
        for run in runs.iter_mut() {
            let Some(m) = run.survey.heatmap_models(field).into_iter().find(|m| m.key == key).cloned() else {
                continue;
            };
            let (sampler, y_range) = field_sampler(run, &m, field, o)?;
            top = top.max(finite_range(sampler.values.iter().flatten().copied()).map_or(0.0, |v| v.1));
            let x_range = o.t.or_else(|| finite_range(sampler.times.iter().copied())).unwrap_or((0.0, 1.0));
            let title = match (nruns > 1, load_text(run)) {
                (true, _) => format!("{name}, {}", run.label),
                (false, Some(l)) => format!("{what}, {name}, {l}"),
                (false, None) => format!("{what}, {name}"),
            };
            panels.push(HeatPanel { title, x_range, y_range, sampler });
        }
        let default_range = range.unwrap_or((0.0, if top > 0.0 { top } else { 1.0 }));
        out.push((
            format!("{}_{key}", fig.stem()),
            Scene::Heat(HeatFigure {
                panels,
                x_label: "t".to_string(),
                y_label: "Z".to_string(),
                bar_label: field.to_string(),
                value_range: o.range(field).unwrap_or(default_range),
            }),
        ));
    }
    Ok(out)
}
