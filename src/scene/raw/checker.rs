//! Checking values with messages that name the file and the key.

use super::*;
use crate::toml_read::Problem;

pub(crate) const THETA_0_WHY: &str = "below that, the fibril law's crimp terms lose their digits to round-off";

pub(crate) const PHI_0_WHY: &str =
    "below that, the pore space leaves no room to compress and the permeability grows as Phi_0^-3";

/// Errors of one file.
pub(crate) struct Checker<'a> {
    pub(crate) file: &'a str,
}

impl Checker<'_> {
    pub(crate) fn err(&self, key: &str, message: impl Into<String>) -> SceneError {
        SceneError { file: self.file.to_string(), key: key.to_string(), message: message.into() }
    }

    /// A number that must lie in a range; `range` says which, in the message's words.
    pub(crate) fn check(&self, key: &str, value: f64, ok: bool, range: &str) -> Result<f64, SceneError> {
        if value.is_finite() && ok {
            Ok(value)
        } else {
            Err(self.err(key, format!("{} is not allowed: must be {range}", number(value))))
        }
    }

    /// A reading error as one line: the file and its line, the key, the problem.
    pub(crate) fn located(&self, e: crate::toml_read::Error) -> SceneError {
        let file = e.line.map_or(self.file.to_string(), |line| format!("{}:{line}", self.file));
        SceneError { file, key: e.path.to_string(), message: e.problem.to_string() }
    }

    /// A section of the scenario as `T`, type errors naming the key and its line.
    pub(crate) fn read<T: serde::de::DeserializeOwned>(&self, node: &Node) -> Result<T, SceneError> {
        node.read().map_err(|e| self.located(e))
    }

    pub(crate) fn time(&self, key: &str, value: f64) -> Result<f64, SceneError> {
        self.check(key, value, value > 0.0, "a positive time")
    }

    /// The material of a section, and a broken fraction's profile along Z if it was given as one.
    pub(super) fn material(
        &self,
        node: Option<&Node>,
        base: Option<&Material>,
        section: &str,
    ) -> Result<(Material, Option<Profile>), SceneError> {
        let key = |k: &str| format!("[{section}] {k}");
        let raw = self.raw_material(node)?;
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
        let permeability_law = raw.permeability.or(base.map(|b| b.permeability_law)).unwrap_or_default();
        let permeability = match permeability_law {
            PermeabilityLaw::Constant => Permeability::Constant,
            PermeabilityLaw::ConstantMobility => Permeability::ConstantMobility,
            PermeabilityLaw::KozenyCarman => Permeability::KozenyCarman { phi_0 },
        };
        let fibrils = super::fibrils::Raw {
            recruitment: node.and_then(|n| n.get("recruitment")),
            breaking: node.and_then(|n| n.get("breaking")),
            crimped_stiffness: raw.crimped_stiffness,
            dir: Path::new(self.file).parent().unwrap_or(Path::new("")),
        };
        let (fibrils, broken_along_z) =
            super::fibrils::parse(&fibrils, base.map(|b| &b.fibrils), section, self.file, theta_0)?;
        let material = Material {
            e_f_gpa: e_f,
            e_m: e_m / e_f,
            e_t: e_t / e_f,
            law_parameters: LawParameters::default(),
            c_f,
            theta_0,
            nu,
            phi_0,
            permeability,
            permeability_law,
            fibrils,
        };
        let law_parameters = self.law_parameters(node, base, &material, section)?;
        Ok((Material { law_parameters, ..material }, broken_along_z))
    }

    /// A section's material keys but the law parameters, as written.
    pub(super) fn raw_material(&self, node: Option<&Node>) -> Result<RawMaterial, SceneError> {
        let Some(node) = node else { return Ok(RawMaterial::default()) };
        let keys: Vec<&str> = law_parameters().map(|p| p.key).collect();
        node.without(&keys).read().map_err(|mut e| {
            // The keys the section takes include the law parameters, read apart.
            if let Problem::UnknownField { allowed, .. } = &mut e.problem {
                *allowed = material_keys(allowed);
            }
            self.located(e)
        })
    }

    /// The registered law parameters of a section: as given (checked, in kept units), else as the
    /// base material has them, else their defaults for `material`.
    fn law_parameters(
        &self,
        node: Option<&Node>,
        base: Option<&Material>,
        material: &Material,
        section: &str,
    ) -> Result<LawParameters, SceneError> {
        let mut values = LawParameters::default();
        for p in law_parameters() {
            let scale = if p.modulus { material.e_f_gpa } else { 1.0 };
            match node.and_then(|n| n.get(p.key)) {
                Some(written) => {
                    let key = format!("[{section}] {}", p.key);
                    let v: f64 = self.read(written)?;
                    let v = self.check(&key, v, (p.allowed.0)(v), p.allowed.1)?;
                    values.set(p, v / scale, true);
                }
                None => match base {
                    Some(b) => {
                        let base_scale = if p.modulus { b.e_f_gpa } else { 1.0 };
                        values.set(p, b.law_parameters.value(p, b) * base_scale / scale, b.law_parameters.given(p));
                    }
                    None => values.set(p, (p.default)(material), false),
                },
            }
        }
        Ok(values)
    }
}

/// `fixed`, the keys of a material's serde struct, and the law parameters' keys: what a material
/// section takes, as a message lists it (made once, and kept for the process's life).
fn material_keys(fixed: &'static [&'static str]) -> &'static [&'static str] {
    static KEYS: std::sync::OnceLock<&'static [&'static str]> = std::sync::OnceLock::new();
    KEYS.get_or_init(|| {
        let mut keys: Vec<&'static str> = fixed.to_vec();
        keys.extend(law_parameters().map(|p| p.key));
        Box::leak(keys.into_boxed_slice())
    })
}

/// A number as a user would write it: 1e-300, not three hundred zeros.
pub fn number(value: f64) -> String {
    if value != 0.0 && value.is_finite() && !(1e-4..1e15).contains(&value.abs()) {
        format!("{value:e}")
    } else {
        value.to_string()
    }
}

pub(crate) fn check_cells(cells: i64, c: &Checker, key: &str) -> Result<usize, SceneError> {
    if cells < 2 {
        return Err(c.err(key, format!("{cells} is not allowed: must be an integer >= 2")));
    }
    Ok(cells as usize)
}
