//! `protocol`: phases of either control one after another (creep-recovery, relaxation-recovery, ...),
//! each `[[load.phases]]` entry a control, a duration and a shape.

use super::{piecewise_phases, stress_range, Control, Kind, KindReader, LoadKind, LoadPiece, Phase};
use crate::scene::raw::Checker;
use crate::scene::SceneError;
use serde_json::{json, Value};

pub(super) const KIND: Kind = Kind { name: "protocol", keys: super::fields_of::<Raw>, parse };

#[derive(serde::Deserialize)]
struct Raw {
    phases: Option<Vec<RawPhase>>,
}

/// One `[[load.phases]]` entry of a protocol.
#[derive(serde::Deserialize)]
#[serde(deny_unknown_fields)]
struct RawPhase {
    control: String,
    duration: f64,
    shape: String,
    value: Option<f64>,
    from: Option<f64>,
    to: Option<f64>,
    amplitude: Option<f64>,
    omega: Option<f64>,
    points: Option<Vec<Vec<f64>>>,
}

/// The phases of the entries, one after another from t = 0.
#[derive(Debug)]
struct Protocol {
    phases: Vec<Phase>,
    /// The `[[load.phases]]` entry each phase comes from (a piecewise entry runs as several).
    entry: Vec<usize>,
}

fn parse(r: &KindReader) -> Result<std::sync::Arc<dyn LoadKind>, SceneError> {
    let raw: Raw = r.typed()?;
    let entries = raw
        .phases
        .filter(|p| !p.is_empty())
        .ok_or_else(|| r.err("phases", "missing: a protocol needs at least one [[load.phases]] entry"))?;
    let (mut phases, mut entry) = (Vec::new(), Vec::new());
    for (i, raw) in entries.iter().enumerate() {
        let t_start = phases.last().map_or(0.0, |p: &Phase| p.t_end);
        let these = protocol_phase(r.checker, raw, i, t_start, r.e_f)?;
        entry.extend(std::iter::repeat_n(i, these.len()));
        phases.extend(these);
    }
    Ok(std::sync::Arc::new(Protocol { phases, entry }))
}

impl LoadKind for Protocol {
    fn phases(&self) -> Vec<Phase> {
        self.phases.clone()
    }

    fn describe(&self, _e_f: f64) -> Value {
        json!({"kind": KIND.name, "phases": self.phases})
    }

    /// Each entry's stresses, named by the entry.
    fn applied_stresses(&self, phases: &[Phase]) -> Vec<(String, f64)> {
        let entries = self.entry.last().map_or(0, |&i| i + 1);
        (0..entries)
            .filter_map(|i| {
                let of_entry: Vec<Phase> =
                    phases.iter().zip(&self.entry).filter(|(_, &e)| e == i).map(|(p, _)| *p).collect();
                stress_range(&of_entry).map(|(lo, hi)| [lo, hi].map(|s| (format!("[load.phases[{i}]]"), s)))
            })
            .flatten()
            .collect()
    }
}

/// One protocol phase from t_start: its control, duration and shape (the keys each shape takes),
/// into the phases it runs as (a piecewise shape is one per segment).
fn protocol_phase(c: &Checker, raw: &RawPhase, i: usize, t_start: f64, e_f: f64) -> Result<Vec<Phase>, SceneError> {
    let section = format!("[load.phases[{i}]]");
    let key = |k: &str| format!("{section} {k}");
    let control = match raw.control.as_str() {
        "stress" => Control::Stress,
        "displacement" => Control::Displacement,
        other => {
            return Err(
                c.err(&key("control"), format!("\"{other}\" is not allowed: must be \"stress\" or \"displacement\""))
            )
        }
    };
    let duration = c.time(&key("duration"), raw.duration)?;
    let t_end = t_start + duration;
    let stress = control == Control::Stress;
    let allowed: &[&str] = match (raw.shape.as_str(), stress) {
        ("constant", true) => &["value"],
        ("constant", false) => &[],
        ("ramp", true) => &["from", "to"],
        ("ramp", false) => &["to"],
        ("cyclic", _) => &["amplitude", "omega"],
        ("piecewise", _) => &["points"],
        (other, _) => {
            return Err(c.err(
                &key("shape"),
                format!("\"{other}\" is not allowed: must be \"constant\", \"ramp\", \"cyclic\" or \"piecewise\""),
            ))
        }
    };
    let present = [
        ("value", raw.value),
        ("from", raw.from),
        ("to", raw.to),
        ("amplitude", raw.amplitude),
        ("omega", raw.omega),
        ("points", raw.points.as_ref().map(|_| 0.0)),
    ];
    if let Some((name, _)) = present.iter().find(|(name, v)| v.is_some() && !allowed.contains(name)) {
        let takes = if allowed.is_empty() { "nothing else".to_string() } else { allowed.join(", ") };
        return Err(c.err(
            &key(name),
            format!("not used by a {} phase of shape \"{}\" (which takes {takes})", raw.control, raw.shape),
        ));
    }
    let needed = |name: &str| {
        let value = present.iter().find(|(n, _)| *n == name).and_then(|(_, v)| *v);
        value.ok_or_else(|| c.err(&key(name), format!("missing: a phase of shape \"{}\" needs it", raw.shape)))
    };
    // Stresses in GPa; extensions are strains, |u| < 1 (J > 0).
    let level = |name: &str| -> Result<f64, SceneError> {
        let v = needed(name)?;
        if stress {
            c.check(&key(name), v, true, "a finite stress in GPa").map(|v| v / e_f)
        } else {
            c.check(&key(name), v, v.abs() < 1.0, "an extension in (-1, 1)")
        }
    };
    let phase = |piece| Phase { t_start, t_end, piece, control };
    Ok(match (raw.shape.as_str(), stress) {
        ("constant", true) => vec![phase(LoadPiece::Constant(level("value")?))],
        // Hold the extension reached.
        ("constant", false) => vec![phase(LoadPiece::Constant(0.0))],
        ("ramp", true) => {
            let (s0, s1) = (level("from")?, level("to")?);
            vec![phase(LoadPiece::Linear { t0: t_start, s0, t1: t_end, s1 })]
        }
        ("ramp", false) => vec![phase(LoadPiece::RampFromCurrent { t0: t_start, t1: t_end, to: level("to")? })],
        ("cyclic", _) => {
            let omega = needed("omega")?;
            let omega = c.check(&key("omega"), omega, omega > 0.0, "a positive angular frequency")?;
            vec![phase(LoadPiece::Cosine { amplitude: level("amplitude")?, omega, t0: t_start })]
        }
        _ => {
            let table = raw.points.as_ref().expect("checked present");
            let mut points = Vec::with_capacity(table.len());
            for (k, p) in table.iter().enumerate() {
                if p.len() != 2 || !p.iter().all(|v| v.is_finite()) {
                    return Err(c.err(&key(&format!("points[{k}]")), "must be a pair [t, value] of finite numbers"));
                }
                points.push((t_start + p[0], if stress { p[1] / e_f } else { p[1] }));
            }
            if points.len() < 2 || table[0][0] != 0.0 || table[table.len() - 1][0] != duration {
                return Err(c.err(
                    &key("points"),
                    format!("needs two or more [t, value] points from t = 0 to the phase's duration {duration}"),
                ));
            }
            if !stress && table[0][1] != 0.0 {
                return Err(c.err(
                    &key("points[0]"),
                    "a displacement phase's points are increments of the extension it starts from: the first is 0",
                ));
            }
            if let Some(k) = points.windows(2).position(|w| w[1].0 <= w[0].0) {
                return Err(c.err(&key(&format!("points[{}]", k + 1)), "times must be strictly increasing"));
            }
            piecewise_phases(&points, control)
        }
    })
}
