//! Unit tests: small synthetic run folders, every figure in both formats.

use super::figures::select_times;
use super::style::{box_filter, short_number, tick_label};
use super::{available_figures, figures_help, plot_dir, Figure, Format, PlotError, PlotOptions};
use std::fmt::Write as _;
use std::path::{Path, PathBuf};
use std::sync::atomic::{AtomicUsize, Ordering};

/// A fresh folder under the system temp dir, removed on drop.
struct TempDir(PathBuf);

impl TempDir {
    fn new(tag: &str) -> TempDir {
        static COUNTER: AtomicUsize = AtomicUsize::new(0);
        let nanos = std::time::SystemTime::now().duration_since(std::time::UNIX_EPOCH).map_or(0, |d| d.as_nanos());
        let dir = std::env::temp_dir().join(format!(
            "tendon-plot-{tag}-{}-{}-{nanos}",
            std::process::id(),
            COUNTER.fetch_add(1, Ordering::Relaxed)
        ));
        std::fs::create_dir_all(&dir).expect("create temp dir");
        TempDir(dir)
    }
}

impl Drop for TempDir {
    fn drop(&mut self) {
        let _ = std::fs::remove_dir_all(&self.0);
    }
}

const ZS: [f64; 6] = [0.0, 0.125, 0.375, 0.625, 0.875, 1.0];
const TIMES: [f64; 6] = [0.0, 0.01, 0.1, 1.0, 3.0, 6.0];

/// phi rises to phi_ss while loaded (t <= 3), then relaxes.
fn phi(z: f64, t: f64, phi_ss: f64) -> f64 {
    let shape = (std::f64::consts::FRAC_PI_2 * z).sin();
    if t <= 3.0 {
        phi_ss * (1.0 - (-t).exp() * shape)
    } else {
        phi_ss * (1.0 - (-3.0f64).exp() * shape) * (-(t - 3.0)).exp()
    }
}

fn write(dir: &Path, name: &str, text: &str) {
    std::fs::write(dir.join(name), text).expect("write test input");
}

/// Writes fields, probes and averages for one model (`fib` gets the fibril columns).
fn write_model(dir: &Path, key: &str, phi_ss: f64) {
    let fib = key == "fib";
    let mut fields = String::from("t,Z,phi,stress,U,P,Q");
    if fib {
        fields.push_str(",s_f,s_m,e_f,e_m,R_c,broken_fraction");
    }
    fields.push_str(",D\n");
    let mut probes = String::from("t,Z,phi,stress\n");
    let mut avg = String::from("t,s_avg,e_avg\n");
    for &t in &TIMES {
        let mut e_avg = 0.0;
        for &z in &ZS {
            let p = phi(z, t, phi_ss);
            let s = 0.4 * p;
            let rc = (p / phi_ss).clamp(0.0, 1.0);
            let _ = write!(fields, "{t},{z},{p},{s},{},{},{}", -p * (1.0 - z), s - 0.0246, -p);
            if fib {
                let _ = write!(fields, ",{},{},{},{},{rc},{}", 0.99 * s, 0.01 * s, 0.99 * s, 0.36 * p, 0.1 * rc);
            }
            let _ = writeln!(fields, ",{}", 0.5 + p);
            e_avg += p / ZS.len() as f64;
        }
        for z in [0.0, 0.5, 1.0] {
            let p = phi(z, t, phi_ss);
            let _ = writeln!(probes, "{t},{z},{p},{}", 0.4 * p);
        }
        let _ = writeln!(avg, "{t},{},{e_avg}", 0.4 * e_avg * e_avg / phi_ss);
    }
    write(dir, &format!("{key}_fields.csv"), &fields);
    write(dir, &format!("{key}_probes.csv"), &probes);
    write(dir, &format!("{key}_averages.csv"), &avg);
}

/// A `<model>_boundary.csv` (`[output] boundary = true`).
fn write_boundary(dir: &Path, key: &str) {
    let mut boundary = String::from("t,s_total,extension,inflow\n");
    for &t in &TIMES {
        let _ = writeln!(boundary, "{t},{},{},0.01", 0.0246 * (1.0 + t), 0.01 * t);
    }
    write(dir, &format!("{key}_boundary.csv"), &boundary);
}

fn write_laws(dir: &Path) {
    let mut laws = String::from("label,law,theta_0,c_f,E_m,nu,phi_c,phi,stress,dstress,s_f,s_m,R_c\n");
    for (label, law, phi_c) in [("theta_0=0.29", "FIB", "0.0436"), ("NH nu=0.3", "NH", "")] {
        for k in 0..=20 {
            let p = 0.005 * k as f64;
            let s = if law == "FIB" { 0.3 * p * p / 0.05 } else { p };
            let _ = writeln!(
                laws,
                "{label},{law},0.29,0.64,0.01,0.3,{phi_c},{p},{s},{},{s},0,0",
                if law == "FIB" { 0.6 * p / 0.05 } else { 1.0 }
            );
        }
    }
    write(dir, "laws.csv", &laws);
}

fn write_run_json(dir: &Path) {
    write(
        dir,
        "run.json",
        r#"{"models": [{"name": "FIB", "phi_ss": 0.0599, "s_star_max": 0.0246},
                       {"name": "NH", "phi_ss": 0.024, "s_star_max": 0.0246}],
            "load": {"kind": "load-unload", "t1": 3.0, "t2": 6.0}, "extra": [1, 2]}"#,
    );
}

fn full_run(tag: &str) -> TempDir {
    let d = TempDir::new(tag);
    write_model(&d.0, "fib", 0.0599);
    write_model(&d.0, "nh", 0.024);
    write_boundary(&d.0, "fib");
    write_boundary(&d.0, "nh");
    write_laws(&d.0);
    write_run_json(&d.0);
    d
}

/// A figure of the registry, by name.
fn fig(name: &str) -> Figure {
    name.parse().expect("a registered figure")
}

/// Names of figures, to compare with the expected ones.
fn names(figures: &[Figure]) -> Vec<&'static str> {
    figures.iter().map(|f| f.name()).collect()
}

fn file_names(paths: &[PathBuf]) -> Vec<String> {
    paths.iter().filter_map(|p| p.file_name().map(|n| n.to_string_lossy().into_owned())).collect()
}

fn check_svg(path: &Path) {
    let text = std::fs::read_to_string(path).expect("read svg");
    assert!(text.starts_with("<svg") || text.starts_with("<?xml"), "{path:?} does not start like an SVG");
    assert!(text.contains("</svg>"), "{path:?} is not closed");
    assert!(text.len() > 1000, "{path:?} is nearly empty");
}

fn crc32(bytes: &[u8]) -> u32 {
    let mut crc = 0xFFFF_FFFFu32;
    for &b in bytes {
        crc ^= b as u32;
        for _ in 0..8 {
            crc = if crc & 1 == 1 { (crc >> 1) ^ 0xEDB8_8320 } else { crc >> 1 };
        }
    }
    !crc
}

fn be32(b: &[u8]) -> u32 {
    u32::from_be_bytes([b[0], b[1], b[2], b[3]])
}

/// Checks the signature and every chunk's CRC, requires IHDR, IDAT and IEND,
/// and returns the IHDR dimensions.
fn check_png(path: &Path) -> (u32, u32) {
    let bytes = std::fs::read(path).expect("read png");
    assert_eq!(&bytes[..8], b"\x89PNG\r\n\x1a\n", "{path:?}: no PNG signature");
    let mut pos = 8;
    let mut seen = Vec::new();
    let mut dims = (0, 0);
    let mut idat = 0usize;
    while pos + 12 <= bytes.len() {
        let len = be32(&bytes[pos..]) as usize;
        let kind = &bytes[pos + 4..pos + 8];
        let end = pos + 8 + len;
        assert!(end + 4 <= bytes.len(), "{path:?}: truncated chunk");
        let crc = be32(&bytes[end..]);
        assert_eq!(crc, crc32(&bytes[pos + 4..end]), "{path:?}: bad CRC");
        let name = String::from_utf8_lossy(kind).into_owned();
        if name == "IHDR" {
            dims = (be32(&bytes[pos + 8..]), be32(&bytes[pos + 12..]));
        }
        if name == "IDAT" {
            idat += len;
        }
        seen.push(name);
        pos = end + 4;
    }
    assert_eq!(seen.first().map(String::as_str), Some("IHDR"), "{path:?}");
    assert_eq!(seen.last().map(String::as_str), Some("IEND"), "{path:?}");
    assert!(idat > 100, "{path:?}: no image data");
    dims
}

/// Every figure of the registry draws from a full folder, in both formats; drawing all of them writes
/// each figure's files in the registry's order.
#[test]
fn draws_every_figure_as_svg_and_png() {
    let run = full_run("all");
    assert_eq!(available_figures(&run.0), Figure::all().collect::<Vec<_>>());
    for format in [Format::Svg, Format::Png] {
        let mut each = Vec::new();
        for f in Figure::all() {
            let alone = plot_dir(&run.0, format, Some(&[f]), None).unwrap_or_else(|e| panic!("{f}: {e}"));
            assert!(!alone.is_empty(), "{f} drew nothing");
            each.extend(alone);
        }
        let written = plot_dir(&run.0, format, None, None).expect("plot_dir");
        assert_eq!(written, each);
        let mut stems = file_names(&written);
        stems.sort();
        stems.dedup();
        assert_eq!(stems.len(), written.len(), "two figures wrote one file: {written:?}");
        let ext = format.extension();
        let profiles = plot_dir(&run.0, format, Some(&[fig("profiles")]), None).expect("profiles");
        assert_eq!(
            file_names(&profiles),
            [format!("fib_profiles.{ext}"), format!("nh_profiles.{ext}"), format!("profiles.{ext}")]
        );
        for p in &written {
            assert_eq!(p.parent(), Some(run.0.join("figures").as_path()));
            match format {
                Format::Svg => check_svg(p),
                Format::Png => {
                    let (w, h) = check_png(p);
                    assert!(w >= 800 && h >= 400, "{p:?} is {w}x{h}");
                    if p.ends_with("rc_heatmap_fib.png") || p.ends_with("broken_heatmap_fib.png") {
                        assert_eq!((w, h), (900, 620));
                    }
                    if p.ends_with("fib_profiles.png") {
                        // 12 fields, the fibril and NCM parts paired: 10 panels, a 3-column grid
                        // of 500 x 380 panels (the fourth row one wide panel) under a legend.
                        assert_eq!(w, 1500);
                        assert!(h > 4 * 380 && h < 5 * 380, "{h}");
                    }
                }
            }
        }
    }
    // Temporary files were renamed away; the list of what was drawn stays.
    let left: Vec<String> = std::fs::read_dir(run.0.join("figures"))
        .expect("figures dir")
        .filter_map(Result::ok)
        .map(|e| e.file_name().to_string_lossy().into_owned())
        .filter(|n| n.starts_with('.') && n != crate::output::DRAWN)
        .collect();
    assert!(left.is_empty(), "{left:?}");
}

#[test]
fn redrawing_replaces_files_and_only_limits_the_set() {
    let run = full_run("only");
    let first = plot_dir(&run.0, Format::Svg, Some(&[fig("hysteresis")]), None).expect("first");
    assert_eq!(file_names(&first), vec!["hysteresis.svg"]);
    let again = plot_dir(&run.0, Format::Png, Some(&[fig("rc-heatmap"), fig("stress-laws"), fig("rc-heatmap")]), None)
        .expect("again");
    assert_eq!(file_names(&again), vec!["stress_laws.png", "rc_heatmap_fib.png"]);
    let redo = plot_dir(&run.0, Format::Svg, Some(&[fig("hysteresis")]), None).expect("redo");
    check_svg(&redo[0]);
}

#[test]
fn availability_follows_the_files() {
    let empty = TempDir::new("empty");
    assert!(available_figures(&empty.0).is_empty());
    assert!(plot_dir(&empty.0, Format::Svg, None, None).expect("nothing to do").is_empty());
    assert!(available_figures(&empty.0.join("missing")).is_empty());

    let laws = TempDir::new("laws");
    write_laws(&laws.0);
    assert_eq!(names(&available_figures(&laws.0)), ["diffusivity", "stress-laws"]);

    // NH alone: no R_c, and without run.json no normalisations.
    let nh = TempDir::new("nh");
    write_model(&nh.0, "nh", 0.024);
    assert_eq!(names(&available_figures(&nh.0)), ["profiles", "probes"]);
    let err = plot_dir(&nh.0, Format::Png, Some(&[fig("rc-heatmap")]), None).expect_err("no R_c");
    assert!(matches!(err, PlotError::Unavailable { figure, .. } if figure == fig("rc-heatmap")));
    assert!(err.to_string().contains("R_c"), "{err}");
    write_run_json(&nh.0);
    assert_eq!(names(&available_figures(&nh.0)), ["profiles", "probes", "relative-porosity", "hysteresis"]);
    let written = plot_dir(&nh.0, Format::Png, None, None).expect("nh figures");
    assert_eq!(file_names(&written), vec!["nh_profiles.png", "probes.png", "relative_porosity.png", "hysteresis.png"]);
}

#[test]
fn cyclic_linear_run_splits_hysteresis_by_direction() {
    let d = TempDir::new("cyclic");
    write_model(&d.0, "linear", 0.03);
    // e_avg rises, falls, rises: three runs without a switch time.
    write(
        &d.0,
        "linear_averages.csv",
        "t,s_avg,e_avg\n0,0,0\n1,0.01,0.01\n2,0.02,0.02\n3,0.01,0.012\n4,0,0.004\n5,0.01,0.01\n",
    );
    write(
        &d.0,
        "run.json",
        r#"{"models": [{"name": "linear", "phi_ss": 0.03, "s_star_max": 0.02, "status": "completed"}],
            "load": {"kind": "cyclic", "amplitude": 0.02, "omega": 1.0, "t_end": 5.0}}"#,
    );
    let figs = available_figures(&d.0);
    assert!(figs.contains(&fig("hysteresis")) && !figs.contains(&fig("rc-heatmap")), "{figs:?}");
    let written = plot_dir(&d.0, Format::Svg, None, None).expect("plot");
    assert!(file_names(&written).contains(&"linear_profiles.svg".to_string()));
    for p in &written {
        check_svg(p);
    }
}

#[test]
fn relative_porosity_falls_back_to_the_largest_probe() {
    let d = TempDir::new("noz1");
    write_run_json(&d.0);
    write(&d.0, "fib_probes.csv", "t,Z,phi\n0,0,0\n0,0.9,0\n1,0,0.06\n1,0.9,0.03\n2,0,0.06\n2,0.9,0.05\n");
    let written = plot_dir(&d.0, Format::Svg, Some(&[fig("relative-porosity")]), None).expect("plot");
    let text = std::fs::read_to_string(&written[0]).expect("svg");
    assert!(text.contains("Z = 0.9"), "legend names the probe used");
}

#[test]
fn bad_inputs_name_the_file() {
    let d = TempDir::new("bad");
    write(&d.0, "fib_fields.csv", "t,Z,phi\n0,0,0\n0,1,abc\n");
    let err = plot_dir(&d.0, Format::Svg, None, None).expect_err("bad number");
    let msg = err.to_string();
    assert!(msg.contains("fib_fields.csv") && msg.contains("line 3"), "{msg}");

    write(&d.0, "fib_fields.csv", "t,Z,phi\n0,0,0\n0,1\n");
    let msg = plot_dir(&d.0, Format::Svg, None, None).expect_err("ragged row").to_string();
    assert!(msg.contains("fib_fields.csv"), "{msg}");

    write(&d.0, "fib_fields.csv", "t,Z,phi\n0,0,0\n");
    write(&d.0, "run.json", "{not json");
    let err = plot_dir(&d.0, Format::Svg, None, None).expect_err("bad json");
    assert!(err.to_string().contains("run.json"), "{err}");
    // Listing what can be drawn tolerates the broken file.
    assert_eq!(names(&available_figures(&d.0)), ["profiles"]);
}

#[test]
fn figure_names_round_trip() {
    for f in Figure::all() {
        assert_eq!(f.to_string().parse::<Figure>().expect("parse"), f);
    }
    assert_eq!("RC_heatmap".parse::<Figure>().expect("lenient"), fig("rc-heatmap"));
    let err = "heat".parse::<Figure>().expect_err("unknown");
    assert!(err.to_string().contains("rc-heatmap"), "{err}");
    assert_eq!("PNG".parse::<Format>().expect("format"), Format::Png);
    assert!("pdf".parse::<Format>().is_err());
}

#[test]
fn time_selection_keeps_ends_and_switch() {
    let times: Vec<f64> = (0..=420).map(|k| k as f64 * 0.05).collect();
    let sel = select_times(&times, Some(3.0), 10);
    assert!(sel.len() <= 10 && sel.len() >= 6, "{sel:?}");
    assert_eq!(sel.first(), Some(&0));
    assert_eq!(sel.last(), Some(&420));
    assert!(sel.contains(&60), "t1 = 3 kept: {sel:?}");
    assert!(sel.windows(2).all(|w| w[0] < w[1]));
    let few = [0.0, 1.0, 2.0];
    assert_eq!(select_times(&few, None, 10), vec![0, 1, 2]);
}

#[test]
fn number_labels_are_short() {
    assert_eq!(tick_label(0.025, 0.03), "0.025");
    assert_eq!(tick_label(10.0, 21.0), "10");
    assert_eq!(tick_label(1e-17, 0.06), "0");
    assert_eq!(tick_label(0.0002, 0.0004), "2e-4");
    assert_eq!(short_number(0.001), "0.001");
    assert_eq!(short_number(21.0), "21");
    assert_eq!(short_number(0.30000000004), "0.3");
}

#[test]
fn supersampled_pixels_average_down() {
    // 4 x 2 RGB image -> 2 x 1: each output pixel averages a 2 x 2 block.
    let big: Vec<u8> = [[0, 0, 0], [255, 255, 255], [10, 20, 30], [10, 20, 30]]
        .iter()
        .chain([[255, 255, 255], [0, 0, 0], [30, 40, 50], [30, 40, 50]].iter())
        .flatten()
        .copied()
        .collect();
    assert_eq!(box_filter(&big, 4, 2), vec![128, 128, 128, 20, 30, 40]);
}

/// Runs are named by what differs in their run.json, in the paper's words; derived keys (the load
/// in GPa, E_T) are not repeated, and runs that differ in nothing are named by their folders.
#[test]
fn runs_are_labelled_by_what_differs() {
    use super::runs::labels;
    let run = |s: f64, e_m: f64, theta: f64| {
        serde_json::json!({"load": {"kind": "load-unload", "s_star": s, "s_star_gpa": 2.8 * s, "t1": 10.0},
                           "material": {"E_m": e_m, "E_T": 0.64 + 0.36 * e_m, "theta_0": theta, "c_f": 0.64},
                           "mesh": {"cells": 400}})
    };
    let (a, b, c) = (run(0.0025, 0.01, 0.29), run(0.25, 0.01, 0.29), run(0.0025, 0.1, 0.36));
    let dirs = [PathBuf::from("out/a"), PathBuf::from("out/b"), PathBuf::from("out/c")];
    let two = labels(&[(dirs[0].clone(), Some(&a)), (dirs[1].clone(), Some(&b))]);
    assert_eq!(two, ["s* = 0.0025 E_f", "s* = 0.25 E_f"]);
    let three = labels(&[(dirs[0].clone(), Some(&a)), (dirs[1].clone(), Some(&b)), (dirs[2].clone(), Some(&c))]);
    assert_eq!(
        three,
        [
            "s* = 0.0025 E_f, E_m = 0.01 E_f, θ₀ = 0.29",
            "s* = 0.25 E_f, E_m = 0.01 E_f, θ₀ = 0.29",
            "s* = 0.0025 E_f, E_m = 0.1 E_f, θ₀ = 0.36"
        ]
    );
    let same = labels(&[(dirs[0].clone(), Some(&a)), (dirs[2].clone(), Some(&a))]);
    assert_eq!(same, ["a", "c"]);
}

/// The registry's rows: names unique and in drawing order, the help naming each figure (and those
/// that overlay runs), every row's axes accepted as `[plot.<figure>]` ranges, heat maps with a field.
#[test]
fn the_registry_is_read_everywhere() {
    let all: Vec<Figure> = Figure::all().collect();
    for (i, a) in all.iter().enumerate() {
        for b in &all[i + 1..] {
            assert!(a.name() != b.name() && a < b, "{a} / {b}");
        }
    }
    let help = figures_help();
    assert!(help.lines().all(|l| l.chars().count() <= 100), "{help}");
    let help = help.replace('\n', " ");
    for f in &all {
        assert!(help.contains(&format!(" {f},")) || help.contains(&format!(" {f}.")), "help lacks {f}: {help}");
        let spec = f.spec();
        assert_eq!(spec.heat_map.is_some(), !f.heatmap_field().is_empty(), "{f}");
        for axis in spec.axes {
            let table = crate::toml_read::parse(&format!("[{f}]\n{axis} = [0, 1]")).expect("toml");
            let o = PlotOptions::from_node(Some(&table)).unwrap_or_else(|e| panic!("{f}: {axis}: {e:?}"));
            assert_eq!(o.of(*f).range(axis), Some((0.0, 1.0)), "{f}: {axis}");
        }
    }
    let overlays = help.split("Several runs overlay ").nth(1).and_then(|t| t.split(", each run").next());
    let overlays = overlays.expect("the help names the overlays").replace(" and ", ", ");
    let listed: Vec<&str> = overlays.split(", ").collect();
    assert_eq!(listed, all.iter().filter(|f| f.overlays_runs()).map(|f| f.name()).collect::<Vec<_>>());
}
