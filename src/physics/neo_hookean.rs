//! The compressible neo-Hookean law in uniaxial strain (eq. 2.13), used for the whole tendon (NH model)
//! and, weighted by 1 - c_f, for the non-collagenous matrix of the FIB model.

use super::StressLaw;

/// C_1 = E/(4(1+nu)) and D_1 = E/(6(1-2nu)) for a modulus E (over E_f) and Poisson's ratio nu.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct NeoHookeanCoefficients {
    /// C1, the shear coefficient (over E_f).
    pub c1: f64,
    /// D1, the bulk coefficient (over E_f).
    pub d1: f64,
}

impl NeoHookeanCoefficients {
    /// The coefficients of Young's modulus E and Poisson ratio nu.
    pub fn new(modulus: f64, nu: f64) -> Self {
        Self { c1: modulus / (4.0 * (1.0 + nu)), d1: modulus / (6.0 * (1.0 - 2.0 * nu)) }
    }

    /// 2 C_1 (J - 1/J) + 2 D_1 (J - 1) at J = 1 + phi, written as 2 C_1 phi (2 + phi)/J + 2 D_1 phi
    /// so that small strains keep full relative precision.
    pub fn stress(&self, phi: f64) -> f64 {
        self.stress_and_slope(phi).0
    }

    /// d/dphi of [`Self::stress`].
    pub fn slope(&self, phi: f64) -> f64 {
        self.stress_and_slope(phi).1
    }

    /// Both, from one reciprocal of J (the residual evaluates them at every cell).
    pub fn stress_and_slope(&self, phi: f64) -> (f64, f64) {
        self.stress_and_slope_with(phi, 1.0 / (1.0 + phi))
    }

    /// Both, given 1/J (shared with the fibrils of the FIB law).
    pub(crate) fn stress_and_slope_with(&self, phi: f64, inv_j: f64) -> (f64, f64) {
        (2.0 * phi * (self.c1 * (2.0 + phi) * inv_j + self.d1), 2.0 * self.c1 * (1.0 + inv_j * inv_j) + 2.0 * self.d1)
    }
}

/// The NH model: the whole tendon as one neo-Hookean solid with modulus E_T.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct NeoHookean {
    /// C1 and D1.
    pub coefficients: NeoHookeanCoefficients,
}

impl NeoHookean {
    /// The law of these coefficients.
    pub fn new(coefficients: NeoHookeanCoefficients) -> Self {
        Self { coefficients }
    }
}

impl StressLaw for NeoHookean {
    fn name(&self) -> &'static str {
        "NH"
    }
    fn stress(&self, phi: f64) -> f64 {
        self.coefficients.stress(phi)
    }
    fn dstress(&self, phi: f64) -> f64 {
        self.coefficients.slope(phi)
    }
    fn stress_and_slope(&self, phi: f64) -> (f64, f64) {
        self.coefficients.stress_and_slope(phi)
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::physics::{invert_stress, tests::central_difference};

    #[test]
    fn derivative_matches_finite_differences() {
        let law = NeoHookean::new(NeoHookeanCoefficients::new(0.6436, 0.3));
        for &phi in &[-0.4, -0.01, 0.0, 0.024, 0.3, 1.0] {
            let fd = central_difference(|x| law.stress(x), phi);
            assert!((law.dstress(phi) - fd).abs() < 1e-8, "phi={phi}");
        }
        assert_eq!(law.stress(0.0), 0.0);
    }

    /// docs/model.md, *Numbers checked against the paper*: inverting the NH law for s* = 0.069 GPa
    /// gives 0.02403 at nu = 0.3 and 0.02902 at nu = 0.
    #[test]
    fn steady_states_match_the_paper() {
        let e_t = 0.64 + 0.36 * 0.01;
        let s_star = 0.069 / 2.8;
        let phi_03 = invert_stress(&NeoHookean::new(NeoHookeanCoefficients::new(e_t, 0.3)), s_star).unwrap();
        let phi_0 = invert_stress(&NeoHookean::new(NeoHookeanCoefficients::new(e_t, 0.0)), s_star).unwrap();
        assert!((phi_03 - 0.0240277).abs() < 5e-8, "{phi_03}");
        assert!((phi_0 - 0.02902).abs() < 5e-6, "{phi_0}");
    }
}
