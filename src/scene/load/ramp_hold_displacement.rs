//! `ramp-hold-displacement`: the extension rises linearly over `ramp_time` and is held until `t_end`
//! (stress relaxation).

use super::{piecewise_phases, Control, Kind, KindReader, LoadKind, Phase};
use serde_json::{json, Value};

pub(super) const KIND: Kind = Kind { name: "ramp-hold-displacement", keys: super::fields_of::<Raw>, parse };

#[derive(serde::Deserialize)]
struct Raw {
    extension: Option<f64>,
    ramp_time: Option<f64>,
    t_end: Option<f64>,
}

/// u rises linearly to `extension` over `ramp_time`, then holds until `t_end`.
#[derive(Debug)]
struct RampHoldDisplacement {
    extension: f64,
    ramp_time: f64,
    t_end: f64,
}

fn parse(r: &KindReader) -> Result<std::sync::Arc<dyn LoadKind>, crate::scene::SceneError> {
    let raw: Raw = r.typed()?;
    let ramp_time = r.time("ramp_time", raw.ramp_time)?;
    let t_end = r.required("t_end", raw.t_end)?;
    r.check("t_end", t_end, t_end >= ramp_time, &format!("at least ramp_time = {ramp_time}"))?;
    Ok(std::sync::Arc::new(RampHoldDisplacement { extension: r.strain("extension", raw.extension)?, ramp_time, t_end }))
}

impl LoadKind for RampHoldDisplacement {
    fn phases(&self) -> Vec<Phase> {
        let mut points = vec![(0.0, 0.0), (self.ramp_time, self.extension)];
        if self.t_end > self.ramp_time {
            points.push((self.t_end, self.extension));
        }
        piecewise_phases(&points, Control::Displacement)
    }

    fn describe(&self, _e_f: f64) -> Value {
        json!({"kind": KIND.name, "extension": self.extension, "ramp_time": self.ramp_time, "t_end": self.t_end})
    }

    fn prescribes_extension(&self) -> bool {
        true
    }
}
