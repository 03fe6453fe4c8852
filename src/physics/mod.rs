//! Constitutive physics: stress laws of the solid skeleton, the permeability, and what follows from them.
//!
//! Everything is non-dimensional as in the paper: stresses over E_f, strain = normalised porosity `phi`,
//! J = 1 + phi.

mod fib;
mod linear;
mod neo;
mod neo_hookean;
mod permeability;
pub mod recruitment;
pub mod root;
mod stiffened;

pub use fib::Fib;
pub use linear::Linear;
pub use neo::Neo;
pub use neo_hookean::{NeoHookean, NeoHookeanCoefficients};
pub use permeability::Permeability;
pub use stiffened::Stiffened;

/// The fibril and matrix parts of the stress and strain at one point (eqs. 2.30-2.31), and the taut
/// fibril fraction R_c (eq. 2.14), the taut area fraction and the broken fraction. Only laws with
/// fibrils have them.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Components {
    /// s_f, the fibrils' stress (over E_f).
    pub s_f: f64,
    /// s_m, the matrix's (NCM) stress.
    pub s_m: f64,
    /// e_f, the fibril strain.
    pub e_f: f64,
    /// e_m, the matrix strain.
    pub e_m: f64,
    /// R_c, the fraction of fibrils taut.
    pub r_c: f64,
    /// The area fraction of fibrils taut (and intact): F(J) of [`recruitment`].
    pub taut_area: f64,
    /// The area fraction of fibrils broken.
    pub broken: f64,
}

/// A nominal effective stress law s'(phi) of the solid skeleton.
///
/// Invariant: `stress` is continuous and strictly increasing in `phi` on (-1, inf), so every load has
/// at most one preimage; `dstress` is its exact derivative. The stress is proportional to the law's
/// moduli, so a stiffness multiplier of the skeleton multiplies the stress ([`Stiffened`]).
pub trait StressLaw: Send + Sync {
    /// The model name used in scenario files and output file names ("FIB", "NH", "linear", "neo").
    fn name(&self) -> &'static str;
    /// s'(phi) and ds'/dphi at once: what a law defines (the two share work, and the residual and
    /// Jacobian want both at every cell).
    fn stress_and_slope(&self, phi: f64) -> (f64, f64);
    /// s'(phi).
    fn stress(&self, phi: f64) -> f64 {
        self.stress_and_slope(phi).0
    }
    /// ds'/dphi.
    fn dstress(&self, phi: f64) -> f64 {
        self.stress_and_slope(phi).1
    }
    /// [`Self::stress_and_slope`] at every `phi[i]` into `stress[i]`, `slope[i]` (over the common
    /// length): one dynamic call per grid instead of one per cell. This default is compiled for each
    /// law, so the loop calls that law's own `stress_and_slope` statically (inlined, vectorised).
    fn stress_and_slope_into(&self, phi: &[f64], stress: &mut [f64], slope: &mut [f64]) {
        for ((&p, s), d) in phi.iter().zip(stress.iter_mut()).zip(slope.iter_mut()) {
            (*s, *d) = self.stress_and_slope(p);
        }
    }
    /// Fibril and matrix components; `None` for laws without fibrils.
    fn components(&self, _phi: f64) -> Option<Components> {
        None
    }
    /// The porosity beyond which every fibril is taut (sec theta_0 - 1); `None` without fibrils.
    fn phi_c(&self) -> Option<f64> {
        None
    }
    /// The porosity with s'(phi) = s in closed form, for laws that have one ([`invert_stress`] uses
    /// it instead of its iteration).
    fn inverse(&self, _s: f64) -> Option<f64> {
        None
    }
    /// The first porosity above 0 where ds'/dphi falls to zero, for a law that softens (fibril
    /// breaking's loading envelope): beyond it the law has no single inverse, and the diffusion
    /// problem is ill-posed. `None`: increasing throughout.
    fn softens_at(&self) -> Option<f64> {
        None
    }
    /// E in s' = E phi, for a law that is linear (then the model is linear diffusion but for the
    /// mobility, see `analysis::consolidation`).
    fn linear_modulus(&self) -> Option<f64> {
        None
    }
}

/// Why a load has no porosity under a stress law.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
#[error("the {law} law cannot reach s* = {s_star:.3e} E_f in {}", beyond(.bound))]
pub struct NoPreimage {
    /// The law's name.
    pub law: &'static str,
    /// The load, over E_f.
    pub s_star: f64,
    /// The bound of the law's stress that s* lies beyond.
    pub bound: StressBound,
}

/// Where a law's stress runs out: in tension the largest stress reached by the porosity `phi` (the
/// end of the search), in compression the least stress on the physical range J > 0.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum StressBound {
    /// In tension: the largest stress reached.
    Above {
        /// The stress.
        stress: f64,
        /// The porosity it is reached at.
        phi: f64,
    },
    /// In compression.
    Below {
        /// The least stress on J > 0.
        stress: f64,
    },
}

/// The side a [`NoPreimage`]'s stress lies beyond, and how far the law's stress goes there.
fn beyond(bound: &StressBound) -> String {
    match *bound {
        StressBound::Above { stress, phi } => {
            format!("tension: its stress is at most {stress:.3e} E_f up to phi = {phi:.3e}")
        }
        StressBound::Below { stress } => {
            format!("compression: its stress is bounded below by {stress:.3e} E_f (J > 0)")
        }
    }
}

/// The porosity with s'(phi) = s_star: bracketing, then Newton safeguarded by bisection, to round-off.
///
/// Works across the kinks of piecewise laws (the FIB toe/taut switch and J = 1) because every Newton
/// step that leaves the bracket is replaced by a bisection.
pub fn invert_stress(law: &dyn StressLaw, s_star: f64) -> Result<f64, NoPreimage> {
    if let Some(phi) = law.inverse(s_star) {
        return Ok(phi);
    }
    let f = |phi: f64| law.stress(phi) - s_star;
    // Bracket [lo, hi] with f(lo) <= 0 <= f(hi), starting from the reference state.
    let (mut lo, mut hi) = (0.0_f64, 0.0_f64);
    if f(0.0) < 0.0 {
        hi = 0.01;
        while f(hi) < 0.0 {
            lo = hi;
            hi *= 2.0;
            if hi > 1e6 {
                let bound = StressBound::Above { stress: law.stress(lo), phi: lo };
                return Err(NoPreimage { law: law.name(), s_star, bound });
            }
        }
    } else if f(0.0) > 0.0 {
        // Compression: J in (0, 1), approach J = 0 geometrically.
        lo = -0.5;
        while f(lo) > 0.0 {
            hi = lo;
            lo = -1.0 + (1.0 + lo) * 0.5;
            if 1.0 + lo < 1e-12 {
                return Err(NoPreimage {
                    law: law.name(),
                    s_star,
                    bound: StressBound::Below { stress: law.stress(lo) },
                });
            }
        }
    } else {
        return Ok(0.0);
    }
    Ok(invert_stress_between(law, s_star, lo, hi))
}

/// The porosity in [lo, hi] with s'(phi) = s_star, given s'(lo) <= s_star <= s'(hi) and the law
/// increasing on [lo, hi]: Newton safeguarded by bisection, to round-off ([`root`]).
pub fn invert_stress_between(law: &dyn StressLaw, s_star: f64, lo: f64, hi: f64) -> f64 {
    let residual = |phi: f64| {
        let (s, ds) = law.stress_and_slope(phi);
        (s - s_star, ds)
    };
    root::newton_bisection(residual, lo, hi).x
}

/// The steady state under a constant load s*: the porosity of [`invert_stress`] on the law's
/// increasing branch. `None` where there is none: a law that softens below s* reaches no steady
/// state (its run stops as ill-posed first).
pub fn steady_state(law: &dyn StressLaw, s_star: f64) -> Option<f64> {
    match law.softens_at() {
        Some(fold) if s_star > 0.0 => {
            (law.stress(fold) >= s_star).then(|| invert_stress_between(law, s_star, 0.0, fold))
        }
        _ => invert_stress(law, s_star).ok(),
    }
}

/// The paper's diffusivity D = k/J ds'/dphi (eq. 2.25).
pub fn diffusivity(law: &dyn StressLaw, permeability: Permeability, phi: f64) -> f64 {
    permeability.mobility(phi) * law.dstress(phi)
}

#[cfg(test)]
pub(crate) mod tests {
    use super::*;

    /// Central difference with a step scaled to phi, good to ~1e-9 relative for smooth laws.
    pub fn central_difference(f: impl Fn(f64) -> f64, x: f64) -> f64 {
        let h = 1e-6 * x.abs().max(1e-2);
        (f(x + h) - f(x - h)) / (2.0 * h)
    }

    /// s' = tanh(phi): increasing but bounded by 1 in tension, so a load of 2 has no preimage.
    struct Saturating;

    impl StressLaw for Saturating {
        fn name(&self) -> &'static str {
            "saturating"
        }
        fn stress_and_slope(&self, phi: f64) -> (f64, f64) {
            (phi.tanh(), 1.0 / phi.cosh().powi(2))
        }
    }

    /// A tension the law never reaches is refused (not searched for ever), with the largest stress
    /// found, which is the bound 1 to round-off.
    #[test]
    fn a_load_beyond_a_bounded_law_has_no_preimage() {
        match invert_stress(&Saturating, 2.0) {
            Err(NoPreimage { bound: StressBound::Above { stress, phi }, .. }) => {
                assert!((stress - 1.0).abs() <= f64::EPSILON && stress == phi.tanh(), "{stress} at {phi}")
            }
            other => panic!("expected no preimage, got {other:?}"),
        }
        // Below the bound it is found.
        let phi = invert_stress(&Saturating, 0.999).unwrap();
        assert!((phi - 0.999f64.atanh()).abs() < 1e-12, "{phi}");
    }

    /// Newton alone diverges on tanh from beyond |phi| = 1.09 (its step overshoots, further each
    /// time); from the middle of a wide bracket the safeguard's bisections bring it in, and the root
    /// is found to round-off.
    #[test]
    fn the_inversion_is_safeguarded_where_newton_alone_diverges() {
        for (root, lo, hi) in [(0.3, -8.0, 20.0), (-0.45, -30.0, 6.0), (1.5, 0.0, 40.0), (0.02, -3.0, 3.5)] {
            let phi = invert_stress_between(&Saturating, f64::tanh(root), lo, hi);
            assert!((phi - root).abs() <= 4.0 * f64::EPSILON * root.abs().max(1.0), "{phi} vs {root} in [{lo}, {hi}]");
        }
    }
}
