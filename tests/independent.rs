//! Checks against something the code under test does not compute: a time rescaling, closed forms
//! (the consolidation series, the quasi-steady constant-flux profile, the prescribed loads) and
//! independent integrations of the written time series. Each drives the `tendon` executable under a
//! time limit and reads the CSV and JSON files it writes (issue, item 9):
//! - the permeability factor of `[heterogeneity]` as the scene builds the medium: a uniform factor c
//!   rescales time by c, and a linear profile sets the quasi-steady profile under a constant inflow;
//! - the reference run's error bars on a scene whose time error dominates: they cover the error
//!   against the series, and carry the time share measured from independent runs;
//! - a sweep's net strain and net flux on a load-unload history where phi and Q change sign, against
//!   the trapezoid rule over the written profiles;
//! - P(0, t) = 0 under a cyclic stress, U(0, t) = -u(t) under displacement control and minus the
//!   series' volume under stress control, and the time integral of the boundary file's inflow equal
//!   to its extension.

mod common;

use std::path::{Path, PathBuf};
use std::time::Duration;

/// Every run of the executable here takes well under a second (release) to a few seconds (an
/// unoptimised build on a loaded machine); a run still going after this is a hang.
const LIMIT: Duration = Duration::from_secs(120);

fn scratch(name: &str) -> PathBuf {
    common::scratch("independent", name)
}

/// Runs tendon with `args` under [`LIMIT`]; it must succeed.
fn tendon_ok(args: &[&str]) {
    let out = common::tendon_within(args, LIMIT);
    assert!(out.status.success(), "{args:?}: {}", String::from_utf8_lossy(&out.stderr));
}

/// Writes `text` to `<dir>/<name>.toml` and runs it into `<dir>/<name>/` with `extra` arguments.
fn run(dir: &Path, name: &str, text: &str, extra: &[&str]) -> PathBuf {
    let file = dir.join(format!("{name}.toml"));
    std::fs::write(&file, text).unwrap();
    let out = dir.join(name);
    let (file, out_arg) = (file.display().to_string(), out.display().to_string());
    let mut args = vec!["run", file.as_str(), "--out", out_arg.as_str(), "--force"];
    args.extend_from_slice(extra);
    tendon_ok(&args);
    out
}

/// A CSV file as written: its header and rows.
struct Csv {
    header: Vec<String>,
    rows: Vec<Vec<String>>,
}

impl Csv {
    fn read(path: &Path) -> Self {
        let mut reader = csv::Reader::from_path(path).unwrap_or_else(|e| panic!("{}: {e}", path.display()));
        let header = reader.headers().unwrap().iter().map(String::from).collect();
        let rows = reader.records().map(|r| r.unwrap().iter().map(String::from).collect()).collect();
        Csv { header, rows }
    }

    fn index(&self, name: &str) -> usize {
        self.header.iter().position(|c| c == name).unwrap_or_else(|| panic!("no column {name} in {:?}", self.header))
    }

    fn column(&self, name: &str) -> Vec<f64> {
        let k = self.index(name);
        self.rows.iter().map(|r| r[k].parse().unwrap_or_else(|e| panic!("{name} = {:?}: {e}", r[k]))).collect()
    }
}

/// One output time of a fields file: Z = 0, the cell centres, Z = 1, and the named columns there.
struct Block {
    t: f64,
    z: Vec<f64>,
    columns: Vec<Vec<f64>>,
}

fn blocks(file: &Path, names: &[&str]) -> Vec<Block> {
    let csv = Csv::read(file);
    let (t, z) = (csv.column("t"), csv.column("Z"));
    let values: Vec<Vec<f64>> = names.iter().map(|n| csv.column(n)).collect();
    let mut out: Vec<Block> = Vec::new();
    for k in 0..t.len() {
        if out.last().is_none_or(|b| b.t != t[k]) {
            out.push(Block { t: t[k], z: Vec::new(), columns: vec![Vec::new(); names.len()] });
        }
        let b = out.last_mut().unwrap();
        b.z.push(z[k]);
        for (c, v) in b.columns.iter_mut().zip(&values) {
            c.push(v[k]);
        }
    }
    out
}

/// The classical consolidation problem phi_t = D phi_ZZ, phi(0, t) = phi*, phi_Z(1, t) = 0,
/// phi(Z, 0) = 0, by its eigenmodes lambda_n = (2n + 1) pi / 2: phi = phi* (1 - sum 2/lambda_n
/// sin(lambda_n Z) e^(-lambda_n^2 D t)), written out here (t >= 0.05 D^-1 needs a few dozen modes).
fn series_phi(z: f64, t: f64, d: f64, phi_star: f64) -> f64 {
    let mut sum = 0.0;
    for n in 0..10_000 {
        let l = (2 * n + 1) as f64 * std::f64::consts::FRAC_PI_2;
        let decay = (-l * l * d * t).exp();
        sum += 2.0 / l * (l * z).sin() * decay;
        if decay < 1e-30 {
            break;
        }
    }
    phi_star * (1.0 - sum)
}

/// The volume (integral of phi over Z) of the same problem: phi* (1 - sum 2/lambda_n^2 e^(...)).
fn series_volume(t: f64, d: f64, phi_star: f64) -> f64 {
    let mut sum = 0.0;
    for n in 0..10_000 {
        let l = (2 * n + 1) as f64 * std::f64::consts::FRAC_PI_2;
        let decay = (-l * l * d * t).exp();
        sum += 2.0 / (l * l) * decay;
        if decay < 1e-30 {
            break;
        }
    }
    phi_star * (1.0 - sum)
}

fn max_abs(values: impl IntoIterator<Item = f64>) -> f64 {
    values.into_iter().map(f64::abs).fold(0.0, f64::max)
}

/// The linear law (E_f = 1 GPa, so stresses are non-dimensional; E_T = 0.5) with constant mobility
/// under a constant load phi* = 0.01: exactly linear diffusion with D = 0.5, the consolidation
/// series. Output from t = 0.05 (the step's initial layer left out).
const LINEAR_DIFFUSION: &str = r#"
models = ["linear"]
[material]
E_f = 1.0
E_T = 0.5
permeability = "constant-mobility"
[load]
kind = "constant"
s_star = 0.005
t_end = 1.0
"#;
const D: f64 = 0.5;
const PHI_STAR: f64 = 0.01;

// ---------------------------------------------------------------------------------------------
// 1. The permeability factor as the scene builds the medium.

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
/// CVODE, against at most 8e-8; error/bar at most 0.21). Without the time share the bars miss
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
/// each point, as the larger of |u(10 rtol) - u(rtol)| on N/8 and on N cells; its bar (README,
/// Accuracy) is 2 |u_N - u_{N/2}| + 5 tau where it keeps the N-cell value, and (|E_a - E_b| +
/// (S(r_a) + S(r_b)) tau) / 0.5 + S(r_b) tau, S(r) = 1 + 4 r/(r - 1)^2, where it extrapolates: with
/// S >= S(8) = 81/49 on the accepted ratios 2..8, at least 5 S(8) tau = 8.27 tau. Here tau comes
/// from four plain runs (N/8 and N cells at rtol and at 10 rtol and 10 atol) at the probes and
/// averages, whose points every mesh shares, and a point is extrapolated where the value written
/// differs from the plain N-cell run's. Two scenes: the time-dominated one (400 cells, rtol 1e-2:
/// every point kept at u_N, its mesh differences far below tau: checked) and a space-dominated one
/// (160 cells, rtol 1e-6: observed ratios about 4, most points extrapolated: checked), so that
/// both branches are seen with bars made mostly of their time share.
///
/// A coverage test cannot see a smaller share: tau is the 10 rtol run's error, about ten times the
/// rtol run's, so a bar of 2.5 tau still covers the error (measured above: error/bar <= 0.21).
#[test]
fn reference_bars_carry_the_measured_time_difference() {
    let dir = scratch("time-share");
    let s_max = 1.0 + 4.0 * 8.0 / 49.0;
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
                    let share = if is_extrapolated { 5.0 * s_max } else { 5.0 };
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
                    "{name} {file} {q}: least bar / (5 tau) where kept {:.4}, bar / (8.27 tau) where extrapolated {:.4}",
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
