//! `load-unload`: s* applied at t = 0, removed at t1, the tendon left to recover until t2 (the
//! paper's figures 6 and 7).

use super::{Kind, KindReader, LoadKind, LoadPiece, Phase};
use serde_json::{json, Value};

pub(super) const KIND: Kind = Kind { name: "load-unload", keys: super::fields_of::<Raw>, parse };

#[derive(serde::Deserialize)]
struct Raw {
    s_star: Option<f64>,
    t1: Option<f64>,
    t2: Option<f64>,
}

/// s* on [0, t1], 0 on (t1, t2].
#[derive(Debug)]
struct LoadUnload {
    s_star: f64,
    t1: f64,
    t2: f64,
}

fn parse(r: &KindReader) -> Result<std::sync::Arc<dyn LoadKind>, crate::scene::SceneError> {
    let raw: Raw = r.typed()?;
    let t1 = r.time("t1", raw.t1)?;
    let t2 = r.required("t2", raw.t2)?;
    r.check("t2", t2, t2 > t1, &format!("greater than t1 = {t1}"))?;
    Ok(std::sync::Arc::new(LoadUnload { s_star: r.stress("s_star", raw.s_star)?, t1, t2 }))
}

impl LoadKind for LoadUnload {
    fn phases(&self) -> Vec<Phase> {
        vec![
            Phase::stress(0.0, self.t1, LoadPiece::Constant(self.s_star)),
            Phase::stress(self.t1, self.t2, LoadPiece::Constant(0.0)),
        ]
    }

    fn describe(&self, e_f: f64) -> Value {
        json!({"kind": KIND.name, "s_star": self.s_star, "s_star_gpa": self.s_star * e_f, "t1": self.t1, "t2": self.t2})
    }
}
