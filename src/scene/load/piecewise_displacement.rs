//! `piecewise-displacement`: the applied extension interpolated linearly between (t, u) points, from
//! rest.

use super::piecewise::{points, Raw};
use super::{piecewise_phases, Control, Kind, KindReader, LoadKind, Phase};
use serde_json::{json, Value};

pub(super) const KIND: Kind = Kind { name: "piecewise-displacement", keys: super::fields_of::<Raw>, parse };

/// Linear interpolation of (t, u) points from (0, 0), times strictly increasing.
#[derive(Debug)]
struct PiecewiseDisplacement {
    points: Vec<(f64, f64)>,
}

fn parse(r: &KindReader) -> Result<std::sync::Arc<dyn LoadKind>, crate::scene::SceneError> {
    let raw: Raw = r.typed()?;
    let extension = |u: f64| {
        if u.abs() < 1.0 {
            Ok(u)
        } else {
            Err(format!("{u} is not allowed: an extension must lie in (-1, 1)"))
        }
    };
    let points = points(r, raw.points, extension)?;
    if points[0].1 != 0.0 {
        return Err(r.err("points[0]", "the extension must start at 0: the tendon starts at rest"));
    }
    Ok(std::sync::Arc::new(PiecewiseDisplacement { points }))
}

impl LoadKind for PiecewiseDisplacement {
    fn phases(&self) -> Vec<Phase> {
        piecewise_phases(&self.points, Control::Displacement)
    }

    fn describe(&self, _e_f: f64) -> Value {
        json!({"kind": KIND.name, "points": self.points})
    }

    fn prescribes_extension(&self) -> bool {
        true
    }
}
