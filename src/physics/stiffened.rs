//! A law with its skeleton's stiffness multiplied along Z (damage: a factor below 1). Every law's
//! stress is proportional to its moduli (E_f and E_m for FIB, E_T for NH, M and L for neo), so
//! scaling the moduli by a scales s', ds'/dphi and the stresses s_f, s_m by a; the strains
//! (e_f = s_f over the local E_f, e_m) and R_c do not change.

use super::{Components, StressLaw};
use std::sync::Arc;

/// A law with every modulus times a factor: s'(phi) = a s'_0(phi).
#[derive(Clone)]
pub struct Stiffened {
    law: Arc<dyn StressLaw>,
    /// The stiffness multiplier a > 0.
    factor: f64,
}

impl Stiffened {
    /// The law times `factor`.
    pub fn new(law: Arc<dyn StressLaw>, factor: f64) -> Self {
        Self { law, factor }
    }
}

impl StressLaw for Stiffened {
    fn name(&self) -> &'static str {
        self.law.name()
    }
    fn stress(&self, phi: f64) -> f64 {
        self.factor * self.law.stress(phi)
    }
    fn dstress(&self, phi: f64) -> f64 {
        self.factor * self.law.dstress(phi)
    }
    fn stress_and_slope(&self, phi: f64) -> (f64, f64) {
        let (s, d) = self.law.stress_and_slope(phi);
        (self.factor * s, self.factor * d)
    }
    fn components(&self, phi: f64) -> Option<Components> {
        let c = self.law.components(phi)?;
        Some(Components { s_f: self.factor * c.s_f, s_m: self.factor * c.s_m, ..c })
    }
    fn phi_c(&self) -> Option<f64> {
        self.law.phi_c()
    }
    fn inverse(&self, s: f64) -> Option<f64> {
        self.law.inverse(s / self.factor)
    }
    fn linear_modulus(&self) -> Option<f64> {
        self.law.linear_modulus().map(|e| self.factor * e)
    }
    fn softens_at(&self) -> Option<f64> {
        self.law.softens_at()
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::physics::{invert_stress, steady_state, Fib, Linear, Neo};

    #[test]
    fn scaling_the_moduli_scales_the_stress() {
        // FIB with E_f and E_m scaled by a: s_f is over E_f, so the fibril part scales with a, and the
        // matrix term with E_m -> a E_m.
        let a = 0.35;
        let law = Stiffened::new(Arc::new(Fib::paper()), a);
        let matrix_scaled = Fib::new(0.64, 0.29, 0.01 * a, 0.3);
        for &phi in &[-0.02, 0.01, 0.04, 0.08] {
            let (c, plain) = (law.components(phi).unwrap(), Fib::paper().components(phi).unwrap());
            assert!((c.s_m - matrix_scaled.components(phi).unwrap().s_m).abs() < 1e-17);
            assert!(
                (c.s_f - a * plain.s_f).abs() < 1e-17 && (c.r_c, c.e_m, c.e_f) == (plain.r_c, plain.e_m, plain.s_f)
            );
            assert!((law.stress(phi) - (c.s_f + c.s_m)).abs() < 1e-17);
        }
        // Scaling the moduli moves no strain: all fibrils are taut beyond sec theta_0 - 1 still.
        let phi_c = StressLaw::phi_c(&law).unwrap();
        assert!((phi_c - (1.0 / 0.29f64.cos() - 1.0)).abs() < 1e-15, "{phi_c}");
        // neo with M -> a M (and L with it), through the analytic inverse.
        let neo = Stiffened::new(Arc::new(Neo::new(1.0, 0.3)), a);
        let phi = neo.inverse(0.05).expect("neo's closed-form inverse, scaled");
        assert!((Neo::new(a, 0.3).stress(phi) - 0.05).abs() < 1e-16, "{phi}");
        assert_eq!(invert_stress(&neo, 0.05).unwrap(), phi);
        // The linear law scaled is linear with the scaled modulus; a scaled neo law is not linear.
        assert_eq!(Stiffened::new(Arc::new(Linear::new(0.6)), a).linear_modulus(), Some(0.6 * a));
        assert_eq!(neo.linear_modulus(), None);
    }

    /// s' = phi - 5 phi^2 turns over at phi = 0.1, where s' = 0.05.
    struct Folding;

    impl StressLaw for Folding {
        fn name(&self) -> &'static str {
            "folding"
        }
        fn stress_and_slope(&self, phi: f64) -> (f64, f64) {
            (phi - 5.0 * phi * phi, 1.0 - 10.0 * phi)
        }
        fn softens_at(&self) -> Option<f64> {
            Some(0.1)
        }
    }

    /// Scaling the moduli scales the stress at the fold but not where it is: a load of a x 0.05 is
    /// reached at the fold and no larger one at all; an increasing law scaled still does not soften.
    #[test]
    fn scaling_keeps_the_fold_where_it_is() {
        let a = 0.4;
        let law = Stiffened::new(Arc::new(Folding), a);
        assert_eq!(law.softens_at(), Some(0.1));
        let phi = steady_state(&law, 0.5 * a * 0.05).unwrap();
        assert!((phi - (1.0 - 0.5f64.sqrt()) / 10.0).abs() < 1e-15, "{phi}");
        assert_eq!(steady_state(&law, 1.001 * a * 0.05), None);
        assert_eq!(Stiffened::new(Arc::new(Fib::paper()), a).softens_at(), None);
    }
}
