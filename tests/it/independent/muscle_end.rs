//! A sweep's integral metrics where phi and Q change sign, and the muscle end's P, U and inflow.

use super::*;

// ---------------------------------------------------------------------------------------------
// 3. A sweep's integral metrics where phi and Q change sign.

/// Load, hold, unload into compression, release: NH at 100 cells. phi is negative in compression
/// and Q changes sign at every ramp (its signed integral over Z and t is at most 1/175 of |Q|'s,
/// phi's about 0.7 of |phi|'s).
fn load_unload(nu: f64, output: &str) -> String {
    format!(
        "models = [\"NH\"]\n[material]\nnu = {nu:?}\n[load]\nkind = \"piecewise\"\n\
         points = [[0.0, 0.0], [0.25, 0.069], [1.5, 0.069], [1.75, -0.02], [3.0, -0.02], [3.25, 0.0], [4.5, 0.0]]\n\
         [mesh]\ncells = 100\n[solver]\nrtol = 1e-8\natol = 1e-11\n[output]\n{output}"
    )
}

/// The net strain and net flux metrics (integrals over Z and t of |phi| and |Q|) of a load-unload
/// sweep, against the trapezoid rule in t over the profiles `tendon run` writes for the same scenes
/// at 1,153 times (dt = 1/256, every load kink a node), each profile summed over the cells (the
/// spatial rule the README states: midpoint sums over the cells). The sweep's own rule is
/// Gauss-Legendre after t = t0 + L s^2 on each phase, exact to 1e-10 here; the trapezoid's error is
/// about a third of |T(dt) - T(2 dt)|, and the tolerance is that difference itself plus 100 rtol of
/// the value (the two runs' dense output at different times). Measured: net flux within 1.1e-5 of
/// itself (0.4 of the tolerance), net strain within 2e-7 (0.1 of it).
#[test]
fn sweep_net_strain_and_net_flux_integrate_absolute_values() {
    let dir = scratch("sweep");
    let nus = [0.0, 0.3];
    std::fs::write(dir.join("base.toml"), load_unload(0.3, "probes = [1.0]\n")).unwrap();
    let sweep = dir.join("sweep.toml");
    std::fs::write(
        &sweep,
        format!(
            "base = \"base.toml\"\n[vary]\n\"material.nu\" = {nus:?}\n[metrics]\n\
             net_strain = {{ integral = \"abs_phi\" }}\nnet_flux = {{ integral = \"abs_Q\" }}\n"
        ),
    )
    .unwrap();
    let out = dir.join("sweep");
    tendon_ok(&["sweep", &sweep.display().to_string(), "--out", &out.display().to_string(), "--jobs", "1"]);
    let table = Csv::read(&out.join("sweep.csv"));
    let status = table.index("status");
    assert!(table.rows.iter().all(|r| r[status] == "completed"), "{:?}", table.rows);
    let (nu_column, strain, flux) = (table.column("material.nu"), table.column("net_strain"), table.column("net_flux"));
    assert_eq!(nu_column, nus);
    let times: Vec<f64> = (0..=1152).map(|i| i as f64 / 256.0).collect();
    let cells = 100;
    for (k, &nu) in nus.iter().enumerate() {
        let output = format!("times = {times:?}\nfields = [\"phi\", \"Q\"]\n");
        let scene = run(&dir, &format!("nu{k}"), &load_unload(nu, &output), &[]);
        let blocks = blocks(&scene.join("nh_fields.csv"), &["phi", "Q"]);
        assert_eq!(blocks.len(), times.len());
        let h = 1.0 / cells as f64;
        for (c, metric, name) in [(0, strain[k], "net_strain"), (1, flux[k], "net_flux")] {
            let sum = |f: fn(f64) -> f64| -> Vec<f64> {
                blocks.iter().map(|b| b.columns[c][1..=cells].iter().map(|&v| f(v)).sum::<f64>() * h).collect()
            };
            let (absolute, signed) = (sum(f64::abs), sum(|v| v));
            let trapezoid = |y: &[f64], step: usize| -> f64 {
                (0..times.len() - step)
                    .step_by(step)
                    .map(|i| 0.5 * (y[i] + y[i + step]) * (times[i + step] - times[i]))
                    .sum()
            };
            let (fine, coarse) = (trapezoid(&absolute, 1), trapezoid(&absolute, 2));
            let net = trapezoid(&signed, 1);
            let tol = (fine - coarse).abs() + 100.0 * 1e-8 * fine;
            eprintln!(
                "nu = {nu}: {name} {metric:.10e}, trapezoid {fine:.10e} (2 dt: {coarse:.10e}), signed {net:.4e}; \
                 difference {:.2e} against {tol:.2e}",
                (metric - fine).abs()
            );
            assert!((metric - fine).abs() <= tol, "nu = {nu}: {name} = {metric:e}, trapezoid of the profiles {fine:e}");
            // The scene tells absolute from signed values apart by far more than the tolerance.
            assert!((fine - net).abs() > 1e3 * tol, "{name}: signed {net:e} vs absolute {fine:e}");
        }
    }
}

// ---------------------------------------------------------------------------------------------
// 4. The muscle end: P(0, t) = 0, U(0, t) = -extension, the integral of the inflow.

fn cyclic_stress(t: f64) -> f64 {
    // A = 0.069 GPa over E_f = 2.8 GPa, omega = 4.
    0.5 * 0.069 / 2.8 * (1.0 - (4.0 * t).cos())
}

/// Under a cyclic applied stress s*(t) = A/2 (1 - cos(omega t)), computed here, the pressure
/// P = s' - s* vanishes at the muscle end at every output time, in the fields and at a probe there;
/// there s'(0, t) is the load itself, and so is the boundary file's total stress. For FIB and NH, by
/// IDA (phi_b an algebraic unknown) and CVODE (phi_b by inverting the law), homogeneous and with the
/// stiffness lowered at the muscle end (the boundary law with the parameters at Z = 0). The boundary
/// value is solved to round-off (measured: |P(0)| <= 7e-18): 1e-14, about 400 ulps of the load, is
/// the tolerance. Everywhere else P + s*(t) = s'.
#[test]
fn pressure_vanishes_at_the_muscle_end_under_a_cyclic_stress() {
    let dir = scratch("pressure");
    let times: Vec<f64> = (0..=30).map(|i| i as f64 * 0.1).collect();
    let profiles =
        ["", "[heterogeneity]\nstiffness = { shape = \"gaussian\", location = 0.0, depth = 0.4, width = 0.2 }\n"];
    for method in ["ida", "cvode"] {
        for (p, heterogeneity) in profiles.iter().enumerate() {
            let text = format!(
                "models = [\"FIB\", \"NH\"]\n{heterogeneity}[load]\nkind = \"cyclic\"\namplitude = 0.069\nomega = 4.0\n\
                 t_end = 3.0\n[mesh]\ncells = 50\n[solver]\nmethod = \"{method}\"\n[output]\ntimes = {times:?}\n\
                 fields = [\"P\", \"stress\"]\nprobes = [0.0, 0.5]\nprobe_fields = [\"P\", \"stress\"]\nboundary = true\n"
            );
            let out = run(&dir, &format!("{method}_{p}"), &text, &[]);
            for model in ["fib", "nh"] {
                let at = format!("{method} {model} profile {p}");
                let fields = blocks(&out.join(format!("{model}_fields.csv")), &["P", "stress"]);
                assert_eq!(fields.len(), times.len(), "{at}: the output times");
                let p0 = max_abs(fields.iter().map(|b| b.columns[0][0]));
                eprintln!("{at}: |P(0, t)| <= {p0:.2e}");
                for b in fields {
                    let s_star = cyclic_stress(b.t);
                    assert_eq!(b.z[0], 0.0);
                    let (pressure, stress) = (&b.columns[0], &b.columns[1]);
                    assert!(pressure[0].abs() <= 1e-14, "{at} t = {}: P(0) = {:e}", b.t, pressure[0]);
                    assert!(
                        (stress[0] - s_star).abs() <= 1e-14,
                        "{at} t = {}: s'(0) {} vs s* {s_star}",
                        b.t,
                        stress[0]
                    );
                    for k in 0..b.z.len() {
                        assert!(
                            (pressure[k] + s_star - stress[k]).abs() <= 1e-14,
                            "{at} t = {} Z = {}: P + s* = {} vs s' = {}",
                            b.t,
                            b.z[k],
                            pressure[k] + s_star,
                            stress[k]
                        );
                    }
                }
                let probes = Csv::read(&out.join(format!("{model}_probes.csv")));
                let (t, z, pressure) = (probes.column("t"), probes.column("Z"), probes.column("P"));
                let stress = probes.column("stress");
                for k in 0..t.len() {
                    let expected = if z[k] == 0.0 { 0.0 } else { stress[k] - cyclic_stress(t[k]) };
                    assert!(
                        (pressure[k] - expected).abs() <= 1e-14,
                        "{at} probe t = {} Z = {}: P {}",
                        t[k],
                        z[k],
                        pressure[k]
                    );
                }
                let boundary = Csv::read(&out.join(format!("{model}_boundary.csv")));
                for (t, s) in boundary.column("t").into_iter().zip(boundary.column("s_total")) {
                    assert!(
                        (s - cyclic_stress(t)).abs() <= 1e-14,
                        "{at} t = {t}: s_total {s} vs s* {}",
                        cyclic_stress(t)
                    );
                }
            }
        }
    }
}

/// Under displacement control the extension u(t), a closed form here (stretch to 0.04 over 0.5,
/// hold, return to 0.02 over 2, hold), is -U(0, t): in the fields, at a probe at Z = 0, and as the
/// boundary file's extension and the averages' e_avg. The prescribed inflow enters the cell
/// equations and BDF keeps linear invariants, so this holds to the Newton tolerance (measured:
/// 2.1e-16; 1e-9 as in tests/displacement.rs).
#[test]
fn muscle_end_displacement_is_minus_the_prescribed_extension() {
    let dir = scratch("extension");
    let points = [(0.0, 0.0), (0.5, 0.04), (1.5, 0.04), (3.5, 0.02), (4.0, 0.02)];
    let u = |t: f64| {
        let k = points.windows(2).position(|w| t <= w[1].0).expect("within the load");
        let ((t0, u0), (t1, u1)) = (points[k], points[k + 1]);
        u0 + (u1 - u0) * (t - t0) / (t1 - t0)
    };
    let times: Vec<f64> = (0..=32).map(|i| i as f64 * 0.125).collect();
    let points_toml: Vec<[f64; 2]> = points.iter().map(|&(t, u)| [t, u]).collect();
    for method in ["ida", "cvode"] {
        let text = format!(
            "models = [\"FIB\", \"NH\"]\n[load]\nkind = \"piecewise-displacement\"\npoints = {points_toml:?}\n\
             [mesh]\ncells = 50\n[solver]\nmethod = \"{method}\"\n[output]\ntimes = {times:?}\nfields = [\"U\"]\n\
             probes = [0.0]\nprobe_fields = [\"U\"]\naverages = true\nboundary = true\n"
        );
        let out = run(&dir, method, &text, &[]);
        for model in ["fib", "nh"] {
            let at = format!("{method} {model}");
            let file = |name: &str| out.join(format!("{model}_{name}.csv"));
            let fields = blocks(&file("fields"), &["U"]);
            assert_eq!(fields.len(), times.len(), "{at}");
            let mut worst: f64 = 0.0;
            for b in &fields {
                assert_eq!(b.z[0], 0.0);
                let error = (b.columns[0][0] + u(b.t)).abs();
                worst = worst.max(error);
                assert!(error <= 1e-9, "{at} t = {}: U(0) {} vs -u {}", b.t, b.columns[0][0], -u(b.t));
            }
            for (name, column, sign) in
                [("probes", "U", -1.0), ("boundary", "extension", 1.0), ("averages", "e_avg", 1.0)]
            {
                let csv = Csv::read(&file(name));
                let t = csv.column("t");
                assert_eq!(t, times, "{at} {name}: the output times");
                for (t, v) in t.into_iter().zip(csv.column(column)) {
                    let error = (v - sign * u(t)).abs();
                    worst = worst.max(error);
                    assert!(error <= 1e-9, "{at} {name} t = {t}: {column} {v} vs u {}", u(t));
                }
            }
            eprintln!("{at}: |U(0) + u|, |extension - u|, |e_avg - u| <= {worst:.2e}");
        }
    }
}

/// Under stress control, in linear diffusion (the consolidation problem), -U(0, t) is the series'
/// volume phi* (1 - sum 2/lambda_n^2 e^(-lambda_n^2 D t)): to the scheme's second-order spatial
/// error (measured: 0.45 h^2 phi*, 4.0 times less at twice the cells), so within h^2 phi* at 100 and
/// 200 cells and with an observed order of at least 1.8. U placed half a cell off would be off by
/// h phi/2, 50 times that.
#[test]
fn muscle_end_displacement_is_minus_the_consolidation_volume() {
    let dir = scratch("volume");
    for method in ["ida", "cvode"] {
        let mut errors = Vec::new();
        for cells in [100, 200] {
            let text = format!(
                "{LINEAR_DIFFUSION}[mesh]\ncells = {cells}\n[solver]\nmethod = \"{method}\"\nrtol = 1e-9\natol = 1e-13\n\
                 [output]\ntimes = [0.05, 0.1, 0.2, 0.4, 0.7, 1.0]\nfields = [\"U\"]\nprobes = [0.0]\nprobe_fields = [\"U\"]\n"
            );
            let out = run(&dir, &format!("{method}_{cells}"), &text, &[]);
            let h = 1.0 / cells as f64;
            let mut worst: f64 = 0.0;
            for b in blocks(&out.join("linear_fields.csv"), &["U"]) {
                let volume = series_volume(b.t, D, PHI_STAR);
                let error = (b.columns[0][0] + volume).abs();
                worst = worst.max(error);
                assert!(
                    error <= h * h * PHI_STAR,
                    "{method} {cells} t = {}: U(0) {} vs -V {}",
                    b.t,
                    b.columns[0][0],
                    -volume
                );
            }
            let probes = Csv::read(&out.join("linear_probes.csv"));
            for (t, v) in probes.column("t").into_iter().zip(probes.column("U")) {
                let volume = series_volume(t, D, PHI_STAR);
                assert!(
                    (v + volume).abs() <= h * h * PHI_STAR,
                    "{method} {cells} probe t = {t}: U(0) {v} vs -V {}",
                    -volume
                );
            }
            errors.push(worst);
        }
        let order = (errors[0] / errors[1]).log2();
        eprintln!(
            "{method}: |U(0) + V| / phi* at 100, 200 cells: {:.2e}, {:.2e}; order {order:.2}",
            errors[0] / PHI_STAR,
            errors[1] / PHI_STAR
        );
        assert!(order >= 1.8, "{method}: observed order {order} ({errors:?})");
    }
}

/// Under stress control the extension is the volume taken in, so the boundary file's extension at
/// every output time equals the trapezoid rule over its own inflow column from t = 0, on 1,025
/// evenly spaced times over two periods of a cyclic stress (smooth, from rest: no inflow jump). The
/// trapezoid's error is about a third of |T(dt) - T(2 dt)| for a smooth inflow (FIB's law has kinks,
/// which the inflow feels less smoothly: measured 0.33-0.39 of it for FIB, 0.32 for NH); the tolerance is
/// that difference itself plus 100 rtol of the extension (the volume balance BDF keeps to its time
/// error). The inflow taken at the first cell centre instead of the face would be off by about
/// h/2 of phi's rise there, 2.5e-4.
#[test]
fn the_integral_of_the_written_inflow_is_the_written_extension() {
    let dir = scratch("inflow");
    let t_end = std::f64::consts::TAU;
    let times: Vec<f64> = (0..=1024).map(|i| i as f64 * t_end / 1024.0).collect();
    let rtol = 1e-8;
    for method in ["ida", "cvode"] {
        let text = format!(
            "models = [\"FIB\", \"NH\"]\n[load]\nkind = \"cyclic\"\namplitude = 0.069\nomega = 2.0\nt_end = {t_end:?}\n\
             [mesh]\ncells = 100\n[solver]\nmethod = \"{method}\"\nrtol = {rtol:?}\natol = 1e-11\n[output]\n\
             times = {times:?}\nboundary = true\n"
        );
        let out = run(&dir, method, &text, &[]);
        for model in ["fib", "nh"] {
            let boundary = Csv::read(&out.join(format!("{model}_boundary.csv")));
            let (t, extension, inflow) =
                (boundary.column("t"), boundary.column("extension"), boundary.column("inflow"));
            assert_eq!(t, times, "{method} {model}: the output times");
            assert_eq!(extension[0], 0.0);
            let cumulative = |step: usize| -> Vec<f64> {
                let mut c = vec![0.0];
                for i in (0..t.len() - step).step_by(step) {
                    c.push(c.last().unwrap() + 0.5 * (inflow[i] + inflow[i + step]) * (t[i + step] - t[i]));
                }
                c
            };
            let (fine, coarse) = (cumulative(1), cumulative(2));
            let estimate = max_abs((0..coarse.len()).map(|i| fine[2 * i] - coarse[i]));
            let largest = max_abs(extension.iter().copied());
            let tol = estimate + 100.0 * rtol * largest;
            let worst = max_abs((0..t.len()).map(|i| fine[i] - extension[i]));
            eprintln!("{method} {model}: |trapezoid - extension| <= {worst:.2e}, |T(dt) - T(2 dt)| <= {estimate:.2e}, tolerance {tol:.2e}");
            assert!(largest > 0.02, "{method} {model}: extension {largest}");
            for i in 0..t.len() {
                assert!(
                    (fine[i] - extension[i]).abs() <= tol,
                    "{method} {model} t = {}: integral of the inflow {} vs extension {}",
                    t[i],
                    fine[i],
                    extension[i]
                );
            }
        }
    }
}
