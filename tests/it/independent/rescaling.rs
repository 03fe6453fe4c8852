//! The permeability factor as the medium takes it, and the reference run's error bars where the time
//! error dominates.

use super::*;
/// phi_t = -dQ/dZ with Q = -c k/J ds'/dZ: a uniform permeability factor c multiplies the right-hand
/// side of the semi-discrete system, so phi(Z, t; c) = phi(Z, c t; 1) and Q(Z, t; c) = c Q(Z, c t; 1)
/// exactly, for the scheme as for the PDE, when the load's times are scaled too. The scene with
/// c = 4 (through `[heterogeneity] permeability`, the heterogeneous path) is compared with the
/// homogeneous scene (no `[heterogeneity]`) with its load and output times multiplied by 4 (exact in
/// binary). What remains is the two runs' time errors, of the order of rtol of phi each (measured at
/// rtol 1e-8: 5e-9 of phi's largest value for FIB by IDA, round-off for NH by IDA, 0 by CVODE, whose
/// steps scale exactly); the tolerance is 100 rtol. The factor applied as its reciprocal rescales
/// time by 1/4 instead.
#[test]
fn a_uniform_permeability_factor_rescales_time() {
    let dir = scratch("rescaling");
    let (c, rtol) = (4.0, 1e-8);
    let times = [0.005, 0.025, 0.1, 0.3, 0.7, 0.8, 1.0, 1.5, 2.5];
    let scene = |heterogeneity: &str, scale: f64, method: &str| {
        let scaled: Vec<f64> = times.iter().map(|t| t * scale).collect();
        format!(
            "models = [\"FIB\", \"NH\"]\n{heterogeneity}\n[load]\nkind = \"load-unload\"\ns_star = 0.069\n\
             t1 = {:?}\nt2 = {:?}\n[mesh]\ncells = 100\n[solver]\nmethod = \"{method}\"\nrtol = {rtol:?}\n\
             atol = 1e-11\n[output]\ntimes = {scaled:?}\nfields = [\"phi\", \"Q\"]\nboundary = true\n",
            0.75 * scale,
            2.5 * scale
        )
    };
    for method in ["ida", "cvode"] {
        let factor = run(
            &dir,
            &format!("factor_{method}"),
            &scene(&format!("[heterogeneity]\npermeability = {c:?}"), 1.0, method),
            &[],
        );
        let plain = run(&dir, &format!("plain_{method}"), &scene("", c, method), &[]);
        for model in ["fib", "nh"] {
            let at = |out: &Path, file: &str| Csv::read(&out.join(format!("{model}_{file}.csv")));
            let (a, b) = (at(&factor, "fields"), at(&plain, "fields"));
            let (ta, tb) = (a.column("t"), b.column("t"));
            assert_eq!(ta.len(), tb.len(), "{method} {model}: rows");
            assert!(ta.iter().zip(&tb).all(|(x, y)| x * c == *y), "{method} {model}: times not rescaled");
            assert_eq!(a.column("Z"), b.column("Z"));
            let (phi_a, phi_b) = (a.column("phi"), b.column("phi"));
            let (q_a, q_b) = (a.column("Q"), b.column("Q"));
            let phi_scale = max_abs(phi_a.iter().copied());
            let q_scale = max_abs(q_b.iter().copied()) * c;
            let tol = 100.0 * rtol;
            let phi_diff = max_abs((0..phi_a.len()).map(|k| phi_a[k] - phi_b[k]));
            let q_diff = max_abs((0..q_a.len()).map(|k| q_a[k] - c * q_b[k]));
            eprintln!(
                "{method} {model}: |phi(Z, t; 4) - phi(Z, 4t; 1)| <= {:.2e} of max phi, |Q - 4 Q| <= {:.2e} of max Q",
                phi_diff / phi_scale,
                q_diff / q_scale
            );
            assert!(phi_diff <= tol * phi_scale, "{method} {model}: phi differs by {phi_diff:e} (max {phi_scale:e})");
            assert!(q_diff <= tol * q_scale, "{method} {model}: Q differs by {q_diff:e} (max {q_scale:e})");
            let (a, b) = (at(&factor, "boundary"), at(&plain, "boundary"));
            let (ext_a, ext_b) = (a.column("extension"), b.column("extension"));
            let (in_a, in_b) = (a.column("inflow"), b.column("inflow"));
            for k in 0..ext_a.len() {
                assert!(
                    (ext_a[k] - ext_b[k]).abs() <= tol * phi_scale,
                    "{method} {model} row {k}: extension {} vs {}",
                    ext_a[k],
                    ext_b[k]
                );
                assert!(
                    (in_a[k] - c * in_b[k]).abs() <= tol * q_scale,
                    "{method} {model} row {k}: inflow {} vs 4 x {}",
                    in_a[k],
                    in_b[k]
                );
            }
        }
    }
}

/// The linear law with constant mobility under a constant inflow q (an extension ramp u = q t) and a
/// permeability profile kappa(Z): once the transient has decayed, every cell rises at the rate q, so
/// the flux is Q(Z) = q (1 - Z) and phi_Z = -q (1 - Z) / (D kappa(Z)). With kappa = a + b Z (a = 1,
/// b = -0.6) the profile between two points is q/D (G(Z2) - G(Z1)), G(Z) = ((a + b) ln(a + b Z) -
/// (a + b Z)) / b^2. The scheme's difference between two cell centres is the midpoint rule of that
/// integral over the faces between them, wrong by (h^2/24) (f'(Z2) - f'(Z1)) q/D, f = (1 - Z)/kappa,
/// |f'| from 0.4 to 2.5: at most 0.0875 h^2 q/D (1.75e-7 at 100 cells; measured: 1.72e-7, the error
/// is that of the midpoint rule); twice that is the tolerance. The slowest transient decays like
/// e^(-pi^2 D min(kappa) t) or faster (measured: e^(-3.8 t)): from t = 5 it is below 1e-9. Time
/// errors are at rtol 1e-9. The reciprocal factor gives the integral of (1 - Z) kappa instead, 38%
/// less.
#[test]
fn a_permeability_profile_sets_the_quasi_steady_constant_flux_profile() {
    let dir = scratch("profile");
    let (a, b, q, cells) = (1.0_f64, -0.6_f64, 0.01, 100);
    let g = |z: f64| ((a + b) * (a + b * z).ln() - (a + b * z)) / (b * b);
    let h = 1.0 / cells as f64;
    let tol = 2.0 * h * h / 24.0 * 2.1 * q / D;
    for method in ["ida", "cvode"] {
        let text = format!(
            "models = [\"linear\"]\n[material]\nE_f = 1.0\nE_T = {D:?}\npermeability = \"constant-mobility\"\n\
             [heterogeneity]\npermeability = {{ shape = \"linear\", at_0 = {a:?}, at_1 = {:?} }}\n[load]\n\
             kind = \"ramp-hold-displacement\"\nextension = {:?}\nramp_time = 6.0\nt_end = 6.0\n[mesh]\n\
             cells = {cells}\n[solver]\nmethod = \"{method}\"\nrtol = 1e-9\natol = 1e-12\n[output]\n\
             times = [5.0, 6.0]\nfields = [\"phi\"]\n",
            a + b,
            q * 6.0
        );
        let out = run(&dir, method, &text, &[]);
        for block in blocks(&out.join("linear_fields.csv"), &["phi"]) {
            let (z, phi) = (&block.z[1..=cells], &block.columns[0][1..=cells]);
            let last = cells - 1;
            let mut worst: f64 = 0.0;
            for i in 0..cells {
                let exact = q / D * (g(z[last]) - g(z[i]));
                let error = (phi[i] - phi[last]) - exact;
                worst = worst.max(error.abs());
                assert!(
                    error.abs() <= tol,
                    "{method} t = {} Z = {}: phi - phi(Z_last) = {:e}, quasi-steady {exact:e}",
                    block.t,
                    z[i],
                    phi[i] - phi[last]
                );
            }
            eprintln!("{method} t = {}: largest error {worst:.2e} against a tolerance {tol:.2e}", block.t);
            // The whole profile rises at the rate q: its mean is q t, the volume put in.
            let mean = phi.iter().sum::<f64>() * h;
            assert!((mean - q * block.t).abs() <= 1e-9, "{method} t = {}: volume {mean} vs q t", block.t);
        }
    }
}

// ---------------------------------------------------------------------------------------------
// 2. The reference run's error bars where the time error dominates.

/// The linear-diffusion scene for a reference run at `cells` cells, `rtol` and `atol`.
fn reference_scene(method: &str, cells: usize, rtol: f64, atol: f64) -> String {
    format!(
        "{LINEAR_DIFFUSION}[mesh]\ncells = {cells}\n[solver]\nmethod = \"{method}\"\nrtol = {rtol:?}\natol = {atol:?}\n\
         [output]\ntimes = [0.05, 0.1, 0.2, 0.4, 0.7, 1.0]\nfields = [\"phi\"]\nprobes = [0.0, 0.1, 0.3, 0.6, 1.0]\n\
         averages = true\n"
    )
}

/// The linear-diffusion scene at 400 cells (meshes 50 to 400) and rtol 1e-2: its spatial error is at
/// most 8e-8 (and less once extrapolated), its time error up to 1e-5.
fn time_dominated(method: &str) -> String {
    reference_scene(method, 400, 1e-2, 1e-6)
}

/// The exact value of a reference column at a row: the series for phi, its volume for e_avg, and
/// E_T times it for s_avg (the linear law).
fn exact(column: &str, t: f64, z: f64) -> f64 {
    match column {
        "phi" => series_phi(z, t, D, PHI_STAR),
        "e_avg" => series_volume(t, D, PHI_STAR),
        "s_avg" => D * series_volume(t, D, PHI_STAR),
        _ => unreachable!(),
    }
}

/// Every bar of the reference run covers the true error, against the consolidation series, in a
/// scene whose time error dominates: the reference values' largest error is more than ten times the
/// largest spatial error of the 400-cell mesh alone (the same mesh at rtol 1e-10 against the
/// series), so what the bars must cover is the time error (measured: 2.7e-6 by IDA, 1.1e-5 by
/// CVODE, against at most 8e-8; error/bar at most 0.87). Without the time share the bars miss
/// (measured with it taken out: a bar of 6e-9 against an error of 1.7e-7 at t = 0.05, Z = 0.6). The
/// bar's round-off floor: where all meshes agree to the last bit (phi at Z = 0, the inverted load)
/// the bar is 0 and the value is off by an ulp or two; 1e-15 |value| covers that.
#[test]
fn reference_bars_cover_a_time_dominated_error() {
    let dir = scratch("reference");
    for method in ["ida", "cvode"] {
        let text = time_dominated(method);
        let out = run(&dir, method, &text, &["--reference"]);
        let tight = run(&dir, &format!("{method}_tight"), &text, &["--rtol", "1e-10", "--atol", "1e-14"]);
        for (file, columns) in [("probes", &["phi"][..]), ("fields", &["phi"]), ("averages", &["e_avg", "s_avg"])] {
            let read = |dir: &Path| Csv::read(&dir.join(format!("linear_{file}.csv")));
            let (csv, mesh) = (read(&out), read(&tight));
            let t = csv.column("t");
            assert_eq!(t, mesh.column("t"));
            let z = if file == "averages" { vec![f64::NAN; t.len()] } else { csv.column("Z") };
            for &q in columns {
                let (value, bar) = (csv.column(q), csv.column(&format!("{q}_err")));
                let spatial = max_abs(mesh.column(q).iter().enumerate().map(|(k, v)| v - exact(q, t[k], z[k])));
                let mut worst_error: f64 = 0.0;
                let mut worst_ratio: f64 = 0.0;
                for k in 0..value.len() {
                    let error = (value[k] - exact(q, t[k], z[k])).abs();
                    worst_error = worst_error.max(error);
                    if bar[k] > 0.0 {
                        worst_ratio = worst_ratio.max(error / bar[k]);
                    }
                    assert!(
                        error <= bar[k] + 1e-15 * value[k].abs(),
                        "{method} {file} {q} t = {} Z = {}: error {error:e} > bar {:e}",
                        t[k],
                        z[k],
                        bar[k]
                    );
                }
                eprintln!(
                    "{method} {file} {q}: largest error {worst_error:.2e}, the mesh's own {spatial:.2e}, \
                     largest error/bar {worst_ratio:.3}"
                );
                assert!(
                    worst_error > 10.0 * spatial,
                    "{method} {file} {q}: not time-dominated: error {worst_error:e}, the mesh's {spatial:e}"
                );
            }
        }
    }
}

/// The time share of the bars, against tau measured independently. The reference run takes tau, at
/// each point, as the larger of |u(10 rtol) - u(rtol)| on N/8 and on N cells; its bar (docs,
/// Accuracy) adds tau/2 to its space part on both branches (the time error common to the meshes, a
/// tenfold looser tolerance multiplying it at least threefold), so every bar is at least tau/2. Here
/// tau comes from four plain runs (N/8 and N cells at rtol and at 10 rtol and 10 atol) at the
/// probes and averages, whose points every mesh shares, and a point is extrapolated where the
/// value written differs from the plain N-cell run's. Two scenes: the time-dominated one (400
/// cells, rtol 1e-2: every point kept at u_N, its mesh differences far below tau: checked) and a
/// space-dominated one (160 cells, rtol 1e-6: observed ratios about 4, most points extrapolated:
/// checked), so that both branches are seen.
#[test]
fn reference_bars_carry_the_measured_time_difference() {
    let dir = scratch("time-share");
    let scenes = [("kept", 400, 1e-2_f64, 1e-6_f64), ("extrapolated", 160, 1e-6, 1e-10)];
    for (name, cells, rtol, atol) in scenes {
        let text = reference_scene("ida", cells, rtol, atol);
        let reference = run(&dir, &format!("{name}_reference"), &text, &["--reference"]);
        let variant = |cells: usize, loose: bool| {
            let (r, a) = if loose { (rtol * 10.0, atol * 10.0) } else { (rtol, atol) };
            let tag = format!("{name}_{cells}_{}", if loose { "loose" } else { "rtol" });
            let (cells, r, a) = (cells.to_string(), format!("{r:?}"), format!("{a:?}"));
            run(&dir, &tag, &text, &["--cells", &cells, "--rtol", &r, "--atol", &a])
        };
        let runs = [variant(cells / 8, false), variant(cells / 8, true), variant(cells, false), variant(cells, true)];
        let half = variant(cells / 2, false);
        let (mut kept, mut extrapolated, mut time_dominated) = (0, 0, 0);
        for (file, columns) in [("probes", &["phi"][..]), ("averages", &["e_avg", "s_avg"])] {
            let read = |out: &Path| Csv::read(&out.join(format!("linear_{file}.csv")));
            let written = read(&reference);
            let tables: Vec<Csv> = runs.iter().chain([&half]).map(|r| read(r)).collect();
            for table in &tables {
                assert_eq!(table.column("t"), written.column("t"), "{name} {file}: the same points");
            }
            for &q in columns {
                let (value, bar) = (written.column(q), written.column(&format!("{q}_err")));
                let [coarse, coarse_loose, fine, fine_loose, fine_half] = [0, 1, 2, 3, 4].map(|k| tables[k].column(q));
                let mut least: [f64; 2] = [f64::INFINITY; 2];
                for k in 0..bar.len() {
                    let tau = (coarse_loose[k] - coarse[k]).abs().max((fine_loose[k] - fine[k]).abs());
                    let is_extrapolated = value[k] != fine[k];
                    let share = 0.5;
                    if is_extrapolated {
                        extrapolated += 1;
                    } else {
                        kept += 1;
                    }
                    if tau > 10.0 * (fine[k] - fine_half[k]).abs() {
                        time_dominated += 1;
                    }
                    if tau > 0.0 {
                        let slot = &mut least[usize::from(is_extrapolated)];
                        *slot = slot.min(bar[k] / (share * tau));
                    }
                    assert!(
                        bar[k] >= share * tau * (1.0 - 1e-12),
                        "{name} {file} {q} row {k} ({}): bar {:e} < {share:.3} tau = {:e}",
                        if is_extrapolated { "extrapolated" } else { "kept" },
                        bar[k],
                        share * tau
                    );
                }
                eprintln!(
                    "{name} {file} {q}: least bar / (tau/2) where kept {:.4}, where extrapolated {:.4}",
                    least[0], least[1]
                );
            }
        }
        eprintln!(
            "{name}: {kept} points kept, {extrapolated} extrapolated, {time_dominated} with tau > 10 |u_N - u_N/2|"
        );
        if name == "kept" {
            assert!(time_dominated >= 10, "{name}: only {time_dominated} points where tau > 10 |u_N - u_N/2|");
        } else {
            assert!(extrapolated >= 10, "{name}: only {extrapolated} points extrapolated");
        }
    }
}
