//! Material profiles along Z (`[heterogeneity]`): a multiplier of the skeleton's stiffness, a
//! multiplier of the permeability, and the FIB parameters c_f and theta_0 as values; each a
//! constant, a gaussian (Godard, Moulton & Waters 2025's local damage), a linear gradient or a table.

use super::raw::Checker;
use super::{Material, Model, SceneError};
use crate::physics::{Stiffened, StressLaw};
use crate::table::{ReadError, Table, DATA_FILE_CAP};
use crate::toml_read::{Finite, Node, NumberOr, Problem, Segment};
use serde::de::IgnoredAny;
use serde::Deserialize;
use std::path::Path;
use std::sync::Arc;

/// A parameter's value along the tendon, 0 <= Z <= 1. Serialised (in run.json and the scene's
/// content hash) with its values, a table's rows included, so that results depend on what it is,
/// not on a file name.
#[derive(Debug, Clone, PartialEq, serde::Serialize)]
#[serde(tag = "shape", rename_all = "lowercase")]
pub enum Profile {
    /// The same value everywhere.
    Constant {
        /// The value.
        value: f64,
    },
    /// base (1 - depth exp(-(Z - location)^2 / (2 width^2))); a negative depth is a local increase.
    Gaussian {
        /// The value away from the gaussian.
        base: f64,
        /// Its centre.
        location: f64,
        /// Its relative depth.
        depth: f64,
        /// Its width.
        width: f64,
    },
    /// From `at_0` at Z = 0 to `at_1` at Z = 1.
    Linear {
        /// The value at Z = 0.
        at_0: f64,
        /// The value at Z = 1.
        at_1: f64,
    },
    /// Linear interpolation in (Z, value) rows, Z strictly increasing and covering [0, 1].
    Table {
        /// The rows' Z.
        z: Vec<f64>,
        /// The rows' values.
        value: Vec<f64>,
    },
}

impl Profile {
    /// The value at Z (a table's rows are validated: at least two, Z increasing).
    pub(crate) fn at(&self, z: f64) -> f64 {
        match self {
            Profile::Constant { value } => *value,
            Profile::Gaussian { base, location, depth, width } => {
                base * (1.0 - depth * (-(z - location).powi(2) / (2.0 * width * width)).exp())
            }
            Profile::Linear { at_0, at_1 } => at_0 + (at_1 - at_0) * z,
            Profile::Table { z: zs, value } => {
                let k = zs.partition_point(|&zk| zk <= z).clamp(1, zs.len() - 1);
                let (z0, z1, v0, v1) = (zs[k - 1], zs[k], value[k - 1], value[k]);
                v0 + (v1 - v0) * (z - z0) / (z1 - z0)
            }
        }
    }

    /// The points of [0, 1] where the profile takes its extreme values (so checking them checks
    /// the whole tendon): the ends, a gaussian's centre, a table's rows.
    fn extremal_points(&self) -> Vec<f64> {
        let mut points = vec![0.0, 1.0];
        match self {
            Profile::Gaussian { location, .. } => points.push(location.clamp(0.0, 1.0)),
            Profile::Table { z, .. } => points.extend(z.iter().copied().filter(|z| (0.0..=1.0).contains(z))),
            Profile::Constant { .. } | Profile::Linear { .. } => {}
        }
        points
    }
}

/// The profiles of a scene; `None` is the `[material]` value everywhere.
#[derive(Debug, Clone, Default, PartialEq, serde::Serialize)]
pub struct Heterogeneity {
    /// Multiplies every modulus of the law.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub(crate) stiffness: Option<Profile>,
    /// Multiplies the permeability k (so the mobility k/J).
    #[serde(skip_serializing_if = "Option::is_none")]
    pub(crate) permeability: Option<Profile>,
    #[serde(skip_serializing_if = "Option::is_none")]
    pub(crate) c_f: Option<Profile>,
    #[serde(skip_serializing_if = "Option::is_none")]
    pub(crate) theta_0: Option<Profile>,
    /// The FIB model's broken fibril fraction (`[material.breaking] broken.fraction` as a profile).
    pub(crate) broken: Option<Profile>,
}

impl Heterogeneity {
    /// No profile at all: the homogeneous scheme, unchanged.
    pub fn is_uniform(&self) -> bool {
        *self == Heterogeneity::default()
    }

    /// Whether only the stiffness and the permeability vary, so that every cell's law is the
    /// `[material]` law times its stiffness (c_f, theta_0 and a broken fraction change the law itself).
    pub fn scales_one_law(&self) -> bool {
        self.c_f.is_none() && self.theta_0.is_none() && self.broken.is_none()
    }

    /// The parameters at Z: the profiles', else the `[material]` values.
    pub(crate) fn parameters_at(&self, material: &Material, z: f64) -> Parameters {
        let at = |p: &Option<Profile>, default: f64| p.as_ref().map_or(default, |p| p.at(z));
        Parameters {
            stiffness: at(&self.stiffness, 1.0),
            permeability_factor: at(&self.permeability, 1.0),
            c_f: at(&self.c_f, material.c_f),
            theta_0: at(&self.theta_0, material.theta_0),
        }
    }

    /// The model's law with the parameters at Z (c_f and theta_0 local, every modulus times the
    /// stiffness multiplier); without profiles the `[material]` law itself.
    pub(crate) fn law_at(&self, model: Model, material: &Material, z: f64) -> Arc<dyn StressLaw> {
        if self.is_uniform() {
            return model.law(material);
        }
        let p = self.parameters_at(material, z);
        let mut fibrils = material.fibrils.clone();
        if let (Some(profile), Some(broken)) = (&self.broken, fibrils.broken.as_mut()) {
            broken.fraction = profile.at(z);
        }
        let law = model.law(&Material { c_f: p.c_f, theta_0: p.theta_0, fibrils, ..material.clone() });
        if p.stiffness == 1.0 {
            law
        } else {
            Arc::new(Stiffened::new(law, p.stiffness))
        }
    }
}

/// The material parameters at one position.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Parameters {
    /// The multiplier a of every modulus.
    pub stiffness: f64,
    /// The multiplier of the permeability.
    pub permeability_factor: f64,
    /// c_f, the fibril fraction.
    pub c_f: f64,
    /// theta_0, the crimp angle.
    pub theta_0: f64,
}

/// What a parameter may be, for validation.
struct Allowed {
    ok: fn(f64) -> bool,
    text: &'static str,
}

/// A multiplier scales the diffusivity and so divides the diffusion time: above 1e12 that time, and
/// the steps that resolve it, fall toward the rounding of t itself (a factor of 1e18 stalls at t = 3
/// with steps below its ulp), and the porosity toward the tolerances.
const MULTIPLIER: Allowed = Allowed {
    ok: |v| v > 0.0 && v <= 1e12,
    text: "a multiplier must stay in (0, 1e12] (a diffusion time t can resolve)",
};
const C_F: Allowed = Allowed { ok: |v| v > 0.0 && v <= 1.0, text: "c_f must stay in (0, 1]" };
const BROKEN: Allowed = Allowed { ok: |v| (0.0..1.0).contains(&v), text: "a broken fraction must stay in [0, 1)" };
const THETA_0: Allowed =
    Allowed { ok: |v| v > 0.0 && v < std::f64::consts::FRAC_PI_2, text: "theta_0 must stay in (0, pi/2) radians" };

/// The `[heterogeneity]` keys: each a profile along Z, a number or a table with its shape.
#[derive(Deserialize, Default)]
#[serde(deny_unknown_fields)]
struct RawHeterogeneity {
    stiffness: Option<NumberOr<IgnoredAny>>,
    permeability: Option<NumberOr<IgnoredAny>>,
    c_f: Option<NumberOr<IgnoredAny>>,
    theta_0: Option<NumberOr<IgnoredAny>>,
}

/// A profile's shape, and the keys of each (read apart from `shape`, as a load's kind).
#[derive(Deserialize, Clone, Copy)]
#[serde(rename_all = "lowercase")]
enum Shape {
    Constant,
    Gaussian,
    Linear,
    Table,
}

#[derive(Deserialize)]
struct Shaped {
    shape: Option<Shape>,
}

#[derive(Deserialize)]
#[serde(deny_unknown_fields)]
struct RawConstant {
    value: Finite,
}

#[derive(Deserialize)]
#[serde(deny_unknown_fields)]
struct RawGaussian {
    location: Finite,
    depth: Finite,
    width: Finite,
    base: Option<Finite>,
}

#[derive(Deserialize)]
#[serde(deny_unknown_fields)]
struct RawLinear {
    at_0: Finite,
    at_1: Finite,
}

#[derive(Deserialize)]
#[serde(deny_unknown_fields)]
struct RawTable {
    file: String,
}

const SHAPES: &str = "a number or a table with shape = \"constant\", \"gaussian\", \"linear\" or \"table\"";

/// Validate the section; table files are read relative to `dir` (the scenario's folder).
pub(super) fn parse(c: &Checker, section: Option<&Node>, dir: &Path) -> Result<Heterogeneity, SceneError> {
    let Some(section) = section else { return Ok(Heterogeneity::default()) };
    let raw: RawHeterogeneity = section.read().map_err(|e| match (&e.problem, section.at(&e.path)) {
        (Problem::Type { .. }, Some(value)) if e.path.0.len() > section.path().0.len() => {
            SceneError { message: format!("{value} is not allowed: must be {SHAPES}"), ..c.located(e) }
        }
        _ => c.located(e),
    })?;
    let one = |name: &str, given: &Option<NumberOr<IgnoredAny>>, allowed: &Allowed| {
        let key = format!("[heterogeneity] {name}");
        given
            .as_ref()
            .map(|v| profile(v, section.get(name).expect("a key read"), c.file, &key, dir, allowed))
            .transpose()
    };
    Ok(Heterogeneity {
        stiffness: one("stiffness", &raw.stiffness, &MULTIPLIER)?,
        permeability: one("permeability", &raw.permeability, &MULTIPLIER)?,
        c_f: one("c_f", &raw.c_f, &C_F)?,
        theta_0: one("theta_0", &raw.theta_0, &THETA_0)?,
        broken: None,
    })
}

/// A broken fraction along Z (a table: a number is a fraction, not a profile), in any shape of the
/// profiles.
pub(super) fn broken_profile(value: &Node, file: &str, key: &str, dir: &Path) -> Result<Profile, SceneError> {
    profile(&NumberOr::Table(IgnoredAny), value, file, key, dir, &BROKEN)
}

/// The profile `given` at `node`, checked over the tendon; errors are `key`'s, the key below it
/// named in the message.
fn profile(
    given: &NumberOr<IgnoredAny>,
    node: &Node,
    file: &str,
    key: &str,
    dir: &Path,
    allowed: &Allowed,
) -> Result<Profile, SceneError> {
    let err = |message: String| SceneError { file: file.to_string(), key: key.to_string(), message };
    let profile = match given {
        NumberOr::Number(v) => Profile::Constant { value: *v },
        NumberOr::Table(_) => {
            let refused = |e: crate::toml_read::Error, shape: &str| {
                let below = match e.path.0.get(node.path().0.len()) {
                    Some(Segment::Key(k)) => k.as_str(),
                    _ => "",
                };
                let written = node.at(&e.path).map(Node::written).unwrap_or_default();
                let message = match &e.problem {
                    Problem::UnknownVariant { variant, .. } => {
                        format!("shape \"{variant}\" is not allowed: must be {SHAPES}")
                    }
                    Problem::Type { .. } if below == "shape" => {
                        format!("shape {written} is not allowed: must be {SHAPES}")
                    }
                    Problem::UnknownField { field, allowed } => {
                        format!("{field}: not used by shape \"{shape}\" (which takes {})", allowed.join(", "))
                    }
                    Problem::MissingField("file") => {
                        "file: missing: shape \"table\" needs a CSV file (columns Z,value)".to_string()
                    }
                    Problem::MissingField(field) => format!("{field}: missing: shape \"{shape}\" needs it"),
                    Problem::Type { expected, .. } => format!("{below}: {written} is not allowed: must be {expected}"),
                    problem => format!("{below}: {problem}"),
                };
                let file = e.line.map_or(file.to_string(), |line| format!("{file}:{line}"));
                SceneError { file, key: key.to_string(), message }
            };
            let shaped: Shaped = node.only(&["shape"]).read().map_err(|e| refused(e, ""))?;
            let shape = shaped.shape.ok_or_else(|| err(format!("missing shape: {SHAPES}")))?;
            let keys = node.without(&["shape"]);
            match shape {
                Shape::Constant => {
                    let c: RawConstant = keys.read().map_err(|e| refused(e, "constant"))?;
                    Profile::Constant { value: c.value.0 }
                }
                Shape::Gaussian => {
                    let g: RawGaussian = keys.read().map_err(|e| refused(e, "gaussian"))?;
                    // Narrower than a cell of a million: no mesh resolves it (and 2 width^2 underflows
                    // below 1e-154).
                    if g.width.0 < 1e-6 {
                        return Err(err(format!(
                            "width: {} is not allowed: must be at least 1e-6",
                            super::number(g.width.0)
                        )));
                    }
                    Profile::Gaussian {
                        base: g.base.map_or(1.0, |b| b.0),
                        location: g.location.0,
                        depth: g.depth.0,
                        width: g.width.0,
                    }
                }
                Shape::Linear => {
                    let l: RawLinear = keys.read().map_err(|e| refused(e, "linear"))?;
                    Profile::Linear { at_0: l.at_0.0, at_1: l.at_1.0 }
                }
                Shape::Table => {
                    let t: RawTable = keys.read().map_err(|e| refused(e, "table"))?;
                    read_table(&dir.join(&t.file), &t.file).map_err(err)?
                }
            }
        }
    };
    // The extreme values over the tendon sit at these points: checking them checks every Z.
    for z in profile.extremal_points() {
        let v = profile.at(z);
        if !(v.is_finite() && (allowed.ok)(v)) {
            return Err(err(format!(
                "is {} at Z = {}: {} over the tendon (0 <= Z <= 1)",
                super::number(v),
                super::number(z),
                allowed.text
            )));
        }
    }
    Ok(profile)
}

/// The rows of a two-column CSV file with header `columns`, every cell a finite number.
pub(super) fn read_pairs(path: &Path, name: &str, columns: [&str; 2]) -> Result<Vec<(f64, f64)>, String> {
    let table = Table::from_path_capped(path, DATA_FILE_CAP).map_err(|e| match e {
        ReadError::Unreadable { source, .. } => format!("cannot read {name}: {source}"),
        ReadError::Malformed { line: Some(line), message, .. } => format!("{name}: line {line}: {message}"),
        ReadError::Malformed { message, .. } => format!("{name}: {message}"),
    })?;
    if table.columns() != columns {
        return Err(format!("{name}: the columns must be {} (found {})", columns.join(","), table.columns().join(",")));
    }
    let (a, b) = (table.column_at(0).unwrap_or_default(), table.column_at(1).unwrap_or_default());
    match (0..table.len()).find(|&i| !(a[i].is_finite() && b[i].is_finite())) {
        Some(i) => {
            Err(format!("{name}: line {}: {} and {} must be finite numbers", table.line(i), columns[0], columns[1]))
        }
        None => Ok(a.iter().copied().zip(b.iter().copied()).collect()),
    }
}

/// A `Z,value` table: at least two rows, finite, Z strictly increasing and covering [0, 1].
fn read_table(path: &Path, name: &str) -> Result<Profile, String> {
    let (mut z, mut value) = (Vec::new(), Vec::new());
    for (i, (zi, vi)) in read_pairs(path, name, ["Z", "value"])?.into_iter().enumerate() {
        let line = i + 2;
        if z.last().is_some_and(|&last| zi <= last) {
            return Err(format!("{name}: line {line}: Z = {zi} is not allowed: Z must be strictly increasing"));
        }
        z.push(zi);
        value.push(vi);
    }
    match (z.first(), z.last()) {
        (Some(&first), Some(&last)) if z.len() >= 2 && first <= 0.0 && last >= 1.0 => Ok(Profile::Table { z, value }),
        _ => Err(format!(
            "{name}: the rows must cover 0 <= Z <= 1 (at least two rows, the first at Z <= 0, the last at Z >= 1)"
        )),
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn parse_in(text: &str, file: &str, dir: &Path) -> Result<Heterogeneity, SceneError> {
        parse(&Checker { file }, Some(&crate::toml_read::parse(text).unwrap()), dir)
    }

    fn parse_one(text: &str) -> Result<Heterogeneity, SceneError> {
        parse_in(text, "test.toml", &std::env::temp_dir())
    }

    #[test]
    fn shapes_evaluate_to_their_formulas() {
        let h = parse_one(
            "stiffness = { shape = \"gaussian\", location = 0.5, depth = 0.5, width = 0.1 }\n\
             permeability = 2\nc_f = { shape = \"linear\", at_0 = 0.7, at_1 = 0.6 }",
        )
        .unwrap();
        let g = h.stiffness.unwrap();
        assert_eq!(g.at(0.5), 0.5);
        assert!((g.at(0.6) - (1.0 - 0.5 * (-0.5f64).exp())).abs() < 1e-15);
        assert_eq!(h.permeability, Some(Profile::Constant { value: 2.0 }));
        assert!((h.c_f.unwrap().at(0.25) - 0.675).abs() < 1e-15);
        let table = Profile::Table { z: vec![-0.5, 0.5, 1.0], value: vec![1.0, 2.0, 4.0] };
        assert_eq!((table.at(0.0), table.at(0.5), table.at(0.75), table.at(1.0)), (1.5, 2.0, 3.0, 4.0));
    }

    #[test]
    fn profiles_are_checked_over_the_whole_tendon_naming_key_and_z() {
        // The gaussian's minimum 1 - 1.2 at its centre Z = 0.3.
        let e =
            parse_one("stiffness = { shape = \"gaussian\", location = 0.3, depth = 1.2, width = 0.1 }").unwrap_err();
        assert_eq!(e.key, "[heterogeneity] stiffness");
        assert!(e.message.contains("at Z = 0.3") && e.message.contains("(0, 1e12]"), "{e}");
        // Above 1e12 (module constant MULTIPLIER), in the shortest form; a gaussian narrower than 1e-6.
        let e = parse_one("stiffness = 1e300").unwrap_err();
        assert!(e.message.starts_with("is 1e300 at Z = 0: a multiplier must stay in (0, 1e12]"), "{e}");
        assert!(parse_one("permeability = 1e12").is_ok());
        let e =
            parse_one("stiffness = { shape = \"gaussian\", location = 0.5, depth = 0.3, width = 1e-300 }").unwrap_err();
        assert_eq!(
            (e.key.as_str(), e.message.as_str()),
            ("[heterogeneity] stiffness", "width: 1e-300 is not allowed: must be at least 1e-6")
        );
        // A centre outside the tendon: the nearer end is the minimum (1 - 1.2 exp(-0.5) > 0 there).
        assert!(parse_one("stiffness = { shape = \"gaussian\", location = 1.1, depth = 1.2, width = 0.1 }").is_ok());
        let e = parse_one("c_f = { shape = \"linear\", at_0 = 0.7, at_1 = 1.2 }").unwrap_err();
        assert!(e.message.contains("at Z = 1") && e.message.contains("(0, 1]"), "{e}");
        let e = parse_one("theta_0 = 1.6").unwrap_err();
        assert!(e.key.ends_with("theta_0") && e.message.contains("pi/2"), "{e}");
        let e = parse_one("permeability = { shape = \"gaussian\", location = 0.5, depth = 0.5 }").unwrap_err();
        assert!(e.message.contains("width: missing"), "{e}");
        let e = parse_one("permeability = { shape = \"linear\", at_0 = 1, at_1 = 1, depth = 2 }").unwrap_err();
        assert!(e.message.contains("depth: not used by shape \"linear\""), "{e}");
        let e = parse_one("permeability = { shape = \"cosine\" }").unwrap_err();
        assert!(e.message.contains("\"cosine\" is not allowed"), "{e}");
    }

    #[test]
    fn tables_are_sorted_finite_covering_and_in_range() {
        let dir = std::env::temp_dir().join(format!("tendon-profile-{}", std::process::id()));
        std::fs::create_dir_all(&dir).unwrap();
        let check = |body: &str| {
            std::fs::write(dir.join("p.csv"), body).unwrap();
            parse_in("theta_0 = { shape = \"table\", file = \"p.csv\" }", "s.toml", &dir)
        };
        let ok = check("Z,value\n0,0.23\n0.5,0.3\n1,0.36\n").unwrap();
        assert!((ok.theta_0.unwrap().at(0.75) - 0.33).abs() < 1e-15);
        for (body, what) in [
            ("Z,value\n0,0.23\n0.5,0.3\n0.5,0.36\n", "line 4: Z = 0.5"),
            ("Z,value\n0,0.23\n0.9,0.36\n", "cover"),
            ("Z,value\n0,0.23\n1,nan\n", "line 3: Z and value must be finite"),
            ("Z,value\n0,0.23\n0.5,1.7\n1,0.3\n", "at Z = 0.5"),
            ("z,v\n0,0.2\n1,0.3\n", "columns must be Z,value"),
        ] {
            let e = check(body).unwrap_err();
            assert!(e.to_string().contains(what), "{what}: {e}");
        }
        let e = parse_in("c_f = { shape = \"table\", file = \"missing.csv\" }", "s.toml", &dir).unwrap_err();
        assert!(e.message.contains("cannot read missing.csv"));
        std::fs::remove_dir_all(&dir).unwrap();
    }
}
