//! Tests that catch wrong physics, each against something the code under test did not produce: a
//! converged value from an independent program, the closed forms of docs/model.md written out here again,
//! exact identities between output columns, and the scheme's observed order of convergence.

use crate::common;

use tendon::drive::{run, ModelRun, Status};
use tendon::physics::Permeability;
use tendon::scene::Scene;

fn scene(text: &str) -> Scene {
    common::scene("physics", text)
}

fn completed(runs: &[ModelRun], name: &str) -> ModelRun {
    let m = runs.iter().find(|m| m.model.name() == name).expect("model ran").clone();
    assert_eq!(m.status, Status::Completed, "{name} failed");
    m
}

/// FIB loaded by s* = 0.069 GPa to t = 1 on `cells` cells, with the given `[solver]`/`[output]` text.
fn fib_loading(cells: usize, rest: &str) -> ModelRun {
    let runs = run(&scene(&format!(
        "models = [\"FIB\"]\n[load]\nkind = \"constant\"\ns_star = 0.069\nt_end = 1.0\n[mesh]\ncells = {cells}\n{rest}"
    )))
    .models;
    completed(&runs, "FIB")
}

/// The paper's base parameters (docs/model.md), over E_f.
const C_F: f64 = 0.64;
const THETA_0: f64 = 0.29;
const NU: f64 = 0.3;
const E_M: f64 = 0.01;
const PHI_0: f64 = 0.55;
const S_STAR: f64 = 0.069 / 2.8;

/// The FIB law of docs/model.md written out again, independent of `tendon::physics`: (s', ds'/dphi, s_f,
/// s_m, R_c). The toe is evaluated as written there (2J - 3 + J^-2), which loses digits at small
/// strain: the comparisons below allow for that.
fn fib(phi: f64) -> (f64, f64, f64, f64, f64) {
    let j = 1.0 + phi;
    let (c1, d1) = (E_M / (4.0 * (1.0 + NU)), E_M / (6.0 * (1.0 - 2.0 * NU)));
    let s_m = 2.0 * (1.0 - C_F) * (c1 * (j - 1.0 / j) + d1 * (j - 1.0));
    let ds_m = 2.0 * (1.0 - C_F) * (c1 * (1.0 + 1.0 / (j * j)) + d1);
    let sin2 = THETA_0.sin().powi(2);
    let (s_f, ds_f) = if j < 1.0 {
        (0.0, 0.0)
    } else if j < 1.0 / THETA_0.cos() {
        (C_F * (2.0 * j - 3.0 + 1.0 / (j * j)) / (3.0 * sin2), C_F * (2.0 - 2.0 / (j * j * j)) / (3.0 * sin2))
    } else {
        let slope = 2.0 * (1.0 - THETA_0.cos().powi(3)) / (3.0 * sin2);
        (C_F * (slope * j - 1.0), C_F * slope)
    };
    // R_c = sqrt(1 - J^-2)/sin theta_0 (eq. 2.14), with 1 - J^-2 = phi (2 + phi)/J^2 so that small phi
    // keep their digits (1 - 1/J^2 loses ~1e-16/phi of them).
    let r_c = if phi <= 0.0 { 0.0 } else { ((phi * (2.0 + phi)).sqrt() / (j * THETA_0.sin())).min(1.0) };
    (s_f + s_m, ds_f + ds_m, s_f, s_m, r_c)
}

/// The NH law with E = E_T = c_f + (1 - c_f) E_m: (s', ds'/dphi).
fn neo_hookean(phi: f64) -> (f64, f64) {
    let e_t = C_F + (1.0 - C_F) * E_M;
    let (c1, d1) = (e_t / (4.0 * (1.0 + NU)), e_t / (6.0 * (1.0 - 2.0 * NU)));
    let j = 1.0 + phi;
    (2.0 * c1 * (j - 1.0 / j) + 2.0 * d1 * (j - 1.0), 2.0 * c1 * (1.0 + 1.0 / (j * j)) + 2.0 * d1)
}

/// The normalised Kozeny-Carman mobility k/J = (phi/Phi_0 + 1)^3 / (1 + phi)^2.
fn kozeny_carman_mobility(phi: f64) -> f64 {
    (phi / PHI_0 + 1.0).powi(3) / (1.0 + phi).powi(2)
}

#[test]
fn permeability_and_mobility_are_their_closed_forms() {
    let kc = Permeability::KozenyCarman { phi_0: PHI_0 };
    for phi in [-0.2, -0.01, 0.0, 0.01, 0.0246, 0.059944, 0.1, 0.3] {
        let j = 1.0 + phi;
        let cases = [
            ("kozeny-carman", kc, (phi / PHI_0 + 1.0).powi(3) / j, kozeny_carman_mobility(phi)),
            ("constant", Permeability::Constant, 1.0, 1.0 / j),
            ("constant-mobility", Permeability::ConstantMobility, j, 1.0),
        ];
        for (name, perm, k, m) in cases {
            assert!((perm.k(phi) - k).abs() <= 1e-15 * k, "{name} k({phi}) = {} vs {k}", perm.k(phi));
            assert!((perm.mobility(phi) - m).abs() <= 1e-15 * m, "{name} m({phi}) = {} vs {m}", perm.mobility(phi));
        }
    }
    // Two numbers by hand: m(0.1) = (0.1/0.55 + 1)^3 / 1.21 = (13/11)^3 / 1.21.
    assert!((kc.mobility(0.1) - 2197.0 / 1331.0 / 1.21).abs() < 1e-15);
    assert!((kc.k(0.1) - 2197.0 / 1331.0 / 1.1).abs() < 1e-15);
}

/// Figure 6b's FIB scene at 400 cells, R_c(Z = 1, t = 21) and at the last cell centre.
///
/// Reference: `bench/peers/cvode_band.c`, a plain C program on Debian's CVODE with SUNDIALS' own band
/// solver and its own implementation of the same scheme (none of this crate's code), run as
/// `cvode_band 400 RTOL RTOL phi.csv`: R_c(1, 21), extrapolated to Z = 1 as the tool does
/// (phi_{N-1} + (phi_{N-1} - phi_{N-2})/8), is 0.2546188997 at rtol 1e-10, 0.2546188837 at 1e-11 and
/// 0.2546188844 at 1e-12; at the last cell centre (Z = 0.99875, from phi.csv) 0.2546187757,
/// 0.2546187597 and 0.2546187604. The values pinned are those of rtol 1e-12, good to ~1e-9 (the issue's 0.25461888 and
/// 0.25461876). A first-order face mobility moves R_c(1, 21) by 9.6e-6, a Kozeny-Carman exponent of 2 by 1.4e-3.
#[test]
fn recruitment_at_the_bone_matches_an_independent_solve() {
    let runs = run(&scene(
        r#"
models = ["FIB"]
[load]
kind = "load-unload"
s_star = 0.069
t1 = 3.0
t2 = 21.0
[mesh]
cells = 400
[solver]
rtol = 1e-9
atol = 1e-12
[output]
times = [21.0]
probes = [0.99875, 1.0]
probe_fields = ["R_c"]
"#,
    ))
    .models;
    let m = completed(&runs, "FIB");
    let probes = m.probes.as_ref().unwrap();
    let r_c = probes.column("R_c").unwrap();
    let (centre, bone) = (r_c[0], r_c[1]);
    eprintln!("R_c(1, 21) = {bone:.10}, at the last centre {centre:.10}");
    // Measured: both within 3e-10 of the independent solve at this rtol.
    assert!((bone - 0.2546188844).abs() < 1e-8, "R_c(1, 21) = {bone}, independent solve 0.2546188844");
    assert!((centre - 0.2546187604).abs() < 1e-8, "R_c(0.99875, 21) = {centre}, independent solve 0.2546187604");
}

/// The load of the invariants scene: s* on [0, 3], 0 after.
fn s_star_at(t: f64) -> f64 {
    if t <= 3.0 {
        S_STAR
    } else {
        0.0
    }
}

const CELLS: usize = 400;

/// Loading and unloading of both laws, with every field at times on both load phases.
fn invariants_runs() -> Vec<ModelRun> {
    run(&scene(&format!(
        r#"
models = ["FIB", "NH"]
[load]
kind = "load-unload"
s_star = 0.069
t1 = 3.0
t2 = 6.0
[mesh]
cells = {CELLS}
[solver]
rtol = 1e-8
atol = 1e-11
[output]
times = [0.25, 1.0, 2.5, 3.5, 6.0]
fields = ["phi", "stress", "U", "P", "s_f", "s_m", "e_f", "e_m", "R_c", "D", "taut_area_fraction"]
averages = true
"#
    )))
    .models
}

/// One time's block of a fields table: (Z, column values) for the named columns.
struct Block {
    t: f64,
    z: Vec<f64>,
    columns: Vec<Vec<f64>>,
}

fn blocks(m: &ModelRun, names: &[&str]) -> Vec<Block> {
    let table = m.fields.as_ref().expect("fields written");
    let index: Vec<usize> = names.iter().map(|n| table.columns().iter().position(|c| c == n).expect(n)).collect();
    let mut out: Vec<Block> = Vec::new();
    for r in table.rows() {
        if out.last().is_none_or(|b| b.t != r[0]) {
            out.push(Block { t: r[0], z: Vec::new(), columns: vec![Vec::new(); names.len()] });
        }
        let b = out.last_mut().unwrap();
        b.z.push(r[1]);
        for (c, &k) in b.columns.iter_mut().zip(&index) {
            c.push(r[k]);
        }
    }
    assert_eq!(out.len(), 5, "{} output times", out.len());
    for b in &out {
        assert_eq!(b.z.len(), CELLS + 2, "Z = 0, the centres and Z = 1");
    }
    out
}

/// The stress columns against the laws written out here, and P, D, s_f + s_m, e_f, e_m, R_c from
/// their definitions, at every written point.
#[test]
fn local_quantities_are_their_definitions() {
    let runs = invariants_runs();
    for name in ["FIB", "NH"] {
        let m = completed(&runs, name);
        let fibrils = name == "FIB";
        let names: &[&str] = if fibrils {
            &["phi", "stress", "P", "D", "s_f", "s_m", "e_f", "e_m", "R_c", "taut_area_fraction"]
        } else {
            &["phi", "stress", "P", "D"]
        };
        for b in blocks(&m, names) {
            let s_star = s_star_at(b.t);
            for k in 0..b.z.len() {
                let value = |c: usize| b.columns[c][k];
                let phi = value(0);
                let (s, ds) = if fibrils {
                    let l = fib(phi);
                    (l.0, l.1)
                } else {
                    neo_hookean(phi)
                };
                let at = format!("{name} t = {} Z = {}", b.t, b.z[k]);
                // The toe as written loses ~1e-16/phi^2 relative; 1e-12 of the load covers it.
                assert!((value(1) - s).abs() <= 1e-12 * S_STAR, "{at}: stress {} vs {s}", value(1));
                // P = s' - s*(t): the total stress is uniform and equals the load.
                assert!((value(2) - (value(1) - s_star)).abs() <= 1e-15, "{at}: P {} vs s' - s*", value(2));
                let d = kozeny_carman_mobility(phi) * ds;
                assert!((value(3) - d).abs() <= 1e-12 * d, "{at}: D {} vs m ds'/dphi = {d}", value(3));
                if fibrils {
                    let (_, _, s_f, s_m, r_c) = fib(phi);
                    assert!((value(4) + value(5) - value(1)).abs() <= 1e-15, "{at}: s_f + s_m != s'");
                    assert!((value(4) - s_f).abs() <= 1e-12 * S_STAR, "{at}: s_f {} vs {s_f}", value(4));
                    assert!((value(5) - s_m).abs() <= 1e-14 * S_STAR, "{at}: s_m {} vs {s_m}", value(5));
                    assert_eq!(value(6), value(4), "{at}: e_f = s_f (over E_f)");
                    assert!((value(7) - (1.0 - C_F) * phi).abs() <= 1e-16, "{at}: e_m {} vs (1 - c_f) phi", value(7));
                    assert!((value(8) - r_c).abs() <= 1e-12, "{at}: R_c {} vs {r_c}", value(8));
                    // The taut area fraction is R_c^2 (eq. 2.14).
                    assert!((value(9) - r_c * r_c).abs() <= 1e-12, "{at}: taut area {} vs R_c^2", value(9));
                }
            }
            // The muscle boundary: s'(phi(0, t)) = s*(t), so P(0, t) = 0. IDA's Newton iteration
            // solves the algebraic row to round-off (measured: |P(0)| <= 4e-18); P = +s* there, or a
            // boundary value off by the tolerances, would be far outside.
            let p0 = b.columns[2][0];
            assert!(p0.abs() <= 1e-14, "{name} t = {}: P(0) = {p0:e}", b.t);
        }
    }
}

/// U(Z) = -int_Z^1 phi: U(1) = 0, U(0) = -e_avg, and at every point the integral by the trapezoid
/// rule over the written profile; s_avg and e_avg the midpoint sums over the cells.
#[test]
fn displacement_and_averages_are_integrals_of_the_profile() {
    let runs = invariants_runs();
    let h = 1.0 / CELLS as f64;
    for name in ["FIB", "NH"] {
        let m = completed(&runs, name);
        let averages = m.averages.as_ref().unwrap();
        let (s_avg, e_avg) = (averages.column("s_avg").unwrap(), averages.column("e_avg").unwrap());
        for (n, b) in blocks(&m, &["phi", "stress", "U"]).iter().enumerate() {
            let (phi, stress, u) = (&b.columns[0], &b.columns[1], &b.columns[2]);
            let at = format!("{name} t = {}", b.t);
            let centres = 1..=CELLS;
            let e: f64 = centres.clone().map(|k| phi[k]).sum::<f64>() * h;
            let s: f64 = centres.map(|k| stress[k]).sum::<f64>() * h;
            assert!((e_avg[n] - e).abs() <= 1e-15, "{at}: e_avg {} vs {e}", e_avg[n]);
            assert!((s_avg[n] - s).abs() <= 1e-15, "{at}: s_avg {} vs {s}", s_avg[n]);
            assert_eq!(u[CELLS + 1], 0.0, "{at}: U(1)");
            assert!((u[0] + e_avg[n]).abs() <= 1e-15, "{at}: U(0) = {} vs -e_avg = {}", u[0], -e_avg[n]);
            // At the centres, the trapezoid rule from Z = 1 down over Z = 1 and the centres. It differs
            // from the cell-average sum the tool writes by h (phi_{N-1} - phi_{N-2})/32, which the
            // no-flux end keeps below 1e-10 here (measured: 2e-11); U placed half a cell off (h phi_i
            // instead of h phi_i/2 at a centre) would be off by h phi_i/2, up to 7.5e-5.
            let mut integral = 0.0;
            for k in (1..=CELLS).rev() {
                integral += 0.5 * (b.z[k + 1] - b.z[k]) * (phi[k + 1] + phi[k]);
                assert!((u[k] + integral).abs() <= 1e-9, "{at} Z = {}: U {} vs -int phi {}", b.z[k], u[k], -integral);
            }
        }
    }
}

/// FIB with Kozeny-Carman permeability converges at second order in space: the observed order from
/// the differences between 200, 400 and 800 cells (p = log2(|u200 - u400| / |u400 - u800|)) in phi at
/// fixed probes and times and in the fluid volume e_avg is at least 1.7. The time tolerance is tight
/// enough (rtol 1e-10) that the time error (~1e-11) stays far below the differences (~5e-6 and
/// ~1e-7). Measured: 2.1 for phi and for e_avg; a first-order face mobility gives about 1.
#[test]
fn fib_converges_at_second_order_in_space() {
    let at = |cells: usize| {
        let m = fib_loading(
            cells,
            "[solver]\nrtol = 1e-10\natol = 1e-13\n[output]\ntimes = [0.05, 0.1, 0.25, 0.5, 1.0]\n\
             probes = [0.0, 0.25, 0.5, 0.75, 1.0]\naverages = true\n",
        );
        (
            m.probes.as_ref().unwrap().column("phi").unwrap().to_vec(),
            m.averages.as_ref().unwrap().column("e_avg").unwrap().to_vec(),
        )
    };
    let (coarse, medium, fine) = (at(200), at(400), at(800));
    let max_difference = |a: &[f64], b: &[f64]| {
        assert_eq!(a.len(), b.len());
        a.iter().zip(b).map(|(x, y)| (x - y).abs()).fold(0.0, f64::max)
    };
    for (what, c, m, f) in [("phi", &coarse.0, &medium.0, &fine.0), ("e_avg", &coarse.1, &medium.1, &fine.1)] {
        let (d1, d2) = (max_difference(c, m), max_difference(m, f));
        let order = (d1 / d2).log2();
        eprintln!("{what}: |u200 - u400| = {d1:e}, |u400 - u800| = {d2:e}, order {order:.3}");
        assert!(order >= 1.7, "{what}: observed order {order} ({d1:e}, {d2:e})");
    }
}

/// The scheme of docs/model.md written out at a state crossing every FIB branch: interior fluxes with the
/// mobility at the mean of the two cells, the muscle face half a cell from phi_b, no flux at the bone.
#[test]
fn fluxes_are_the_schemes_closed_form() {
    use std::sync::Arc;
    use tendon::discretisation::FiniteVolume;
    let phi = [0.07, 0.055, 0.03, 0.012, -0.004, 0.002];
    let n = phi.len();
    let h = 1.0 / n as f64;
    let (phi_b, s_star) = (0.0599437, S_STAR);
    let mut fv = FiniteVolume::new(
        Arc::new(tendon::physics::Fib::new(C_F, THETA_0, E_M, NU)),
        Permeability::KozenyCarman { phi_0: PHI_0 },
        n,
    );
    let mut dphi = vec![0.0; n];
    fv.rhs(phi_b, s_star, &phi, &mut dphi);
    let s = |p: f64| fib(p).0;
    let mut q = vec![-kozeny_carman_mobility(phi_b) * (s(phi[0]) - s_star) / (h / 2.0)];
    q.extend((1..n).map(|f| -kozeny_carman_mobility(0.5 * (phi[f - 1] + phi[f])) * (s(phi[f]) - s(phi[f - 1])) / h));
    q.push(0.0);
    // The toe as written here loses ~1e-16 absolute in s' near J = 1, which m/h turns into ~1e-15.
    let close = |a: f64, b: f64| (a - b).abs() <= 1e-12 * b.abs() + 1e-14;
    for (f, (&ours, &theirs)) in fv.fluxes().iter().zip(&q).enumerate() {
        assert!(close(ours, theirs), "face {f}: Q {ours} vs {theirs}");
    }
    for i in 0..n {
        let expected = -(q[i + 1] - q[i]) / h;
        assert!(close(dphi[i], expected), "cell {i}: {} vs {expected}", dphi[i]);
    }
}

/// The stress laws against docs/model.md's closed forms (written out above), on every FIB branch and in
/// compression: s', ds'/dphi, the fibril and matrix parts and R_c, also through the batch evaluation.
#[test]
fn stress_laws_are_their_closed_forms() {
    use tendon::physics::{Fib, Linear, NeoHookean, NeoHookeanCoefficients, StressLaw};
    let fib_law = Fib::new(C_F, THETA_0, E_M, NU);
    let e_t = C_F + (1.0 - C_F) * E_M;
    let nh = NeoHookean::new(NeoHookeanCoefficients::new(e_t, NU));
    let linear = Linear::new(e_t);
    assert!((fib_law.phi_c() - (1.0 / THETA_0.cos() - 1.0)).abs() < 1e-15);
    // Slack, J = 1, toe (through small strain where the toe as written keeps ~1e-10 relative), the
    // switch, all taut, and compression for NH.
    let phi: Vec<f64> = vec![-0.5, -0.1, -1e-3, 0.0, 1e-3, 0.01, 0.03, 0.0435, 0.0436, 0.05, 0.0599, 0.2, 1.0];
    let (mut s, mut d) = (vec![0.0; phi.len()], vec![0.0; phi.len()]);
    let close = |a: f64, b: f64| (a - b).abs() <= 1e-12 * b.abs().max(1e-3);
    fib_law.stress_and_slope_into(&phi, &mut s, &mut d);
    for (k, &p) in phi.iter().enumerate() {
        let (stress, slope, s_f, s_m, r_c) = fib(p);
        assert!(close(fib_law.stress(p), stress) && close(s[k], stress), "FIB s'({p}) = {} vs {stress}", s[k]);
        assert!(close(fib_law.dstress(p), slope) && close(d[k], slope), "FIB ds'({p}) = {} vs {slope}", d[k]);
        let c = fib_law.components(p).expect("FIB has fibrils");
        assert!(close(c.s_f, s_f) && close(c.s_m, s_m), "FIB parts at {p}: {c:?} vs {s_f}, {s_m}");
        assert!(close(c.e_f, s_f) && close(c.e_m, (1.0 - C_F) * p), "FIB strains at {p}: {c:?}");
        assert!((c.r_c - r_c).abs() <= 1e-12 && (fib_law.r_c(p) - r_c).abs() <= 1e-12, "R_c({p}) = {}", c.r_c);
    }
    for law in [&nh as &dyn StressLaw, &linear] {
        law.stress_and_slope_into(&phi, &mut s, &mut d);
        for (k, &p) in phi.iter().enumerate() {
            let (stress, slope) = if law.name() == "NH" { neo_hookean(p) } else { (e_t * p, e_t) };
            assert!(close(law.stress(p), stress) && close(s[k], stress), "{} s'({p})", law.name());
            assert!(close(law.dstress(p), slope) && close(d[k], slope), "{} ds'({p})", law.name());
            assert_eq!(law.stress_and_slope(p), (law.stress(p), law.dstress(p)));
            assert!(law.components(p).is_none(), "{} has no fibrils", law.name());
        }
    }
    assert_eq!((fib_law.name(), nh.name(), linear.name()), ("FIB", "NH", "linear"));
}

/// U and Q asked for only at probes (no fields): U(0) = -e_avg, U(1) = 0, and Q(1) = 0 (the bone).
#[test]
fn probe_only_displacement_is_the_integral_of_phi() {
    let m = fib_loading(
        100,
        "[output]\ntimes = [0.5, 1.0]\nprobes = [0.0, 1.0]\nprobe_fields = [\"U\", \"Q\"]\naverages = true\n",
    );
    assert!(m.fields.is_none());
    let probes = m.probes.as_ref().unwrap();
    let (u, q) = (probes.column("U").unwrap(), probes.column("Q").unwrap());
    let e_avg = m.averages.as_ref().unwrap().column("e_avg").unwrap();
    for (n, e) in e_avg.iter().enumerate() {
        assert!(*e > 0.01, "loaded: e_avg {e}");
        assert!((u[2 * n] + e).abs() <= 1e-15, "U(0) = {} vs -e_avg = {}", u[2 * n], -e);
        assert_eq!((u[2 * n + 1], q[2 * n + 1]), (0.0, 0.0), "U and Q at the bone");
        assert!(q[2 * n] > 0.0, "inflow at the muscle while loading: {}", q[2 * n]);
    }
}

/// The step log has one row per accepted step, in time order, ending at t_end, with positive steps
/// and BDF orders 1..=5, and the error peak at a grid point.
#[test]
fn step_log_has_a_row_per_step() {
    let m = fib_loading(50, "[output]\ntimes = [1.0]\nsteps = true\n");
    let steps = m.steps.as_ref().expect("step log written");
    assert_eq!(steps.len() as u64, m.total.steps);
    let (t, h, order) = (steps.column("t").unwrap(), steps.column("h").unwrap(), steps.column("order").unwrap());
    let (z, share) = (steps.column("Z_err").unwrap(), steps.column("err_share").unwrap());
    assert!(t.windows(2).all(|w| w[0] < w[1]), "steps in time order");
    assert!((t[t.len() - 1] - 1.0).abs() < 1e-12, "last step ends at t_end: {}", t[t.len() - 1]);
    assert!(h.iter().all(|&h| h > 0.0) && order.iter().all(|&q| (1.0..=5.0).contains(&q)));
    assert!(
        z.iter().all(|&z| z == 0.0 || {
            let i = z * 50.0 - 0.5;
            (i - i.round()).abs() < 1e-9
        }),
        "Z_err at Z = 0 or a centre"
    );
    assert!(share.iter().all(|&s| s > 0.0 && s <= 1.0 + 1e-12));
}

/// `tendon laws` tabulates the laws as docs/model.md writes them, and says how many rows it wrote.
#[test]
fn laws_table_is_the_closed_forms() {
    let scene = scene(
        r#"
[laws]
phi_min = -0.02
phi_max = 0.08
points = 11
[[laws.sets]]
label = "FIB"
model = "FIB"
[[laws.sets]]
label = "NH"
model = "NH"
"#,
    );
    let dir = std::env::temp_dir().join(format!("tendon-physics-laws-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    let path = dir.join("laws.csv");
    let rows = tendon::output::write_laws(scene.laws().unwrap(), &path).unwrap();
    assert_eq!(rows, 22);
    let text = std::fs::read_to_string(&path).unwrap();
    std::fs::remove_dir_all(&dir).unwrap();
    let mut lines = text.lines();
    assert_eq!(lines.next().unwrap(), tendon::output::LAWS_COLUMNS.join(","));
    let records: Vec<Vec<&str>> = lines.map(|l| l.split(',').collect()).collect();
    assert_eq!(records.len(), 22);
    let close = |a: f64, b: f64| (a - b).abs() <= 1e-12 * b.abs().max(1e-3);
    for (k, r) in records.iter().enumerate() {
        let num = |c: usize| r[c].parse::<f64>().unwrap();
        let phi = num(7);
        assert!(close(phi, -0.02 + 0.01 * (k % 11) as f64), "row {k}: phi {phi}");
        if k < 11 {
            let (s, ds, s_f, s_m, r_c) = fib(phi);
            assert_eq!(r[1], "FIB");
            assert!(close(num(6), 1.0 / THETA_0.cos() - 1.0), "phi_c");
            for (c, v) in [(8, s), (9, ds), (10, s_f), (11, s_m), (12, r_c)] {
                assert!(close(num(c), v), "FIB row {k} column {}: {} vs {v}", tendon::output::LAWS_COLUMNS[c], r[c]);
            }
        } else {
            let (s, ds) = neo_hookean(phi);
            assert_eq!((r[1], r[6], r[10], r[11], r[12]), ("NH", "", "", "", ""));
            assert!(close(num(8), s) && close(num(9), ds), "NH row {k}");
        }
    }
}

/// A load the law cannot reach names the law, the load and the bound: FIB without a matrix bears no
/// compression.
#[test]
fn unreachable_load_is_explained() {
    use tendon::physics::{invert_stress, Fib};
    let err = invert_stress(&Fib::new(C_F, THETA_0, 0.0, NU), -0.01).unwrap_err();
    let message = err.to_string();
    for part in ["FIB law", "s* = -1.000e-2 E_f", "bounded below by 0.000e0 E_f"] {
        assert!(message.contains(part), "{message:?} lacks {part:?}");
    }
}

/// A law that implements only what `StressLaw` requires gets the trait's defaults: each value
/// alone, the batch evaluation, and no fibril parts.
#[test]
fn stress_law_defaults_evaluate_the_law() {
    use tendon::physics::StressLaw;
    struct Cubic;
    impl StressLaw for Cubic {
        fn name(&self) -> &'static str {
            "cubic"
        }
        fn stress_and_slope(&self, phi: f64) -> (f64, f64) {
            (phi + phi.powi(3), 1.0 + 3.0 * phi * phi)
        }
    }
    let phi = [-0.5, 0.0, 0.1, 2.0];
    let (mut s, mut d) = ([f64::NAN; 4], [f64::NAN; 4]);
    Cubic.stress_and_slope_into(&phi, &mut s, &mut d);
    assert_eq!(s, [-0.625, 0.0, 0.1 + 0.1f64.powi(3), 10.0]);
    assert_eq!(d, [1.75, 1.0, 1.0 + 3.0 * 0.1 * 0.1, 13.0]);
    assert_eq!((Cubic.stress(2.0), Cubic.dstress(2.0)), (10.0, 13.0));
    assert!(Cubic.components(0.1).is_none());
}
