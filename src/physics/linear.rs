//! The linear law s' = E_T phi, with which (and constant permeability) the model becomes a linear
//! diffusion problem with a classical series solution, used for verification.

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
