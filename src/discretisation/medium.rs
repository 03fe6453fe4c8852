//! The heterogeneous medium: the material parameters along Z, sampled once per scene (module docs
//! of `discretisation`).

use crate::physics::StressLaw;
use std::sync::Arc;

/// Material parameters along Z, sampled once per scene (module docs).
pub struct Medium {
    /// s'(.; Z_i): the law at each cell centre, with that cell's parameters.
    pub(super) cells: Vec<Arc<dyn StressLaw>>,
    /// kappa(Z_f) at the faces f = 0..=N.
    pub(super) faces: Vec<f64>,
    /// When every cell's law is one law times the cell's stiffness a_i (no profile of the law's own
    /// parameters): that law and a_i. A residual then evaluates the law over the grid in one call
    /// and scales it, which gives the same numbers as the cell laws (a_i s', exactly) at the cost
    /// of a homogeneous evaluation.
    pub(super) common: Option<(Arc<dyn StressLaw>, Vec<f64>)>,
}

impl Medium {
    /// Sample the law and the permeability factor of a tendon on `cells` uniform cells.
    pub fn new(cells: usize, law_at: impl Fn(f64) -> Arc<dyn StressLaw>, permeability_at: impl Fn(f64) -> f64) -> Self {
        let h = 1.0 / cells as f64;
        Self {
            cells: (0..cells).map(|i| law_at((i as f64 + 0.5) * h)).collect(),
            faces: (0..=cells).map(|f| permeability_at(f as f64 * h)).collect(),
            common: None,
        }
    }

    /// Declare that the law at Z is `stiffness_at(Z)` times `law` ([`crate::physics::Stiffened`]),
    /// as it is when only the stiffness and the permeability vary.
    pub fn with_common_law(self, law: Arc<dyn StressLaw>, stiffness_at: impl Fn(f64) -> f64) -> Self {
        let h = 1.0 / self.cells.len() as f64;
        let stiffness = (0..self.cells.len()).map(|i| stiffness_at((i as f64 + 0.5) * h)).collect();
        Self { common: Some((law, stiffness)), ..self }
    }
}
