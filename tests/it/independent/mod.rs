//! Checks against something the code under test does not compute: a time rescaling, closed forms
//! (the consolidation series, the quasi-steady constant-flux profile, the prescribed loads) and
//! independent integrations of the written time series. Each drives the `tendon` executable under a
//! time limit and reads the CSV and JSON files it writes:
//! - the permeability factor of `[heterogeneity]` as the scene builds the medium: a uniform factor c
//!   rescales time by c, and a linear profile sets the quasi-steady profile under a constant inflow;
//! - the reference run's error bars on a scene whose time error dominates: they cover the error
//!   against the series, and carry the time share measured from independent runs;
//! - a sweep's net strain and net flux on a load-unload history where phi and Q change sign, against
//!   the trapezoid rule over the written profiles;
//! - P(0, t) = 0 under a cyclic stress, U(0, t) = -u(t) under displacement control and minus the
//!   series' volume under stress control, and the time integral of the boundary file's inflow equal
//!   to its extension.

mod muscle_end;
mod rescaling;

use crate::common;

use std::path::{Path, PathBuf};
use std::time::Duration;

/// Every run of the executable here takes well under a second (release) to a few seconds (an
/// unoptimised build on a loaded machine); a run still going after this is a hang.
pub const LIMIT: Duration = Duration::from_secs(120);

pub fn scratch(name: &str) -> PathBuf {
    common::scratch("independent", name)
}

/// Runs tendon with `args` under [`LIMIT`]; it must succeed.
pub fn tendon_ok(args: &[&str]) {
    let out = common::tendon_within(args, LIMIT);
    assert!(out.status.success(), "{args:?}: {}", String::from_utf8_lossy(&out.stderr));
}

/// Writes `text` to `<dir>/<name>.toml` and runs it into `<dir>/<name>/` with `extra` arguments.
pub fn run(dir: &Path, name: &str, text: &str, extra: &[&str]) -> PathBuf {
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
pub struct Csv {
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
pub struct Block {
    t: f64,
    z: Vec<f64>,
    columns: Vec<Vec<f64>>,
}

pub fn blocks(file: &Path, names: &[&str]) -> Vec<Block> {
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
pub fn series_phi(z: f64, t: f64, d: f64, phi_star: f64) -> f64 {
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
pub fn series_volume(t: f64, d: f64, phi_star: f64) -> f64 {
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

pub fn max_abs(values: impl IntoIterator<Item = f64>) -> f64 {
    values.into_iter().map(f64::abs).fold(0.0, f64::max)
}

/// The linear law (E_f = 1 GPa, so stresses are non-dimensional; E_T = 0.5) with constant mobility
/// under a constant load phi* = 0.01: exactly linear diffusion with D = 0.5, the consolidation
/// series. Output from t = 0.05 (the step's initial layer left out).
pub const LINEAR_DIFFUSION: &str = r#"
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
pub const D: f64 = 0.5;
pub const PHI_STAR: f64 = 0.01;

// ---------------------------------------------------------------------------------------------
// 1. The permeability factor as the scene builds the medium.
