use super::jacobian::Entries;
use super::*;
use crate::physics::{invert_stress, Fib, NeoHookean, NeoHookeanCoefficients, NoPreimage};
use crate::sundials::{MatrixSink, Pattern};

/// A dense matrix for comparing Jacobians.
struct Dense {
    n: usize,
    a: Vec<f64>,
}

impl MatrixSink for Dense {
    fn set(&mut self, row: usize, col: usize, value: f64) {
        self.a[row * self.n + col] = value;
    }
}

fn states(n: usize) -> Vec<Vec<f64>> {
    // Profiles crossing the slack, toe and taut branches of the FIB law.
    let ramp: Vec<f64> = (0..n).map(|i| 0.07 * (1.0 - i as f64 / n as f64) - 0.005).collect();
    let wave: Vec<f64> = (0..n).map(|i| 0.03 + 0.02 * (i as f64 * 1.7).sin()).collect();
    vec![ramp, wave]
}

fn laws() -> Vec<(Arc<dyn StressLaw>, Permeability)> {
    vec![
        (Arc::new(Fib::paper()), Permeability::KozenyCarman { phi_0: 0.55 }),
        (Arc::new(NeoHookean::new(NeoHookeanCoefficients::new(0.6436, 0.3))), Permeability::Constant),
    ]
}

/// Heterogeneous grids: FIB with c_f, theta_0 and the stiffness varying, neo with a damaged
/// stiffness, NH with a permeability table; one profile shape each (gaussian, linear, table,
/// constant), for the stiffness and for the permeability.
fn heterogeneous(cells: usize) -> Vec<FiniteVolume> {
    use crate::physics::{Neo, Stiffened};
    // The profile shapes a scene can give (gaussian dip, linear, piecewise-linear table, constant).
    let gaussian = |z: f64| 1.0 - 0.6 * (-(z - 0.4f64).powi(2) / (2.0 * 0.15 * 0.15)).exp();
    let linear = |z: f64| 0.5 + z;
    let table = |z: f64| {
        let (zs, vs) = ([0.0, 0.3, 0.7, 1.0], [1.0, 0.4, 2.0, 0.8]);
        let k = zs.windows(2).position(|w| z <= w[1]).unwrap_or(2);
        vs[k] + (vs[k + 1] - vs[k]) * (z - zs[k]) / (zs[k + 1] - zs[k])
    };
    let constant = |_: f64| 0.7;
    let kc = Permeability::KozenyCarman { phi_0: 0.55 };
    let fib = |z: f64| -> Arc<dyn StressLaw> {
        let law = Arc::new(Fib::new(0.64 - 0.2 * z, 0.23 + 0.13 * z, 0.01, 0.3));
        Arc::new(Stiffened::new(law, gaussian(z)))
    };
    let neo = |z: f64| -> Arc<dyn StressLaw> { Arc::new(Stiffened::new(Arc::new(Neo::new(1.0, 0.3)), table(z))) };
    let nh = |z: f64| -> Arc<dyn StressLaw> {
        Arc::new(Stiffened::new(Arc::new(NeoHookean::new(NeoHookeanCoefficients::new(0.6436, 0.3))), linear(z)))
    };
    vec![
        FiniteVolume::heterogeneous(fib(0.0), kc, Medium::new(cells, fib, linear)),
        FiniteVolume::heterogeneous(neo(0.0), kc, Medium::new(cells, neo, gaussian)),
        // Only the stiffness varies: the common law's path (one evaluation over the grid).
        FiniteVolume::heterogeneous(
            neo(0.0),
            kc,
            Medium::new(cells, neo, gaussian).with_common_law(Arc::new(Neo::new(1.0, 0.3)), table),
        ),
        FiniteVolume::heterogeneous(nh(0.0), Permeability::Constant, Medium::new(cells, nh, table)),
        FiniteVolume::heterogeneous(
            nh(0.0),
            Permeability::Constant,
            Medium::new(cells, nh, table)
                .with_common_law(Arc::new(NeoHookean::new(NeoHookeanCoefficients::new(0.6436, 0.3))), linear),
        ),
        FiniteVolume::heterogeneous(fib(0.0), kc, Medium::new(cells, fib, constant)),
    ]
}

/// Every grid of the Jacobian tests: homogeneous and heterogeneous, with the boundary law.
fn grids(cells: usize) -> Vec<FiniteVolume> {
    let homogeneous = laws().into_iter().map(|(law, perm)| FiniteVolume::new(law, perm, cells));
    homogeneous.chain(heterogeneous(cells)).collect()
}

/// Relative difference of two Jacobians, entry by entry, against the largest entry of the row.
fn assert_close(analytic: &Dense, fd: &Dense, what: &str) {
    let n = analytic.n;
    for r in 0..n {
        let scale = (0..n).map(|c| fd.a[r * n + c].abs()).fold(1e-300, f64::max);
        for c in 0..n {
            let (a, f) = (analytic.a[r * n + c], fd.a[r * n + c]);
            assert!((a - f).abs() <= 2e-6 * scale, "{what}: entry ({r},{c}) analytic {a} fd {f}");
        }
    }
}

/// Central differences of the DAE residual: dr/dy + cj dr/dy', perturbing y by e and y' by cj e
/// together.
fn dae_finite_differences(fv: &mut FiniteVolume, end: MuscleEnd, cj: f64, y: &[f64], yp: &[f64]) -> Dense {
    let n = y.len();
    let mut fd = Dense { n, a: vec![0.0; n * n] };
    let (mut plus, mut minus) = (vec![0.0; n], vec![0.0; n]);
    for c in 0..n {
        let e = 1e-8;
        let (mut yy, mut yyp) = (y.to_vec(), yp.to_vec());
        yy[c] += e;
        yyp[c] += cj * e;
        fv.residual(end, &yy, &yyp, &mut plus);
        yy[c] -= 2.0 * e;
        yyp[c] -= 2.0 * cj * e;
        fv.residual(end, &yy, &yyp, &mut minus);
        for r in 0..n {
            fd.a[r * n + c] = (plus[r] - minus[r]) / (2.0 * e);
        }
    }
    fd
}

/// Central differences of the ODE right-hand side. Steps of 1e-8 do not straddle the kinks of the
/// FIB law at the test states.
fn ode_finite_differences(fv: &mut FiniteVolume, phi_b: f64, end: MuscleEnd, phi: &[f64]) -> Dense {
    let n = phi.len();
    let mut fd = Dense { n, a: vec![0.0; n * n] };
    let (mut plus, mut minus) = (vec![0.0; n], vec![0.0; n]);
    for c in 0..n {
        let e = 1e-8;
        let mut p = phi.to_vec();
        p[c] += e;
        fv.rhs(phi_b, end, &p, &mut plus);
        p[c] -= 2.0 * e;
        fv.rhs(phi_b, end, &p, &mut minus);
        for r in 0..n {
            fd.a[r * n + c] = (plus[r] - minus[r]) / (2.0 * e);
        }
    }
    fd
}

#[test]
fn ode_jacobian_matches_finite_differences() {
    let n = 12;
    for mut fv in grids(n) {
        let s_star = 0.024642857142857144;
        let phi_b = invert_stress(fv.law(), s_star).unwrap();
        for phi in states(n) {
            let mut analytic = Dense { n, a: vec![0.0; n * n] };
            fv.rhs_jacobian(phi_b, s_star, &phi, &mut analytic);
            let fd = ode_finite_differences(&mut fv, phi_b, s_star.into(), &phi);
            assert_close(&analytic, &fd, fv.law().name());
        }
    }
}

#[test]
fn dae_jacobian_matches_finite_differences() {
    let cells = 10;
    let n = cells + 1;
    for mut fv in grids(cells) {
        let s_star = 0.02;
        let cj = 37.0;
        for phi in states(cells) {
            let mut y = vec![0.065];
            y.extend(&phi);
            let yp: Vec<f64> = (0..n).map(|i| 0.1 * i as f64).collect();
            let mut analytic = Dense { n, a: vec![0.0; n * n] };
            fv.residual_jacobian(s_star, cj, &y, &mut analytic);
            let fd = dae_finite_differences(&mut fv, s_star.into(), cj, &y, &yp);
            assert_close(&analytic, &fd, fv.law().name());
        }
    }
}

/// A grid reuses its last evaluation only for the same inputs: a Jacobian asked after evaluations at
/// the same state, at another state, under another muscle end or under the other kind of end is,
/// bit for bit, the one a grid that never evaluated anything gives.
#[test]
fn jacobians_after_evaluations_are_those_of_a_fresh_grid() {
    let n = 12;
    let bits = |d: &Dense| d.a.iter().map(|x| x.to_bits()).collect::<Vec<_>>();
    for fv in grids(n) {
        let s_star = 0.024642857142857144;
        let phi_b = invert_stress(fv.law(), s_star).unwrap();
        let [ramp, wave] = <[Vec<f64>; 2]>::try_from(states(n)).unwrap();
        let ends = [MuscleEnd::Stress(s_star), MuscleEnd::Stress(0.5 * s_star), MuscleEnd::Inflow(-1e-3)];
        for end in ends {
            let fresh = |phi: &[f64]| {
                let mut d = Dense { n, a: vec![0.0; n * n] };
                fv.clone().rhs_jacobian(phi_b, end, phi, &mut d);
                bits(&d)
            };
            let mut used = fv.clone();
            let mut out = vec![0.0; n];
            for (before, phi) in [(&wave, &wave), (&ramp, &wave), (&wave, &ramp)] {
                for previous in ends {
                    used.rhs(phi_b, previous, before, &mut out);
                    let mut d = Dense { n, a: vec![0.0; n * n] };
                    used.rhs_jacobian(phi_b, end, phi, &mut d);
                    assert_eq!(bits(&d), fresh(phi), "{} after {previous:?}", fv.law().name());
                }
            }
        }
    }
}

/// Under a prescribed inflow both Jacobians match finite differences too, with the algebraic row
/// (1, -dB/dphi_0) of the face-flux condition; shortening and extension, every law.
#[test]
fn jacobians_under_a_prescribed_inflow_match_finite_differences() {
    let cells = 10;
    let n = cells + 1;
    // Homogeneous and heterogeneous grids: cell 0's law and the muscle face's permeability factor
    // enter the face-flux condition.
    for mut fv in grids(cells) {
        let name = fv.law().name();
        let cj = 37.0;
        for q in [0.05, -0.02] {
            for phi in states(cells) {
                let end = MuscleEnd::Inflow(q);
                let mut y = vec![fv.boundary_value(end, phi[0]).unwrap().0];
                y.extend(&phi);
                let yp: Vec<f64> = (0..n).map(|i| 0.1 * i as f64).collect();
                let mut analytic = Dense { n, a: vec![0.0; n * n] };
                fv.residual_jacobian(end, cj, &y, &mut analytic);
                let fd = dae_finite_differences(&mut fv, end, cj, &y, &yp);
                assert!(fv.take_boundary_failure().is_none());
                assert!(analytic.a[1] != 0.0, "{}: dB/dphi_0 is written", name);
                assert_close(&analytic, &fd, name);
                let mut ode = Dense { n: cells, a: vec![0.0; cells * cells] };
                fv.rhs_jacobian(f64::NAN, end, &phi, &mut ode);
                assert_close(&ode, &ode_finite_differences(&mut fv, f64::NAN, end, &phi), name);
            }
        }
    }
}

/// The boundary value satisfies the face-flux condition as written (not as solved), and the
/// prescribed inflow is the flux the cells see.
#[test]
fn the_boundary_value_satisfies_the_face_flux_condition() {
    for (law, perm) in laws() {
        let mut fv = FiniteVolume::new(law.clone(), perm, 40);
        for &phi_0 in &[-0.005, 0.0, 0.02, 0.07] {
            for &q in &[1.0, 0.01, 1e-6, 0.0, -1e-6, -0.01] {
                let (phi_b, _) = fv.boundary_value(MuscleEnd::Inflow(q), phi_0).unwrap();
                let scale = perm.mobility(phi_b) / (0.5 * fv.h());
                let flux = -scale * (law.stress(phi_0) - law.stress(phi_b));
                // Round-off of the stress difference as written, at the stresses' own size.
                let cancellation = 16.0 * f64::EPSILON * law.stress(phi_0).abs().max(law.stress(phi_b).abs()) * scale;
                assert!(
                    (flux - q).abs() <= 1e-12 * q.abs() + cancellation,
                    "{} phi_0={phi_0} q={q}: flux {flux} at phi_b={phi_b}",
                    law.name()
                );
            }
        }
        let mut dphi = vec![0.0; 40];
        fv.rhs(f64::NAN, MuscleEnd::Inflow(0.3), &states(40)[1], &mut dphi);
        assert_eq!(fv.fluxes()[0], 0.3);
    }
}

/// Fluid cannot leave faster than the face lets it: the largest outflow m(p) (s'_0 - s'(p))/(h/2)
/// over a fine scan of p bounds what is feasible, and a rate beyond it is refused with that limit.
#[test]
fn an_infeasible_shortening_rate_is_refused_with_the_limit() {
    let (law, perm): (Arc<dyn StressLaw>, _) = (Arc::new(Fib::paper()), Permeability::KozenyCarman { phi_0: 0.55 });
    let mut fv = FiniteVolume::new(law.clone(), perm, 40);
    let phi_0 = 0.02;
    let outflow = |p: f64| perm.mobility(p) * (law.stress(phi_0) - law.stress(p)) / (0.5 * fv.h());
    let most = (1..100_000).map(|i| outflow(phi_0 - 0.55 * i as f64 / 100_000.0)).fold(0.0, f64::max);
    let q = -1.01 * most;
    match fv.boundary_value(MuscleEnd::Inflow(q), phi_0) {
        Err(e @ BoundaryError::Infeasible { limit, .. }) => {
            // The turnover is found to round-off, the scan to its spacing: they agree to 1e-4.
            assert!(limit < 0.0 && (-limit - most).abs() <= 1e-4 * most, "limit {limit} vs scanned {most}");
            // The message names the direction, the rate asked for and the limit.
            let message = e.to_string();
            let (rate, at_most) = (format!("du/dt = {q:e}"), format!("at most {:e}", limit.abs()));
            assert!(message.contains("shortening") && message.contains(&rate), "{message}");
            assert!(message.contains(&at_most), "{message}");
        }
        other => panic!("expected an infeasible rate, got {other:?}"),
    }
    assert!(fv.boundary_value(MuscleEnd::Inflow(-0.99 * most), phi_0).is_ok());
}

/// A face flux that never turns over: the linear law with a mobility of 1 has G(p) = E (p - phi_0),
/// increasing down to J = 0, so the boundary value is phi_0 + q h / (2E) in closed form for every
/// outflow up to E (1 + phi_0) / (h/2), the flux at J = 0, and a faster one is refused with about
/// that flux as the limit and J = 0 as the closest boundary value.
#[test]
fn the_outflow_is_limited_at_j_zero_when_the_face_flux_never_turns_over() {
    use crate::physics::Linear;
    let (e, phi_0) = (0.6, 0.02);
    let mut fv = FiniteVolume::new(Arc::new(Linear::new(e)), Permeability::ConstantMobility, 40);
    let most = e * (1.0 + phi_0) / (0.5 * fv.h());
    for fraction in [1e-3, 0.5, 0.99, 0.999999] {
        let q = -fraction * most;
        let (phi_b, _) = fv.boundary_value(MuscleEnd::Inflow(q), phi_0).unwrap();
        let exact = phi_0 + q * 0.5 * fv.h() / e;
        assert!((phi_b - exact).abs() < 1e-14, "q = {q}: phi_b {phi_b} vs {exact}");
    }
    match fv.boundary_value(MuscleEnd::Inflow(-1.01 * most), phi_0) {
        // The bracket stops within 2^-22 of J = 0 (after 30 doublings of its step): the limit is
        // the flux there, an outflow just short of the closed form.
        Err(BoundaryError::Infeasible { limit, closest, .. }) => {
            assert!(limit < 0.0 && -limit <= most && -limit > (1.0 - 1e-6) * most, "limit {limit} vs -{most}");
            assert!(closest > -1.0 && closest < -1.0 + 1e-6, "closest {closest}");
        }
        other => panic!("expected an infeasible rate, got {other:?}"),
    }
    // A first cell already at J = 1e-12: the bracket halves its way to J = 0 itself, and the
    // limit is the flux there, E (1 + phi_0) / (h/2) (to the digits 1 + phi_0 keeps, 1e-4).
    let phi_0 = -1.0 + 1e-12;
    let most = e * (1.0 + phi_0) / (0.5 * fv.h());
    match fv.boundary_value(MuscleEnd::Inflow(-2.0 * most), phi_0) {
        Err(BoundaryError::Infeasible { limit, closest, .. }) => {
            assert!((limit + most).abs() < 1e-3 * most, "limit {limit} vs -{most}");
            assert!(closest >= -1.0 && closest < phi_0, "closest {closest}");
        }
        other => panic!("expected an infeasible rate, got {other:?}"),
    }
}

/// s'(phi) = tanh(phi - c) + tanh(c): increasing everywhere, with its inflection at phi = c.
struct ShiftedSaturating(f64);

impl StressLaw for ShiftedSaturating {
    fn name(&self) -> &'static str {
        "shifted-saturating"
    }
    fn stress_and_slope(&self, phi: f64) -> (f64, f64) {
        ((phi - self.0).tanh() + self.0.tanh(), 1.0 / (phi - self.0).cosh().powi(2))
    }
}

/// With a mobility of 1, G(p) = s'(p) - s'(phi_0) - q h/2, so the boundary value is the closed
/// form c + atanh(q h/2 + s'(phi_0) - tanh c). Its root sits near the inflection c, far from
/// phi_0 = 0: the bracket's doubling steps end with a bracket some c/2 wide, whose middle is well
/// beyond |p - c| = 1.09, where Newton alone on tanh overshoots further each step. The safeguard's
/// bisections bring it in, and the root is found to round-off.
#[test]
fn the_face_flux_solve_is_safeguarded_where_newton_alone_diverges() {
    for (c, offset) in [(20.0, 0.1), (20.0, -0.3), (45.0, 0.02), (7.0, 0.25)] {
        let law = ShiftedSaturating(c);
        let mut fv = FiniteVolume::new(Arc::new(ShiftedSaturating(c)), Permeability::ConstantMobility, 10);
        let root: f64 = c + offset;
        let q = (law.stress(root) - law.stress(0.0)) / (0.5 * fv.h());
        let (phi_b, _) = fv.boundary_value(MuscleEnd::Inflow(q), 0.0).unwrap();
        let exact = c + (0.5 * q * fv.h() + law.stress(0.0) - c.tanh()).atanh();
        // atanh near 0 loses nothing; the bound is the round-off of a porosity of size c.
        assert!((phi_b - exact).abs() <= 8.0 * f64::EPSILON * c, "c = {c}: phi_b {phi_b} vs {exact}");
        assert!((phi_b - root).abs() <= 1e-13 * c, "c = {c}: phi_b {phi_b} vs {root}");
    }
}

/// A stress beyond a bounded law (here s' < 1 + tanh c) has no boundary value: the residual's
/// algebraic row is NaN, and the reason is kept, once, for the integrator to ask (IDA then retries
/// a smaller step rather than taking the NaN). The cells' rows are still those of the state.
#[test]
fn an_unreachable_stress_is_kept_as_the_boundary_failure() {
    let c = 0.5;
    let mut fv = FiniteVolume::new(Arc::new(ShiftedSaturating(c)), Permeability::ConstantMobility, 4);
    let (y, yp) = (vec![0.1, 0.1, 0.05, 0.02, 0.0], vec![0.0; 5]);
    let mut r = vec![0.0; 5];
    fv.residual(MuscleEnd::Stress(0.3), &y, &yp, &mut r);
    assert!(r.iter().all(|v| v.is_finite()) && fv.take_boundary_failure().is_none());
    fv.residual(MuscleEnd::Stress(1.0 + c.tanh() + 0.5), &y, &yp, &mut r);
    assert!(r[0].is_nan() && r[1..].iter().all(|v| v.is_finite()), "{r:?}");
    match fv.take_boundary_failure() {
        Some(BoundaryError::Unreachable(NoPreimage {
            bound: crate::physics::StressBound::Above { stress, .. },
            ..
        })) => {
            assert!((stress - (1.0 + c.tanh())).abs() < 1e-12, "{stress}")
        }
        other => panic!("expected an unreachable stress, got {other:?}"),
    }
    assert!(fv.take_boundary_failure().is_none(), "the failure is taken once");
}

/// The inflow's rate is its derivative along the ODE: Q_0 at (phi + e phi', phi_b(t + e), s*(t + e)).
#[test]
fn inflow_rate_is_the_time_derivative_along_the_ode() {
    let n = 20;
    for mut fv in grids(n) {
        let law = fv.law_arc();
        let s_at = |t: f64| 0.02 * (1.0 - (3.0 * t).cos()) + 0.001;
        let ds_at = |t: f64| 0.06 * (3.0 * t).sin();
        let t = 0.4;
        let phi = &states(n)[1];
        let phi_b = invert_stress(law.as_ref(), s_at(t)).unwrap();
        let mut dphi = vec![0.0; n];
        fv.rhs(phi_b, s_at(t), phi, &mut dphi);
        let dphi_b = ds_at(t) / law.dstress(phi_b);
        let (q, rate) = fv.inflow_and_rate(phi_b, dphi_b, s_at(t), ds_at(t), phi[0], dphi[0]);
        assert!((q - fv.fluxes()[0]).abs() < 1e-15 * q.abs().max(1.0));
        let e = 1e-7;
        let q_at = |sign: f64| {
            let p: Vec<f64> = phi.iter().zip(&dphi).map(|(p, d)| p + sign * e * d).collect();
            let tt = t + sign * e;
            fv.inflow_and_rate(invert_stress(law.as_ref(), s_at(tt)).unwrap(), 0.0, s_at(tt), 0.0, p[0], 0.0).0
        };
        let fd = (q_at(1.0) - q_at(-1.0)) / (2.0 * e);
        assert!((rate - fd).abs() < 1e-6 * fd.abs().max(1.0), "{}: rate {rate} vs {fd}", law.name());
    }
}

#[test]
fn patterns_are_the_tridiagonal_structure_the_jacobians_write() {
    let cells = 9;
    let fv = FiniteVolume::new(Arc::new(Fib::paper()), Permeability::KozenyCarman { phi_0: 0.55 }, cells);
    assert_eq!(fv.ode_pattern(), Pattern::banded(cells, 1, 1));
    let tridiagonal = Pattern::banded(cells + 1, 1, 1).entries().filter(|&e| e != (0, 1)).collect::<Vec<_>>();
    assert_eq!(fv.dae_pattern(), Pattern::from_entries(cells + 1, tridiagonal));
    // And the Jacobians at a real state write nothing else.
    let mut fv = fv;
    let (mut dae, mut ode) = (Entries(Vec::new()), Entries(Vec::new()));
    let phi = &states(cells)[1];
    let mut y = vec![0.06];
    y.extend(phi);
    fv.residual_jacobian(0.02, 37.0, &y, &mut dae);
    fv.rhs_jacobian(0.06, 0.02, phi, &mut ode);
    assert_eq!(Pattern::from_entries(cells + 1, dae.0), fv.dae_pattern());
    assert_eq!(Pattern::from_entries(cells, ode.0), fv.ode_pattern());
}

/// The scheme is conservative: sum_i h d phi_i/dt = Q_0 (inflow at the muscle), Q_N = 0.
#[test]
fn fluxes_telescope_to_the_inflow() {
    let n = 50;
    for mut fv in grids(n) {
        let phi = &states(n)[1];
        let mut dphi = vec![0.0; n];
        fv.rhs(0.06, 0.0246, phi, &mut dphi);
        let volume_rate: f64 = dphi.iter().sum::<f64>() * fv.h();
        assert!((volume_rate - fv.fluxes()[0]).abs() < 1e-12 * fv.fluxes()[0].abs());
    }
}

/// The heterogeneous right-hand side is the module docs' formula: cell laws at the centres, the
/// permeability factor at the face positions (Z = 0 for the muscle face), written out here.
#[test]
fn heterogeneous_fluxes_are_the_documented_scheme() {
    use crate::physics::Stiffened;
    let n = 16;
    let h = 1.0 / n as f64;
    let kc = Permeability::KozenyCarman { phi_0: 0.55 };
    let stiffness = |z: f64| 1.0 - 0.5 * (-(z - 0.3f64).powi(2) / 0.02).exp();
    let kappa = |z: f64| 0.4 + z * z;
    let law_at = |z: f64| -> Arc<dyn StressLaw> { Arc::new(Stiffened::new(Arc::new(Fib::paper()), stiffness(z))) };
    let mut fv = FiniteVolume::heterogeneous(law_at(0.0), kc, Medium::new(n, law_at, kappa));
    let phi = &states(n)[1];
    let (phi_b, s_star) = (0.05, 0.012);
    let mut dphi = vec![0.0; n];
    fv.rhs(phi_b, s_star, phi, &mut dphi);
    let s: Vec<f64> = (0..n).map(|i| Fib::paper().stress(phi[i]) * stiffness((i as f64 + 0.5) * h)).collect();
    let mut q = vec![0.0; n + 1];
    q[0] = -kappa(0.0) * kc.mobility(phi_b) * (s[0] - s_star) / (h / 2.0);
    for f in 1..n {
        q[f] = -kappa(f as f64 * h) * kc.mobility(0.5 * (phi[f - 1] + phi[f])) * (s[f] - s[f - 1]) / h;
    }
    for i in 0..n {
        let expected = -(q[i + 1] - q[i]) / h;
        assert!((dphi[i] - expected).abs() < 1e-12 * expected.abs().max(1e-3), "cell {i}: {} vs {expected}", dphi[i]);
    }
    // The boundary equation is the law at Z = 0.
    assert_eq!(fv.law().stress(phi_b), Fib::paper().stress(phi_b) * stiffness(0.0));
}

/// A medium whose laws are one law times the stiffness gives, through its common law, the
/// numbers the cell laws give, to the last bit (a_i s' either way).
#[test]
fn the_common_law_path_equals_the_cell_laws() {
    let grids = heterogeneous(40);
    // (cell laws, common law): neo, then NH.
    for (a, b) in [(&grids[1], &grids[2]), (&grids[3], &grids[4])] {
        let (mut a, mut b) = (a.clone(), b.clone());
        let y: Vec<f64> = (0..41).map(|i| 0.02 + 0.001 * (i as f64).sin()).collect();
        let yp = vec![0.01; 41];
        let (mut ra, mut rb) = (vec![0.0; 41], vec![0.0; 41]);
        a.residual(MuscleEnd::Stress(0.01), &y, &yp, &mut ra);
        b.residual(MuscleEnd::Stress(0.01), &y, &yp, &mut rb);
        assert!(ra.iter().zip(&rb).all(|(x, y)| x.to_bits() == y.to_bits()), "{ra:?} vs {rb:?}");
    }
}
