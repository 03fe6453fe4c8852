//! `piecewise`: the applied stress interpolated linearly between (t, s*) points.

use super::{piecewise_phases, Control, Kind, KindReader, LoadKind, Phase};
use crate::scene::SceneError;
use serde_json::{json, Value};

pub(super) const KIND: Kind = Kind { name: "piecewise", keys: super::fields_of::<Raw>, parse };

#[derive(serde::Deserialize)]
pub(super) struct Raw {
    pub(super) points: Option<Vec<Vec<f64>>>,
}

/// Linear interpolation of (t, s*) points, the first at t = 0, times strictly increasing.
#[derive(Debug)]
struct Piecewise {
    points: Vec<(f64, f64)>,
}

/// The `points` table: two or more finite [t, value] pairs from t = 0, times strictly increasing;
/// each value through `value` (which checks and scales it, or says why not).
pub(super) fn points(
    r: &KindReader,
    raw: Option<Vec<Vec<f64>>>,
    value: impl Fn(f64) -> Result<f64, String>,
) -> Result<Vec<(f64, f64)>, SceneError> {
    let table = raw.ok_or_else(|| r.err("points", format!("missing: load kind \"{}\" needs it", r.kind)))?;
    if table.len() < 2 {
        return Err(r.err("points", "needs at least two [t, s] points"));
    }
    let mut points = Vec::with_capacity(table.len());
    for (i, p) in table.iter().enumerate() {
        let key = format!("points[{i}]");
        if p.len() != 2 || !p.iter().all(|v| v.is_finite()) {
            return Err(r.err(&key, "must be a pair [t, s] of finite numbers"));
        }
        points.push((p[0], value(p[1]).map_err(|message| r.err(&key, message))?));
    }
    if points[0].0 != 0.0 {
        return Err(r.err("points[0]", "the table must start at t = 0"));
    }
    if let Some(i) = points.windows(2).position(|w| w[1].0 <= w[0].0) {
        return Err(r.err(&format!("points[{}]", i + 1), "times must be strictly increasing"));
    }
    Ok(points)
}

fn parse(r: &KindReader) -> Result<std::sync::Arc<dyn LoadKind>, SceneError> {
    let raw: Raw = r.typed()?;
    Ok(std::sync::Arc::new(Piecewise { points: points(r, raw.points, |s| Ok(s / r.e_f))? }))
}

impl LoadKind for Piecewise {
    fn phases(&self) -> Vec<Phase> {
        piecewise_phases(&self.points, Control::Stress)
    }

    fn describe(&self, _e_f: f64) -> Value {
        json!({"kind": KIND.name, "points": self.points})
    }
}
