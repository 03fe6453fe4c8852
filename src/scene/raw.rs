//! The scenario file as written (serde), and its validation into a [`Scene`].

use super::*;
use serde::Deserialize;

#[derive(Deserialize)]
#[serde(deny_unknown_fields)]
struct RawScene {
    models: Option<Vec<String>>,
    #[serde(default)]
    material: RawMaterial,
    #[serde(default)]
    heterogeneity: heterogeneity::RawHeterogeneity,
    load: Option<super::load::RawLoad>,
    #[serde(default)]
    mesh: RawMesh,
    #[serde(default)]
    solver: RawSolver,
    #[serde(default)]
    output: RawOutput,
    /// The figures' section: read by the layer that draws them (`scenario::Scenario`), accepted
    /// here so that a scene can be read from a whole scenario file.
    #[serde(rename = "plot")]
    _plot: Option<serde::de::IgnoredAny>,
    laws: Option<RawLaws>,
}

/// Moduli in GPa; defaults are the paper's base parameters (section 2.6).
#[derive(Deserialize, Default, Clone)]
#[serde(deny_unknown_fields)]
struct RawMaterial {
    #[serde(rename = "E_f")]
    e_f: Option<f64>,
    #[serde(rename = "E_m")]
    e_m: Option<f64>,
    #[serde(rename = "E_T")]
    e_t: Option<f64>,
    #[serde(rename = "M")]
    m: Option<f64>,
    c_f: Option<f64>,
    theta_0: Option<f64>,
    nu: Option<f64>,
    #[serde(rename = "Phi_0")]
    phi_0: Option<f64>,
    permeability: Option<String>,
    crimped_stiffness: Option<f64>,
    recruitment: Option<toml::Table>,
    breaking: Option<toml::Table>,
}

#[derive(Deserialize, Default)]
#[serde(deny_unknown_fields)]
struct RawMesh {
    cells: Option<i64>,
}

#[derive(Deserialize, Default)]
#[serde(deny_unknown_fields)]
struct RawSolver {
    method: Option<String>,
    jacobian: Option<String>,
    kernels: Option<String>,
    rtol: Option<f64>,
    atol: Option<f64>,
    max_order: Option<i64>,
    max_steps: Option<i64>,
    initial_step: Option<f64>,
    max_step: Option<f64>,
    jacobian_every: Option<i64>,
    delta_cj: Option<f64>,
}

#[derive(Deserialize, Default)]
#[serde(deny_unknown_fields)]
struct RawOutput {
    times: Option<Vec<f64>>,
    #[serde(default)]
    fields: Vec<String>,
    #[serde(default)]
    probes: Vec<f64>,
    probe_fields: Option<Vec<String>>,
    #[serde(default)]
    averages: bool,
    #[serde(default)]
    steps: bool,
    #[serde(default)]
    boundary: bool,
}

#[derive(Deserialize)]
#[serde(deny_unknown_fields)]
struct RawLaws {
    phi_min: Option<f64>,
    phi_max: Option<f64>,
    points: Option<i64>,
    sets: Vec<RawLawSet>,
}

#[derive(Deserialize)]
#[serde(deny_unknown_fields)]
struct RawLawSet {
    label: String,
    model: String,
    #[serde(flatten)]
    material: RawMaterial,
}

pub const DEFAULT_CELLS: usize = 400;
pub const DEFAULT_RTOL: f64 = 1e-6;
pub const DEFAULT_ATOL: f64 = 1e-9;
pub const DEFAULT_MAX_STEPS: u64 = 1_000_000;
/// CVODE's Jacobian age limit in steps. The tridiagonal Jacobian costs about what a right-hand side
/// does, and a fresh one keeps Newton converging at the FIB front: against SUNDIALS' 20/51 the
/// figure 6b scene takes a third fewer steps and half the evaluations (docs/performance.md, *Solver settings*).
pub const DEFAULT_JACOBIAN_EVERY: u32 = 3;
/// IDA's c_j change that triggers a new Jacobian, for the same reason (SUNDIALS' default is 0.25).
pub const DEFAULT_DELTA_CJ: f64 = 0.01;

/// The least crimp angle: the FIB law divides 1 - cos^3 theta_0 by sin^2 theta_0, and below this
/// both lose their digits to round-off (theta_0 = 0, straight fibrils, is a law with a kink at J = 1).
pub const MIN_THETA_0: f64 = 1e-3;
const THETA_0_WHY: &str = "below that, the fibril law's crimp terms lose their digits to round-off";
/// The least reference porosity: J must stay above 1 - Phi_0, and the Kozeny-Carman permeability
/// (phi/Phi_0 + 1)^3 grows as Phi_0^-3, so a vanishing pore space makes the problem degenerate.
pub const MIN_PHI_0: f64 = 1e-3;
const PHI_0_WHY: &str = "below that, the pore space leaves no room to compress and the permeability grows as Phi_0^-3";

/// Errors of one file.
pub(super) struct Checker<'a> {
    pub(super) file: &'a str,
    /// The file's text, to find the line of a key in a section read as a plain table.
    pub(super) text: &'a str,
}

impl Checker<'_> {
    pub(super) fn err(&self, key: &str, message: impl Into<String>) -> SceneError {
        SceneError { file: self.file.to_string(), key: key.to_string(), message: message.into() }
    }

    /// A number that must lie in a range; `range` says which, in the message's words.
    pub(super) fn check(&self, key: &str, value: f64, ok: bool, range: &str) -> Result<f64, SceneError> {
        if value.is_finite() && ok {
            Ok(value)
        } else {
            Err(self.err(key, format!("{} is not allowed: must be {range}", number(value))))
        }
    }

    /// `value` (a section of the scenario at `section`, a TOML path) as `T`, with type errors in
    /// the scenario's words.
    pub(super) fn typed<T: serde::de::DeserializeOwned>(
        &self,
        value: toml::Value,
        section: &str,
    ) -> Result<T, SceneError> {
        serde_path_to_error::deserialize(value).map_err(|e| {
            let mut error = toml_error("", self.file, &e);
            error.key = match error.key.strip_prefix('[') {
                Some(inner) => format!("[{section}.{inner}"),
                None => format!("[{section}] {}", error.key),
            };
            if let Some(line) = key_line(self.text, &error.key) {
                error.file = format!("{}:{line}", self.file);
            }
            error
        })
    }

    pub(super) fn time(&self, key: &str, value: f64) -> Result<f64, SceneError> {
        self.check(key, value, value > 0.0, "a positive time")
    }

    /// The material of a section, and a broken fraction's profile along Z if it was given as one.
    fn material(
        &self,
        raw: &RawMaterial,
        base: Option<&Material>,
        section: &str,
    ) -> Result<(Material, Option<Profile>), SceneError> {
        let key = |k: &str| format!("[{section}] {k}");
        let e_f = self.check(
            &key("E_f"),
            raw.e_f.or(base.map(|b| b.e_f_gpa)).unwrap_or(2.8),
            raw.e_f.is_none_or(|v| v > 0.0),
            "a positive modulus in GPa",
        )?;
        let default_e_m = base.map_or(0.01 * e_f, |b| b.e_m * b.e_f_gpa);
        let e_m = raw.e_m.unwrap_or(default_e_m);
        self.check(&key("E_m"), e_m, e_m > 0.0, "a positive modulus in GPa")?;
        let c_f = raw.c_f.or(base.map(|b| b.c_f)).unwrap_or(0.64);
        self.check(&key("c_f"), c_f, (0.0..=1.0).contains(&c_f), "in [0, 1]")?;
        let theta_0 = raw.theta_0.or(base.map(|b| b.theta_0)).unwrap_or(0.29);
        self.check(
            &key("theta_0"),
            theta_0,
            (MIN_THETA_0..std::f64::consts::FRAC_PI_2).contains(&theta_0),
            &format!("in [{MIN_THETA_0}, pi/2) radians ({THETA_0_WHY})"),
        )?;
        let nu = raw.nu.or(base.map(|b| b.nu)).unwrap_or(0.3);
        self.check(&key("nu"), nu, (0.0..0.5).contains(&nu), "in [0, 0.5)")?;
        let phi_0 = raw.phi_0.or(base.map(|b| b.phi_0)).unwrap_or(0.55);
        self.check(
            &key("Phi_0"),
            phi_0,
            (MIN_PHI_0..1.0).contains(&phi_0),
            &format!("in [{MIN_PHI_0}, 1) ({PHI_0_WHY})"),
        )?;
        // E_T follows the set's own c_f and E_m unless given (a base's explicit E_T is not inherited
        // by a set that changes c_f or E_m, to keep E_T = c_f E_f + (1 - c_f) E_m consistent).
        let e_t = match raw.e_t {
            Some(v) => self.check(&key("E_T"), v, v > 0.0, "a positive modulus in GPa")?,
            None if raw.c_f.is_none() && raw.e_m.is_none() && base.is_some() => base.map_or(0.0, |b| b.e_t * b.e_f_gpa),
            None => c_f * e_f + (1.0 - c_f) * e_m,
        };
        // The neo law's modulus; by default E_T, so that neo and NH start with the same stiffness.
        let m = match raw.m {
            Some(v) => self.check(&key("M"), v, v > 0.0, "a positive modulus in GPa")?,
            None => base.map_or(e_t, |b| b.m * b.e_f_gpa),
        };
        let permeability_name = match raw.permeability.as_deref().or(base.map(|b| b.permeability_name)) {
            None | Some("kozeny-carman") => "kozeny-carman",
            Some("constant") => "constant",
            Some("constant-mobility") => "constant-mobility",
            Some(other) => {
                return Err(self.err(
                    &key("permeability"),
                    format!(
                        "\"{other}\" is not allowed: must be \"kozeny-carman\", \"constant\" or \"constant-mobility\""
                    ),
                ))
            }
        };
        let permeability = match permeability_name {
            "constant" => Permeability::Constant,
            "constant-mobility" => Permeability::ConstantMobility,
            _ => Permeability::KozenyCarman { phi_0 },
        };
        let fibrils = super::fibrils::Raw {
            recruitment: raw.recruitment.as_ref(),
            breaking: raw.breaking.as_ref(),
            crimped_stiffness: raw.crimped_stiffness,
            dir: Path::new(self.file).parent().unwrap_or(Path::new("")),
        };
        let (fibrils, broken_along_z) =
            super::fibrils::parse(&fibrils, base.map(|b| &b.fibrils), section, self.file, theta_0)?;
        let material = Material {
            e_f_gpa: e_f,
            e_m: e_m / e_f,
            e_t: e_t / e_f,
            m: m / e_f,
            c_f,
            theta_0,
            nu,
            phi_0,
            permeability,
            permeability_name,
            fibrils,
        };
        Ok((material, broken_along_z))
    }
}

/// The FIB parameters' profiles need a law with fibrils; and every cell of a heterogeneous tendon
/// must reach the loads with its own parameters (at steady state s'(phi_i; Z_i) = s*).
fn check_heterogeneity(
    c: &Checker,
    heterogeneity: &Heterogeneity,
    material: &Material,
    models: &[Model],
    load: Option<&LoadHistory>,
    cells: usize,
) -> Result<(), SceneError> {
    if heterogeneity.is_uniform() || models.is_empty() {
        return Ok(());
    }
    for (key, given) in [("c_f", heterogeneity.c_f.is_some()), ("theta_0", heterogeneity.theta_0.is_some())] {
        if given && !models.iter().any(|m| m.has_fibrils(material)) {
            let names: Vec<&str> = models.iter().map(|m| m.name()).collect();
            return Err(c.err(
                &format!("[heterogeneity] {key}"),
                format!("only laws with fibrils have {key}, and none of the models ({}) has", names.join(", ")),
            ));
        }
    }
    let Some(load) = load else { return Ok(()) };
    let (lo, hi) = load.range();
    let h = 1.0 / cells as f64;
    for &model in models {
        for z in std::iter::once(0.0).chain((0..cells).map(|i| (i as f64 + 0.5) * h)) {
            for s in [lo, hi] {
                let e_f = material.e_f_gpa;
                match invert_stress(heterogeneity.law_at(model, material, z).as_ref(), s) {
                    Ok(phi) if phi > -material.phi_0 => {}
                    Ok(phi) => {
                        return Err(c.err(
                            "[heterogeneity]",
                            format!(
                                "the {} law at Z = {z} needs phi = {phi:.4} for s* = {:e} GPa, below -Phi_0 = {} (negative porosity)",
                                model.name(),
                                s * e_f,
                                -material.phi_0
                            ),
                        ))
                    }
                    Err(e) => return Err(c.err("[heterogeneity]", format!("at Z = {z}: {e}"))),
                }
            }
        }
    }
    Ok(())
}

/// A number as a user would write it: 1e-300, not three hundred zeros.
fn number(value: f64) -> String {
    if value != 0.0 && value.is_finite() && !(1e-4..1e15).contains(&value.abs()) {
        format!("{value:e}")
    } else {
        value.to_string()
    }
}

fn check_cells(cells: i64, c: &Checker, key: &str) -> Result<usize, SceneError> {
    if cells < 2 {
        return Err(c.err(key, format!("{cells} is not allowed: must be an integer >= 2")));
    }
    Ok(cells as usize)
}

/// The named quantities, each once, and each one that at least one of the models has: a quantity
/// no model can give would silently write nothing.
fn quantities(
    names: &[String],
    key: &str,
    c: &Checker,
    models: &[Model],
    material: &Material,
) -> Result<Vec<Quantity>, SceneError> {
    let mut quantities = Vec::with_capacity(names.len());
    for n in names {
        let q = Quantity::parse(n).ok_or_else(|| {
            let all: Vec<&str> = Quantity::ALL.iter().map(|q| q.name()).collect();
            c.err(key, format!("\"{n}\" is not allowed: must be one of {}", all.join(", ")))
        })?;
        if quantities.contains(&q) {
            return Err(c.err(key, format!("\"{n}\" is listed twice")));
        }
        if q.needs_fibrils() && !models.is_empty() && !models.iter().any(|m| m.has_fibrils(material)) {
            let names: Vec<&str> = models.iter().map(|m| m.name()).collect();
            return Err(c.err(
                key,
                format!(
                    "\"{n}\" is not a quantity of the {} model{}: only laws with fibrils have it",
                    names.join(" and "),
                    if names.len() > 1 { "s" } else { "" }
                ),
            ));
        }
        quantities.push(q);
    }
    Ok(quantities)
}

/// A toml or serde diagnostic as one line in the scenario's words: the line, the key, what was
/// expected and what was found (`[mesh] cells: expected a positive integer, found the string "fifty"`).
fn toml_error(text: &str, file: &str, e: &serde_path_to_error::Error<toml::de::Error>) -> SceneError {
    let inner = e.inner();
    // Counted in bytes: a span need not fall on a character boundary of the text.
    let line = inner
        .span()
        .filter(|_| !text.is_empty())
        .map(|s| text.as_bytes()[..s.start.min(text.len())].iter().filter(|&&b| b == b'\n').count() + 1);
    let file = line.map_or(file.to_string(), |l| format!("{file}:{l}"));
    let message = inner.message().replace('\n', " ");
    let message = message.trim();
    let mut key = key_of(e.path(), None);
    let message = if let Some((found, expected)) = type_mismatch(message) {
        format!("expected {}, found {}", expected_words(expected), found_words(found))
    } else if let Some(field) = quoted_after(message, "missing field ") {
        key = key_of(e.path(), Some(field));
        "missing".to_string()
    } else if let Some(field) = quoted_after(message, "unknown field ") {
        // The path ends at the unknown key already, except in flattened tables.
        let at_field =
            matches!(e.path().iter().next_back(), Some(serde_path_to_error::Segment::Map { key }) if key == field);
        if !at_field {
            key = key_of(e.path(), Some(field));
        }
        let allowed = message.split_once(", expected ").map_or(String::new(), |(_, rest)| {
            format!(": allowed here: {}", rest.trim_start_matches("one of ").replace('`', ""))
        });
        format!("unknown key{allowed}")
    } else {
        message.to_string()
    };
    SceneError { file, key, message }
}

/// The line of `[section] key` (or `[section[n]] key`, the n-th `[[section]]`) in `text`, by scanning
/// the section's lines: a section read as a plain table has lost the spans toml gives serde.
fn key_line(text: &str, key: &str) -> Option<usize> {
    let (section, leaf) = key.strip_prefix('[')?.split_once("] ")?;
    let leaf = leaf.split('[').next()?;
    let (header, nth) = match section.split_once('[') {
        Some((name, index)) => (format!("[[{name}]]"), index.trim_end_matches(']').parse().ok()?),
        None => (format!("[{section}]"), 0),
    };
    let (mut occurrence, mut inside) = (0, false);
    for (i, line) in text.lines().enumerate() {
        let line = line.split('#').next().unwrap_or_default().trim();
        if line.starts_with('[') {
            inside = line == header && occurrence == nth;
            occurrence += usize::from(line == header);
        } else if inside && line.split('=').next().map(str::trim) == Some(leaf) {
            return Some(i + 1);
        }
    }
    None
}

/// `[section] key` from a serde path such as `laws.sets[1].E_m` (`[laws.sets[1]] E_m`), with `leaf`
/// appended when given.
fn key_of(path: &serde_path_to_error::Path, leaf: Option<&str>) -> String {
    use serde_path_to_error::Segment;
    let mut parts: Vec<String> = Vec::new();
    for segment in path.iter() {
        match segment {
            Segment::Map { key } => parts.push(key.clone()),
            Segment::Seq { index } => match parts.last_mut() {
                Some(last) => last.push_str(&format!("[{index}]")),
                None => parts.push(format!("[{index}]")),
            },
            Segment::Enum { .. } | Segment::Unknown => {}
        }
    }
    parts.extend(leaf.map(str::to_string));
    match parts.split_last() {
        None => String::new(),
        Some((leaf, [])) => leaf.clone(),
        Some((leaf, section)) => format!("[{}] {leaf}", section.join(".")),
    }
}

/// (found, expected) of serde's "invalid type: string \"x\", expected f64" (or "invalid value").
fn type_mismatch(message: &str) -> Option<(&str, &str)> {
    let rest = message.strip_prefix("invalid type: ").or_else(|| message.strip_prefix("invalid value: "))?;
    rest.rsplit_once(", expected ")
}

/// The name in backquotes after `prefix`.
fn quoted_after<'a>(message: &'a str, prefix: &str) -> Option<&'a str> {
    message.strip_prefix(prefix)?.strip_prefix('`')?.split('`').next()
}

/// Serde's name of the expected Rust type, in the scenario's words. Every integer key of a
/// scenario is a positive count or order.
fn expected_words(expected: &str) -> String {
    match expected {
        "i64" | "u64" | "u32" | "usize" => "a positive integer".into(),
        "f64" => "a number".into(),
        "a sequence" => "a list".into(),
        "a boolean" => "true or false".into(),
        "a map" => "a table".into(),
        other if other.starts_with("struct ") => "a table".into(),
        other => other.into(),
    }
}

/// Serde's description of the value found, in the scenario's words.
fn found_words(found: &str) -> String {
    let value = |prefix: &str| found.strip_prefix(prefix).map(|v| v.trim_matches('`').to_string());
    if let Some(v) = value("string ") {
        format!("the string {v}")
    } else if let Some(v) = value("integer ") {
        format!("the integer {v}")
    } else if let Some(v) = value("floating point ") {
        format!("the number {v}")
    } else if let Some(v) = value("boolean ") {
        v
    } else {
        match found {
            "sequence" => "a list".into(),
            "map" => "a table".into(),
            other => other.into(),
        }
    }
}

/// `models`: the list, each model once (empty only in a scene that tabulates laws).
fn models(c: &Checker, raw: &RawScene) -> Result<Vec<Model>, SceneError> {
    Ok(match &raw.models {
        None if raw.laws.is_some() => Vec::new(),
        None => return Err(c.err("models", "missing: list the models to run, e.g. models = [\"FIB\", \"NH\"]")),
        Some(list) if list.is_empty() && raw.laws.is_none() => {
            return Err(c.err("models", format!("empty: list at least one of {}", Model::choices())))
        }
        Some(list) => {
            let mut models = Vec::new();
            for m in list {
                let model = Model::parse(m)
                    .ok_or_else(|| c.err("models", format!("\"{m}\" is not allowed: must be {}", Model::choices())))?;
                if models.contains(&model) {
                    return Err(c.err("models", format!("\"{m}\" is listed twice")));
                }
                models.push(model);
            }
            models
        }
    })
}

/// Fibril keys that no model uses would be silently ignored.
fn check_fibrils_used(c: &Checker, raw: &RawMaterial, material: &Material, models: &[Model]) -> Result<(), SceneError> {
    if material.fibrils == Default::default() || models.is_empty() || models.iter().any(|m| m.has_fibrils(material)) {
        return Ok(());
    }
    let given = [("recruitment", raw.recruitment.is_some()), ("breaking", raw.breaking.is_some())];
    let key = given
        .iter()
        .find(|g| g.1)
        .map_or("[material] crimped_stiffness".to_string(), |g| format!("[material.{}]", g.0));
    Err(c.err(&key, "not used: only the FIB model has fibrils, and it is not in models"))
}

/// Every stress the load applies is reached by each model's law at a non-negative porosity.
fn check_reachable(c: &Checker, load: &LoadHistory, models: &[Model], material: &Material) -> Result<(), SceneError> {
    // Each stress the load applies, with the section that applies it: a protocol names its phase.
    let applied = load.applied_stresses();
    for &model in models {
        let law = model.law(material);
        for (section, s) in &applied {
            match invert_stress(law.as_ref(), *s) {
                // J must stay above 1 - Phi_0: the porosity cannot become negative.
                Ok(phi) if phi > -material.phi_0 => {}
                Ok(phi) => {
                    return Err(c.err(
                        section,
                        format!(
                            "the {} law needs phi = {phi:.4} for s* = {:e} GPa, below -Phi_0 = {} (negative porosity)",
                            model.name(),
                            s * material.e_f_gpa,
                            -material.phi_0
                        ),
                    ))
                }
                Err(e) => return Err(c.err(section, e.to_string())),
            }
        }
    }
    Ok(())
}

/// `[solver]`, with the command line's overrides; each method's own options only.
fn solver(c: &Checker, s: &RawSolver, overrides: &Overrides) -> Result<Solver, SceneError> {
    let positive = |key: &str, v: f64| c.check(key, v, v > 0.0, "a positive number");
    // A relative tolerance of 1 or more asks for no accuracy at all.
    let fraction = |key: &str, v: f64| c.check(key, v, v > 0.0 && v < 1.0, "a relative tolerance in (0, 1)");
    let rtol = match overrides.rtol {
        Some(v) => fraction("[solver] rtol (from --rtol)", v)?,
        None => fraction("[solver] rtol", s.rtol.unwrap_or(DEFAULT_RTOL))?,
    };
    let atol = match overrides.atol {
        Some(v) => positive("[solver] atol (from --atol)", v)?,
        None => positive("[solver] atol", s.atol.unwrap_or(DEFAULT_ATOL))?,
    };
    let method = match overrides.method.as_deref().or(s.method.as_deref()) {
        None | Some("ida") => Method::Ida,
        Some("cvode") => Method::Cvode,
        Some(other) => {
            return Err(c.err("[solver] method", format!("\"{other}\" is not allowed: must be \"ida\" or \"cvode\"")))
        }
    };
    let jacobian = match overrides.jacobian.as_deref().or(s.jacobian.as_deref()) {
        None | Some("band") => JacobianKind::Band,
        Some("sparse") => JacobianKind::Sparse,
        Some(other) => {
            return Err(
                c.err("[solver] jacobian", format!("\"{other}\" is not allowed: must be \"band\" or \"sparse\""))
            )
        }
    };
    let kernels = match s.kernels.as_deref() {
        None | Some("rust") => Kernels::Rust,
        Some("sundials") => Kernels::Sundials,
        Some(other) => {
            return Err(
                c.err("[solver] kernels", format!("\"{other}\" is not allowed: must be \"rust\" or \"sundials\""))
            )
        }
    };
    let max_order = match s.max_order {
        None => None,
        Some(k) if (1..=5).contains(&k) => Some(k as u32),
        Some(k) => return Err(c.err("[solver] max_order", format!("{k} is not allowed: must be an integer in 1..=5"))),
    };
    let max_steps = match s.max_steps {
        None => DEFAULT_MAX_STEPS,
        Some(k) if k > 0 => k as u64,
        Some(k) => return Err(c.err("[solver] max_steps", format!("{k} is not allowed: must be a positive integer"))),
    };
    let initial_step = s.initial_step.map(|v| positive("[solver] initial_step", v)).transpose()?;
    let max_step = s.max_step.map(|v| positive("[solver] max_step", v)).transpose()?;
    let jacobian_every = match s.jacobian_every {
        None => DEFAULT_JACOBIAN_EVERY,
        Some(k) if (1..=1_000_000).contains(&k) => k as u32,
        Some(k) => {
            return Err(
                c.err("[solver] jacobian_every", format!("{k} is not allowed: must be an integer in 1..=1000000"))
            )
        }
    };
    let delta_cj = match s.delta_cj {
        None => DEFAULT_DELTA_CJ,
        Some(v) => c.check("[solver] delta_cj", v, (0.0..1.0).contains(&v), "a fraction in [0, 1)")?,
    };
    // Each integrator reads only its own options: one given to the other method would be ignored.
    let foreign = match method {
        Method::Ida => s.jacobian_every.map(|_| ("jacobian_every", "a CVODE", "cvode")),
        Method::Cvode => s.delta_cj.map(|_| ("delta_cj", "an IDA", "ida")),
    };
    if let Some((key, owner, name)) = foreign {
        return Err(c.err(
            &format!("[solver] {key}"),
            format!("{owner} option, not used by method \"{}\": remove it or set method = \"{name}\"", method.name()),
        ));
    }
    Ok(Solver {
        method,
        jacobian,
        kernels,
        tolerances: crate::sundials::Tolerances {
            rtol,
            atol,
            max_steps,
            max_order,
            initial_step,
            max_step,
            cvode: crate::sundials::CvodeOptions { jacobian_every: Some(jacobian_every) },
            ida: crate::sundials::IdaOptions { delta_cj: Some(delta_cj) },
        },
    })
}

/// `[output]`: times within the load's span `t_end`, probes in [0, 1], quantities the models have.
fn output(c: &Checker, o: &RawOutput, t_end: f64, models: &[Model], material: &Material) -> Result<Output, SceneError> {
    if let Some(times) = &o.times {
        if times.is_empty() {
            return Err(
                c.err("[output] times", "empty: give output times, or leave the key out to write every internal step")
            );
        }
        if let Some(&t) = times.iter().find(|&&t| !(t.is_finite() && (0.0..=t_end).contains(&t))) {
            return Err(c.err(
                "[output] times",
                format!("{t} is not allowed: times must lie in [0, {t_end}], the load's time span"),
            ));
        }
        if times.windows(2).any(|w| w[1] <= w[0]) {
            return Err(c.err("[output] times", "must be strictly increasing"));
        }
    }
    if let Some(&z) = o.probes.iter().find(|&&z| !(z.is_finite() && (0.0..=1.0).contains(&z))) {
        return Err(c.err("[output] probes", format!("{z} is not allowed: probe positions must lie in [0, 1]")));
    }
    if let Some(z) = o.probes.iter().enumerate().find_map(|(i, z)| o.probes[..i].contains(z).then_some(z)) {
        return Err(c.err("[output] probes", format!("{z} is listed twice")));
    }
    let fields = quantities(&o.fields, "[output] fields", c, models, material)?;
    let probe_fields = match &o.probe_fields {
        Some(names) => quantities(names, "[output] probe_fields", c, models, material)?,
        None => vec![Quantity::Phi],
    };
    let output = Output {
        times: o.times.clone(),
        fields,
        probes: o.probes.clone(),
        probe_fields,
        averages: o.averages,
        steps: o.steps,
        boundary: o.boundary,
        watch_steps: false,
    };
    if !models.is_empty()
        && output.fields.is_empty()
        && output.probes.is_empty()
        && !output.averages
        && !output.steps
        && !output.boundary
    {
        return Err(c.err("[output]", "nothing to write: ask for fields, probes, averages, steps or boundary"));
    }
    Ok(output)
}

/// `[laws]`: the porosity range and the law sets, each material over the scene's.
fn laws(c: &Checker, laws: &Option<RawLaws>, material: &Material) -> Result<Option<Laws>, SceneError> {
    Ok(match laws {
        None => None,
        Some(l) => {
            let phi_min = l.phi_min.unwrap_or(0.0);
            let phi_max = l.phi_max.unwrap_or(0.08);
            c.check("[laws] phi_min", phi_min, phi_min > -1.0, "greater than -1 (J > 0)")?;
            c.check("[laws] phi_max", phi_max, phi_max > phi_min, &format!("greater than phi_min = {phi_min}"))?;
            let points = l.points.unwrap_or(401);
            if points < 2 {
                return Err(c.err("[laws] points", format!("{points} is not allowed: must be an integer >= 2")));
            }
            if l.sets.is_empty() {
                return Err(c.err("[laws] sets", "empty: give at least one [[laws.sets]] with a label and a model"));
            }
            let mut sets = Vec::new();
            for (i, set) in l.sets.iter().enumerate() {
                let section = format!("laws.sets[{i}]");
                let model = Model::parse(&set.model).ok_or_else(|| {
                    c.err(
                        &format!("[{section}] model"),
                        format!("\"{}\" is not allowed: must be {}", set.model, Model::choices()),
                    )
                })?;
                let (set_material, along_z) = c.material(&set.material, Some(material), &section)?;
                if along_z.is_some() {
                    return Err(c.err(
                        &format!("[{section}.breaking] broken.fraction"),
                        "a profile along Z is not allowed in a law set (a law is tabulated at one point): give a number",
                    ));
                }
                sets.push(LawSet { label: set.label.clone(), model, material: set_material });
            }
            Some(Laws { phi_min, phi_max, points: points as usize, sets })
        }
    })
}

pub(super) fn parse(text: &str, file: &str, name: &str, overrides: &Overrides) -> Result<Scene, SceneError> {
    let raw: RawScene =
        serde_path_to_error::deserialize(toml::Deserializer::new(text)).map_err(|e| toml_error(text, file, &e))?;
    let c = Checker { file, text };
    let (material, broken_along_z) = c.material(&raw.material, None, "material")?;
    let mut heterogeneity =
        heterogeneity::parse(&raw.heterogeneity, file, Path::new(file).parent().unwrap_or(Path::new("")))?;

    heterogeneity.broken = broken_along_z;

    let models = models(&c, &raw)?;

    check_fibrils_used(&c, &raw.material, &material, &models)?;
    let load = match &raw.load {
        Some(l) => Some(super::load::parse(&c, l, material.e_f_gpa)?),
        None if !models.is_empty() => {
            return Err(c.err("[load]", "missing: a scene with models needs a [load] section"))
        }
        None => None,
    };
    if let Some(load) = &load {
        check_reachable(&c, load, &models, &material)?;
    }

    let cells = match overrides.cells {
        Some(n) => check_cells(n, &c, "[mesh] cells (from --cells)")?,
        None => check_cells(raw.mesh.cells.unwrap_or(DEFAULT_CELLS as i64), &c, "[mesh] cells")?,
    };
    check_heterogeneity(&c, &heterogeneity, &material, &models, load.as_ref(), cells)?;
    if material.fibrils.failure_strain.is_some() {
        // The muscle end's history follows the applied stress alone (discretisation::history).
        if load.as_ref().is_some_and(|l| l.has_displacement()) {
            return Err(c.err(
                "[material.breaking] failure_strain",
                "not available under an applied displacement: progressive breaking needs a stress-controlled load",
            ));
        }
    }

    let solver = solver(&c, &raw.solver, overrides)?;

    let t_end = load.as_ref().map_or(0.0, |l| l.t_end());
    let output = output(&c, &raw.output, t_end, &models, &material)?;

    let laws = laws(&c, &raw.laws, &material)?;

    Ok(Scene {
        name: name.to_string(),
        source: text.to_string(),
        models,
        material,
        heterogeneity,
        load,
        cells,
        solver,
        output,
        laws,
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    fn parse_str(text: &str) -> Result<Scene, SceneError> {
        parse(text, "test.toml", "test", &Overrides::default())
    }

    const GOOD: &str = r#"
models = ["FIB", "NH"]
[load]
kind = "load-unload"
s_star = 0.069
t1 = 3
t2 = 21
[output]
probes = [1.0]
"#;

    #[test]
    fn defaults_are_the_papers_base_parameters() {
        let s = parse_str(GOOD).unwrap();
        let m = &s.material;
        assert_eq!((m.c_f, m.theta_0, m.nu, m.phi_0, m.e_f_gpa), (0.64, 0.29, 0.3, 0.55, 2.8));
        assert!((m.e_m - 0.01).abs() < 1e-15 && (m.e_t - 0.6436).abs() < 1e-15);
        assert_eq!(s.load.as_ref().and_then(|l| l.load_unload()), Some((0.069 / 2.8, 3.0, 21.0)));
        assert_eq!(s.cells, DEFAULT_CELLS);
    }

    #[test]
    fn overrides_replace_the_file_and_are_validated() {
        let o = Overrides { cells: Some(50), rtol: Some(1e-8), ..Default::default() };
        let s = parse(GOOD, "f", "n", &o).unwrap();
        assert_eq!((s.cells, s.solver.tolerances.rtol), (50, 1e-8));
        let bad = Overrides { cells: Some(1), ..Default::default() };
        let e = parse(GOOD, "f", "n", &bad).unwrap_err();
        assert!(e.key.contains("--cells"), "{e}");
    }

    #[test]
    fn the_jacobian_is_band_or_sparse() {
        assert_eq!(parse_str(GOOD).unwrap().solver.jacobian, JacobianKind::Band);
        let with = |kind: &str| parse_str(&format!("{GOOD}[solver]\njacobian = \"{kind}\"\n"));
        assert_eq!(with("band").unwrap().solver.jacobian, JacobianKind::Band);
        assert_eq!(with("sparse").unwrap().solver.jacobian, JacobianKind::Sparse);
        let e = with("dense").unwrap_err();
        assert_eq!(e.key, "[solver] jacobian");
        assert!(e.to_string().contains(r#""dense" is not allowed: must be "band" or "sparse""#), "{e}");
    }

    #[test]
    fn each_method_refuses_the_others_options_also_from_the_command_line() {
        let ida = parse_str(&format!("{GOOD}[solver]\ndelta_cj = 0.25\n")).unwrap();
        assert_eq!(ida.solver.tolerances.ida.delta_cj, Some(0.25));
        let cvode = parse_str(&format!("{GOOD}[solver]\nmethod = \"cvode\"\njacobian_every = 7\n")).unwrap();
        assert_eq!(cvode.solver.tolerances.cvode.jacobian_every, Some(7));
        let text = format!("{GOOD}[solver]\ndelta_cj = 0.25\n");
        let o = Overrides { method: Some("cvode".into()), ..Default::default() };
        let e = parse(&text, "f", "n", &o).unwrap_err();
        assert_eq!(
            e.to_string(),
            "f: [solver] delta_cj: an IDA option, not used by method \"cvode\": remove it or set method = \"ida\""
        );
        let e = parse_str(&format!("{GOOD}[solver]\njacobian_every = 7\n")).unwrap_err();
        assert_eq!(e.key, "[solver] jacobian_every");
        assert!(e.message.starts_with("a CVODE option, not used by method \"ida\""), "{e}");
    }

    #[test]
    fn kernels_default_to_rust_and_are_validated() {
        assert_eq!(parse_str(GOOD).unwrap().solver.kernels, Kernels::Rust);
        let with = |k: &str| parse_str(&format!("{GOOD}[solver]\nkernels = \"{k}\"\n"));
        assert_eq!(with("sundials").unwrap().solver.kernels, Kernels::Sundials);
        assert_eq!(with("rust").unwrap().solver.kernels, Kernels::Rust);
        let e = with("fortran").unwrap_err();
        assert_eq!(e.key, "[solver] kernels");
        assert!(e.message.contains("\"rust\" or \"sundials\""), "{e}");
    }

    #[test]
    fn heterogeneity_is_validated_against_the_models_and_the_load() {
        let with = |models: &str, section: &str| {
            parse_str(
                &GOOD.replace(r#"models = ["FIB", "NH"]"#, &format!("models = {models}\n[heterogeneity]\n{section}")),
            )
        };
        let s = with(r#"["FIB", "neo"]"#, "c_f = { shape = \"linear\", at_0 = 0.5, at_1 = 0.7 }").unwrap();
        assert!(!s.heterogeneity.is_uniform());
        assert_eq!(s.parameters_at(0.5).c_f, 0.6);
        let e = with(r#"["NH", "neo"]"#, "theta_0 = 0.3").unwrap_err();
        assert_eq!(e.key, "[heterogeneity] theta_0");
        assert!(e.message.contains("none of the models (NH, neo)"), "{e}");
        let e = with(r#"["NH"]"#, "damage = 0.5").unwrap_err();
        assert!(
            e.to_string().contains("[heterogeneity] damage: unknown key: allowed here: stiffness, permeability"),
            "{e}"
        );
        // A soft band that cannot hold the load without negative porosity: named with its Z.
        let text = GOOD.replace("s_star = 0.069", "s_star = -0.3").replace(r#"["FIB", "NH"]"#, r#"["NH"]"#);
        let e = parse_str(&text.replace(
            "[load]",
            "[heterogeneity]\nstiffness = { shape = \"gaussian\", location = 0.5, depth = 0.95, width = 0.05 }\n[load]",
        ))
        .unwrap_err();
        assert!(
            e.key == "[heterogeneity]"
                && e.message.contains("the NH law at Z = 0.4")
                && e.message.contains("negative porosity"),
            "{e}"
        );
        assert!(parse_str(&text).is_ok());
    }
}
