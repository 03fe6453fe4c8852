//! The checks of each section of a scenario, into the scene's typed values.

use super::*;
use crate::scene::Sensitivity;

/// The FIB parameters' profiles need a law with fibrils; and every cell of a heterogeneous tendon
/// must reach the loads with its own parameters (at steady state s'(phi_i; Z_i) = s*).
pub(super) fn check_heterogeneity(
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

/// The named quantities, each once, and each one that at least one of the models has: a quantity
/// no model can give would silently write nothing.
pub(super) fn quantities(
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

/// `models`: the list, each model once (empty only in a scene that tabulates laws).
pub(super) fn models(c: &Checker, raw: &RawScene) -> Result<Vec<Model>, SceneError> {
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
pub(super) fn check_fibrils_used(
    c: &Checker,
    written: Option<&Node>,
    material: &Material,
    models: &[Model],
) -> Result<(), SceneError> {
    if material.fibrils == Default::default() || models.is_empty() || models.iter().any(|m| m.has_fibrils(material)) {
        return Ok(());
    }
    let key = ["recruitment", "breaking"]
        .into_iter()
        .find(|k| written.is_some_and(|m| m.get(k).is_some()))
        .map_or("[material] crimped_stiffness".to_string(), |k| format!("[material.{k}]"));
    Err(c.err(&key, "not used: only the FIB model has fibrils, and it is not in models"))
}

/// Every stress the load applies is reached by each model's law at a non-negative porosity.
pub(super) fn check_reachable(
    c: &Checker,
    load: &LoadHistory,
    models: &[Model],
    material: &Material,
) -> Result<(), SceneError> {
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
pub(super) fn solver(c: &Checker, s: &RawSolver, overrides: &Overrides) -> Result<Solver, SceneError> {
    let positive = |key: &str, v: f64| c.check(key, v, v > 0.0, "a positive number");
    let defaults = crate::sundials::Tolerances::default();
    // A relative tolerance of 1 or more asks for no accuracy at all.
    let fraction = |key: &str, v: f64| c.check(key, v, v > 0.0 && v < 1.0, "a relative tolerance in (0, 1)");
    let rtol = match overrides.rtol {
        Some(v) => fraction("[solver] rtol (from --rtol)", v)?,
        None => fraction("[solver] rtol", s.rtol.unwrap_or(defaults.rtol))?,
    };
    let (atol, atol_key) = match (overrides.atol, s.atol) {
        (Some(v), _) => (positive("[solver] atol (from --atol)", v)?, Some("[solver] atol (from --atol)")),
        (None, Some(v)) => (positive("[solver] atol", v)?, Some("[solver] atol")),
        (None, None) => (defaults.atol, None),
    };
    let method = overrides.method.or(s.method).unwrap_or_default();
    let jacobian = overrides.jacobian.or(s.jacobian).unwrap_or_default();
    let kernels = s.kernels.unwrap_or_default();
    let max_order = match s.max_order {
        None => None,
        Some(k) if (1..=5).contains(&k) => Some(k as u32),
        Some(k) => return Err(c.err("[solver] max_order", format!("{k} is not allowed: must be an integer in 1..=5"))),
    };
    let max_steps = match s.max_steps {
        None => defaults.max_steps,
        Some(k) if k > 0 => k as u64,
        Some(k) => return Err(c.err("[solver] max_steps", format!("{k} is not allowed: must be a positive integer"))),
    };
    let initial_step = s.initial_step.map(|v| positive("[solver] initial_step", v)).transpose()?;
    let max_step = s.max_step.map(|v| positive("[solver] max_step", v)).transpose()?;
    let jacobian_every = match s.jacobian_every {
        None => defaults.cvode.jacobian_every,
        Some(k) if (1..=1_000_000).contains(&k) => Some(k as u32),
        Some(k) => {
            return Err(
                c.err("[solver] jacobian_every", format!("{k} is not allowed: must be an integer in 1..=1000000"))
            )
        }
    };
    let delta_cj = match s.delta_cj {
        None => defaults.ida.delta_cj,
        Some(v) => Some(c.check("[solver] delta_cj", v, (0.0..1.0).contains(&v), "a fraction in [0, 1)")?),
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
        atol_key,
        sensitivity_error_control: s.sensitivity_error_control.unwrap_or(true),
        target: None,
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
            cvode: crate::sundials::CvodeOptions { jacobian_every },
            ida: crate::sundials::IdaOptions { delta_cj },
        },
    })
}

/// `[solver] target` or `--target`, a fraction in (0, 1). The command line's choice wins over the
/// file's: `--target` sets aside the file's cells and rtol, and `--cells` or `--rtol` the file's
/// target (the run is then at the mesh and tolerance given). In the file, a target with cells or rtol
/// would leave one of them unused, and is refused.
pub(super) fn target(
    c: &Checker,
    s: &RawSolver,
    file_cells: bool,
    overrides: &Overrides,
) -> Result<Option<f64>, SceneError> {
    let fraction = |key: &str, v: f64| {
        c.check(key, v, v > 0.0 && v < 1.0, "a fraction in (0, 1) of each output column's range over the run")
    };
    if let Some(v) = overrides.target {
        let key = "[solver] target (from --target)";
        let v = fraction(key, v)?;
        if overrides.cells.is_some() || overrides.rtol.is_some() {
            return Err(c.err(key, "chooses the mesh and rtol: give --target, or --cells and --rtol, not both"));
        }
        return Ok(Some(v));
    }
    let Some(v) = s.target else { return Ok(None) };
    let v = fraction("[solver] target", v)?;
    if overrides.cells.is_some() || overrides.rtol.is_some() {
        return Ok(None);
    }
    let conflict =
        if file_cells { Some(("[mesh] cells", "the mesh")) } else { s.rtol.map(|_| ("[solver] rtol", "rtol")) };
    if let Some((key, what)) = conflict {
        return Err(c.err(
            key,
            format!("not used with [solver] target, which chooses {what}: remove one of them (or give --cells / --rtol to run without the target)"),
        ));
    }
    Ok(Some(v))
}

/// `[output]`: times within the load's span `t_end`, probes in [0, 1], quantities the models have.
pub(super) fn output(
    c: &Checker,
    o: &RawOutput,
    t_end: f64,
    models: &[Model],
    material: &Material,
) -> Result<Output, SceneError> {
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
        sensitivities: o.sensitivities.iter().map(|path| Sensitivity { path: path.clone(), value: f64::NAN }).collect(),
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

/// `[laws]`: the porosity range and the law sets (`node`'s), each material over the scene's.
pub(super) fn laws(
    c: &Checker,
    laws: &Option<RawLaws>,
    node: Option<&Node>,
    material: &Material,
) -> Result<Option<Laws>, SceneError> {
    let (Some(l), Some(node)) = (laws, node) else { return Ok(None) };
    let phi_min = l.phi_min.unwrap_or(0.0);
    let phi_max = l.phi_max.unwrap_or(0.08);
    c.check("[laws] phi_min", phi_min, phi_min > -1.0, "greater than -1 (J > 0)")?;
    c.check("[laws] phi_max", phi_max, phi_max > phi_min, &format!("greater than phi_min = {phi_min}"))?;
    // A million points tabulate any law finely; more only fill the disk.
    const MOST_POINTS: i64 = 1_000_000;
    let points = l.points.unwrap_or(401);
    if !(2..=MOST_POINTS).contains(&points) {
        return Err(c.err("[laws] points", format!("{points} is not allowed: must be an integer in 2..={MOST_POINTS}")));
    }
    let set_nodes = node.get("sets").and_then(Node::as_array).unwrap_or_default();
    if set_nodes.is_empty() {
        return Err(c.err("[laws] sets", "empty: give at least one [[laws.sets]] with a label and a model"));
    }
    let mut sets = Vec::new();
    for (i, set_node) in set_nodes.iter().enumerate() {
        let section = format!("laws.sets[{i}]");
        const OWN: [&str; 2] = ["label", "model"];
        let set: RawLawSet = c.read(&set_node.only(&OWN))?;
        let model = Model::parse(&set.model).ok_or_else(|| {
            c.err(
                &format!("[{section}] model"),
                format!("\"{}\" is not allowed: must be {}", set.model, Model::choices()),
            )
        })?;
        let (set_material, along_z) = c.material(Some(&set_node.without(&OWN)), Some(material), &section)?;
        if along_z.is_some() {
            return Err(c.err(
                &format!("[{section}.breaking] broken.fraction"),
                "a profile along Z is not allowed in a law set (a law is tabulated at one point): give a number",
            ));
        }
        sets.push(LawSet { label: set.label, model, material: set_material });
    }
    Ok(Some(Laws { phi_min, phi_max, points: points as usize, sets }))
}
