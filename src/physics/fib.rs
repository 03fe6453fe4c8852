//! The FIB law: crimped fibrils recruited by stretch (Shearer 2015, eqs. 2.10-2.12) in a neo-Hookean
//! non-collagenous matrix (NCM).

use super::{Components, NeoHookeanCoefficients, StressLaw};

/// Fibril fraction c_f and maximum crimp angle theta_0 with crimp distribution
/// theta(r) = asin(r sin theta_0), so fibrils are taut for r <= R_c = sqrt(1 - J^-2)/sin theta_0.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Fib {
    /// c_f, the fibril volume fraction.
    pub c_f: f64,
    /// theta_0, the crimp angle of the outermost fibrils (radians).
    pub theta_0: f64,
    /// The NCM's neo-Hookean coefficients, from E_m (over E_f) and nu.
    pub matrix: NeoHookeanCoefficients,
    sin2: f64,
    /// sec theta_0: the stretch beyond which every fibril is taut.
    j_c: f64,
    /// 2 (1 - cos^3 theta_0) / (3 sin^2 theta_0): the slope of the all-taut branch over c_f.
    taut_slope: f64,
    /// taut_slope - 1, the all-taut branch's value at J = 1 over c_f.
    taut_offset: f64,
    /// The crimped fibrils' stiffness kappa over E_f (0 in the paper; see `recruitment`).
    kappa: f64,
}

impl Fib {
    /// The FIB law for c_f, theta_0, E_m/E_f and nu, with the paper's recruitment.
    pub fn new(c_f: f64, theta_0: f64, e_m: f64, nu: f64) -> Self {
        let (s, c) = theta_0.sin_cos();
        let sin2 = s * s;
        Self {
            c_f,
            theta_0,
            matrix: NeoHookeanCoefficients::new(e_m, nu),
            sin2,
            j_c: 1.0 / c,
            taut_slope: 2.0 * (1.0 - c * c * c) / (3.0 * sin2),
            taut_offset: 2.0 * (1.0 - c * c * c) / (3.0 * sin2) - 1.0,
            kappa: 0.0,
        }
    }

    /// The law with crimped fibrils of stiffness kappa (over E_f): each carries kappa (J - 1) until
    /// taut and keeps kappa (lambda_c - 1) beyond (the `recruitment` module's form, in closed form
    /// here: int_1^J F dlambda = phi^2/(J sin^2 theta_0)).
    pub fn with_crimped_stiffness(self, kappa: f64) -> Self {
        Self { kappa, ..self }
    }

    /// The paper's base parameters: c_f = 0.64, theta_0 = 0.29, E_m = 0.01 E_f, nu = 0.3.
    pub fn paper() -> Self {
        Self::new(0.64, 0.29, 0.01, 0.3)
    }

    /// phi_c = sec theta_0 - 1: the porosity beyond which all fibrils are taut.
    pub fn phi_c(&self) -> f64 {
        self.j_c - 1.0
    }

    /// The fibril stress s_f and its slope (eq. 2.31) at J = 1 + phi. Zero for J < 1: all fibrils
    /// crimped. The toe branch 2J - 3 + J^-2 is evaluated as phi^2 (2J + 1)/J^2, free of cancellation.
    fn fibrils(&self, phi: f64) -> (f64, f64) {
        self.fibrils_with(phi, 1.0 / (1.0 + phi))
    }

    /// [`Self::fibrils`] given 1/J.
    fn fibrils_with(&self, phi: f64, inv_j: f64) -> (f64, f64) {
        let (s, ds) = self.recruited_with(phi, inv_j);
        if self.kappa == 0.0 {
            return (s, ds);
        }
        let k = self.c_f * self.kappa;
        let (c, dc) = if phi < 0.0 {
            (phi, 1.0)
        } else if 1.0 + phi < self.j_c {
            // phi - int_1^J F and 1 - F(J), F = phi (2 + phi)/(J^2 sin^2 theta_0).
            (phi - phi * phi * inv_j / self.sin2, 1.0 - phi * (2.0 + phi) * inv_j * inv_j / self.sin2)
        } else {
            let phi_c = self.phi_c();
            (phi_c - phi_c * phi_c / (self.j_c * self.sin2), 0.0)
        };
        (s + k * c, ds + k * dc)
    }

    /// The fibrils' stress without crimped stiffness: the paper's eq. 2.31.
    fn recruited_with(&self, phi: f64, inv_j: f64) -> (f64, f64) {
        let j = 1.0 + phi;
        if phi < 0.0 {
            (0.0, 0.0)
        } else if j < self.j_c {
            let k = self.c_f / (3.0 * self.sin2);
            let inv_j2 = inv_j * inv_j;
            (k * phi * phi * (2.0 * j + 1.0) * inv_j2, k * 2.0 * phi * (j * j + j + 1.0) * (inv_j2 * inv_j))
        } else {
            // taut_slope J - 1 = taut_slope phi + (taut_slope - 1), without cancelling the leading 1.
            (self.c_f * (self.taut_slope * phi + self.taut_offset), self.c_f * self.taut_slope)
        }
    }

    /// The matrix stress s_m = 2 (1 - c_f) [C_1 (J - 1/J) + D_1 (J - 1)] and its slope.
    fn matrix_part(&self, phi: f64) -> (f64, f64) {
        self.matrix_part_with(phi, 1.0 / (1.0 + phi))
    }

    fn matrix_part_with(&self, phi: f64, inv_j: f64) -> (f64, f64) {
        let w = 1.0 - self.c_f;
        let (s, ds) = self.matrix.stress_and_slope_with(phi, inv_j);
        (w * s, w * ds)
    }

    /// The taut area fraction R_c^2 = (1 - J^-2)/sin^2 theta_0 in [0, 1].
    pub fn taut_area(&self, phi: f64) -> f64 {
        if phi <= 0.0 {
            0.0
        } else if 1.0 + phi >= self.j_c {
            1.0
        } else {
            (phi * (2.0 + phi) / ((1.0 + phi) * (1.0 + phi) * self.sin2)).min(1.0)
        }
    }

    /// The taut fibril fraction R_c in [0, 1] (eq. 2.14), the square root of [`Self::taut_area`]:
    /// 1 - J^-2 written as phi (2 + phi) / J^2, which keeps its digits as J -> 1 (as the fibrils
    /// re-crimp while unloading), where 1 - 1/J^2 loses them to cancellation.
    pub fn r_c(&self, phi: f64) -> f64 {
        self.taut_area(phi).sqrt()
    }
}

impl StressLaw for Fib {
    fn name(&self) -> &'static str {
        "FIB"
    }
    fn stress_and_slope(&self, phi: f64) -> (f64, f64) {
        // One division per evaluation: the residual calls this at every cell.
        let inv_j = 1.0 / (1.0 + phi);
        let (sf, dsf) = self.fibrils_with(phi, inv_j);
        let (sm, dsm) = self.matrix_part_with(phi, inv_j);
        (sf + sm, dsf + dsm)
    }
    fn components(&self, phi: f64) -> Option<Components> {
        let s_f = self.fibrils(phi).0;
        Some(Components {
            s_f,
            s_m: self.matrix_part(phi).0,
            e_f: s_f,
            e_m: (1.0 - self.c_f) * phi,
            r_c: self.r_c(phi),
            taut_area: self.taut_area(phi),
            broken: 0.0,
        })
    }
    fn phi_c(&self) -> Option<f64> {
        Some(Fib::phi_c(self))
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::physics::{invert_stress, tests::central_difference};

    #[test]
    fn derivative_matches_finite_differences_on_every_branch() {
        let law = Fib::paper();
        let phi_c = law.phi_c();
        // Slack (J < 1), toe (1 < J < sec theta_0) and all-taut branches, away from the kinks.
        for &phi in &[-0.3, -0.01, 1e-3, 0.01, 0.03, phi_c + 1e-3, 0.06, 0.3] {
            let fd = central_difference(|x| law.stress(x), phi);
            let d = law.dstress(phi);
            assert!((d - fd).abs() < 1e-7 * d.abs().max(1e-3), "phi={phi}: {d} vs {fd}");
        }
    }

    #[test]
    fn branches_meet_with_equal_value_and_slope() {
        let law = Fib::paper();
        let j_c = law.j_c;
        // The toe branch in the paper's form at J = sec theta_0, against the taut branch there.
        let k = law.c_f / (3.0 * law.sin2);
        let toe_at_jc = (k * (2.0 * j_c - 3.0 + 1.0 / (j_c * j_c)), k * (2.0 - 2.0 / j_c.powi(3)));
        let taut = law.fibrils(law.phi_c());
        assert!((toe_at_jc.0 - taut.0).abs() < 1e-15 && (toe_at_jc.1 - taut.1).abs() < 1e-14);
        let below = law.fibrils(law.phi_c() * (1.0 - 1e-13));
        assert!((below.0 - taut.0).abs() < 1e-13 && (below.1 - taut.1).abs() < 1e-12);
        // ds_f/dJ = 0 at J = 1, so the law is C^1 across the slack/toe switch too.
        assert_eq!(law.fibrils(0.0), (0.0, 0.0));
        // The cancellation-free toe form equals the paper's 2J - 3 + J^-2 where that is accurate.
        let phi = 0.02;
        let j = 1.0 + phi;
        assert!((law.fibrils(phi).0 - k * (2.0 * j - 3.0 + 1.0 / (j * j))).abs() < 1e-14);
    }

    #[test]
    fn r_c_keeps_its_digits_as_the_fibrils_re_crimp() {
        // R_c = sqrt(2 phi) (1 - 3 phi / 4 + O(phi^2)) / sin theta_0: exact to round-off at phi = 1e-12.
        let law = Fib::paper();
        for phi in [1e-12f64, 1e-9, 1e-6] {
            let series = (2.0 * phi).sqrt() * (1.0 - 0.75 * phi) / 0.29f64.sin();
            let tolerance = 4e-16 + phi * phi;
            assert!((law.r_c(phi) / series - 1.0).abs() < tolerance, "phi {phi}: {} vs {series}", law.r_c(phi));
        }
    }

    #[test]
    fn components_add_up_and_r_c_is_clipped() {
        let law = Fib::paper();
        for &phi in &[-0.1, 0.0, 0.01, 0.05, 0.2] {
            let c = law.components(phi).unwrap();
            assert!((c.s_f + c.s_m - law.stress(phi)).abs() < 1e-16);
            assert!((0.0..=1.0).contains(&c.r_c));
            assert_eq!(c.e_f, c.s_f);
        }
        assert_eq!(law.r_c(-0.1), 0.0);
        assert_eq!(law.r_c(law.phi_c()), 1.0);
        // R_c = 1 exactly as J reaches sec theta_0 from below.
        assert!((law.r_c(law.phi_c() * (1.0 - 1e-12)) - 1.0).abs() < 1e-6);
    }

    /// docs/model.md, *Numbers checked against the paper*: phi_ss(FIB) = 0.059944 for s* = 0.069 GPa;
    /// s'(phi_c) about 0.0143; phi_c grows 153% as theta_0 goes 0.23 -> 0.36.
    #[test]
    fn paper_numbers() {
        let law = Fib::paper();
        let phi_ss = invert_stress(&law, 0.069 / 2.8).unwrap();
        assert!((phi_ss - 0.0599437).abs() < 5e-8, "{phi_ss}");
        assert!((law.phi_c() - 0.04358).abs() < 1e-5);
        assert!((law.stress(law.phi_c()) - 0.0143).abs() < 5e-5, "{}", law.stress(law.phi_c()));
        let growth = Fib::new(0.64, 0.36, 0.01, 0.3).phi_c() / Fib::new(0.64, 0.23, 0.01, 0.3).phi_c() - 1.0;
        assert!((growth - 1.53).abs() < 0.01, "{growth}");
    }
}
