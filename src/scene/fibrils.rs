//! `[material.recruitment]`, `[material.breaking]` and `crimped_stiffness`: the FIB model's fibrils
//! beyond the paper (`physics::recruitment`), validated key by key.

use super::{Profile, SceneError};
use crate::physics::recruitment::{
    Broken, FailureStrain, Fibrils, Recruitment, Variable, Which, CRITICAL_STRETCH, DISTRIBUTIONS, FAILURE_STRAIN,
};
use crate::toml_read::{Node, NumberOr, Problem, Segment};
use serde::de::{DeserializeSeed, IgnoredAny, MapAccess, Visitor};
use serde::Deserialize;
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

/// A reading error of a section (`node`) as one line: `key` names the key the error is at (from its
/// path below the section, empty for the section itself), `message` says what is wrong given the
/// key, the problem and how the value was written.
fn refused(
    e: crate::toml_read::Error,
    node: &Node,
    file: &str,
    key: impl Fn(&str) -> String,
    message: impl Fn(&str, &Problem, &str) -> Option<String>,
) -> SceneError {
    let below: Vec<String> = e.path.0[node.path().0.len().min(e.path.0.len())..]
        .iter()
        .map(|s| match s {
            Segment::Key(k) => k.clone(),
            Segment::Index(i) => format!("[{i}]"),
        })
        .collect();
    let below = below.join(".");
    let written = node.at(&e.path).map(Node::written).unwrap_or_default();
    let file = e.line.map_or(file.to_string(), |line| format!("{file}:{line}"));
    let message = message(&below, &e.problem, written).unwrap_or_else(|| e.problem.to_string());
    SceneError { file, key: key(&below), message }
}

/// `[material.breaking]` as written; a broken fraction and a failure strain are numbers or tables
/// (a profile, a distribution), read as such from their nodes.
#[derive(Deserialize)]
#[serde(deny_unknown_fields)]
struct RawBreaking {
    broken: Option<RawBroken>,
    failure_strain: Option<NumberOr<IgnoredAny>>,
}

#[derive(Deserialize)]
#[serde(deny_unknown_fields)]
struct RawBroken {
    fraction: Option<NumberOr<IgnoredAny>>,
    which: Option<Which>,
}

/// A distribution's name; its parameters are read apart, against its registry row.
#[derive(Deserialize)]
struct Named {
    distribution: Option<String>,
}

/// A distribution's parameters: the keys of its row (`keys`), each a number but `file`, a CSV file
/// name, in file order.
struct Parameters<'a> {
    name: &'static str,
    keys: &'a [&'a str],
}

impl<'de> DeserializeSeed<'de> for Parameters<'_> {
    type Value = (Vec<(String, f64)>, Option<String>);

    fn deserialize<D: serde::Deserializer<'de>>(self, deserializer: D) -> Result<Self::Value, D::Error> {
        deserializer.deserialize_map(self)
    }
}

impl<'de> Visitor<'de> for Parameters<'_> {
    type Value = (Vec<(String, f64)>, Option<String>);

    fn expecting(&self, f: &mut std::fmt::Formatter) -> std::fmt::Result {
        write!(f, "the parameters of distribution \"{}\"", self.name)
    }

    fn visit_map<A: MapAccess<'de>>(self, mut map: A) -> Result<Self::Value, A::Error> {
        let (mut values, mut file) = (Vec::new(), None);
        while let Some(key) = map.next_key_seed(ParameterKey(&self))? {
            if key == "file" {
                file = Some(map.next_value()?);
            } else {
                values.push((key, map.next_value()?));
            }
        }
        Ok((values, file))
    }
}

/// A key of a distribution's table: one of its row's.
struct ParameterKey<'a, 'b>(&'a Parameters<'b>);

impl<'de> DeserializeSeed<'de> for ParameterKey<'_, '_> {
    type Value = String;

    fn deserialize<D: serde::Deserializer<'de>>(self, deserializer: D) -> Result<String, D::Error> {
        let key = String::deserialize(deserializer)?;
        let Parameters { name, keys } = self.0;
        if keys.contains(&key.as_str()) {
            return Ok(key);
        }
        let takes = if keys.is_empty() { "no parameters".to_string() } else { keys.join(", ") };
        Err(serde::de::Error::custom(format!("not used by distribution \"{name}\" (which takes {takes})")))
    }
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
    let offered = || DISTRIBUTIONS.iter().filter(|d| d.of_strain || variable.crimp);
    let all = choices(offered().map(|d| d.name));
    let key = |below: &str| match below {
        "" => section.trim_end_matches([' ', '.']).to_string(),
        below => format!("{section}{below}"),
    };
    let not_allowed = |what: &str, written: &str| format!("{written} is not allowed: must be {what}");
    let named: Named = t.only(&["distribution"]).read().map_err(|e| {
        refused(e, t, file, key, |below, problem, written| {
            matches!(problem, Problem::Type { .. }).then(|| not_allowed(&all, written)).filter(|_| !below.is_empty())
        })
    })?;
    let name = named.distribution.ok_or_else(|| err("distribution", format!("missing: must be {all}")))?;
    let spec = offered().find(|d| d.name == name).ok_or_else(|| {
        let written = t.get("distribution").map(Node::written).unwrap_or_default();
        err("distribution", not_allowed(&all, written))
    })?;
    // The support's upper end is `lambda_max` for a critical stretch, `max` for a strain.
    let keys: Vec<&str> =
        spec.keys.iter().map(|&k| if k == CRITICAL_STRETCH.max_key { variable.max_key } else { k }).collect();
    let (values, table) =
        t.without(&["distribution"]).read_seed(Parameters { name: spec.name, keys: &keys }).map_err(|e| {
            refused(e, t, file, key, |below, problem, written| match problem {
                Problem::Type { .. } if below == "file" => Some(not_allowed("a CSV file name", written)),
                Problem::Type { .. } => Some(not_allowed("a number", written)),
                _ => None,
            })
        })?;
    let (mut rows, mut table_file) = (None, String::new());
    if let Some(path) = table {
        // (The rows' order and range are the distribution's to check.)
        let pairs = super::heterogeneity::read_pairs(&dir.join(&path), &path, [variable.column, "fraction"]);
        rows = Some(pairs.map_err(|m| err("file", m))?.into());
        table_file = format!("{path}: ");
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
    let whiches = choices(Which::NAMES.iter().map(|w| w.0));
    const RANGE: &str = "must be in [0, 1), or a profile along Z (a table with shape = ...)";
    const STRAIN: &str = "must be a finite strain > 0 or a distribution of it (a table with distribution = ...)";
    let raw: RawBreaking = t.read().map_err(|e| {
        let key = |below: &str| if below.is_empty() { section.to_string() } else { format!("{section} {below}") };
        refused(e, t, file, key, |below, problem, written| {
            if let Problem::UnknownField { .. } = problem {
                let takes = match below.starts_with("broken.") {
                    true => "broken takes fraction and which",
                    false => "[material.breaking] takes broken and failure_strain",
                };
                return Some(format!("unknown key: {takes}"));
            }
            let must = match below {
                "broken" => "must be a table { fraction = ..., which = ... }",
                "broken.fraction" => RANGE,
                "broken.which" => &format!("must be {whiches}"),
                "failure_strain" => STRAIN,
                _ => return None,
            };
            matches!(problem, Problem::Type { .. }).then(|| format!("{written} is not allowed: {must}"))
        })
    })?;
    let written = |keys: &[&str]| {
        let node = keys.iter().try_fold(t, |n, k| n.get(k));
        node.expect("a key read is in the tree")
    };
    let mut along_z = None;
    let broken = match raw.broken {
        None => None,
        Some(RawBroken { fraction, which }) => {
            let fraction = match fraction {
                None => return Err(err("broken.fraction", format!("missing: {RANGE}"))),
                Some(NumberOr::Number(f)) if (0.0..1.0).contains(&f) => f,
                Some(NumberOr::Number(_)) => {
                    let v = written(&["broken", "fraction"]);
                    return Err(err("broken.fraction", format!("{v} is not allowed: {RANGE}")));
                }
                Some(NumberOr::Table(_)) => {
                    let key = format!("{section} broken.fraction");
                    let profile =
                        super::heterogeneity::broken_profile(written(&["broken", "fraction"]), file, &key, dir)?;
                    let at_0 = profile.at(0.0);
                    along_z = Some(profile);
                    at_0
                }
            };
            let which = which.ok_or_else(|| err("broken.which", format!("missing: must be {whiches}")))?;
            Some(Broken { fraction, which })
        }
    };
    let failure_strain = match raw.failure_strain {
        None => None,
        Some(NumberOr::Number(v)) if v.is_finite() && v > 0.0 => Some(FailureStrain::Value(v)),
        Some(NumberOr::Number(_)) => {
            let v = written(&["failure_strain"]);
            return Err(err("failure_strain", format!("{v} is not allowed: {STRAIN}")));
        }
        Some(NumberOr::Table(_)) => {
            let section = format!("{section} failure_strain.");
            let build = |r: &Recruitment| r.failure_strain().map(|_| ());
            let d = distribution(written(&["failure_strain"]), &section, file, dir, &FAILURE_STRAIN, build)?;
            Some(FailureStrain::Distribution(d))
        }
    };
    if broken.is_some() && failure_strain.is_some() {
        return Err(err(
            "failure_strain",
            "not available with broken: progressive breaking starts from the intact population".into(),
        ));
    }
    Ok((broken, failure_strain, along_z))
}
