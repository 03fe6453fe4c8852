//! Permeability k(phi) and the face mobility k/J that multiplies the stress gradient in Darcy's law.

/// The permeability law (eq. 2.26), normalised so that k(0) = 1.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum Permeability {
    /// Normalised Kozeny-Carman, k = (phi/Phi_0 + 1)^3 / (1 + phi).
    KozenyCarman {
        /// The reference porosity Phi_0.
        phi_0: f64,
    },
    /// k = 1: the mobility is still 1/J, so with the linear law the model is not linear diffusion.
    Constant,
    /// A verification device, not a material: k = J, so the mobility k/J is 1 and the linear law
    /// makes the model exactly linear diffusion (the consolidation series is then its exact solution).
    ConstantMobility,
}

impl Permeability {
    /// k(phi).
    pub fn k(self, phi: f64) -> f64 {
        match self {
            Permeability::KozenyCarman { phi_0 } => (phi / phi_0 + 1.0).powi(3) / (1.0 + phi),
            Permeability::Constant => 1.0,
            Permeability::ConstantMobility => 1.0 + phi,
        }
    }

    /// The mobility m = k/J, with J = 1 + phi (Darcy's law in Lagrangian form, eq. 2.20).
    pub fn mobility(self, phi: f64) -> f64 {
        self.mobility_and_slope(phi).0
    }

    /// (m, dm/dphi).
    pub fn mobility_and_slope(self, phi: f64) -> (f64, f64) {
        let j = 1.0 + phi;
        match self {
            Permeability::KozenyCarman { phi_0 } => {
                let a = phi / phi_0 + 1.0;
                let m = a * a * a / (j * j);
                (m, m * (3.0 / (phi_0 * a) - 2.0 / j))
            }
            Permeability::Constant => (1.0 / j, -1.0 / (j * j)),
            Permeability::ConstantMobility => (1.0, 0.0),
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::physics::tests::central_difference;

    #[test]
    fn mobility_slope_matches_finite_differences() {
        for perm in [Permeability::KozenyCarman { phi_0: 0.55 }, Permeability::Constant, Permeability::ConstantMobility]
        {
            for &phi in &[-0.3, -0.01, 0.0, 0.02, 0.06, 0.4] {
                let (m, dm) = perm.mobility_and_slope(phi);
                assert!((m - perm.k(phi) / (1.0 + phi)).abs() < 1e-15);
                let fd = central_difference(|x| perm.mobility(x), phi);
                assert!((dm - fd).abs() < 1e-8 * dm.abs().max(1.0), "{perm:?} phi={phi}: {dm} vs {fd}");
            }
        }
        assert_eq!(Permeability::KozenyCarman { phi_0: 0.55 }.k(0.0), 1.0);
    }
}
