//! `tendon fit`: synthetic data made from known parameters plus seeded noise are fitted back, and
//! the true values lie within the fit's 95% intervals; the parameter the model barely depends on is
//! named unidentifiable; bad fit files are refused (exit 2) before any run; fit.json has every key.
//! The method itself is tested on Moré-Garbow-Hillstrom problems (src/fit/lm/mgh.rs).

use crate::common::{scratch, tendon};
use std::path::{Path, PathBuf};

fn root() -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).to_path_buf()
}

/// splitmix64 and Box-Muller: seeded standard normal deviates, the same on every machine.
struct Normal(u64);

impl Normal {
    fn uniform(&mut self) -> f64 {
        self.0 = self.0.wrapping_add(0x9e3779b97f4a7c15);
        let mut z = self.0;
        z = (z ^ (z >> 30)).wrapping_mul(0xbf58476d1ce4e5b9);
        z = (z ^ (z >> 27)).wrapping_mul(0x94d049bb133111eb);
        (((z ^ (z >> 31)) >> 11) as f64 + 0.5) / (1u64 << 53) as f64
    }

    fn next(&mut self) -> f64 {
        let (u, v) = (self.uniform(), self.uniform());
        (-2.0 * u.ln()).sqrt() * (2.0 * std::f64::consts::PI * v).cos()
    }
}

/// The generator of synthetic data: experiment `index` of the fit file `fit` run at the `truth`
/// values (a value for each parameter, in the file's order) at `times`, plus Gaussian noise of the
/// experiment's sigma from `seed`; written as CSV (t and the observable) at `out`. The fit file's own
/// data file for that experiment must exist (any values at `times`): it is read for the setup only.
pub fn synthesize(fit: &Path, index: usize, truth: &[f64], seed: u64, out: &Path) {
    let file = tendon::fit::read(fit).unwrap_or_else(|e| panic!("{e}"));
    let evaluator = tendon::fit::Evaluator::new(&file);
    let u: Vec<f64> = file.parameters.iter().zip(truth).map(|(p, v)| p.internal(*v)).collect();
    let e = &file.experiments[index];
    let model = evaluator.simulate(e, &u, None).unwrap();
    let mut noise = Normal(seed);
    let mut text = format!("t,{}\n", e.observable_name);
    for ((t, m), s) in e.t.iter().zip(&model).zip(&e.sigma) {
        text += &format!("{t:?},{:?}\n", m + s * noise.next());
    }
    std::fs::write(out, text).unwrap();
}

/// `n` times from `a` to `b`, evenly spaced in log.
fn log_times(a: f64, b: f64, n: usize) -> Vec<f64> {
    (0..n).map(|k| a * (b / a).powf(k as f64 / (n - 1) as f64)).collect()
}

/// Write a data file with columns t and `observable` (zeros) at `times`, for the generator's setup.
fn placeholder(path: &Path, observable: &str, times: &[f64]) {
    let rows: String = times.iter().map(|t| format!("{t:?},0\n")).collect();
    std::fs::write(path, format!("t,{observable}\n{rows}")).unwrap();
}

const TRUTH: [f64; 3] = [2.8, 0.29, 1.0];

/// The shipped data of scenarios/fit/ are the generator's output at the true values stated in the
/// fit files (regenerated into a scratch copy and compared); TENDON_WRITE_FIT_DATA=1 rewrites them.
#[test]
fn shipped_data_are_the_generators() {
    let shipped = root().join("scenarios/fit");
    let dir = scratch("fit", "shipped");
    std::fs::create_dir_all(&dir).unwrap();
    for f in ["creep_scene.toml", "relaxation_scene.toml", "creep_relaxation.toml"] {
        std::fs::copy(shipped.join(f), dir.join(f)).unwrap();
    }
    let sets = [("creep.csv", "extension", log_times(0.01, 3.0, 25), 0, 1), ("relaxation.csv", "s_total", log_times(0.01, 3.0, 25), 1, 2)];
    for (name, observable, times, _, _) in &sets {
        placeholder(&dir.join(name), observable, times);
    }
    for (name, _, _, index, seed) in &sets {
        let made = dir.join(format!("made_{name}"));
        synthesize(&dir.join("creep_relaxation.toml"), *index, &TRUTH, *seed, &made);
        if std::env::var_os("TENDON_WRITE_FIT_DATA").is_some() {
            std::fs::copy(&made, shipped.join(name)).unwrap();
        }
        let read = |p: &Path| -> Vec<Vec<f64>> {
            let text = std::fs::read_to_string(p).unwrap();
            text.lines().skip(1).map(|l| l.split(',').map(|v| v.parse().unwrap()).collect()).collect()
        };
        let (want, got) = (read(&made), read(&shipped.join(name)));
        assert_eq!(want.len(), got.len(), "{name}");
        for (w, g) in want.iter().zip(&got) {
            assert_eq!(w[0], g[0], "{name}: times");
            // The solver's round-off may differ between machines; the noise is 1e-4 and more.
            assert!((w[1] - g[1]).abs() < 1e-8, "{name}: {w:?} against {g:?}");
        }
    }
    std::fs::remove_dir_all(&dir).unwrap();
}
