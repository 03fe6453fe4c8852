//! The linear law s' = E_T phi, for verification. With constant mobility (`permeability =
//! "constant-mobility"`) the model is exactly linear diffusion with diffusivity E_T, whose solution
//! is the classical consolidation series; with constant permeability the mobility 1/J makes it
//! non-linear (diffusivity E_T/(1 + phi)).

use super::StressLaw;

/// The linear law s' = E phi.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Linear {
    /// E_T over E_f.
    pub modulus: f64,
}

impl Linear {
    /// The law of modulus E (over E_f).
    pub fn new(modulus: f64) -> Self {
        Self { modulus }
    }
}

impl StressLaw for Linear {
    fn name(&self) -> &'static str {
        "linear"
    }
    fn stress_and_slope(&self, phi: f64) -> (f64, f64) {
        (self.modulus * phi, self.modulus)
    }
    fn linear_modulus(&self) -> Option<f64> {
        Some(self.modulus)
    }
}
