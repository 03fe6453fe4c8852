//! `[material.recruitment]`, `[material.breaking]` and `crimped_stiffness`: the FIB model's fibrils
//! beyond the paper (`physics::recruitment`), validated key by key.

use super::{Profile, SceneError};
use crate::physics::recruitment::{
    Broken, FailureStrain, Fibrils, Recruitment, Variable, Which, CRITICAL_STRETCH, DISTRIBUTIONS, FAILURE_STRAIN,
};
use crate::toml_read::Node;
use std::path::Path;

/// The sections as written, the scene's folder (tables are read relative to it), and the base a law
/// set inherits from.
pub(super) struct Raw<'a> {
    pub recruitment: Option<&'a Node>,
    pub breaking: Option<&'a Node>,
    pub crimped_stiffness: Option<f64>,
    pub dir: &'a Path,
}

fn choices(names: impl Iterator<Item = &'static str>) -> String {
    crate::toml_read::alternatives(&names.collect::<Vec<_>>())
}

/// A table's entries; a section that is not a table has none of its keys.
fn entries<'a>(t: &'a Node, section: &str, file: &str) -> Result<&'a [(String, Node)], SceneError> {
    t.entries().ok_or_else(|| SceneError {
        file: file.to_string(),
        key: section.trim_end_matches([' ', '.']).to_string(),
        message: format!("expected a table, found {}", t.found()),
    })
}

/// Validate the fibril keys of section `section` ("material" or a law set) with `theta_0`; a broken
/// fraction given as a profile along Z comes back beside them (the fibrils have its value at Z = 0).
pub(super) fn parse(
    raw: &Raw,
    base: Option<&Fibrils>,
    section: &str,
    file: &str,
    theta_0: f64,
) -> Result<(Fibrils, Option<Profile>), SceneError> {
    let err = |key: String, message: String| SceneError { file: file.to_string(), key, message };
    let crimped_stiffness = match raw.crimped_stiffness {
        Some(v) if v.is_finite() && (0.0..=1.0).contains(&v) => v,
        Some(v) => {
            return Err(err(
                format!("[{section}] crimped_stiffness"),
                format!("{v} is not allowed: must be in [0, 1] (a fraction of E_f)"),
            ))
        }
        None => base.map_or(0.0, |b| b.crimped_stiffness),
    };
    let recruitment = match raw.recruitment {
        Some(t) => Some(recruitment(t, &format!("[{section}.recruitment]"), file, raw.dir, theta_0)?),
        None => base.and_then(|b| b.recruitment.clone()),
    };
    let (broken, failure_strain, along_z) = match raw.breaking {
        Some(t) => breaking(t, &format!("[{section}.breaking]"), file, raw.dir)?,
        None => (base.and_then(|b| b.broken), base.and_then(|b| b.failure_strain.clone()), None),
    };
    Ok((Fibrils { recruitment, crimped_stiffness, broken, failure_strain }, along_z))
}

fn recruitment(t: &Node, section: &str, file: &str, dir: &Path, theta_0: f64) -> Result<Recruitment, SceneError> {
    distribution(t, &format!("{section} "), file, dir, &CRITICAL_STRETCH, |r| r.distribution(theta_0).map(|_| ()))
}

/// A distribution of `variable` (`[material.recruitment]`, or a failure strain's table), checked by
/// building it (`build`); `section` prefixes its keys in messages.
fn distribution(
    t: &Node,
    section: &str,
    file: &str,
    dir: &Path,
    variable: &Variable,
    build: impl Fn(&Recruitment) -> Result<(), crate::physics::recruitment::Invalid>,
) -> Result<Recruitment, SceneError> {
    let err =
        |key: &str, message: String| SceneError { file: file.to_string(), key: format!("{section}{key}"), message };
    let entries = entries(t, section, file)?;
    let offered = || DISTRIBUTIONS.iter().filter(|d| d.of_strain || variable.crimp);
    let all = choices(offered().map(|d| d.name));
    let name = match t.get("distribution") {
        None => return Err(err("distribution", format!("missing: must be {all}"))),
        Some(v) => v.as_str().unwrap_or_default(),
    };
    let spec = offered().find(|d| d.name == name).ok_or_else(|| {
        let written = t.get("distribution").map(Node::written).unwrap_or_default();
        err("distribution", format!("{written} is not allowed: must be {all}"))
    })?;
    // The support's upper end is `lambda_max` for a critical stretch, `max` for a strain.
    let keys: Vec<&str> =
        spec.keys.iter().map(|&k| if k == CRITICAL_STRETCH.max_key { variable.max_key } else { k }).collect();
    let mut values = Vec::new();
    let mut rows = None;
    let mut table_file = String::new();
    for (key, value) in entries.iter().filter(|(k, _)| k.as_str() != "distribution") {
        if !keys.contains(&key.as_str()) {
            let takes = if keys.is_empty() { "no parameters".to_string() } else { keys.join(", ") };
            return Err(err(key, format!("not used by distribution \"{name}\" (which takes {takes})")));
        }
        if key == "file" {
            let path =
                value.as_str().ok_or_else(|| err(key, format!("{value} is not allowed: must be a CSV file name")))?;
            // (The rows' order and range are the distribution's to check.)
            let pairs = super::heterogeneity::read_pairs(&dir.join(path), path, [variable.column, "fraction"]);
            rows = Some(pairs.map_err(|m| err(key, m))?.into());
            table_file = format!("{path}: ");
        } else {
            let v = value.as_number().ok_or_else(|| err(key, format!("{value} is not allowed: must be a number")))?;
            values.push((key.clone(), v));
        }
    }
    let recruitment = Recruitment { distribution: spec.name, values, rows };
    build(&recruitment).map_err(|e| {
        let file = if e.key == "file" { table_file.as_str() } else { "" };
        err(&e.key, format!("{file}{}", e.message))
    })?;
    Ok(recruitment)
}

/// `[material.breaking]` as validated: static damage, progressive breaking's failure strain, and a
/// broken fraction along Z.
type Breaking = (Option<Broken>, Option<FailureStrain>, Option<Profile>);

fn breaking(t: &Node, section: &str, file: &str, dir: &Path) -> Result<Breaking, SceneError> {
    let err =
        |key: &str, message: String| SceneError { file: file.to_string(), key: format!("{section} {key}"), message };
    let (mut broken, mut failure_strain, mut along_z) = (None, None, None);
    for (key, value) in entries(t, section, file)? {
        match key.as_str() {
            "broken" => {
                let b = value.entries().ok_or_else(|| {
                    err(key, format!("{value} is not allowed: must be a table {{ fraction = ..., which = ... }}"))
                })?;
                let whiches = choices(Which::NAMES.iter().map(|w| w.0));
                if let Some((k, _)) = b.iter().find(|(k, _)| !["fraction", "which"].contains(&k.as_str())) {
                    return Err(err(&format!("broken.{k}"), "unknown key: broken takes fraction and which".into()));
                }
                const RANGE: &str = "must be in [0, 1), or a profile along Z (a table with shape = ...)";
                let fraction = match value.get("fraction").map(|v| (v, v.as_number())) {
                    None => return Err(err("broken.fraction", format!("missing: {RANGE}"))),
                    Some((_, Some(f))) if (0.0..1.0).contains(&f) => f,
                    Some((v, _)) if v.entries().is_some() => {
                        let key = format!("{section} broken.fraction");
                        let profile = super::heterogeneity::broken_profile(v, file, &key, dir)?;
                        let at_0 = profile.at(0.0);
                        along_z = Some(profile);
                        at_0
                    }
                    Some((v, _)) => return Err(err("broken.fraction", format!("{v} is not allowed: {RANGE}"))),
                };
                let which = match value.get("which") {
                    None => return Err(err("broken.which", format!("missing: must be {whiches}"))),
                    Some(v) => Which::NAMES
                        .iter()
                        .find(|w| Some(w.0) == v.as_str())
                        .map(|w| w.1)
                        .ok_or_else(|| err("broken.which", format!("{v} is not allowed: must be {whiches}")))?,
                };
                broken = Some(Broken { fraction, which });
            }
            "failure_strain" => match (value.as_number(), value.entries()) {
                (Some(v), _) if v.is_finite() && v > 0.0 => failure_strain = Some(FailureStrain::Value(v)),
                (_, Some(_)) => {
                    let section = format!("{section} failure_strain.");
                    let build = |r: &Recruitment| r.failure_strain().map(|_| ());
                    let d = distribution(value, &section, file, dir, &FAILURE_STRAIN, build)?;
                    failure_strain = Some(FailureStrain::Distribution(d));
                }
                _ => {
                    return Err(err(
                        key,
                        format!("{value} is not allowed: must be a finite strain > 0 or a distribution of it (a table with distribution = ...)"),
                    ))
                }
            },
            _ => return Err(err(key, "unknown key: [material.breaking] takes broken and failure_strain".into())),
        }
    }
    if broken.is_some() && failure_strain.is_some() {
        return Err(err(
            "failure_strain",
            "not available with broken: progressive breaking starts from the intact population".into(),
        ));
    }
    Ok((broken, failure_strain, along_z))
}
