//! Every figure kind renders from a small real run as a valid, non-empty SVG and PNG.

use crate::common;

use common::tendon_ok as tendon;

#[test]
fn every_figure_kind_renders_from_a_small_run() {
    let dir = std::env::temp_dir().join(format!("tendon-plot-{}", std::process::id()));
    let _ = std::fs::remove_dir_all(&dir);
    std::fs::create_dir_all(&dir).unwrap();
    let scene = dir.join("small.toml");
    std::fs::write(
        &scene,
        r#"
models = ["FIB", "NH"]
[load]
kind = "load-unload"
s_star = 0.069
t1 = 1.0
t2 = 2.0
[mesh]
cells = 30
[output]
times = [0.0, 0.1, 0.5, 1.0, 1.5, 2.0]
fields = ["phi", "R_c"]
probes = [0.0, 1.0]
probe_fields = ["phi", "R_c"]
averages = true
[laws]
phi_max = 0.07
points = 50
[[laws.sets]]
label = "FIB"
model = "FIB"
[[laws.sets]]
label = "NH"
model = "NH"
"#,
    )
    .unwrap();
    let out = dir.join("out");
    let out_s = out.to_str().unwrap();
    tendon(&["run", scene.to_str().unwrap(), "--out", out_s]);
    tendon(&["laws", scene.to_str().unwrap(), "--out", out_s]);
    for format in ["svg", "png"] {
        tendon(&["plot", out_s, "--format", format]);
    }
    let figures = out.join("figures");
    for stem in [
        "profiles",
        "fib_profiles",
        "probes",
        "relative_porosity",
        "diffusivity",
        "stress_laws",
        "hysteresis",
        "rc_heatmap_fib",
    ] {
        let svg = std::fs::read_to_string(figures.join(format!("{stem}.svg"))).unwrap();
        assert!(svg.starts_with("<svg") || svg.starts_with("<?xml"), "{stem}.svg");
        assert!(svg.trim_end().ends_with("</svg>") && svg.len() > 1000, "{stem}.svg");
        let png = std::fs::read(figures.join(format!("{stem}.png"))).unwrap();
        assert_eq!(&png[..8], b"\x89PNG\r\n\x1a\n", "{stem}.png signature");
        // IHDR: width and height, big-endian, at bytes 16..24.
        let width = u32::from_be_bytes(png[16..20].try_into().unwrap());
        let height = u32::from_be_bytes(png[20..24].try_into().unwrap());
        assert!(width >= 400 && height >= 300 && png.len() > 5000, "{stem}.png {width}x{height}");
    }
    let _ = std::fs::remove_dir_all(&dir);
}
