//! The absolute tolerance against the scene's own porosity scale, known before the solve.
//!
//! The error test weighs porosity by 1/(rtol |phi| + atol): where |phi| is below atol/rtol the error
//! allowed is atol, not rtol |phi|. The default atol (1e-9) is therefore lowered to rtol times the
//! porosity scale when that is smaller, so that a tiny load is solved to the same relative accuracy
//! as the paper's; an atol given that is not below the scale allows an error as large as the answer
//! and is refused, as is one not below the distance from rest to zero porosity (Phi_0).

use super::{number, Control, LoadPiece, Scene, SceneError};
use crate::physics::steady_state;

/// The largest |phi| the load aims at: the steady states of its least and largest stress for every
/// model, and the mean porosity (the extension) a prescribed displacement reaches. 0 without a load.
pub fn porosity_scale(scene: &Scene) -> f64 {
    let Some(load) = scene.load.as_ref() else { return 0.0 };
    let (lo, hi) = load.range();
    let stresses = scene.models.iter().flat_map(|&model| {
        let law = scene.law_at(model, 0.0);
        [lo, hi].into_iter().filter(|&s| s != 0.0).filter_map(move |s| steady_state(law.as_ref(), s))
    });
    let extensions = load.phases().iter().filter(|p| p.control == Control::Displacement).map(|p| {
        match p.from_extension(0.0).piece {
            LoadPiece::Cosine { amplitude, .. } => amplitude,
            piece => piece.value(p.t_start).abs().max(piece.value(p.t_end).abs()),
        }
    });
    stresses.map(f64::abs).chain(extensions.map(f64::abs)).filter(|v| v.is_finite()).fold(0.0, f64::max)
}

/// Fit the default atol to the scene's porosity scale, or refuse a given one that cannot resolve it
/// (module documentation).
pub fn fit_atol(scene: &mut Scene, file: &str) -> Result<(), SceneError> {
    let scale = porosity_scale(scene);
    let solver = &mut scene.solver;
    let (rtol, atol) = (solver.tolerances.rtol, solver.tolerances.atol);
    let Some(key) = solver.atol_key else {
        if scale > 0.0 {
            solver.tolerances.atol = crate::sundials::Tolerances::default().atol.min(rtol * scale);
        }
        return Ok(());
    };
    let floor = scene.material.phi_0.min(1.0);
    let reason = if atol >= floor {
        format!("not below Phi_0 = {}, the distance from rest to zero porosity", number(floor))
    } else if scale > 0.0 && atol >= scale {
        format!(
            "not below the scene's porosity scale {} (the largest |phi| its loads reach): every porosity would be within the error allowed",
            number(scale)
        )
    } else {
        return Ok(());
    };
    let hint = if scale > 0.0 {
        format!("; e.g. rtol x scale = {}, or leave atol out", number(rtol * scale))
    } else {
        String::new()
    };
    Err(SceneError {
        file: file.to_string(),
        key: key.to_string(),
        message: format!("{} is {reason}: must be below it{hint}", number(atol)),
    })
}
