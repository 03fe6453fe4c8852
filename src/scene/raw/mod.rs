//! The scenario file as written (serde over the tree of `toml_read`, which names the key and its
//! line), and its validation into a [`Scene`]: the sections' checks (`sections`) and the checker
//! that names file and key (`checker`).

use super::*;

mod checker;
mod sections;

use crate::toml_read::Node;
pub use checker::number;
pub(crate) use checker::Checker;
use checker::*;
use sections::*;
use serde::de::IgnoredAny;
use serde::Deserialize;

#[derive(Deserialize)]
#[serde(deny_unknown_fields)]
struct RawScene {
    models: Option<Vec<String>>,
    /// Read from the tree apart from its law parameters (`material`).
    #[serde(rename = "material")]
    _material: Option<IgnoredAny>,
    /// Profiles, read by `heterogeneity::parse`.
    #[serde(rename = "heterogeneity")]
    _heterogeneity: Option<IgnoredAny>,
    /// Read from the tree by its kind (`load::parse`).
    #[serde(rename = "load")]
    _load: Option<IgnoredAny>,
    #[serde(default)]
    mesh: RawMesh,
    #[serde(default)]
    solver: RawSolver,
    #[serde(default)]
    output: RawOutput,
    /// The figures' section: read by the layer that draws them (`scenario::Scenario`), accepted
    /// here so that a scene can be read from a whole scenario file.
    #[serde(rename = "plot")]
    _plot: Option<IgnoredAny>,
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
    c_f: Option<f64>,
    theta_0: Option<f64>,
    nu: Option<f64>,
    #[serde(rename = "Phi_0")]
    phi_0: Option<f64>,
    permeability: Option<PermeabilityLaw>,
    crimped_stiffness: Option<f64>,
    /// Read by `fibrils::parse` (its keys are the distribution's).
    #[serde(rename = "recruitment")]
    _recruitment: Option<IgnoredAny>,
    /// Read by `fibrils::parse`.
    #[serde(rename = "breaking")]
    _breaking: Option<IgnoredAny>,
}

#[derive(Deserialize, Default)]
#[serde(deny_unknown_fields)]
struct RawMesh {
    cells: Option<i64>,
}

#[derive(Deserialize, Default)]
#[serde(deny_unknown_fields)]
struct RawSolver {
    method: Option<Method>,
    jacobian: Option<JacobianKind>,
    kernels: Option<Kernels>,
    rtol: Option<f64>,
    atol: Option<f64>,
    max_order: Option<i64>,
    max_steps: Option<i64>,
    initial_step: Option<f64>,
    max_step: Option<f64>,
    jacobian_every: Option<i64>,
    delta_cj: Option<f64>,
    sensitivity_error_control: Option<bool>,
    target: Option<f64>,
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
    #[serde(default)]
    sensitivities: Vec<String>,
}

#[derive(Deserialize)]
#[serde(deny_unknown_fields)]
struct RawLaws {
    phi_min: Option<f64>,
    phi_max: Option<f64>,
    points: Option<i64>,
    /// Each a label, a model and a material: read from the tree (`sections::laws`).
    #[serde(rename = "sets")]
    _sets: Vec<IgnoredAny>,
}

/// A law set's own keys; the rest of its table is a [`RawMaterial`].
#[derive(Deserialize)]
struct RawLawSet {
    label: String,
    model: String,
}

pub const DEFAULT_CELLS: usize = 400;

/// The least crimp angle: the FIB law divides 1 - cos^3 theta_0 by sin^2 theta_0, and below this
/// both lose their digits to round-off (theta_0 = 0, straight fibrils, is a law with a kink at J = 1).
pub const MIN_THETA_0: f64 = 1e-3;

/// The least reference porosity: J must stay above 1 - Phi_0, and the Kozeny-Carman permeability
/// (phi/Phi_0 + 1)^3 grows as Phi_0^-3, so a vanishing pore space makes the problem degenerate.
pub const MIN_PHI_0: f64 = 1e-3;

pub(super) fn parse(text: &str, file: &str, name: &str, overrides: &Overrides) -> Result<Scene, SceneError> {
    let c = Checker { file };
    let root = crate::toml_read::parse(text).map_err(|e| c.located(e))?;
    let raw: RawScene = c.read(&root)?;
    let (material, broken_along_z) = c.material(root.get("material"), None, "material")?;
    let dir = Path::new(file).parent().unwrap_or(Path::new(""));
    let mut heterogeneity = heterogeneity::parse(&c, root.get("heterogeneity"), dir)?;

    heterogeneity.broken = broken_along_z;

    let models = models(&c, &raw)?;

    check_fibrils_used(&c, root.get("material"), &material, &models)?;
    let load = match root.get("load") {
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

    let mut solver = solver(&c, &raw.solver, overrides)?;
    solver.target = target(&c, &raw.solver, raw.mesh.cells.is_some(), overrides)?;

    let t_end = load.as_ref().map_or(0.0, |l| l.t_end());
    let output = output(&c, &raw.output, t_end, &models, &material)?;

    let laws = laws(&c, &raw.laws, root.get("laws"), &material)?;

    let scene = Scene {
        name: name.to_string(),
        source: text.to_string(),
        file: file.to_string(),
        overrides: overrides.clone(),
        models,
        material,
        heterogeneity,
        load,
        cells,
        solver,
        output,
        laws,
    };
    super::checks::check(&scene, &root, file)?;
    Ok(scene)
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
        let o = Overrides { method: Some(Method::Cvode), ..Default::default() };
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
