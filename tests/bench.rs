//! The benchmark machinery runs on a tiny grid (no timing is asserted: speed is the bench's job).

use std::process::Command;

#[test]
fn bench_runs_on_a_tiny_grid_and_writes_its_table_csv_and_svg() {
    let out = std::env::temp_dir().join(format!("tendon-bench-{}", std::process::id()));
    let _ = std::fs::remove_dir_all(&out);
    let scene = concat!(env!("CARGO_MANIFEST_DIR"), "/scenarios/fig6b_load_unload_long.toml");
    let run = Command::new(env!("CARGO_BIN_EXE_tendon"))
        .current_dir(env!("CARGO_MANIFEST_DIR"))
        .args([
            "bench",
            scene,
            "--cells",
            "20,40",
            "--rtol",
            "1e-4,1e-5",
            "--repeat",
            "1",
            "--out",
            out.to_str().unwrap(),
        ])
        .output()
        .unwrap();
    let stdout = String::from_utf8_lossy(&run.stdout);
    assert!(run.status.success(), "{stdout}\n{}", String::from_utf8_lossy(&run.stderr));
    // Four paths x two meshes x two tolerances for each of the two models, plus what the peers gave.
    let csv = std::fs::read_to_string(out.join("bench.csv")).unwrap();
    let rows: Vec<&str> = csv.lines().skip(1).collect();
    let ours = rows.iter().filter(|r| r.starts_with("tendon ")).count();
    assert_eq!(ours, 4 * 2 * 2 * 2, "{csv}");
    for peer in ["C CVODE band", "SciPy BDF"] {
        // A peer either ran on every configuration or was reported as skipped, never silently absent.
        let ran = rows.iter().filter(|r| r.starts_with(peer)).count();
        assert!(ran == 4 || stdout.contains(&format!("peer skipped: {peer}")), "{peer}: {ran} rows\n{stdout}");
    }
    for model in ["fib", "nh"] {
        let svg = std::fs::read_to_string(out.join(format!("work_precision_{model}.svg"))).unwrap();
        assert!(svg.contains("<svg") && svg.trim_end().ends_with("</svg>"));
    }
    // The reference is cached: a second run reuses it.
    let cached = std::fs::read_dir(&out)
        .unwrap()
        .filter(|e| e.as_ref().unwrap().file_name().to_string_lossy().starts_with("reference-"))
        .count();
    assert_eq!(cached, 2);
    let _ = std::fs::remove_dir_all(&out);
}
