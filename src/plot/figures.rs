//! Turning tables into figures: which lines go in which panel.

use super::data::{blocks, data_columns, Columns, ModelFiles, Table};
use super::options::{FigureOptions, Inset, Units};
use super::runs::Run;
use super::style::{
    category, finite_range, lighter, model_dash, ramp, short_number, Dash, HeatFigure, HeatPanel, LegendEntry,
    LineFigure, Panel, Scene, Series,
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
/// Near-black for legend samples of line styles and the NH law.
const INK: RGBColor = RGBColor(40, 40, 40);
/// The paper's pink for the odd fibril fraction (figure 2, c_f = 0.85).
const PINK: RGBColor = RGBColor(227, 119, 194);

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

/// The one run a single-run figure draws.
fn single(runs: &mut [Run]) -> Result<&mut Run, PlotError> {
    runs.first_mut().ok_or_else(|| PlotError::Parse { path: ".".into(), message: "no run folder".to_string() })
}

/// Builds the scenes of one figure kind, each with its file stem.
pub(crate) fn build(fig: Figure, runs: &mut [Run], o: &FigureOptions) -> Result<Vec<(String, Scene)>, PlotError> {
    let one = |s: Scene, stem: &str| vec![(stem.to_string(), s)];
    match fig {
        Figure::Profiles => profiles(single(runs)?, o),
        Figure::Probes => probes(single(runs)?, o).map(|s| one(s, "probes")),
        Figure::RelativePorosity => relative_porosity(runs, o).map(|s| one(s, "relative_porosity")),
        Figure::Diffusivity => laws(single(runs)?, o, false).map(|s| one(s, "diffusivity")),
        Figure::StressLaws => laws(single(runs)?, o, true).map(|s| one(s, "stress_laws")),
        Figure::Hysteresis => hysteresis(runs, o).map(|s| one(s, "hysteresis")),
        Figure::RcHeatmap | Figure::BrokenHeatmap => heatmaps(fig, runs, o),
        Figure::Reaction => {
            boundary_curves(single(runs)?, o, "t", "Total stress at the muscle end", "t").map(|s| one(s, "reaction"))
        }
        Figure::StressExtension => {
            boundary_curves(single(runs)?, o, "extension", "Total stress against extension", "extension u = -U(0, t)")
                .map(|s| one(s, "stress_extension"))
        }
    }
}

/// Fields that carry a stress (scaled by E_f when the figure is in GPa).
fn is_stress(field: &str) -> bool {
    matches!(field, "stress" | "P" | "s_f" | "s_m" | "s_total" | "s_avg")
}

/// The factor stresses are multiplied by and the axis symbol's unit for a figure's units.
struct StressUnits {
    scale: f64,
    gpa: bool,
}

impl StressUnits {
    fn new(o: &FigureOptions, e_f_gpa: Option<f64>) -> StressUnits {
        match (o.units, e_f_gpa) {
            (Units::Gpa, Some(e)) => StressUnits { scale: e, gpa: true },
            _ => StressUnits { scale: 1.0, gpa: false },
        }
    }

    /// The value factor for a field.
    fn of(&self, field: &str) -> f64 {
        if is_stress(field) {
            self.scale
        } else {
            1.0
        }
    }

    /// An axis symbol: `s′/E_f` becomes `s′ (GPa)`.
    fn symbol(&self, field: &str, symbol: &str) -> String {
        if self.gpa && is_stress(field) {
            format!("{} (GPa)", symbol.trim_end_matches("/E_f"))
        } else {
            symbol.to_string()
        }
    }
}

/// The E_f a figure's GPa axes use: the run's record, else the scene's.
fn e_f(run: &Run, o: &FigureOptions) -> Option<f64> {
    run.survey.run.as_ref().and_then(|r| r.e_f_gpa()).or(o.e_f_gpa)
}

/// `s* = 0.0025 E_f` for a run's load, when recorded.
fn load_text(run: &Run) -> Option<String> {
    run.survey.run.as_ref().and_then(|r| r.s_star()).map(|s| format!("s* = {} E_f", short_number(s)))
}

/// Fields shown in one panel, fibril solid and NCM dashed (paper figure 5).
const PAIRS: [(&str, &str, &str); 2] =
    [("s_f", "s_m", "stress: fibril s_f, NCM s_m"), ("e_f", "e_m", "strain: fibril e_f, NCM e_m")];

fn profiles(run: &mut Run, o: &FigureOptions) -> Result<Vec<(String, Scene)>, PlotError> {
    let mut loaded: Vec<(&ModelFiles, Rc<Table>)> = Vec::new();
    for m in run.survey.profile_models() {
        if o.shows(&m.name) {
            loaded.push((m, run.loader.fields(m)?));
        }
    }
    let units = StressUnits::new(o, run.survey.run.as_ref().and_then(|r| r.e_f_gpa()).or(o.e_f_gpa));
    let t1 = run.survey.t1();
    let mut out = Vec::new();
    for one in &loaded {
        let scene = profile_figure(std::slice::from_ref(one), t1, o, &units)?;
        out.push((format!("{}_profiles", one.0.key), scene));
    }
    if loaded.len() >= 2 {
        out.push(("profiles".to_string(), profile_figure(&loaded, t1, o, &units)?));
    }
    Ok(out)
}

/// One panel of a profile figure: which fields (with a dash that overrides the model's), of which
/// models, and whether t = 0 is left out.
struct PanelPlan {
    title: String,
    symbol: String,
    lines: Vec<(String, Option<Dash>)>,
    models: Vec<usize>,
    skip_zero: bool,
}

/// Profiles against Z at up to ten times. The flux leaves out t = 0: its muscle-face value there is
/// the initial jump (s* against a tendon at rest across half a cell, 2 N s* m(0)), which grows with
/// the mesh and is not a value of the field. With several models the flux has a panel per model.
fn profile_figure(
    models: &[(&ModelFiles, Rc<Table>)],
    t1: Option<f64>,
    o: &FigureOptions,
    units: &StressUnits,
) -> Result<Scene, PlotError> {
    let headers: Vec<&[String]> = models.iter().map(|(_, t)| t.columns()).collect();
    let fields = ordered_fields(&headers);
    let mut per_model = Vec::new();
    let mut times: Vec<f64> = Vec::new();
    for (m, table) in models {
        let bt = block_times(table.num("t")?);
        times.extend(bt.iter().map(|b| b.0).filter(|&t| o.in_window(t)));
        per_model.push((*m, table, bt, table.num("Z")?));
    }
    times.sort_by(f64::total_cmp);
    times.dedup_by(|a, b| (*a - *b).abs() <= 1e-12 * b.abs().max(1.0));
    let sel: Vec<f64> = select_times(&times, t1, MAX_TIMES).into_iter().filter_map(|i| times.get(i).copied()).collect();
    let nsel = sel.len();
    let paired = models.len() == 1;
    let has = |f: &str| fields.iter().any(|x| x == f);
    let mut layout: Vec<PanelPlan> = Vec::new();
    let all: Vec<usize> = (0..per_model.len()).collect();
    for field in &fields {
        let pair = PAIRS.iter().find(|p| paired && (p.0 == field || p.1 == field) && has(p.0) && has(p.1));
        if let Some(&(solid, dashed, title)) = pair {
            if field == solid {
                let symbol = units.symbol(solid, if solid == "s_f" { "s/E_f" } else { "e" });
                let lines = vec![(solid.to_string(), Some(Dash::Solid)), (dashed.to_string(), Some(Dash::Dashed))];
                layout.push(PanelPlan {
                    title: title.to_string(),
                    symbol,
                    lines,
                    models: all.clone(),
                    skip_zero: false,
                });
            }
            continue;
        }
        let (title, symbol) = field_text(field);
        let symbol = units.symbol(field, &symbol);
        let line = vec![(field.clone(), None)];
        if field == "Q" && per_model.len() > 1 {
            for (k, (m, ..)) in per_model.iter().enumerate() {
                let title = format!("{title}, {}", m.name);
                layout.push(PanelPlan {
                    title,
                    symbol: symbol.clone(),
                    lines: line.clone(),
                    models: vec![k],
                    skip_zero: true,
                });
            }
        } else {
            layout.push(PanelPlan { title, symbol, lines: line, models: all.clone(), skip_zero: field == "Q" });
        }
    }
    let mut panels = Vec::new();
    for (pi, PanelPlan { title, symbol, lines, models: which, skip_zero }) in layout.into_iter().enumerate() {
        let mut panel = Panel::new(panel_title(pi, &title), "Z", symbol);
        for &k in &which {
            let Some((m, table, bt, z)) = per_model.get(k) else { continue };
            for (field, dash) in &lines {
                let Ok(v) = table.num(field) else { continue };
                let factor = units.of(field);
                for (ti, &t) in sel.iter().enumerate() {
                    if skip_zero && t == 0.0 {
                        continue;
                    }
                    let Some((_, r)) = bt.iter().find(|(bt_t, _)| (bt_t - t).abs() <= 1e-12 * t.abs().max(1.0)) else {
                        continue;
                    };
                    let points = r.clone().filter_map(|i| Some((*z.get(i)?, *v.get(i)? * factor))).collect();
                    let dash = dash.unwrap_or_else(|| model_dash(&m.key));
                    panel.series.push(Series { points, colour: ramp(ti, nsel), dash, width: 2 });
                }
            }
            panel.y_range = lines.first().and_then(|(f, _)| o.range(f));
        }
        panels.push(panel);
    }
    let mut legend = Vec::new();
    if models.len() == 1 {
        let name = models.first().map_or("", |m| m.0.name.as_str());
        if PAIRS.iter().any(|p| has(p.0) && has(p.1)) {
            legend.push(LegendEntry::line(INK, Dash::Solid, "fibril"));
            legend.push(LegendEntry::line(INK, Dash::Dashed, "NCM"));
        }
        legend.push(LegendEntry::heading(format!("{name}, t =")));
    } else {
        for (m, _) in models {
            legend.push(LegendEntry::line(INK, model_dash(&m.key), m.name.clone()));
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

fn probes(run: &mut Run, o: &FigureOptions) -> Result<Scene, PlotError> {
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
    Ok(Scene::Lines(LineFigure { panels, legend, cols: COLS }))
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
fn relative_porosity(runs: &mut [Run], o: &FigureOptions) -> Result<Scene, PlotError> {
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
    Ok(Scene::Lines(LineFigure { panels, legend, cols }))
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

/// One law curve of laws.csv: its rows in phi order.
struct LawCurve {
    label: String,
    law: String,
    c_f: Option<f64>,
    phi: Vec<f64>,
    value: Vec<f64>,
    phi_c: Option<f64>,
}

fn law_curves(table: &Table, stress: bool) -> Result<Vec<LawCurve>, PlotError> {
    let labels = table.labels("label")?;
    let law_col: Vec<String> = match table.labels("law") {
        Ok(l) => l.to_vec(),
        Err(_) => vec![String::new(); table.len()],
    };
    let phi = table.num("phi")?;
    let value = table.num(if stress { "stress" } else { "dstress" })?;
    let (phi_c, c_f) = (table.num("phi_c").ok(), table.num("c_f").ok());
    let mut curves: Vec<LawCurve> = Vec::new();
    for i in 0..table.len() {
        let (Some(label), Some(law)) = (labels.get(i), law_col.get(i)) else {
            continue;
        };
        let pos = curves.iter().position(|c| &c.label == label && &c.law == law).unwrap_or_else(|| {
            curves.push(LawCurve {
                label: label.clone(),
                law: law.clone(),
                c_f: c_f.and_then(|c| c.get(i)).copied(),
                phi: Vec::new(),
                value: Vec::new(),
                phi_c: None,
            });
            curves.len() - 1
        });
        if let Some(c) = curves.get_mut(pos) {
            c.phi.push(phi.get(i).copied().unwrap_or(f64::NAN));
            c.value.push(value.get(i).copied().unwrap_or(f64::NAN));
            if c.phi_c.is_none() {
                c.phi_c = phi_c.and_then(|p| p.get(i)).copied().filter(|v| v.is_finite());
            }
        }
    }
    Ok(curves)
}

/// The colour of each law curve: laws without fibrils black (the paper's NH), a set whose c_f differs
/// from the most common one pink (the paper's c_f = 0.85), the others in turn.
fn law_colours(curves: &[LawCurve]) -> Vec<RGBColor> {
    let usual = curves
        .iter()
        .filter_map(|c| c.c_f)
        .max_by_key(|v| curves.iter().filter(|c| c.c_f == Some(*v)).count())
        .filter(|_| curves.iter().filter(|c| c.phi_c.is_some()).count() > 1);
    let mut next = 0;
    curves
        .iter()
        .map(|c| {
            if c.phi_c.is_none() {
                INK
            } else if usual.is_some() && c.c_f.is_some() && c.c_f != usual {
                PINK
            } else {
                next += 1;
                // Skip the categorical pink, kept for the odd c_f.
                category(if next > 6 { next } else { next - 1 })
            }
        })
        .collect()
}

/// Paper figures 2 and 4b: s' (or ds'/dphi) against phi per law set, phi_c = sec theta_0 - 1 marked
/// in a lighter shade of the curve's colour (once per distinct value); `panels` groups the sets.
fn laws(run: &mut Run, o: &FigureOptions, stress: bool) -> Result<Scene, PlotError> {
    let table = run.loader.laws()?;
    let curves = law_curves(&table, stress)?;
    let colours = law_colours(&curves);
    let units = StressUnits::new(o, e_f(run, o));
    let field = "stress";
    let scale = units.of(field);
    let groups: Vec<Vec<usize>> = match &o.panels {
        None => vec![(0..curves.len()).collect()],
        Some(groups) => groups
            .iter()
            .map(|g| {
                g.iter()
                    .map(|label| {
                        curves.iter().position(|c| &c.label == label).ok_or_else(|| PlotError::Parse {
                            path: table.source().into(),
                            message: format!("[plot] panels: no law set labelled \"{label}\""),
                        })
                    })
                    .collect::<Result<Vec<_>, _>>()
            })
            .collect::<Result<_, _>>()?,
    };
    let (title, y_label) = if stress {
        ("Effective stress laws", units.symbol(field, "s′/E_f"))
    } else {
        ("Stiffness ∂s′/∂φ (drives the diffusivity)", units.symbol(field, "(∂s′/∂φ)/E_f"))
    };
    let mut panels = Vec::new();
    let mut legend = Vec::new();
    let mut mark_colours: Vec<RGBColor> = Vec::new();
    for (gi, group) in groups.iter().enumerate() {
        let values = || group.iter().filter_map(|&i| curves.get(i)).flat_map(|c| c.value.iter().map(|v| v * scale));
        let phis = || group.iter().filter_map(|&i| curves.get(i)).flat_map(|c| c.phi.iter().copied());
        let y_data = finite_range(values()).unwrap_or((0.0, 1.0));
        let x_data = finite_range(phis()).unwrap_or((0.0, 1.0));
        let y_floor = y_data.0.min(0.0);
        let (mut marks, mut lines) = (Vec::new(), Vec::new());
        let mut marked: Vec<f64> = Vec::new();
        for &i in group {
            let (Some(c), Some(&colour)) = (curves.get(i), colours.get(i)) else { continue };
            let dash = model_dash(&c.law);
            let mut pts: Vec<(f64, f64)> = c.phi.iter().copied().zip(c.value.iter().map(|v| v * scale)).collect();
            pts.sort_by(|a, b| a.0.total_cmp(&b.0));
            let name = if c.label.is_empty() { c.law.clone() } else { c.label.clone() };
            if !legend.iter().any(|e: &LegendEntry| e.label == name) {
                legend.push(LegendEntry::line(colour, dash, name));
            }
            let same = |a: f64, b: f64| (a - b).abs() < 1e-12;
            let new_mark = c.phi_c.filter(|p| *p > x_data.0 && *p < x_data.1 && !marked.iter().any(|&m| same(m, *p)));
            if let Some(pc) = new_mark {
                marked.push(pc);
                // A threshold several curves share is drawn once, in grey.
                let sharing =
                    group.iter().filter(|&&j| curves.get(j).and_then(|d| d.phi_c).is_some_and(|q| same(q, pc)));
                let shade = if sharing.count() > 1 { lighter(GUIDE, 0.2) } else { lighter(colour, 0.5) };
                mark_colours.push(shade);
                let (xs, ys): (Vec<f64>, Vec<f64>) = pts.iter().copied().unzip();
                let top = if stress { interp(&xs, &ys, pc) } else { Some(y_data.1) };
                if let Some(sc) = top {
                    marks.push(Series {
                        points: vec![(pc, y_floor), (pc, sc)],
                        colour: shade,
                        dash: Dash::Dashed,
                        width: 2,
                    });
                    if stress {
                        let left = vec![(x_data.0, sc), (pc, sc)];
                        marks.push(Series { points: left, colour: shade, dash: Dash::Dashed, width: 2 });
                    }
                }
            }
            lines.push(Series { points: pts, colour, dash, width: 3 });
        }
        marks.extend(lines);
        let t = o.titles.as_ref().and_then(|t| t.get(gi)).map_or(title, String::as_str);
        let t = if groups.len() > 1 { panel_title(gi, t) } else { t.to_string() };
        let mut p = Panel::new(t, "φ", y_label.clone());
        p.series = marks;
        p.x_range = Some(x_data);
        p.y_range = o
            .range(field)
            .map(|(a, b)| (a * scale, b * scale))
            .or(Some((y_floor, y_data.1 + 0.04 * (y_data.1 - y_floor))));
        panels.push(p);
    }
    if let Some(&first) = mark_colours.first() {
        // The swatch is the marks' colour when they share one, else grey with a note.
        if mark_colours.iter().all(|&c| c == first) {
            legend.push(LegendEntry::line(first, Dash::Dashed, "φ_c = sec θ₀ − 1"));
        } else {
            legend.push(LegendEntry::line(lighter(GUIDE, 0.2), Dash::Dashed, "φ_c = sec θ₀ − 1 (lighter shade)"));
        }
    }
    let cols = panels.len();
    Ok(Scene::Lines(LineFigure { panels, legend, cols }))
}

/// s_total from `<model>_boundary.csv` against one of its columns, a line per model (FIB solid, NH
/// dashed): the reaction against time, or the stress-extension loop.
fn boundary_curves(
    run: &mut Run,
    o: &FigureOptions,
    x_column: &str,
    title: &str,
    x_label: &str,
) -> Result<Scene, PlotError> {
    let units = StressUnits::new(o, e_f(run, o));
    let scale = units.of("s_total");
    let mut series = Vec::new();
    let mut legend = Vec::new();
    for (i, m) in run.survey.boundary_models().into_iter().filter(|m| o.shows(&m.name)).enumerate() {
        let table = run.loader.boundary(m)?;
        let (t, x, s) = (table.num("t")?, table.num(x_column)?, table.num("s_total")?);
        let points = (0..t.len().min(x.len()).min(s.len()))
            .filter(|&k| o.in_window(t[k]))
            .map(|k| (x[k], s[k] * scale))
            .collect();
        let (colour, dash) = (category(i), model_dash(&m.key));
        legend.push(LegendEntry::line(colour, dash, m.name.clone()));
        series.push(Series { points, colour, dash, width: 3 });
    }
    let x = finite_range(series.iter().flat_map(|s| s.points.iter().map(|p| p.0)));
    let y = o.range("s_total").or_else(|| finite_range(series.iter().flat_map(|s| s.points.iter().map(|p| p.1))));
    let mut p = Panel::new(title, x_label, units.symbol("s_total", "s_total/E_f"));
    (p.series, p.x_range, p.y_range) = (series, x, y);
    Ok(Scene::Lines(LineFigure { panels: vec![p], legend, cols: 1 }))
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
fn hysteresis(runs: &mut [Run], o: &FigureOptions) -> Result<Scene, PlotError> {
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
    Ok(Scene::Lines(LineFigure { panels, legend, cols }))
}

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
fn heatmaps(fig: Figure, runs: &mut [Run], o: &FigureOptions) -> Result<Vec<(String, Scene)>, PlotError> {
    let field = fig.heatmap_field();
    let what = match fig {
        Figure::RcHeatmap => "Fraction of taut fibrils R_c(Z, t)",
        _ => "Broken fibril fraction (Z, t)",
    };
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
        let default_range = match fig {
            Figure::RcHeatmap => (0.0, 1.0),
            _ => (0.0, if top > 0.0 { top } else { 1.0 }),
        };
        out.push((
            format!("{}_{key}", fig.name().replace('-', "_")),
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
