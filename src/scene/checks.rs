//! Checks on a whole scene, made once it is built and before any work: what can be known to be
//! impossible or ignored from the scene alone (an extension the pore space cannot give, probe lists
//! that write nothing, law sets that clash or carry keys their law ignores).

use super::{Control, LoadPiece, Scene, SceneError};
use crate::toml_read::Node;

/// Refuse what the scene asks for but could not do, naming the key; which keys were written is read
/// from the scenario's tree `root`.
pub(super) fn check(scene: &Scene, root: &Node, file: &str) -> Result<(), SceneError> {
    let err = |key: &str, message: String| SceneError { file: file.to_string(), key: key.to_string(), message };
    let section = |name: &str| root.get(name);
    extension(scene).map_err(|(key, m)| err(key, m))?;
    let output = section("output");
    let given = |key: &str| output.is_some_and(|o| o.get(key).is_some());
    if scene.output.probes.is_empty() && given("probe_fields") && !scene.output.probe_fields.is_empty() {
        return Err(err(
            "[output] probe_fields",
            "given without probe positions ([output] probes is empty or missing), so no probes file would be written: list the positions or leave probe_fields out".into(),
        ));
    }
    if !scene.output.probes.is_empty() && scene.output.probe_fields.is_empty() {
        return Err(err(
            "[output] probe_fields",
            "empty, so the probes at [output] probes would write nothing: name the quantities (e.g. [\"phi\"]) or leave the key out for phi".into(),
        ));
    }
    if let Some(laws) = &scene.laws {
        let sets = section("laws").and_then(|l| l.get("sets")).and_then(Node::as_array);
        for (i, set) in laws.sets.iter().enumerate() {
            let at = format!("[laws.sets[{i}]]");
            let limit = -set.material.phi_0;
            if laws.phi_min <= limit {
                return Err(err(
                    "[laws] phi_min",
                    format!(
                        "{} is not allowed: must be greater than -Phi_0 = {limit} (set \"{}\"): below it the porosity is negative",
                        laws.phi_min, set.label
                    ),
                ));
            }
            if let Some(j) = laws.sets[..i].iter().position(|s| s.label == set.label) {
                return Err(err(
                    &format!("{at} label"),
                    format!(
                        "\"{}\" is the label of [laws.sets[{j}]] too: each set's rows are told apart by it",
                        set.label
                    ),
                ));
            }
            let written = sets.and_then(|s| s.get(i));
            let fibril_key = ["recruitment", "breaking", "crimped_stiffness"]
                .into_iter()
                .find(|k| written.is_some_and(|r| r.get(k).is_some()));
            if let Some(key) = fibril_key.filter(|_| !set.model.has_fibrils(&set.material)) {
                return Err(err(
                    &format!("{at} {key}"),
                    format!("not used: the {} law has no fibrils (only FIB has)", set.model.name()),
                ));
            }
        }
    }
    Ok(())
}

/// A prescribed extension is the integral of phi over Z, and phi > -Phi_0 (the porosity stays
/// positive): an extension at or below -Phi_0 cannot be reached.
fn extension(scene: &Scene) -> Result<(), (&'static str, String)> {
    let Some(load) = &scene.load else { return Ok(()) };
    let limit = -scene.material.phi_0;
    let least = load
        .phases()
        .iter()
        .filter(|p| p.control == Control::Displacement)
        .map(|p| match p.piece {
            LoadPiece::Constant(v) => v,
            LoadPiece::Linear { s0, s1, .. } => s0.min(s1),
            LoadPiece::Cosine { amplitude, .. } => amplitude.min(0.0),
            LoadPiece::RampFromCurrent { to, .. } => to,
        })
        .fold(f64::INFINITY, f64::min);
    if least > limit {
        return Ok(());
    }
    let key = match load.kind() {
        "ramp-hold-displacement" => "[load] extension",
        "cyclic-displacement" => "[load] amplitude",
        "protocol" => "[[load.phases]]",
        _ => "[load]",
    };
    Err((
        key,
        format!(
            "{least} is not allowed: must be greater than -Phi_0 = {limit} (the extension is the integral of phi, and phi > -Phi_0 keeps the porosity positive)"
        ),
    ))
}
