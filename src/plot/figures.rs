//! Turning tables into figures: which lines go in which panel.

use super::data::{blocks, data_columns, Loader, ModelFiles, Survey, Table};
use super::style::{
    category, finite_range, lighter, ramp, short_number, Dash, HeatFigure, LegendEntry, LineFigure, Panel, Scene,
    Series,
};
use super::{Figure, PlotError};
use crate::scene::QUANTITIES;
use plotters::style::RGBColor;
use std::rc::Rc;

/// At most this many profile times, so lines stay distinguishable.
const MAX_TIMES: usize = 10;
/// Panels per row in grids.
const COLS: usize = 3;
/// Positions closer than this are the same probe.
const Z_TOL: f64 = 1e-9;
/// Grey for reference lines (steady state, switch time).
const GUIDE: RGBColor = RGBColor(150, 150, 150);
/// Near-black for legend samples of line styles.
const INK: RGBColor = RGBColor(40, 40, 40);

/// Panel title and axis label of a field, from the output quantities' list (unknown: its name).
fn field_text(field: &str) -> (String, String) {
    let (title, symbol) = QUANTITIES.iter().find(|q| q.name == field).map_or((field, field), |q| (q.title, q.symbol));
    (title.to_string(), symbol.to_string())
}

fn panel_title(i: usize, text: &str) -> String {
    let letter = char::from_u32('a' as u32 + (i % 26) as u32).unwrap_or('?');
    format!("({letter}) {text}")
}

/// Fields in canonical order, then unknown ones in header order.
fn ordered_fields(headers: &[&[String]]) -> Vec<String> {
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

/// Picks up to `max` times spread like the paper's (0, 0.001, 0.003, ... 3):
/// nearest outputs to 1-2-3-5 steps per decade, always keeping the first,
/// the last and the load switch time `t1`.
pub(crate) fn select_times(times: &[f64], t1: Option<f64>, max: usize) -> Vec<usize> {
    let n = times.len();
    if n <= max {
        return (0..n).collect();
    }
    let last = n - 1;
    // Indices below come from 0..n; `at` keeps the lookups panic-free anyway.
    let at = |i: usize| times.get(i).copied().unwrap_or(f64::NAN);
    let positive: Vec<usize> = (0..n).filter(|&i| at(i) > 0.0).collect();
    let nearest_log = |v: f64| -> Option<usize> {
        positive
            .iter()
            .copied()
            .min_by(|&a, &b| {
                let da = (at(a) / v).ln().abs();
                let db = (at(b) / v).ln().abs();
                da.total_cmp(&db)
            })
            .filter(|&i| (at(i) / v).ln().abs() < 0.5)
    };
    let mut mandatory = vec![0, last];
    if let Some(t1) = t1 {
        if let Some(i) = (0..n).min_by(|&a, &b| (at(a) - t1).abs().total_cmp(&(at(b) - t1).abs())) {
            mandatory.push(i);
        }
    }
    mandatory.sort_unstable();
    mandatory.dedup();
    // A candidate within ~25% of a kept time would draw a near-duplicate line.
    let near_kept = |i: usize| {
        mandatory.iter().any(|&j| {
            let (a, b) = (at(i), at(j));
            a > 0.0 && b > 0.0 && (a / b).ln().abs() < 0.25
        })
    };
    let mut cands: Vec<usize> = Vec::new();
    for k in -8..=8 {
        for m in [1.0, 2.0, 3.0, 5.0] {
            let v = m * 10f64.powi(k);
            if let Some(i) = nearest_log(v) {
                if !mandatory.contains(&i) && !cands.contains(&i) && !near_kept(i) {
                    cands.push(i);
                }
            }
        }
    }
    cands.sort_unstable();
    let k = max.saturating_sub(mandatory.len());
    let mut chosen: Vec<usize> = if cands.len() <= k {
        cands
    } else if k == 1 {
        cands.get(cands.len() / 2).copied().into_iter().collect()
    } else if k == 0 {
        Vec::new()
    } else {
        (0..k)
            .filter_map(|j| {
                let pos = (j as f64 * (cands.len() - 1) as f64 / (k - 1) as f64).round() as usize;
                cands.get(pos).copied()
            })
            .collect()
    };
    chosen.extend(mandatory);
    chosen.sort_unstable();
    chosen.dedup();
    chosen
}

/// Distinct t values of a table (rows grouped by t).
fn block_times(t: &[f64]) -> Vec<(f64, std::ops::Range<usize>)> {
    blocks(t).into_iter().filter_map(|r| t.get(r.start).map(|&v| (v, r))).collect()
}

/// Builds the scenes of one figure kind, each with its file stem.
pub(crate) fn build(fig: Figure, survey: &Survey, loader: &mut Loader) -> Result<Vec<(String, Scene)>, PlotError> {
    match fig {
        Figure::Profiles => profiles(survey, loader),
        Figure::Probes => probes(survey, loader).map(|s| vec![("probes".to_string(), s)]),
        Figure::RelativePorosity => {
            relative_porosity(survey, loader).map(|s| vec![("relative_porosity".to_string(), s)])
        }
        Figure::Diffusivity => laws(loader, false).map(|s| vec![("diffusivity".to_string(), s)]),
        Figure::StressLaws => laws(loader, true).map(|s| vec![("stress_laws".to_string(), s)]),
        Figure::Hysteresis => hysteresis(survey, loader).map(|s| vec![("hysteresis".to_string(), s)]),
        Figure::RcHeatmap => heatmaps(survey, loader),
        Figure::Reaction => boundary_curves(survey, loader, "t", "Total stress at the muscle end", "t")
            .map(|s| vec![("reaction".to_string(), s)]),
        Figure::StressExtension => {
            boundary_curves(survey, loader, "extension", "Total stress against extension", "extension u = -U(0, t)")
                .map(|s| vec![("stress_extension".to_string(), s)])
        }
    }
}

fn profiles(survey: &Survey, loader: &mut Loader) -> Result<Vec<(String, Scene)>, PlotError> {
    let mut loaded: Vec<(&ModelFiles, Rc<Table>)> = Vec::new();
    for m in survey.profile_models() {
        loaded.push((m, loader.fields(m)?));
    }
    let mut out = Vec::new();
    for one in &loaded {
        let scene = profile_figure(std::slice::from_ref(one), survey.t1())?;
        out.push((format!("{}_profiles", one.0.key), scene));
    }
    if loaded.len() >= 2 {
        out.push(("profiles".to_string(), profile_figure(&loaded, survey.t1())?));
    }
    Ok(out)
}

fn profile_figure(models: &[(&ModelFiles, Rc<Table>)], t1: Option<f64>) -> Result<Scene, PlotError> {
    let headers: Vec<&[String]> = models.iter().map(|(_, t)| t.columns.as_slice()).collect();
    let fields = ordered_fields(&headers);
    let mut per_model = Vec::new();
    let mut times: Vec<f64> = Vec::new();
    for (m, table) in models {
        let bt = block_times(table.num("t")?);
        times.extend(bt.iter().map(|b| b.0));
        per_model.push((*m, table, bt, table.num("Z")?));
    }
    times.sort_by(f64::total_cmp);
    times.dedup_by(|a, b| (*a - *b).abs() <= 1e-12 * b.abs().max(1.0));
    let sel: Vec<f64> = select_times(&times, t1, MAX_TIMES).into_iter().filter_map(|i| times.get(i).copied()).collect();
    let nsel = sel.len();
    let mut panels = Vec::new();
    for (fi, field) in fields.iter().enumerate() {
        let (title, symbol) = field_text(field);
        let mut series = Vec::new();
        for (m, table, bt, z) in &per_model {
            let Ok(v) = table.num(field) else { continue };
            for (ti, &t) in sel.iter().enumerate() {
                let Some((_, r)) = bt.iter().find(|(bt_t, _)| (bt_t - t).abs() <= 1e-12 * t.abs().max(1.0)) else {
                    continue;
                };
                let points = r.clone().filter_map(|i| Some((*z.get(i)?, *v.get(i)?))).collect();
                series.push(Series { points, colour: ramp(ti, nsel), dash: Dash::for_model(&m.key), width: 2 });
            }
        }
        panels.push(Panel {
            title: panel_title(fi, &title),
            x_label: "Z".to_string(),
            y_label: symbol,
            series,
            x_range: None,
            y_range: None,
        });
    }
    let mut legend = Vec::new();
    if models.len() == 1 {
        let name = models.first().map_or("", |m| m.0.name.as_str());
        legend.push(LegendEntry::heading(format!("{name}, t =")));
    } else {
        for (m, _) in models {
            legend.push(LegendEntry::line(INK, Dash::for_model(&m.key), m.name.clone()));
        }
        legend.push(LegendEntry::heading("  t ="));
    }
    for (i, t) in sel.iter().enumerate() {
        legend.push(LegendEntry::line(ramp(i, nsel), Dash::Solid, short_number(*t)));
    }
    Ok(Scene::Lines(LineFigure { panels, legend, cols: COLS }))
}

/// Index of `z` in `zs` within the probe tolerance.
fn z_index(zs: &[f64], z: f64) -> Option<usize> {
    zs.iter().position(|&q| (q - z).abs() <= Z_TOL)
}

fn probes(survey: &Survey, loader: &mut Loader) -> Result<Scene, PlotError> {
    let mut loaded: Vec<(&ModelFiles, Rc<Table>)> = Vec::new();
    for m in survey.probe_models() {
        loaded.push((m, loader.probes(m)?));
    }
    let headers: Vec<&[String]> = loaded.iter().map(|(_, t)| t.columns.as_slice()).collect();
    let fields = ordered_fields(&headers);
    let mut zs: Vec<f64> = Vec::new();
    for (_, t) in &loaded {
        for &z in t.num("Z")? {
            if z.is_finite() && z_index(&zs, z).is_none() {
                zs.push(z);
            }
        }
    }
    zs.sort_by(f64::total_cmp);
    let nz = zs.len();
    let mut panels = Vec::new();
    for (fi, field) in fields.iter().enumerate() {
        let (title, symbol) = field_text(field);
        let mut series = Vec::new();
        for (m, table) in &loaded {
            let Ok(v) = table.num(field) else { continue };
            let (t, z) = (table.num("t")?, table.num("Z")?);
            let mut lines: Vec<Vec<(f64, f64)>> = vec![Vec::new(); nz];
            for ((&ti, &zi), &vi) in t.iter().zip(z).zip(v) {
                if let Some(line) = z_index(&zs, zi).and_then(|k| lines.get_mut(k)) {
                    line.push((ti, vi));
                }
            }
            for (k, points) in lines.into_iter().enumerate() {
                if !points.is_empty() {
                    series.push(Series { points, colour: ramp(k, nz), dash: Dash::for_model(&m.key), width: 2 });
                }
            }
        }
        panels.push(Panel {
            title: panel_title(fi, &title),
            x_label: "t".to_string(),
            y_label: symbol,
            series,
            x_range: None,
            y_range: None,
        });
    }
    let mut legend = Vec::new();
    for (m, _) in &loaded {
        legend.push(LegendEntry::line(INK, Dash::for_model(&m.key), m.name.clone()));
    }
    legend.push(LegendEntry::heading("  Z ="));
    for (k, z) in zs.iter().enumerate() {
        legend.push(LegendEntry::line(ramp(k, nz), Dash::Solid, short_number(*z)));
    }
    Ok(Scene::Lines(LineFigure { panels, legend, cols: COLS }))
}

/// Vertical guide at the load switch time, spanning `y`.
fn switch_line(t1: Option<f64>, x: Option<(f64, f64)>, y: (f64, f64)) -> Option<Series> {
    let t1 = t1?;
    let (a, b) = x?;
    (t1 > a && t1 < b).then(|| Series {
        points: vec![(t1, y.0), (t1, y.1)],
        colour: lighter(GUIDE, 0.3),
        dash: Dash::Dotted,
        width: 2,
    })
}

fn relative_porosity(survey: &Survey, loader: &mut Loader) -> Result<Scene, PlotError> {
    let mut series = Vec::new();
    let mut legend = Vec::new();
    let mut bone_end = true;
    for (i, m) in survey.relative_porosity_models().into_iter().enumerate() {
        let Some(phi_ss) = survey.phi_ss(&m.key) else {
            continue;
        };
        let table = if m.probes.as_ref().is_some_and(|h| h.iter().any(|c| c == "phi")) {
            loader.probes(m)?
        } else {
            loader.fields(m)?
        };
        let (t, z, phi) = (table.num("t")?, table.num("Z")?, table.num("phi")?);
        let zmax = finite_range(z.iter().copied()).map_or(1.0, |r| r.1);
        let target = if z.iter().any(|&q| (q - 1.0).abs() <= Z_TOL) { 1.0 } else { zmax };
        bone_end &= (target - 1.0).abs() <= Z_TOL;
        let points: Vec<(f64, f64)> = t
            .iter()
            .zip(z)
            .zip(phi)
            .filter(|((_, &zz), _)| (zz - target).abs() <= Z_TOL)
            .map(|((&tt, _), &p)| (tt, p / phi_ss))
            .collect();
        let colour = category(i);
        let label = if (target - 1.0).abs() <= Z_TOL {
            m.name.clone()
        } else {
            format!("{} (Z = {})", m.name, short_number(target))
        };
        legend.push(LegendEntry::line(colour, Dash::for_model(&m.key), label));
        series.push(Series { points, colour, dash: Dash::for_model(&m.key), width: 3 });
    }
    let x = finite_range(series.iter().flat_map(|s| s.points.iter().map(|p| p.0)));
    let y = finite_range(series.iter().flat_map(|s| s.points.iter().map(|p| p.1)))
        .map_or((0.0, 1.0), |(a, b)| (a.min(0.0), b.max(1.0)));
    if let Some((a, b)) = x {
        series.insert(
            0,
            Series { points: vec![(a, 1.0), (b, 1.0)], colour: lighter(GUIDE, 0.3), dash: Dash::Dashed, width: 2 },
        );
    }
    if let Some(s) = switch_line(survey.t1(), x, y) {
        series.insert(0, s);
    }
    legend.push(LegendEntry::line(lighter(GUIDE, 0.3), Dash::Dashed, "steady state"));
    let at = if bone_end { "Z = 1" } else { "the last probe" };
    Ok(Scene::Lines(LineFigure {
        panels: vec![Panel {
            title: format!("Porosity at {at} relative to steady state"),
            x_label: "t".to_string(),
            y_label: "φ / φ_ss".to_string(),
            series,
            x_range: x,
            y_range: None,
        }],
        legend,
        cols: 1,
    }))
}

/// One law curve of laws.csv: its rows in phi order.
struct LawCurve {
    label: String,
    law: String,
    phi: Vec<f64>,
    value: Vec<f64>,
    stress: Vec<f64>,
    phi_c: Option<f64>,
}

/// Linear interpolation of `ys(xs)` at `x` (xs ascending).
fn interp(xs: &[f64], ys: &[f64], x: f64) -> Option<f64> {
    let k = xs.partition_point(|&q| q < x);
    match (k.checked_sub(1).and_then(|j| xs.get(j).zip(ys.get(j))), xs.get(k).zip(ys.get(k))) {
        (Some((&x0, &y0)), Some((&x1, &y1))) if x1 > x0 => Some(y0 + (y1 - y0) * (x - x0) / (x1 - x0)),
        (_, Some((&x1, &y1))) if x1 == x => Some(y1),
        (Some((_, &y0)), None) => Some(y0),
        (None, Some((_, &y1))) => Some(y1),
        _ => None,
    }
}

fn laws(loader: &mut Loader, stress: bool) -> Result<Scene, PlotError> {
    let table = loader.laws()?;
    let labels = table.text("label")?;
    let law_col: Vec<String> = match table.text("law") {
        Ok(l) => l.to_vec(),
        Err(_) => vec![String::new(); table.len],
    };
    let phi = table.num("phi")?;
    let value = table.num(if stress { "stress" } else { "dstress" })?;
    let s = table.num("stress").ok();
    let phi_c = table.num("phi_c").ok();
    let mut curves: Vec<LawCurve> = Vec::new();
    for i in 0..table.len {
        let (Some(label), Some(law)) = (labels.get(i), law_col.get(i)) else {
            continue;
        };
        let pos = curves.iter().position(|c| &c.label == label && &c.law == law).unwrap_or_else(|| {
            curves.push(LawCurve {
                label: label.clone(),
                law: law.clone(),
                phi: Vec::new(),
                value: Vec::new(),
                stress: Vec::new(),
                phi_c: None,
            });
            curves.len() - 1
        });
        if let Some(c) = curves.get_mut(pos) {
            c.phi.push(phi.get(i).copied().unwrap_or(f64::NAN));
            c.value.push(value.get(i).copied().unwrap_or(f64::NAN));
            c.stress.push(s.and_then(|s| s.get(i)).copied().unwrap_or(f64::NAN));
            if c.phi_c.is_none() {
                c.phi_c = phi_c.and_then(|p| p.get(i)).copied().filter(|v| v.is_finite());
            }
        }
    }
    let y_data = finite_range(curves.iter().flat_map(|c| c.value.iter().copied())).unwrap_or((0.0, 1.0));
    let x_data = finite_range(curves.iter().flat_map(|c| c.phi.iter().copied())).unwrap_or((0.0, 1.0));
    let y_floor = y_data.0.min(0.0);
    let mut marks = Vec::new();
    let mut lines = Vec::new();
    let mut legend = Vec::new();
    let mut any_mark = false;
    for (i, c) in curves.iter().enumerate() {
        let colour = category(i);
        let dash = Dash::for_model(&c.law);
        let mut pts: Vec<(f64, f64)> = c.phi.iter().copied().zip(c.value.iter().copied()).collect();
        pts.sort_by(|a, b| a.0.total_cmp(&b.0));
        let name = if c.label.is_empty() { c.law.clone() } else { c.label.clone() };
        legend.push(LegendEntry::line(colour, dash, name));
        if let Some(pc) = c.phi_c.filter(|p| *p > x_data.0 && *p < x_data.1) {
            let shade = lighter(colour, 0.5);
            any_mark = true;
            if stress {
                let (xs, ys): (Vec<f64>, Vec<f64>) = pts.iter().copied().unzip();
                if let Some(sc) = interp(&xs, &ys, pc) {
                    marks.push(Series {
                        points: vec![(pc, y_floor), (pc, sc)],
                        colour: shade,
                        dash: Dash::Dashed,
                        width: 2,
                    });
                    marks.push(Series {
                        points: vec![(x_data.0, sc), (pc, sc)],
                        colour: shade,
                        dash: Dash::Dashed,
                        width: 2,
                    });
                }
            } else {
                marks.push(Series {
                    points: vec![(pc, y_floor), (pc, y_data.1)],
                    colour: shade,
                    dash: Dash::Dashed,
                    width: 2,
                });
            }
        }
        lines.push(Series { points: pts, colour, dash, width: 3 });
    }
    if any_mark {
        legend.push(LegendEntry::line(lighter(GUIDE, 0.2), Dash::Dashed, "φ_c = sec θ₀ − 1"));
    }
    marks.extend(lines);
    let (title, y_label) = if stress {
        ("Effective stress laws", "s′/E_f")
    } else {
        ("Stiffness ∂s′/∂φ (drives the diffusivity)", "(∂s′/∂φ)/E_f")
    };
    Ok(Scene::Lines(LineFigure {
        panels: vec![Panel {
            title: title.to_string(),
            x_label: "φ".to_string(),
            y_label: y_label.to_string(),
            series: marks,
            x_range: Some(x_data),
            y_range: Some((y_floor, y_data.1 + 0.04 * (y_data.1 - y_floor))),
        }],
        legend,
        cols: 1,
    }))
}

/// s_total from `<model>_boundary.csv` against one of its columns, a line per model (FIB solid, NH
/// dashed): the reaction against time, or the stress-extension loop.
fn boundary_curves(
    survey: &Survey,
    loader: &mut Loader,
    x_column: &str,
    title: &str,
    x_label: &str,
) -> Result<Scene, PlotError> {
    let mut series = Vec::new();
    let mut legend = Vec::new();
    for (i, m) in survey.boundary_models().into_iter().enumerate() {
        let table = loader.boundary(m)?;
        let points = table.num(x_column)?.iter().copied().zip(table.num("s_total")?.iter().copied()).collect();
        let (colour, dash) = (category(i), Dash::for_model(&m.key));
        legend.push(LegendEntry::line(colour, dash, m.name.clone()));
        series.push(Series { points, colour, dash, width: 3 });
    }
    let x = finite_range(series.iter().flat_map(|s| s.points.iter().map(|p| p.0)));
    let y = finite_range(series.iter().flat_map(|s| s.points.iter().map(|p| p.1)));
    Ok(Scene::Lines(LineFigure {
        panels: vec![Panel {
            title: title.to_string(),
            x_label: x_label.to_string(),
            y_label: "s_total / E_f".to_string(),
            series,
            x_range: x,
            y_range: y,
        }],
        legend,
        cols: 1,
    }))
}

fn hysteresis(survey: &Survey, loader: &mut Loader) -> Result<Scene, PlotError> {
    let t1 = survey.t1();
    let mut series = Vec::new();
    let mut legend = Vec::new();
    for (i, m) in survey.hysteresis_models().into_iter().enumerate() {
        let (Some(phi_ss), Some(s_max)) = (survey.phi_ss(&m.key), survey.s_star_max(&m.key)) else {
            continue;
        };
        let table = loader.averages(m)?;
        let (t, s, e) = (table.num("t")?, table.num("s_avg")?, table.num("e_avg")?);
        let pts: Vec<(f64, f64, f64)> =
            t.iter().zip(s).zip(e).map(|((&t, &s), &e)| (t, e / phi_ss, s / s_max)).collect();
        // Loading: before the switch time, or (without one) while strain grows.
        let mut loading = Vec::with_capacity(pts.len());
        let mut last = true;
        for (k, p) in pts.iter().enumerate() {
            let l = match t1 {
                Some(t1) => p.0 <= t1,
                None => match pts.get(k + 1) {
                    Some(q) if q.1 > p.1 => true,
                    Some(q) if q.1 < p.1 => false,
                    _ => last,
                },
            };
            loading.push(l);
            last = l;
        }
        let colour = category(i);
        legend.push(LegendEntry::line(colour, Dash::Solid, m.name.clone()));
        let mut start = 0;
        for k in 1..=pts.len() {
            let boundary = k == pts.len() || loading.get(k) != loading.get(start);
            if boundary {
                // Include the next run's first point so the runs join up.
                let end = (k + 1).min(pts.len());
                let points = pts.get(start..end).unwrap_or(&[]).iter().map(|p| (p.1, p.2)).collect();
                let dash = if loading.get(start).copied().unwrap_or(true) { Dash::Solid } else { Dash::Dashed };
                series.push(Series { points, colour, dash, width: 3 });
                start = k;
            }
        }
    }
    legend.push(LegendEntry::heading("  "));
    legend.push(LegendEntry::line(INK, Dash::Solid, "loading"));
    legend.push(LegendEntry::line(INK, Dash::Dashed, "unloading"));
    let x = finite_range(series.iter().flat_map(|s| s.points.iter().map(|p| p.0)))
        .map(|(a, b)| (a.min(0.0), b.max(1.0) * 1.03));
    let y = finite_range(series.iter().flat_map(|s| s.points.iter().map(|p| p.1)))
        .map(|(a, b)| (a.min(0.0), b.max(1.0) * 1.03));
    Ok(Scene::Lines(LineFigure {
        panels: vec![Panel {
            title: "Average stress against average strain".to_string(),
            x_label: "e_avg / φ_ss".to_string(),
            y_label: "s_avg / s*_max".to_string(),
            series,
            x_range: x,
            y_range: y,
        }],
        legend,
        cols: 1,
    }))
}

/// R_c(Z, t) sampled by linear interpolation in Z within each output time,
/// then linearly between output times (copes with any number of times).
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

fn heatmaps(survey: &Survey, loader: &mut Loader) -> Result<Vec<(String, Scene)>, PlotError> {
    let mut out = Vec::new();
    for m in survey.heatmap_models() {
        let table = loader.fields(m)?;
        let (t, z, rc) = (table.num("t")?, table.num("Z")?, table.num("R_c")?);
        let mut sampler = GridSampler { times: Vec::new(), zs: Vec::new(), values: Vec::new() };
        for (tv, r) in block_times(t) {
            if !tv.is_finite() {
                continue;
            }
            let mut col: Vec<(f64, f64)> =
                r.filter_map(|i| Some((*z.get(i)?, *rc.get(i)?))).filter(|p| p.0.is_finite()).collect();
            col.sort_by(|a, b| a.0.total_cmp(&b.0));
            let (zs, vs): (Vec<f64>, Vec<f64>) = col.into_iter().unzip();
            sampler.times.push(tv);
            sampler.zs.push(zs);
            sampler.values.push(vs);
        }
        let x_range = finite_range(sampler.times.iter().copied()).unwrap_or((0.0, 1.0));
        let y_range = finite_range(z.iter().copied()).unwrap_or((0.0, 1.0));
        out.push((
            format!("rc_heatmap_{}", m.key),
            Scene::Heat(HeatFigure {
                title: format!("Fraction of taut fibrils R_c(Z, t), {}", m.name),
                x_label: "t".to_string(),
                y_label: "Z".to_string(),
                bar_label: "R_c".to_string(),
                x_range,
                y_range,
                value_range: (0.0, 1.0),
                sampler,
            }),
        ));
    }
    Ok(out)
}
