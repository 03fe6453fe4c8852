//! The stress laws and their stiffness against phi, from `laws.csv` (paper figures 2 and 4b).

use super::super::data::{Columns, Table};
use super::super::options::FigureOptions;
use super::super::runs::Run;
use super::super::style::{
    category, finite_range, lighter, model_dash, Dash, LegendEntry, LineFigure, Panel, Scene, Series,
};
use super::super::PlotError;
use super::common::{e_f, interp, panel_title, single, StressUnits, GUIDE, INK};
use super::{one, Figure, Scenes};
use plotters::style::RGBColor;

/// The paper's pink for the odd fibril fraction (figure 2, c_f = 0.85).
const PINK: RGBColor = RGBColor(227, 119, 194);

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

/// Paper figure 4b: the stiffness ds'/dphi of each law set against phi.
pub(super) fn diffusivity(fig: Figure, runs: &mut [Run], o: &FigureOptions) -> Scenes {
    Ok(one(fig, laws(single(runs)?, o, false)?))
}

/// Paper figure 2: the effective stress s' of each law set against phi.
pub(super) fn stress_laws(fig: Figure, runs: &mut [Run], o: &FigureOptions) -> Scenes {
    Ok(one(fig, laws(single(runs)?, o, true)?))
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
