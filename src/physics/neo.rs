//! The `neo` law (MacMinn, Dufresne & Wettlaufer 2016), the default of the authors' heterogeneous
//! study: s' = M/2 (J - 1/J) + L/2 (J + 1/J - 2) with the Lamé-like L = nu/(1 - nu) M, so that
//! ds'/dJ = M at J = 1 (M is the oedometric modulus).

use super::StressLaw;

/// The neo law: the compressible neo-Hookean of oedometric modulus M (docs/model.md).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Neo {
    /// M over E_f.
    pub m: f64,
    /// L = nu/(1 - nu) M, over E_f.
    pub l: f64,
}

impl Neo {
    /// The law of modulus M (over E_f) and Poisson ratio nu.
    pub fn new(m: f64, nu: f64) -> Self {
        Self { m, l: nu / (1.0 - nu) * m }
    }
}

impl StressLaw for Neo {
    fn name(&self) -> &'static str {
        "neo"
    }
    /// J - 1/J = phi (2 + phi)/J and J + 1/J - 2 = phi^2/J, free of cancellation at small strain.
    fn stress_and_slope(&self, phi: f64) -> (f64, f64) {
        let inv_j = 1.0 / (1.0 + phi);
        let inv_j2 = inv_j * inv_j;
        let s = 0.5 * phi * (self.m * (2.0 + phi) + self.l * phi) * inv_j;
        (s, 0.5 * self.m * (1.0 + inv_j2) + 0.5 * self.l * (1.0 - inv_j2))
    }
    /// s' = s is (M + L) J^2 - 2 (s + L) J - (M - L) = 0, i.e. in phi = J - 1
    /// (M + L) phi^2 + 2 (M - s) phi - 2 s = 0, whose root above -1 is taken in the form without
    /// cancellation: 2 s / ((M - s) + disc) for s <= M, (disc - (M - s))/(M + L) beyond.
    fn inverse(&self, s: f64) -> Option<f64> {
        let (m, l) = (self.m, self.l);
        let b = m - s;
        let disc = (b * b + 2.0 * s * (m + l)).sqrt();
        Some(if b >= 0.0 { 2.0 * s / (b + disc) } else { (disc - b) / (m + l) })
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::physics::{invert_stress, tests::central_difference};

    #[test]
    fn derivative_matches_finite_differences_and_the_modulus_at_rest() {
        let law = Neo::new(0.7, 0.3);
        for &phi in &[-0.6, -0.05, 0.0, 0.02, 0.3, 2.0] {
            let fd = central_difference(|x| law.stress(x), phi);
            assert!((law.dstress(phi) - fd).abs() < 1e-8 * fd.abs().max(1.0), "phi={phi}");
        }
        assert_eq!((law.stress(0.0), law.dstress(0.0)), (0.0, 0.7));
        // The paper form M/2 (J - 1/J) + L/2 (J + 1/J - 2) where it is accurate.
        let (j, l) = (1.3, 0.3 / 0.7 * 0.7);
        let paper = 0.35 * (j - 1.0 / j) + 0.5 * l * (j + 1.0 / j - 2.0);
        assert!((law.stress(0.3) - paper).abs() < 1e-15);
    }

    #[test]
    fn the_analytic_inverse_is_the_closed_form_and_the_bracketed_root() {
        for nu in [0.0, 0.3, 0.45] {
            let law = Neo::new(1.0, nu);
            let (m, l) = (law.m, law.l);
            for &s in &[-3.0, -0.2, -1e-6, 0.0, 1e-9, 0.01, 0.2, 1.0, 5.0] {
                let phi = law.inverse(s).unwrap();
                // docs/model.md, *The neo law*: J = [(s + L) + sqrt((s + L)^2 + (M + L)(M - L))]/(M + L).
                let j = ((s + l) + ((s + l) * (s + l) + (m + l) * (m - l)).sqrt()) / (m + l);
                // (The closed form in J cancels digits of s + L as J -> 0: a tolerance of its size.)
                assert!(
                    (1.0 + phi - j).abs() < 4.0 * f64::EPSILON * (1.0 + s.abs()),
                    "nu={nu} s={s}: {phi} vs J = {j}"
                );
                assert!((law.stress(phi) - s).abs() <= 8.0 * f64::EPSILON * s.abs(), "nu={nu} s={s}");
                // invert_stress uses the closed form; bisection-Newton on the law finds the same root.
                assert_eq!(invert_stress(&law, s).unwrap(), phi);
                let bracketed = invert_stress(&Bare(law), s).unwrap();
                assert!((bracketed - phi).abs() <= 4.0 * f64::EPSILON * phi.abs().max(1e-300), "s={s}");
            }
        }
    }

    /// The same law without its inverse, so that `invert_stress` brackets it.
    struct Bare(Neo);

    impl StressLaw for Bare {
        fn name(&self) -> &'static str {
            "bare neo"
        }
        fn stress_and_slope(&self, phi: f64) -> (f64, f64) {
            self.0.stress_and_slope(phi)
        }
    }
}
