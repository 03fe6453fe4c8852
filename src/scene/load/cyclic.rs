//! `cyclic` and `cyclic-displacement`: the applied stress s*(t) = A/2 (1 - cos(omega t)) of Godard,
//! Moulton & Waters 2025, or the applied extension u(t) of the same form (their a(t) = -u(t)).

use super::{Control, Kind, KindReader, LoadKind, LoadPiece, Phase};
use serde_json::{json, Value};

pub(super) const KIND: Kind =
    Kind { name: "cyclic", keys: super::fields_of::<Raw>, parse: |r| parse(r, Control::Stress) };
pub(super) const DISPLACEMENT_KIND: Kind =
    Kind { name: "cyclic-displacement", keys: super::fields_of::<Raw>, parse: |r| parse(r, Control::Displacement) };

#[derive(serde::Deserialize)]
struct Raw {
    amplitude: Option<f64>,
    omega: Option<f64>,
    t_end: Option<f64>,
}

/// A/2 (1 - cos(omega t)) on [0, t_end], a stress or an extension.
#[derive(Debug)]
struct Cyclic {
    amplitude: f64,
    omega: f64,
    t_end: f64,
    control: Control,
}

fn parse(r: &KindReader, control: Control) -> Result<std::sync::Arc<dyn LoadKind>, crate::scene::SceneError> {
    let raw: Raw = r.typed()?;
    let amplitude = match control {
        Control::Stress => r.stress("amplitude", raw.amplitude)?,
        Control::Displacement => r.strain("amplitude", raw.amplitude)?,
    };
    Ok(std::sync::Arc::new(Cyclic {
        amplitude,
        omega: r.omega(raw.omega)?,
        t_end: r.time("t_end", raw.t_end)?,
        control,
    }))
}

impl LoadKind for Cyclic {
    fn phases(&self) -> Vec<Phase> {
        let Cyclic { amplitude, omega, t_end, control } = *self;
        vec![Phase { t_start: 0.0, t_end, piece: LoadPiece::Cosine { amplitude, omega, t0: 0.0 }, control }]
    }

    fn describe(&self, e_f: f64) -> Value {
        let (amplitude, omega, t_end) = (self.amplitude, self.omega, self.t_end);
        match self.control {
            Control::Stress => {
                json!({"kind": KIND.name, "amplitude": amplitude, "amplitude_gpa": amplitude * e_f, "omega": omega, "t_end": t_end})
            }
            Control::Displacement => {
                json!({"kind": DISPLACEMENT_KIND.name, "amplitude": amplitude, "omega": omega, "t_end": t_end})
            }
        }
    }

    fn prescribes_extension(&self) -> bool {
        self.control == Control::Displacement
    }
}
