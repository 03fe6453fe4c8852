//! Scalars per scene (`[metrics]`), the run that computes them and nothing more, and their evaluation
//! from the dense output of that run.
//!
//! Time integrals use the substitution t = t0 + L s^2 on each load phase [t0, t0 + L] and composite
//! 4-point Gauss-Legendre in s: the phase-start behaviour of the paper's step loads (phi ~ sqrt(t - t0),
//! Q(0, t) ~ 1/sqrt(t - t0)) becomes smooth in s, and no node sits on a load jump. The states at the
//! nodes come from the integrator's dense output, so sampling never shortens a step.

use super::SweepError;
use crate::drive::{ModelRun, Results};
use crate::scene::{Model, Output, Quantity, Scene};
use crate::toml_read::{self, Entries, Finite, Node};

/// Gauss-Legendre panels per load phase (4 nodes each).
pub const PANELS: usize = 128;

/// The time integrals over the run of a spatial integral (or the stress-strain loop).
#[derive(Debug, Clone, Copy, PartialEq, serde::Deserialize)]
pub enum Integral {
    /// Integral over Z and t of |phi|: the authors' net strain.
    #[serde(rename = "abs_phi")]
    AbsPhi,
    /// Integral over Z and t of |Q|: the authors' net flux.
    #[serde(rename = "abs_Q")]
    AbsQ,
    /// The integral of s_avg d e_avg along the run: the area of the figure 7a loop when it closes.
    #[serde(rename = "hysteresis")]
    Hysteresis,
}

/// What a metric reduces a run to.
#[derive(Debug, Clone, PartialEq)]
pub enum MetricKind {
    /// A field at (Z, t).
    Field {
        /// The quantity.
        field: Quantity,
        /// Where.
        z: f64,
        /// When.
        t: f64,
    },
    /// The first time the field at Z has covered `fraction` of its change from t = 0 to the end.
    TimeTo {
        /// The quantity.
        field: Quantity,
        /// Where.
        z: f64,
        /// The fraction of the change, in (0, 1).
        fraction: f64,
    },
    /// An integral of a quantity over Z or t.
    Integral(Integral),
    /// The largest inflow Q(0, t) over the run.
    PeakInflow,
}

/// A named metric of one model (default: the scene's first).
#[derive(Debug, Clone, PartialEq)]
pub struct Metric {
    /// The metric's column in `sweep.csv`.
    pub name: String,
    /// What it measures.
    pub kind: MetricKind,
    /// The model it measures (`None`: the scene's first).
    pub model: Option<Model>,
}

impl Metric {
    fn model_of(&self, scene: &Scene) -> Model {
        self.model.unwrap_or(scene.models[0])
    }

    /// Whether the metric can be computed for this scene (before anything runs).
    pub fn check(&self, scene: &Scene) -> Result<(), String> {
        let model = self.model_of(scene);
        if !scene.models.contains(&model) {
            return Err(format!("model \"{}\" is not among the scene's models", model.name()));
        }
        let load = scene.load().ok_or("the scene has no load")?;
        let field_ok = |q: Quantity| {
            if q.needs_fibrils() && !model.has_fibrils(&scene.material) {
                Err(format!("{} is not defined for the {} law (no fibrils)", q.name(), model.name()))
            } else {
                Ok(())
            }
        };
        match &self.kind {
            MetricKind::Field { field, t, .. } => {
                field_ok(*field)?;
                if !(0.0..=load.t_end()).contains(t) {
                    return Err(format!("t = {t} is outside the load's time span [0, {}]", load.t_end()));
                }
            }
            MetricKind::TimeTo { field, .. } => field_ok(*field)?,
            MetricKind::PeakInflow => {
                // A load that jumps (from rest at t = 0, or at t1) drives an inflow ~ 1/sqrt(t - t_jump):
                // its discrete peak is the mesh's, not the model's.
                if !load.continuous() {
                    return Err(format!(
                        "peak inflow is unbounded under a load that jumps (kind \"{}\"): use a cyclic load or a piecewise one starting at 0",
                        load.kind()
                    ));
                }
            }
            MetricKind::Integral(_) => {}
        }
        Ok(())
    }
}

/// A `[metrics]` entry as written: which keys it has decides its kind.
#[derive(Debug, serde::Deserialize)]
#[serde(deny_unknown_fields)]
struct MetricTable {
    field: Option<String>,
    #[serde(rename = "Z")]
    z: Option<Finite>,
    t: Option<Finite>,
    fraction: Option<Finite>,
    integral: Option<Integral>,
    peak: Option<Peak>,
    model: Option<String>,
}

/// What `peak` takes.
#[derive(Debug, serde::Deserialize)]
enum Peak {
    #[serde(rename = "inflow")]
    Inflow,
}

/// Parse `[metrics]`: `name = { field = "R_c", Z = 1.0, t = 21.0 }`, `{ field, Z, fraction }`,
/// `{ integral = "abs_phi" | "abs_Q" | "hysteresis" }`, `{ peak = "inflow" }`, each with an optional
/// `model = "FIB"`. `section` is the `[metrics]` table as written, where each error finds its key's
/// line.
pub fn parse(section: &Node, file: &str) -> Result<Vec<Metric>, SweepError> {
    let located = |e: toml_read::Error| SweepError {
        file: e.line.map_or_else(|| file.to_string(), |line| format!("{file}:{line}")),
        key: e.path.to_string(),
        scene: None,
        message: e.problem.to_string(),
    };
    let entries: Entries<MetricTable> = section.read().map_err(located)?;
    let mut metrics = Vec::new();
    for (name, t) in entries.0 {
        let node = section.get(&name).expect("an entry of the section");
        // The entry's key `k` (its table's line where `k` is not written).
        let err = |k: &str, m: String| {
            let at = node.get(k).unwrap_or(node);
            located(at.error(toml_read::Problem::Custom(m)))
        };
        let model = match &t.model {
            None => None,
            Some(s) => Some(
                Model::parse(s)
                    .ok_or_else(|| err("model", format!("\"{s}\" is not allowed: must be {}", Model::choices())))?,
            ),
        };
        let written = |k: &str| node.get(k).is_some();
        let allowed = |keys: &[&str]| -> Result<(), SweepError> {
            let all = ["field", "Z", "t", "fraction", "integral", "peak"];
            match all.iter().find(|k| written(k) && !keys.contains(k)) {
                Some(k) => Err(err(k, format!("not taken here: this metric takes {} (and model)", keys.join(", ")))),
                None => Ok(()),
            }
        };
        let number = |k: &str, v: Option<Finite>, ok: fn(f64) -> bool, what: &str| match v {
            Some(Finite(x)) if ok(x) => Ok(x),
            Some(Finite(x)) => Err(err(k, format!("{x} is not allowed: must be {what}"))),
            None => Err(err(k, format!("missing {k} ({what})"))),
        };
        let field = || -> Result<Quantity, SweepError> {
            let Some(s) = &t.field else { return Err(err("field", "missing field = \"<quantity>\"".into())) };
            Quantity::parse(s).ok_or_else(|| {
                let all: Vec<&str> = Quantity::ALL.iter().map(|q| q.name()).collect();
                err("field", format!("\"{s}\" is not allowed: must be one of {}", all.join(", ")))
            })
        };
        let position = |z: f64| (0.0..=1.0).contains(&z);
        let kind = if let Some(integral) = t.integral {
            allowed(&["integral"])?;
            MetricKind::Integral(integral)
        } else if let Some(Peak::Inflow) = t.peak {
            allowed(&["peak"])?;
            MetricKind::PeakInflow
        } else if t.fraction.is_some() {
            allowed(&["field", "Z", "fraction"])?;
            MetricKind::TimeTo {
                field: field()?,
                z: number("Z", t.z, position, "a position in [0, 1]")?,
                fraction: number("fraction", t.fraction, |f| f > 0.0 && f <= 1.0, "a fraction in (0, 1]")?,
            }
        } else {
            allowed(&["field", "Z", "t"])?;
            MetricKind::Field {
                field: field()?,
                z: number("Z", t.z, position, "a position in [0, 1]")?,
                t: number("t", t.t, |t| t >= 0.0, "a time >= 0")?,
            }
        };
        metrics.push(Metric { name, kind, model });
    }
    Ok(metrics)
}

/// The output times of a metrics run, with the quadrature weight of each (0 for times that are not
/// quadrature nodes: t = 0, the end, the metric times).
#[derive(Debug, Clone, PartialEq, Default)]
pub(crate) struct Grid {
    /// The output times.
    pub times: Vec<f64>,
    /// Their quadrature weights.
    pub weights: Vec<f64>,
}

/// 4-point Gauss-Legendre on [-1, 1].
const GAUSS: [(f64, f64); 4] = [
    (-0.861_136_311_594_052_6, 0.347_854_845_137_453_86),
    (-0.339_981_043_584_856_26, 0.652_145_154_862_546_1),
    (0.339_981_043_584_856_26, 0.652_145_154_862_546_1),
    (0.861_136_311_594_052_6, 0.347_854_845_137_453_86),
];

/// Nodes and weights for the integral over [t0, t0 + L] of f(t) dt = integral over [0, 1] of
/// f(t0 + L s^2) 2 L s ds.
pub(crate) fn phase_rule(t0: f64, length: f64, panels: usize) -> Vec<(f64, f64)> {
    let mut rule = Vec::with_capacity(4 * panels);
    let ds = 1.0 / panels as f64;
    for j in 0..panels {
        let mid = (j as f64 + 0.5) * ds;
        for (x, w) in GAUSS {
            let s = mid + 0.5 * ds * x;
            rule.push((t0 + length * s * s, 0.5 * ds * w * 2.0 * length * s));
        }
    }
    rule
}

/// The scene that computes `metrics` and nothing else: only the models they name, only the
/// outputs they read (probes at their positions, the phi and Q profiles for the net strain and
/// flux, the averages for the loop), only at the times they need.
pub(crate) fn metrics_scene(scene: &Scene, metrics: &[Metric]) -> (Scene, Grid) {
    let load = scene.load().expect("checked: the scene has a load");
    let mut models: Vec<Model> = Vec::new();
    for m in metrics {
        let model = m.model_of(scene);
        if !models.contains(&model) {
            models.push(model);
        }
    }
    models.sort_by_key(|m| scene.models.iter().position(|x| x == m));
    let mut probes: Vec<f64> = Vec::new();
    let mut probe_fields: Vec<Quantity> = Vec::new();
    let mut probe = |z: f64, q: Quantity| {
        if !probes.contains(&z) {
            probes.push(z);
        }
        if !probe_fields.contains(&q) {
            probe_fields.push(q);
        }
    };
    let (mut dense, mut averages) = (false, false);
    // The profiles the net strain and flux integrate: only those asked for (each costs a field per time).
    let mut profiles: Vec<Quantity> = Vec::new();
    let mut points: Vec<(f64, f64)> = Vec::new();
    for m in metrics {
        match m.kind {
            MetricKind::Field { field, z, t } => {
                probe(z, field);
                points.push((t, 0.0));
            }
            MetricKind::TimeTo { field, z, .. } => {
                probe(z, field);
                dense = true;
            }
            MetricKind::PeakInflow => {
                probe(0.0, Quantity::Q);
                dense = true;
            }
            MetricKind::Integral(Integral::Hysteresis) => {
                averages = true;
                dense = true;
            }
            MetricKind::Integral(which) => {
                let q = if which == Integral::AbsPhi { Quantity::Phi } else { Quantity::Q };
                if !profiles.contains(&q) {
                    profiles.push(q);
                }
                dense = true;
            }
        }
    }
    probes.sort_by(f64::total_cmp);
    if dense {
        points.push((0.0, 0.0));
        points.push((load.t_end(), 0.0));
        for phase in load.phases() {
            points.extend(phase_rule(phase.t_start, phase.t_end - phase.t_start, PANELS));
        }
    }
    points.sort_by(|a, b| a.0.total_cmp(&b.0));
    let mut grid = Grid::default();
    for (t, w) in points {
        match grid.times.last() {
            Some(&last) if last == t => *grid.weights.last_mut().expect("same length") += w,
            _ => {
                grid.times.push(t);
                grid.weights.push(w);
            }
        }
    }
    let mut run = scene.clone();
    run.models = models;
    run.output = Output {
        times: Some(grid.times.clone()),
        fields: profiles,
        probes,
        probe_fields,
        averages,
        ..Output::default()
    };
    (run, grid)
}

/// Per output time, integral over Z of |column| by the midpoint rule on the cells (the rule that
/// makes the integral of phi the volume the scheme conserves).
fn profile_integrals(run: &ModelRun, column: &str, cells: usize) -> Option<Vec<f64>> {
    let fields = run.fields.as_ref()?;
    let values = fields.column(column)?;
    let h = 1.0 / cells as f64;
    // Blocks of cells + 2 rows per time: Z = 0, the cell centres, Z = 1.
    let mut sums = vec![0.0; fields.len() / (cells + 2)];
    for (i, v) in values.iter().enumerate() {
        if (1..=cells).contains(&(i % (cells + 2))) {
            sums[i / (cells + 2)] += v.abs();
        }
    }
    Some(sums.into_iter().map(|s| s * h).collect())
}

/// The probe series of `field` at z: (t, value) in time order.
fn probe_series(run: &ModelRun, field: Quantity, z: f64) -> Option<Vec<(f64, f64)>> {
    let probes = run.probes.as_ref()?;
    let (t, at, values) = (probes.column("t")?, probes.column("Z")?, probes.column(field.name())?);
    Some((0..values.len()).filter(|&i| at[i] == z).map(|i| (t[i], values[i])).collect())
}

/// Evaluate every metric from the results of [`metrics_scene`]'s scene (`None` where a model did not
/// run to the end).
pub(crate) fn evaluate(metrics: &[Metric], scene: &Scene, results: &Results, grid: &Grid) -> Vec<Option<f64>> {
    metrics
        .iter()
        .map(|m| {
            let model = m.model_of(scene);
            let run = results.models.iter().find(|r| r.model == model)?;
            if run.status != crate::drive::Status::Completed {
                return None;
            }
            match m.kind {
                MetricKind::Field { field, z, t } => {
                    probe_series(run, field, z)?.into_iter().find(|&(tk, _)| tk == t).map(|(_, v)| v)
                }
                MetricKind::TimeTo { field, z, fraction } => time_to(&probe_series(run, field, z)?, fraction),
                MetricKind::PeakInflow => {
                    probe_series(run, Quantity::Q, 0.0)?.into_iter().map(|(_, q)| q).reduce(f64::max)
                }
                MetricKind::Integral(Integral::Hysteresis) => {
                    let a = run.averages.as_ref()?;
                    let (s, e) = (a.column("s_avg")?, a.column("e_avg")?);
                    Some((1..s.len()).map(|k| 0.5 * (s[k] + s[k - 1]) * (e[k] - e[k - 1])).sum())
                }
                MetricKind::Integral(which) => {
                    let column = if which == Integral::AbsPhi { "phi" } else { "Q" };
                    let per_time = profile_integrals(run, column, scene.cells)?;
                    debug_assert_eq!(per_time.len(), grid.weights.len());
                    Some(per_time.iter().zip(&grid.weights).map(|(v, w)| v * w).sum())
                }
            }
        })
        .collect()
}

/// The first time f has covered `fraction` of its change f(end) - f(0), linear between samples.
fn time_to(series: &[(f64, f64)], fraction: f64) -> Option<f64> {
    let (&(_, f0), &(_, f_end)) = (series.first()?, series.last()?);
    let change = f_end - f0;
    if change == 0.0 {
        return None;
    }
    let covered = |f: f64| (f - f0) / change;
    let k = series.iter().position(|&(_, f)| covered(f) >= fraction)?;
    if k == 0 {
        return Some(series[0].0);
    }
    let ((ta, fa), (tb, fb)) = (series[k - 1], series[k]);
    let (ca, cb) = (covered(fa), covered(fb));
    Some(ta + (tb - ta) * (fraction - ca) / (cb - ca))
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_phase_rule_integrates_the_step_load_singularities() {
        // Integral over [2, 5] of sqrt(t - 2) and of 1/sqrt(t - 2): 2 sqrt(3)^3 / 3 and 2 sqrt(3).
        let rule = phase_rule(2.0, 3.0, 8);
        assert!(rule.iter().all(|&(t, _)| t > 2.0 && t < 5.0));
        let int = |f: fn(f64) -> f64| rule.iter().map(|&(t, w)| w * f(t - 2.0)).sum::<f64>();
        assert!((int(f64::sqrt) - 2.0 * 3f64.powf(1.5) / 3.0).abs() < 1e-14);
        assert!((int(|x| 1.0 / x.sqrt()) - 2.0 * 3f64.sqrt()).abs() < 1e-13);
        // A smooth function, with the panels the metrics use: exp over the phase.
        let fine = phase_rule(2.0, 3.0, PANELS);
        let exact = 5f64.exp() - 2f64.exp();
        let error = (fine.iter().map(|&(t, w)| w * t.exp()).sum::<f64>() - exact).abs() / exact;
        assert!(error < 1e-13, "{error:e}");
    }

    #[test]
    fn a_metric_takes_every_registered_model_and_names_them_all_when_refused() {
        let section = |model: &str| {
            let text = format!("[metrics]\nm = {{ field = \"phi\", Z = 1.0, t = 1.0, model = \"{model}\" }}");
            crate::toml_read::parse(&text).unwrap().get("metrics").unwrap().clone()
        };
        for model in Model::all() {
            assert!(parse(&section(model.name()), "s.toml").is_ok(), "{}", model.name());
        }
        let refused = parse(&section("fib"), "s.toml").unwrap_err();
        assert_eq!((refused.file.as_str(), refused.key.as_str()), ("s.toml:2", "[metrics.m] model"));
        let message = refused.message;
        assert_eq!(message, format!("\"fib\" is not allowed: must be {}", Model::choices()));
        assert!(Model::all().all(|m| message.contains(&format!("\"{}\"", m.name()))), "{message}");
    }

    #[test]
    fn time_to_a_fraction_interpolates_between_samples_in_either_direction() {
        let rising: Vec<(f64, f64)> = (0..=10).map(|k| (k as f64, 2.0 * k as f64)).collect();
        assert_eq!(time_to(&rising, 0.5), Some(5.0));
        assert!((time_to(&rising, 0.55).unwrap() - 5.5).abs() < 1e-14);
        let falling: Vec<(f64, f64)> = (0..=4).map(|k| (k as f64, 1.0 - 0.25 * k as f64)).collect();
        assert!((time_to(&falling, 0.5).unwrap() - 2.0).abs() < 1e-14);
        assert_eq!(time_to(&[(0.0, 1.0), (1.0, 1.0)], 0.5), None);
    }
}
