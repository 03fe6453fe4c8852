//! The linear law s' = E_T phi, for verification. With constant mobility (`permeability =
//! "constant-mobility"`) the model is exactly linear diffusion with diffusivity E_T, whose solution
//! is the classical consolidation series; with constant permeability the mobility 1/J makes it
//! non-linear (diffusivity E_T/(1 + phi)).

use super::StressLaw;

#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Linear {
    /// E_T over E_f.
    pub modulus: f64,
}

impl Linear {
    pub fn new(modulus: f64) -> Self {
        Self { modulus }
    }
}

impl StressLaw for Linear {
    fn name(&self) -> &'static str {
        "linear"
    }
    fn stress(&self, phi: f64) -> f64 {
        self.modulus * phi
    }
    fn dstress(&self, _phi: f64) -> f64 {
        self.modulus
    }
    fn stress_and_slope_into(&self, phi: &[f64], stress: &mut [f64], slope: &mut [f64]) {
        for ((&p, s), d) in phi.iter().zip(stress.iter_mut()).zip(slope.iter_mut()) {
            (*s, *d) = self.stress_and_slope(p);
        }
    }
    fn linear_modulus(&self) -> Option<f64> {
        Some(self.modulus)
    }
}
