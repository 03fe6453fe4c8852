//! The benchmark machinery runs on a tiny grid (no timing is asserted: speed is the bench's job).

use std::process::Command;

#[test]
fn bench_runs_on_a_tiny_grid_and_writes_its_table_csv_and_svg() {
    let out = std::env::temp_dir().join(format!("tendon-bench-{}", std::process::id()));
    let _ = std::fs::remove_dir_all(&out);
    let scene = concat!(env!("CARGO_MANIFEST_DIR"), "/scenarios/fig6b_load_unload_long.toml");
    let run = crate::common::limited(
        Command::new(env!("CARGO_BIN_EXE_tendon")).current_dir(env!("CARGO_MANIFEST_DIR")).args([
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
        ]),
    );
    let stdout = String::from_utf8_lossy(&run.stdout);
    assert!(run.status.success(), "{stdout}\n{}", String::from_utf8_lossy(&run.stderr));
    // Four paths x two meshes x two tolerances for each of the two models, plus what the peers gave.
    let csv = std::fs::read_to_string(out.join("bench.csv")).unwrap();
    let rows: Vec<&str> = csv.lines().skip(1).collect();
    let ours = rows.iter().filter(|r| r.starts_with("tendon ")).count();
    assert_eq!(ours, 4 * 2 * 2 * 2, "{csv}");
    for peer in ["C CVODE band (Debian", "C CVODE band (SUNDIALS", "SciPy BDF"] {
        // A peer either ran on every configuration or was reported as skipped, never silently absent.
        let ran = rows.iter().filter(|r| r.starts_with(peer)).count();
        assert!(ran == 4 || stdout.contains(&format!("peer skipped: {peer}")), "{peer}: {ran} rows\n{stdout}");
    }
    // The floor: a table per model at the bench's meshes and at 400 and 6,400 cells, and every band
    // run's floor per step (positive, finite), none for the sparse paths and the peers.
    let header = csv.lines().next().unwrap().split(',').collect::<Vec<_>>();
    let floor = header.iter().position(|&c| c == "floor_per_step").expect("a floor_per_step column");
    for row in &rows {
        let value = row.split(',').nth(floor).unwrap();
        if row.starts_with("tendon ida/band,") || row.starts_with("tendon cvode/band,") {
            let f: f64 = value.parse().unwrap_or_else(|_| panic!("{row}: floor {value:?}"));
            assert!(f > 0.0 && f.is_finite(), "{row}");
        } else {
            assert!(value.is_empty(), "{row}: floor {value:?}");
        }
    }
    for model in ["FIB", "NH"] {
        let table = stdout.split(&format!("{model} floor:")).nth(1).expect("a floor table per model");
        for cells in ["20", "40", "400", "6400"] {
            assert!(
                table.lines().take(6).any(|l| l.split_whitespace().next() == Some(cells)),
                "{model} {cells}\n{table}"
            );
        }
    }
    // Per phase: the counters of each run's phases add up to its totals, over contiguous phases from
    // t = 0 to t2 = 21.
    let phases = std::fs::read_to_string(out.join("bench_phases.csv")).unwrap();
    let mut lines = phases.lines();
    assert_eq!(lines.next(), Some("solver,model,cells,rtol,t_start,t_end,steps,rhs_evals,jac_evals,lin_setups"));
    let phase_rows: Vec<Vec<&str>> = lines.map(|l| l.split(',').collect()).collect();
    for row in &rows {
        let f: Vec<&str> = row.split(',').collect();
        let (key, totals) = (&f[..4], [&f[6], &f[7], &f[8], &f[9]].map(|v| v.parse::<u64>().unwrap()));
        let mine: Vec<&Vec<&str>> = phase_rows.iter().filter(|p| p[..4] == *key).collect();
        assert_eq!(mine.len(), 2, "{row}: two load phases");
        let t: Vec<[f64; 2]> = mine.iter().map(|p| [p[4].parse().unwrap(), p[5].parse().unwrap()]).collect();
        assert_eq!((t[0][0], t[0][1], t[1][0], t[1][1]), (0.0, 3.0, 3.0, 21.0), "{row}");
        let sums = [6, 7, 8, 9].map(|k| mine.iter().map(|p| p[k].parse::<u64>().unwrap()).sum::<u64>());
        assert_eq!(sums, totals, "{row}: phases {mine:?}");
    }
    for model in ["fib", "nh"] {
        let svg = std::fs::read_to_string(out.join(format!("work_precision_{model}.svg"))).unwrap();
        assert!(svg.contains("<svg") && svg.trim_end().ends_with("</svg>"));
    }
    // Both error measures, each with its diagram.
    for model in ["fib", "nh"] {
        let svg = std::fs::read_to_string(out.join(format!("work_precision_{model}_time.svg"))).unwrap();
        assert!(svg.contains("<svg") && svg.trim_end().ends_with("</svg>"));
    }
    assert!(stdout.contains("by the total error") && stdout.contains("by the time-integration error"), "{stdout}");
    // The references are cached, one per model and mesh and a continuum one per model: a second
    // run reuses them.
    let cached = |kind: &str| {
        std::fs::read_dir(&out)
            .unwrap()
            .filter(|e| e.as_ref().unwrap().file_name().to_string_lossy().starts_with(kind))
            .count()
    };
    assert_eq!((cached("reference-"), cached("continuum-")), (4, 2));
    let _ = std::fs::remove_dir_all(&out);
}

/// The optimised peer builds the SUNDIALS source of the `sundials-sys` release the project locks (the
/// executable's constant, read from its source: the executable has no unit tests of its own).
#[test]
fn optimised_peer_builds_the_locked_sundials_sys() {
    let root = env!("CARGO_MANIFEST_DIR");
    let lock = std::fs::read_to_string(format!("{root}/Cargo.lock")).unwrap();
    let locked = lock.split("name = \"sundials-sys\"\nversion = \"").nth(1).and_then(|r| r.split('"').next());
    let peers = std::fs::read_to_string(format!("{root}/src/bin/tendon/peers.rs")).unwrap();
    let built = peers.split("pub const SUNDIALS_SYS: &str = \"").nth(1).and_then(|r| r.split('"').next());
    assert!(built.is_some(), "no SUNDIALS_SYS constant in src/bin/tendon/peers.rs");
    assert_eq!(locked.map(|v| format!("sundials-sys-{v}")).as_deref(), built);
}
