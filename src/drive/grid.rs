//! The finite-volume grid of a scene for one model: the driver builds it from the scene's laws and
//! profiles, sampled once.

use crate::discretisation::{FiniteVolume, Medium};
use crate::scene::{Model, Scene};

/// The discretisation of this scene for one model, its parameters sampled once.
pub fn finite_volume(scene: &Scene, model: Model) -> FiniteVolume {
    let permeability = scene.material.permeability;
    if scene.heterogeneity.is_uniform() {
        let fv = FiniteVolume::new(model.law(&scene.material), permeability, scene.cells);
        return match scene.progressive(model) {
            Some(law) => fv.with_history(law, scene.solver.tolerances.atol),
            None => fv,
        };
    }
    let mut medium =
        Medium::new(scene.cells, |z| scene.law_at(model, z), |z| scene.parameters_at(z).permeability_factor);
    if scene.heterogeneity.scales_one_law() {
        medium = medium.with_common_law(model.law(&scene.material), |z| scene.parameters_at(z).stiffness);
    }
    let fv = FiniteVolume::heterogeneous(scene.law_at(model, 0.0), permeability, medium);
    match scene.progressive_at(model, 0.0) {
        Some(law) => {
            let h = 1.0 / scene.cells as f64;
            let cells = (0..scene.cells).map(|i| scene.progressive_at(model, (i as f64 + 0.5) * h));
            fv.with_cell_histories(law, cells.map(|l| l.expect("as at Z = 0")).collect(), scene.solver.tolerances.atol)
        }
        None => fv,
    }
}
