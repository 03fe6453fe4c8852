//! `constant`: s* applied at t = 0 and held until t_end (the paper's loading, figures 3-5).

use super::{Kind, KindReader, LoadKind, LoadPiece, Phase};
use serde_json::{json, Value};

pub(super) const KIND: Kind = Kind { name: "constant", keys: super::fields_of::<Raw>, parse };

#[derive(serde::Deserialize)]
struct Raw {
    s_star: Option<f64>,
    t_end: Option<f64>,
}

/// s* on [0, t_end].
#[derive(Debug)]
struct Constant {
    s_star: f64,
    t_end: f64,
}

fn parse(r: &KindReader) -> Result<std::sync::Arc<dyn LoadKind>, crate::scene::SceneError> {
    let raw: Raw = r.typed()?;
    Ok(std::sync::Arc::new(Constant { s_star: r.stress("s_star", raw.s_star)?, t_end: r.time("t_end", raw.t_end)? }))
}

impl LoadKind for Constant {
    fn phases(&self) -> Vec<Phase> {
        vec![Phase::stress(0.0, self.t_end, LoadPiece::Constant(self.s_star))]
    }

    fn describe(&self, e_f: f64) -> Value {
        json!({"kind": KIND.name, "s_star": self.s_star, "s_star_gpa": self.s_star * e_f, "t_end": self.t_end})
    }
}
