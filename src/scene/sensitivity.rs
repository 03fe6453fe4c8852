//! `[output] sensitivities`: the parameters whose derivatives a run records, each a numeric key the
//! file writes, resolved to its value and checked, before any work, against what the run can
//! differentiate.

use super::{Scene, SceneError};
use toml::Value;

/// The relative step of the perturbed copies, h = SENSITIVITY_STEP pbar: the central differences
/// through them err by O(h^2) in truncation and O(eps/h) in round-off, both near 1e-10 here.
pub const SENSITIVITY_STEP: f64 = 1e-5;

/// One parameter of `[output] sensitivities`: its dotted path as written and its value in the file.
#[derive(Debug, Clone, PartialEq)]
pub struct Sensitivity {
    /// The parameter's dotted key path, as written (`material.E_f`).
    pub path: String,
    /// Its value in the scene, in the file's units.
    pub value: f64,
}

impl Sensitivity {
    /// The parameter's scale (pbar) for the error weights: |p|, or 1 at p = 0.
    pub fn scale(&self) -> f64 {
        if self.value == 0.0 {
            1.0
        } else {
            self.value.abs()
        }
    }

    /// The step h of the perturbed copies at p + h and p - h.
    pub fn step(&self) -> f64 {
        SENSITIVITY_STEP * self.scale()
    }
}

const KEY: &str = "[output] sensitivities";

/// Sections whose keys are no parameters of the model.
const NOT_PARAMETERS: [&str; 4] = ["mesh", "solver", "output", "plot"];

/// Read each parameter's value from the file and refuse what cannot be differentiated: a key the
/// file does not set or that is not a number, a section that holds no model parameters, a breaking
/// scene, a parameter that moves a load switch.
pub(super) fn resolve(scene: &mut Scene) -> Result<(), SceneError> {
    if scene.output.sensitivities.is_empty() {
        return Ok(());
    }
    let file = scene.file.clone();
    let err = |message: String| SceneError { file: file.clone(), key: KEY.to_string(), message };
    if scene.models.is_empty() {
        return Err(err("needs models and a load to differentiate".into()));
    }
    if scene.material.fibrils.failure_strain.is_some() {
        return Err(err(
            "not available with [material.breaking]: its switches depend on the parameters, and derivatives across them are not computed"
                .into(),
        ));
    }
    let paths: Vec<String> = scene.output.sensitivities.iter().map(|s| s.path.clone()).collect();
    for (i, path) in paths.iter().enumerate() {
        if paths[..i].contains(path) {
            return Err(err(format!("\"{path}\" is listed twice")));
        }
        let section = path.split('.').next().unwrap_or_default();
        if !path.contains('.') || NOT_PARAMETERS.contains(&section) {
            return Err(err(format!(
                "\"{path}\" is not a parameter of the model: name a key of [material], [heterogeneity] or [load] by its dotted path"
            )));
        }
        let value = match scene.source_value(path) {
            Some(Value::Float(x)) => x,
            Some(Value::Integer(k)) => k as f64,
            Some(other) => {
                return Err(err(format!("\"{path}\" is not a number (it is {}): only numeric keys", other.type_str())))
            }
            None => {
                return Err(err(format!(
                    "\"{path}\" is not a key this file sets: write the parameter's value in the file to differentiate with respect to it"
                )))
            }
        };
        scene.output.sensitivities[i].value = value;
    }
    let phases = |s: &Scene| -> Vec<(f64, f64)> {
        s.load.as_ref().map(|l| l.phases().iter().map(|p| (p.t_start, p.t_end)).collect()).unwrap_or_default()
    };
    let base = phases(scene);
    for (k, path) in paths.iter().enumerate() {
        for copy in scene.perturbed(k)? {
            if phases(&copy) != base {
                return Err(err(format!(
                    "\"{path}\" moves a load switch time (the end of a phase): derivatives across a moving switch are not computed"
                )));
            }
        }
    }
    Ok(())
}

impl Scene {
    /// The scene with parameter k of `[output] sensitivities` at p + h and at p - h
    /// ([`Sensitivity::step`]), read and validated again, without sensitivities of their own. A copy
    /// the parser refuses is refused naming the parameter, the value and the parser's reason.
    pub fn perturbed(&self, k: usize) -> Result<[Scene; 2], SceneError> {
        let s = &self.output.sensitivities[k];
        let at = |v: f64| {
            self.replace(&[(s.path.as_str(), Value::Float(v)), ("output.sensitivities", Value::Array(Vec::new()))])
                .map_err(|e| SceneError {
                    file: self.file.clone(),
                    key: KEY.to_string(),
                    message: format!(
                        "\"{}\" cannot be varied about {}: at {v}, {}: {}",
                        s.path, s.value, e.key, e.message
                    ),
                })
        };
        Ok([at(s.value + s.step())?, at(s.value - s.step())?])
    }
}
