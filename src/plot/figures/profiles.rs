//! Profiles: fields against Z at selected times (paper figures 3 and 5).

use super::super::data::Columns;
use super::super::data::{ModelFiles, Table};
use super::super::options::FigureOptions;
use super::super::runs::Run;
use super::super::style::{model_dash, ramp, short_number, Dash, LegendEntry, LineFigure, Panel, Scene, Series};
use super::super::PlotError;
use super::common::{block_times, field_text, ordered_fields, panel_title, single, StressUnits, COLS, INK};
use super::{Figure, Scenes};
use std::rc::Rc;

/// At most this many profile times, so lines stay distinguishable.
const MAX_TIMES: usize = 10;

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

/// Fields shown in one panel, fibril solid and NCM dashed (paper figure 5).
const PAIRS: [(&str, &str, &str); 2] =
    [("s_f", "s_m", "stress: fibril s_f, NCM s_m"), ("e_f", "e_m", "strain: fibril e_f, NCM e_m")];

/// A figure per model, and one overlaying the models when there are several.
pub(super) fn profiles(fig: Figure, runs: &mut [Run], o: &FigureOptions) -> Scenes {
    let run = single(runs)?;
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
        out.push((format!("{}_{}", one.0.key, fig.stem()), scene));
    }
    if loaded.len() >= 2 {
        out.push((fig.stem(), profile_figure(&loaded, t1, o, &units)?));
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
