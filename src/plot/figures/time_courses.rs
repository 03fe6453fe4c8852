//! Time courses: probes against t, the relative porosity at the bone end, and the hysteresis of the
//! average stress against the average strain.

use super::super::data::{Columns, ModelFiles, Table};
use super::super::options::{FigureOptions, Inset};
use super::super::runs::Run;
use super::super::style::{
    category, finite_range, lighter, model_dash, ramp, short_number, Dash, LegendEntry, LineFigure, Panel, Scene,
    Series,
};
use super::super::PlotError;
use super::common::{
    e_f, field_text, load_text, ordered_fields, panel_title, single, StressUnits, COLS, GUIDE, INK, Z_TOL,
};
use super::{one, Figure, Scenes};
use plotters::style::RGBColor;
use std::rc::Rc;

/// Index of `z` in `zs` within the probe tolerance.
fn z_index(zs: &[f64], z: f64) -> Option<usize> {
    zs.iter().position(|&q| (q - z).abs() <= Z_TOL)
}

/// One model's probe time courses of one field: a line per position in `zs`, within the window.
fn probe_lines(table: &Table, field: &str, zs: &[f64], o: &FigureOptions) -> Result<Vec<Vec<(f64, f64)>>, PlotError> {
    let (t, z, v) = (table.num("t")?, table.num("Z")?, table.num(field)?);
    let mut lines: Vec<Vec<(f64, f64)>> = vec![Vec::new(); zs.len()];
    for ((&ti, &zi), &vi) in t.iter().zip(z).zip(v) {
        if let Some(line) = z_index(zs, zi).and_then(|k| lines.get_mut(k)).filter(|_| o.in_window(ti)) {
            line.push((ti, vi));
        }
    }
    Ok(lines)
}

pub(super) fn probes(fig: Figure, runs: &mut [Run], o: &FigureOptions) -> Scenes {
    let run = single(runs)?;
    let mut loaded: Vec<(&ModelFiles, Rc<Table>)> = Vec::new();
    for m in run.survey.probe_models() {
        if o.shows(&m.name) {
            loaded.push((m, run.loader.probes(m)?));
        }
    }
    let units = StressUnits::new(o, e_f(run, o));
    let headers: Vec<&[String]> = loaded.iter().map(|(_, t)| t.columns()).collect();
    let fields = ordered_fields(&headers);
    let mut zs: Vec<f64> = Vec::new();
    for (_, t) in &loaded {
        for &z in t.num("Z")? {
            let wanted = o.z.as_ref().is_none_or(|w| z_index(w, z).is_some());
            if z.is_finite() && wanted && z_index(&zs, z).is_none() {
                zs.push(z);
            }
        }
    }
    zs.sort_by(f64::total_cmp);
    let nz = zs.len();
    let t1 = run.survey.t1();
    let mut panels = Vec::new();
    for (fi, field) in fields.iter().enumerate() {
        let (title, symbol) = field_text(field);
        let mut panel = Panel::new(panel_title(fi, &title), "t", units.symbol(field, &symbol));
        let factor = units.of(field);
        for (m, table) in &loaded {
            if table.num(field).is_err() {
                continue;
            }
            for (k, points) in probe_lines(table, field, &zs, o)?.into_iter().enumerate() {
                if !points.is_empty() {
                    let points = points.into_iter().map(|(t, v)| (t, v * factor)).collect();
                    panel.series.push(Series { points, colour: ramp(k, nz), dash: model_dash(&m.key), width: 2 });
                }
            }
        }
        panel.x_range = o.t;
        panel.y_range = o.range(field);
        if let Some(inset) = &o.inset {
            panel.inset = symmetry_inset(run, &loaded, inset, field, &zs, t1, factor)?.map(Box::new);
        }
        panels.push(panel);
    }
    let mut legend = Vec::new();
    for (m, _) in &loaded {
        legend.push(LegendEntry::line(INK, model_dash(&m.key), m.name.clone()));
    }
    legend.push(LegendEntry::heading("  Z ="));
    for (k, z) in zs.iter().enumerate() {
        legend.push(LegendEntry::line(ramp(k, nz), Dash::Solid, short_number(*z)));
    }
    if o.inset.as_ref().is_some_and(|i| i.mirror) {
        legend.push(LegendEntry::heading("  inset:"));
        legend.push(LegendEntry::line(GUIDE, Dash::Solid, "loading f(t)"));
        legend.push(LegendEntry::line(GUIDE, Dash::Dotted, "unloading f_ss − f(t − t1)"));
    }
    Ok(one(fig, Scene::Lines(LineFigure { panels, legend, cols: COLS })))
}

/// Paper figure 6a's inset: one model's loading curves f(t) over [0, t1], and with `mirror` its
/// unloading curves as f_ss - f(t - t1) (f_ss = s* for the stress, phi_ss for the porosity) laid over
/// them, in greys. Fields without a steady value to mirror about get no inset.
fn symmetry_inset(
    run: &Run,
    loaded: &[(&ModelFiles, Rc<Table>)],
    inset: &Inset,
    field: &str,
    zs: &[f64],
    t1: Option<f64>,
    factor: f64,
) -> Result<Option<Panel>, PlotError> {
    let name = inset.model.as_deref().unwrap_or("NH");
    let Some((m, table)) = loaded.iter().find(|(m, _)| m.name.eq_ignore_ascii_case(name)) else {
        return Ok(None);
    };
    let steady = match field {
        "stress" => run.survey.s_star_max(&m.key),
        "phi" => run.survey.phi_ss(&m.key),
        _ => None,
    };
    let (Some(steady), Some(t1)) = (steady, t1) else { return Ok(None) };
    let window = inset.t.unwrap_or((0.0, t1));
    let all = FigureOptions::default();
    let mut panel = Panel::new(format!("{}: loading, unloading mirrored", m.name), "", "");
    let nz = zs.len();
    for (k, line) in probe_lines(table, field, zs, &all)?.into_iter().enumerate() {
        let grey = lighter(INK, 0.6 * k as f64 / nz.max(1) as f64);
        let loading: Vec<(f64, f64)> =
            line.iter().copied().filter(|p| p.0 <= t1).map(|(t, v)| (t, v * factor)).collect();
        panel.series.push(Series { points: loading, colour: grey, dash: Dash::Solid, width: 2 });
        if inset.mirror {
            let unloading =
                line.iter().copied().filter(|p| p.0 >= t1).map(|(t, v)| (t - t1, (steady - v) * factor)).collect();
            panel.series.push(Series { points: unloading, colour: grey, dash: Dash::Dotted, width: 3 });
        }
    }
    panel.x_range = Some(window);
    Ok(Some(panel))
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

/// A line's colour: by run when several runs are overlaid, else by model.
fn line_colour(runs: usize, run: usize, model: usize) -> RGBColor {
    category(if runs > 1 { run } else { model })
}

/// A line's legend text: the run's label, with the model's name where several models are shown.
fn line_label(run: &Run, model: &str, models: usize) -> String {
    match (run.label.is_empty(), models > 1) {
        (true, _) => model.to_string(),
        (false, true) => format!("{model}, {}", run.label),
        (false, false) => run.label.clone(),
    }
}

/// Paper figures 4a, 6b and 7c: at Z = 1 (or the `Z` option's first position), the relative porosity
/// phi/phi_ss; with several runs also phi itself (they differ in phi_ss), and R_c where recorded.
pub(super) fn relative_porosity(fig: Figure, runs: &mut [Run], o: &FigureOptions) -> Scenes {
    let target = o.z.as_ref().and_then(|z| z.first().copied()).unwrap_or(1.0);
    let nruns = runs.len();
    let (mut abs, mut rel, mut rc) = (Vec::new(), Vec::new(), Vec::new());
    let mut legend = Vec::new();
    let mut shown: Option<f64> = None;
    let mut t1 = None;
    for (ri, run) in runs.iter_mut().enumerate() {
        t1 = t1.or(run.survey.t1());
        let models: Vec<&ModelFiles> =
            run.survey.relative_porosity_models().into_iter().filter(|m| o.shows(&m.name)).collect();
        let nm = models.len();
        for (mi, m) in models.into_iter().enumerate() {
            let Some(phi_ss) = run.survey.phi_ss(&m.key) else { continue };
            let table = if m.probes.as_ref().is_some_and(|h| h.iter().any(|c| c == "phi")) {
                run.loader.probes(m)?
            } else {
                run.loader.fields(m)?
            };
            let (t, z, phi) = (table.num("t")?, table.num("Z")?, table.num("phi")?);
            let r_c = table.num("R_c").ok();
            // The recorded position nearest the target.
            let Some(zk) = z
                .iter()
                .copied()
                .filter(|v| v.is_finite())
                .min_by(|a, b| (a - target).abs().total_cmp(&(b - target).abs()))
            else {
                continue;
            };
            shown = shown.or(Some(zk));
            let rows: Vec<usize> = (0..t.len()).filter(|&i| (z[i] - zk).abs() <= Z_TOL && o.in_window(t[i])).collect();
            let (colour, dash) = (line_colour(nruns, ri, mi), model_dash(&m.key));
            let line = |f: &dyn Fn(usize) -> f64| Series {
                points: rows.iter().map(|&i| (t[i], f(i))).collect(),
                colour,
                dash,
                width: 3,
            };
            abs.push(line(&|i| phi[i]));
            rel.push(line(&|i| phi[i] / phi_ss));
            if let Some(r) = r_c {
                rc.push(line(&|i| r[i]));
            }
            legend.push(LegendEntry::line(colour, dash, line_label(run, &m.name, nm)));
        }
    }
    let x = o.t.or_else(|| finite_range(rel.iter().flat_map(|s: &Series| s.points.iter().map(|p| p.0))));
    let y = finite_range(rel.iter().flat_map(|s| s.points.iter().map(|p| p.1)))
        .map_or((0.0, 1.0), |(a, b)| (a.min(0.0), b.max(1.0)));
    if let Some((a, b)) = x {
        rel.insert(
            0,
            Series { points: vec![(a, 1.0), (b, 1.0)], colour: lighter(GUIDE, 0.3), dash: Dash::Dashed, width: 2 },
        );
    }
    if let Some(s) = switch_line(t1, x, y) {
        rel.insert(0, s);
    }
    legend.push(LegendEntry::line(lighter(GUIDE, 0.3), Dash::Dashed, "steady state"));
    // The position drawn: the target, or the recorded one nearest it.
    let at = format!("Z = {}", short_number(shown.unwrap_or(target)));
    let mut panels = Vec::new();
    if nruns > 1 || o.range("phi").is_some() {
        let mut p = Panel::new(format!("porosity φ at {at}"), "t", "φ");
        (p.series, p.x_range, p.y_range) = (abs, x, o.range("phi"));
        panels.push(p);
    }
    let mut p = Panel::new(format!("relative porosity at {at}"), "t", "φ / φ_ss");
    (p.series, p.x_range, p.y_range) = (rel, x, o.range("relative"));
    panels.push(p);
    if !rc.is_empty() {
        let mut p = Panel::new(format!("taut fibril fraction at {at}"), "t", "R_c");
        (p.series, p.x_range, p.y_range) = (rc, x, o.range("R_c"));
        panels.push(p);
    }
    if panels.len() > 1 {
        for (i, p) in panels.iter_mut().enumerate() {
            p.title = panel_title(i, &p.title);
        }
    } else if let Some(p) = panels.first_mut() {
        p.title = format!("Porosity at {at} relative to steady state");
    }
    let cols = panels.len();
    Ok(one(fig, Scene::Lines(LineFigure { panels, legend, cols })))
}

/// Loading (solid) and unloading (dashed) pieces of a run's averages, normalised (paper figure 7a).
fn hysteresis_lines(
    table: &Table,
    t1: Option<f64>,
    (phi_ss, s_max): (f64, f64),
    colour: RGBColor,
    o: &FigureOptions,
) -> Result<Vec<Series>, PlotError> {
    let (t, s, e) = (table.num("t")?, table.num("s_avg")?, table.num("e_avg")?);
    let pts: Vec<(f64, f64, f64)> = t
        .iter()
        .zip(s)
        .zip(e)
        .filter(|((&t, _), _)| o.in_window(t))
        .map(|((&t, &s), &e)| (t, e / phi_ss, s / s_max))
        .collect();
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
    let mut series = Vec::new();
    let mut start = 0;
    for k in 1..=pts.len() {
        if k == pts.len() || loading.get(k) != loading.get(start) {
            // Include the next run's first point so the pieces join up.
            let end = (k + 1).min(pts.len());
            let points = pts.get(start..end).unwrap_or(&[]).iter().map(|p| (p.1, p.2)).collect();
            let dash = if loading.get(start).copied().unwrap_or(true) { Dash::Solid } else { Dash::Dashed };
            series.push(Series { points, colour, dash, width: 3 });
            start = k;
        }
    }
    Ok(series)
}

/// Normalised average stress against strain; several runs get a panel per model, a line per run.
pub(super) fn hysteresis(fig: Figure, runs: &mut [Run], o: &FigureOptions) -> Scenes {
    let nruns = runs.len();
    // (model name, series), one entry per panel.
    let mut panels: Vec<(String, Vec<Series>)> = Vec::new();
    let mut legend = Vec::new();
    for (ri, run) in runs.iter_mut().enumerate() {
        let t1 = run.survey.t1();
        let models: Vec<&ModelFiles> =
            run.survey.hysteresis_models().into_iter().filter(|m| o.shows(&m.name)).collect();
        let nm = models.len();
        for (mi, m) in models.into_iter().enumerate() {
            let (Some(phi_ss), Some(s_max)) = (run.survey.phi_ss(&m.key), run.survey.s_star_max(&m.key)) else {
                continue;
            };
            let table = run.loader.averages(m)?;
            let colour = line_colour(nruns, ri, mi);
            let lines = hysteresis_lines(&table, t1, (phi_ss, s_max), colour, o)?;
            let panel_key = if nruns > 1 { m.name.clone() } else { String::new() };
            match panels.iter_mut().find(|p| p.0 == panel_key) {
                Some(p) => p.1.extend(lines),
                None => panels.push((panel_key, lines)),
            }
            let label = if nruns > 1 { run.label.clone() } else { line_label(run, &m.name, nm) };
            if !legend.iter().any(|e: &LegendEntry| e.label == label) {
                legend.push(LegendEntry::line(colour, Dash::Solid, label));
            }
        }
    }
    legend.push(LegendEntry::heading("  "));
    legend.push(LegendEntry::line(INK, Dash::Solid, "loading"));
    legend.push(LegendEntry::line(INK, Dash::Dashed, "unloading"));
    let load = if nruns == 1 { runs.first().and_then(load_text) } else { None };
    let many = panels.len() > 1;
    let panels = panels
        .into_iter()
        .enumerate()
        .map(|(i, (model, series))| {
            let title = match (&load, model.is_empty()) {
                (Some(l), _) => format!("Average stress against average strain, {l}"),
                (None, true) => "Average stress against average strain".to_string(),
                (None, false) => model,
            };
            let title = if many { panel_title(i, &title) } else { title };
            let x = finite_range(series.iter().flat_map(|s| s.points.iter().map(|p| p.0)))
                .map(|(a, b)| (a.min(0.0), b.max(1.0) * 1.03));
            let y = finite_range(series.iter().flat_map(|s| s.points.iter().map(|p| p.1)))
                .map(|(a, b)| (a.min(0.0), b.max(1.0) * 1.03));
            let mut p = Panel::new(title, "e_avg / φ_ss", "s_avg / s*_max");
            (p.series, p.x_range, p.y_range) = (series, o.range("e_avg").or(x), o.range("s_avg").or(y));
            p
        })
        .collect::<Vec<_>>();
    let cols = panels.len().max(1);
    Ok(one(fig, Scene::Lines(LineFigure { panels, legend, cols })))
}
