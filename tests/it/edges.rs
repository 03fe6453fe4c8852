//! Parameters at the edges of their ranges: each is refused before any work with exit 2, one line
//! naming the file, the key and the limit, in the shortest form of its numbers.

use crate::common::{output_within, scratch, tendon, tendon_within_in};
use std::time::Duration;

/// The base scene, on 20 cells.
fn base() -> String {
    crate::common::load_unload(20, "")
}

/// Runs `tendon <command> <file> --out out` on `text` written to `name` in a fresh folder named after
/// `case`, under a time limit; (status, stderr).
fn tendon_on(case: &str, command: &str, name: &str, text: &str) -> (i32, String) {
    let folder: String = case.chars().map(|c| if c.is_ascii_alphanumeric() { c } else { '_' }).collect();
    let dir = scratch("edges", &folder);
    std::fs::write(dir.join(name), text).unwrap();
    std::fs::write(dir.join("base.toml"), base()).unwrap();
    let out = tendon_within_in(&dir, &[command, name, "--out", "out"], Duration::from_secs(60));
    (out.status.code().unwrap_or(-1), String::from_utf8_lossy(&out.stderr).into_owned())
}

#[test]
fn values_at_the_edges_are_refused_with_their_limit() {
    let base = base();
    // (what, command, file text, message fragments)
    let sweep = |body: &str| {
        format!("base = \"base.toml\"\n{body}\n[metrics]\nphi = {{ field = \"phi\", Z = 1.0, t = 6.0 }}\n")
    };
    let cases: Vec<(&str, &str, String, Vec<&str>)> = vec![
        ("atol = 1", "run", format!("{base}[solver]\natol = 1.0\n"), vec!["[solver] atol: 1 is not below Phi_0 = 0.55"]),
        (
            "atol at the porosity scale",
            "run",
            base.replace("s_star = 0.069", "s_star = 1e-12") + "[solver]\natol = 1e-9\n",
            vec!["[solver] atol: 1e-9 is not below the scene's porosity scale"],
        ),
        ("rtol = 1", "run", format!("{base}[solver]\nrtol = 1.0\n"), vec!["[solver] rtol", "(0, 1)"]),
        (
            "gaussian width 1e-300",
            "run",
            format!("{base}[heterogeneity]\nstiffness = {{ shape = \"gaussian\", location = 0.5, depth = 0.3, width = 1e-300 }}\n"),
            vec!["[heterogeneity] stiffness: width: 1e-300 is not allowed: must be at least 1e-6"],
        ),
        (
            "stiffness factor 1e300",
            "run",
            format!("{base}[heterogeneity]\nstiffness = 1e300\n"),
            vec!["[heterogeneity] stiffness: is 1e300 at Z = 0", "(0, 1e12]"],
        ),
        (
            "a table file that never ends",
            "run",
            format!("{base}[heterogeneity]\nstiffness = {{ shape = \"table\", file = \"/dev/zero\" }}\n"),
            vec!["[heterogeneity] stiffness: cannot read /dev/zero: larger than 256 MiB, the cap for a data file"],
        ),
        (
            "a sweep base that never ends",
            "sweep",
            "base = \"/dev/zero\"\n[vary]\n\"load.t1\" = [2.0]\n".to_string(),
            vec!["sweep.toml", "base: cannot read /dev/zero: larger than 256 MiB"],
        ),
        (
            "[laws] points = 1e9",
            "laws",
            "[laws]\npoints = 1000000000\n[[laws.sets]]\nlabel = \"a\"\nmodel = \"FIB\"\n".to_string(),
            vec!["[laws] points: 1000000000 is not allowed: must be an integer in 2..=1000000"],
        ),
        (
            "a [vary] product of 1e9",
            "sweep",
            sweep("[vary]\n\"load.s_star\" = { linspace = [0.01, 0.1, 1000] }\n\"load.t1\" = { linspace = [1.0, 2.0, 1000] }\n\"load.t2\" = { linspace = [6.0, 7.0, 1000] }"),
            vec!["[vary]", "1000 x 1000 x 1000", "at most 100000 scenes"],
        ),
        (
            "linspace of 1e9 points",
            "sweep",
            sweep("[vary]\n\"load.s_star\" = { linspace = [0.01, 0.1, 1000000000] }"),
            vec!["[vary] load.s_star", "1000000000 points are not allowed", "at most 100000 scenes"],
        ),
        (
            "[sample] n = 1e12",
            "sweep",
            sweep("[sample]\nn = 1000000000000\n\"material.c_f\" = [0.5, 0.85]"),
            vec!["[sample] n", "at most 100000 scenes"],
        ),
    ];
    for (what, command, text, fragments) in cases {
        let name = if command == "sweep" { "sweep.toml" } else { "scene.toml" };
        let (status, stderr) = tendon_on(what, command, name, &text);
        assert_eq!(status, 2, "{what}: {stderr}");
        assert_eq!(stderr.trim_end().lines().count(), 1, "{what}: {stderr}");
        for fragment in fragments {
            assert!(stderr.contains(fragment), "{what}: {fragment:?} not in {stderr}");
        }
    }
}

/// A run that fails at a tiny time prints it in the shortest form (`max_step = 1e-300` once printed
/// 300 zeros), and exits 1.
#[test]
fn a_failure_at_a_tiny_time_prints_it_shortest() {
    let base = base();
    let (status, stderr) = tendon_on(
        "tiny max_step",
        "run",
        "scene.toml",
        &format!("{base}[solver]\nmax_step = 1e-300\nmax_steps = 100\n"),
    );
    assert_eq!(status, 1, "{stderr}");
    let line = stderr.lines().find(|l| l.starts_with("FIB: solver failed at t = ")).expect(&stderr);
    let t = line["FIB: solver failed at t = ".len()..].split(':').next().unwrap();
    assert!(t.contains("e-29") && t.len() < 30, "{line}");
}

/// A thread count out of bounds is refused before any scene runs, named after where it came from:
/// `--jobs`, or SLURM's variable when no `--jobs` is given.
#[test]
fn thread_counts_out_of_bounds_are_refused_naming_their_source() {
    let dir = scratch("edges", "threads");
    std::fs::write(dir.join("base.toml"), base()).unwrap();
    let sweep =
        "base = \"base.toml\"\n[vary]\n\"load.t1\" = [2.0]\n[metrics]\nphi = { field = \"phi\", Z = 1.0, t = 6.0 }\n";
    std::fs::write(dir.join("sweep.toml"), sweep).unwrap();
    let cores = std::thread::available_parallelism().map_or(1, |n| n.get());
    let most = (4 * cores).to_string();
    let over = (4 * cores + 1).to_string();
    // (extra arguments, SLURM_CPUS_PER_TASK, message fragments)
    let cases: Vec<(Vec<&str>, Option<&str>, Vec<String>)> = vec![
        (vec!["--jobs", "100000"], None, vec![format!("--jobs: 100000 is not allowed: at most {most} threads")]),
        (vec!["--jobs", &over], Some("2"), vec![format!("--jobs: {over} is not allowed")]),
        (vec!["--jobs", "0"], None, vec!["--jobs: 0 is not allowed".into()]),
        (vec![], Some("0"), vec!["environment variable SLURM_CPUS_PER_TASK: 0 is not allowed".into()]),
        (
            vec![],
            Some("four"),
            vec!["environment variable SLURM_CPUS_PER_TASK: \"four\" is not allowed: must be a positive integer".into()],
        ),
        (vec![], Some(&over), vec![format!("SLURM_CPUS_PER_TASK: {over} is not allowed: at most {most} threads")]),
    ];
    for (extra, slurm, fragments) in cases {
        let mut command = tendon();
        command.current_dir(&dir).args(["sweep", "sweep.toml", "--out", "out"]).args(&extra);
        command.env_remove("SLURM_CPUS_PER_TASK");
        if let Some(value) = slurm {
            command.env("SLURM_CPUS_PER_TASK", value);
        }
        let out = output_within(&mut command, Duration::from_secs(60));
        let stderr = String::from_utf8_lossy(&out.stderr);
        let what = format!("{extra:?} with SLURM_CPUS_PER_TASK={slurm:?}");
        assert_eq!(out.status.code(), Some(2), "{what}: {stderr}");
        assert_eq!(stderr.trim_end().lines().count(), 1, "{what}: {stderr}");
        for fragment in fragments {
            assert!(stderr.contains(&fragment), "{what}: {fragment:?} not in {stderr}");
        }
        assert!(!dir.join("out").exists(), "{what}: wrote its output folder");
    }
}

/// Under `ulimit -v`, a mesh the memory guard lets through runs: at every limit the run is either
/// refused with exit 2 naming the cells, or set up and stopped by its step limit (exit 1), never
/// aborted by a failed allocation nor failed in the solver's set-up. (The guard once ignored the
/// address space the worker threads reserve, and 150,000 cells that passed it aborted.)
#[test]
fn a_mesh_that_passes_the_memory_guard_does_not_abort() {
    let base = base();
    let dir = scratch("edges", "ulimit");
    std::fs::write(dir.join("scene.toml"), format!("{base}[solver]\nmax_steps = 5\n")).unwrap();
    let exe = env!("CARGO_BIN_EXE_tendon");
    for kb in (150_000..=400_000).step_by(25_000) {
        let script = format!("ulimit -v {kb} && exec \"$0\" run scene.toml --cells 150000 --out out{kb}");
        let mut command = std::process::Command::new("sh");
        command.current_dir(&dir).args(["-c", &script, exe]);
        let out = output_within(&mut command, Duration::from_secs(60));
        let stderr = String::from_utf8_lossy(&out.stderr);
        let refused = out.status.code() == Some(2) && stderr.contains("[mesh] cells (from --cells): 150000 cells need");
        let ran = out.status.code() == Some(1) && stderr.contains("took the limit of 5 internal steps");
        assert!(refused || ran, "ulimit -v {kb}: {:?}: {stderr}", out.status);
    }
}

/// `compare` and `plot` read result files whole; a stream that never ends (`/dev/zero`) is refused
/// at the data-file cap, exit 2, naming it, where it would be read until memory ran out.
#[test]
fn a_result_file_that_never_ends_is_refused_at_the_cap() {
    let dir = scratch("edges", "endless_result");
    std::fs::write(dir.join("ref.csv"), "t,Z,phi\n0,1,0\n").unwrap();
    let started = std::time::Instant::now();
    let out = tendon_within_in(&dir, &["compare", "ref.csv", "/dev/zero", "--columns", "phi"], Duration::from_secs(60));
    let stderr = String::from_utf8_lossy(&out.stderr);
    assert_eq!(out.status.code(), Some(2), "{stderr}");
    assert!(stderr.contains("/dev/zero") && stderr.contains("larger than 256 MiB"), "{stderr}");
    assert!(started.elapsed() < Duration::from_secs(30), "{:?}", started.elapsed());
}

/// A displacement-controlled run stopped by an infeasible shortening rate: its run.json `t_reached`
/// is the time its failure line and message give, and its volume balance is taken there, with the
/// inflow integrated to that same time: both equal the prescribed extension u(t_reached) of the
/// piecewise-linear return (u = 0.06 - 0.6 (t - 0.1) on [0.1, 0.2]). The balance once took the
/// volume a refused step later than the inflow.
#[test]
fn a_failed_displacement_run_balances_its_volume_at_the_time_it_reached() {
    for method in ["ida", "cvode"] {
        let dir = scratch("edges", &format!("displacement_stop_{method}"));
        let scene = format!(
            "models = [\"FIB\"]\n[load]\nkind = \"piecewise-displacement\"\npoints = [[0.0, 0.0], [0.1, 0.06], [0.2, 0.0], [1.0, 0.0]]\n\
             [mesh]\ncells = 100\n[solver]\nmethod = \"{method}\"\n[output]\ntimes = [0.0, 1.0]\nboundary = true\n"
        );
        std::fs::write(dir.join("scene.toml"), scene).unwrap();
        let out = tendon_within_in(&dir, &["run", "scene.toml", "--out", "out"], Duration::from_secs(60));
        let stderr = String::from_utf8_lossy(&out.stderr);
        assert_eq!(out.status.code(), Some(1), "{method}: {stderr}");
        let json: serde_json::Value =
            serde_json::from_str(&std::fs::read_to_string(dir.join("out/run.json")).unwrap()).unwrap();
        let model = &json["models"][0];
        assert_eq!(model["flag"], "INFEASIBLE_RATE", "{method}: {model}");
        let t_reached = model["t_reached"].as_f64().unwrap();
        // The first time each message names, read back exactly (numbers are written shortest round-trip).
        let first_time = |text: &str| -> f64 {
            let at =
                text.find("stopped at t = ").unwrap_or_else(|| panic!("{method}: {text}")) + "stopped at t = ".len();
            let number: String = text[at..].chars().take_while(|c| !matches!(c, ' ' | ',' | ':' | '(')).collect();
            number.parse().unwrap_or_else(|_| panic!("{method}: {number:?} in {text}"))
        };
        let line = stderr.lines().find(|l| l.starts_with("FIB: ")).unwrap_or_else(|| panic!("{method}: {stderr}"));
        assert_eq!(first_time(line), t_reached, "{method}: {line}");
        assert_eq!(first_time(model["message"].as_str().unwrap()), t_reached, "{method}: {model}");
        assert!((0.1..0.2).contains(&t_reached), "{method}: {t_reached}");
        let u = 0.06 - 0.6 * (t_reached - 0.1);
        let balance = &model["volume_balance"];
        let (volume, inflow) = (balance["volume"].as_f64().unwrap(), balance["inflow"].as_f64().unwrap());
        assert!((inflow - u).abs() < 1e-12 && (volume - u).abs() < 1e-12, "{method}: u = {u}, {balance}");
        assert!(balance["error"].as_f64().unwrap().abs() < 1e-12, "{method}: {balance}");
    }
}

/// A piecewise load of 20,001 points is 20,000 phases: the run report lists the first and last ten
/// and one line for those between, and run.json the same, with the sum of the phases left out; the
/// counters of the phases listed and that sum add up to the run's totals. (A load of 200,001 points
/// once printed 180k lines and wrote an 86 MB run.json.)
#[test]
fn a_load_of_many_points_keeps_the_report_and_run_json_short() {
    let dir = scratch("edges", "many_phases");
    let n = 20_000;
    let points: Vec<String> =
        (0..=n).map(|i| format!("[{:?}, {:?}]", i as f64 * 1e-4, 0.05 * i as f64 / n as f64)).collect();
    let scene = format!(
        "models = [\"FIB\"]\n[load]\nkind = \"piecewise\"\npoints = [{}]\n[mesh]\ncells = 4\n[solver]\nrtol = 1e-4\natol = 1e-7\n\
         [output]\ntimes = [0.0, 2.0]\nprobes = [1.0]\n",
        points.join(", ")
    );
    std::fs::write(dir.join("scene.toml"), scene).unwrap();
    let out = tendon_within_in(&dir, &["run", "scene.toml", "--out", "out"], Duration::from_secs(600));
    let stdout = String::from_utf8_lossy(&out.stdout);
    assert!(out.status.success(), "{}", String::from_utf8_lossy(&out.stderr));
    assert!(stdout.lines().count() <= 30, "{} lines: {}", stdout.lines().count(), &stdout[..2000.min(stdout.len())]);
    assert!(stdout.contains(&format!("{} phases t = ", n - 20)), "{stdout}");
    let size = std::fs::metadata(dir.join("out/run.json")).unwrap().len();
    assert!(size < 3_000_000, "run.json is {size} bytes");
    let json: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(dir.join("out/run.json")).unwrap()).unwrap();
    let model = &json["models"][0];
    let listed = model["phases"].as_array().unwrap();
    let omitted = &model["phases_omitted"];
    assert_eq!((listed.len(), omitted["count"].as_u64(), omitted["after"].as_u64()), (20, Some(n - 20), Some(10)));
    // The sum covers the time between the phases listed around it.
    assert_eq!(listed[9]["t_end"], omitted["sum"]["t_start"]);
    assert_eq!(omitted["sum"]["t_end"], listed[10]["t_start"]);
    for counter in
        ["steps", "rhs_evals", "jac_evals", "lin_setups", "nonlin_iters", "nonlin_conv_fails", "err_test_fails"]
    {
        let sum: u64 = listed.iter().chain([&omitted["sum"]]).map(|p| p[counter].as_u64().unwrap()).sum();
        assert_eq!(Some(sum), model["statistics"][counter].as_u64(), "{counter}");
    }
}

/// The memory guard counts what runs at once: a run's models (solved in parallel), a sweep's
/// `--jobs` scenes. Under `ulimit -v 400000` the guard's own figure of what the process can take
/// (from its refusal of a mesh far too large) sets a mesh that one model fits in and two do not:
/// FIB alone runs (to its step limit, exit 1), FIB and NH are refused with exit 2 naming both; a
/// sweep of two such scenes runs with `--jobs 1` and is refused with `--jobs 2`, naming `--jobs`.
#[test]
fn the_memory_guard_counts_the_models_and_scenes_that_run_at_once() {
    let base = base();
    let dir = scratch("edges", "memory_at_once");
    let one = format!("{base}[solver]\nmax_steps = 5\n");
    std::fs::write(dir.join("one.toml"), &one).unwrap();
    std::fs::write(dir.join("two.toml"), one.replace("[\"FIB\"]", "[\"FIB\", \"NH\"]")).unwrap();
    let exe = env!("CARGO_BIN_EXE_tendon");
    let limited = |args: &str| {
        let script = format!("ulimit -v 400000 && exec \"$0\" {args}");
        let out = output_within(
            std::process::Command::new("sh").current_dir(&dir).args(["-c", &script, exe]),
            Duration::from_secs(120),
        );
        (out.status.code(), String::from_utf8_lossy(&out.stderr).into_owned())
    };
    let (status, stderr) = limited("run one.toml --cells 100000000 --out huge");
    assert_eq!(status, Some(2), "{stderr}");
    let at = stderr.find("this process can take ").expect(&stderr) + "this process can take ".len();
    let available: f64 = stderr[at..].split(' ').next().unwrap().parse().unwrap();
    // 0.7 of it for one model's solver; two need 1.4 of it.
    let cells = (0.7 * available * 1e9 / tendon::scene::memory::BYTES_PER_CELL as f64) as usize;
    let (status, stderr) = limited(&format!("run one.toml --cells {cells} --out one"));
    assert!(status == Some(1) && stderr.contains("took the limit of 5 internal steps"), "{status:?}: {stderr}");
    let (status, stderr) = limited(&format!("run two.toml --cells {cells} --out two"));
    assert_eq!(status, Some(2), "{stderr}");
    assert_eq!(stderr.trim_end().lines().count(), 1, "{stderr}");
    let named = format!("two.toml: [mesh] cells (from --cells): 2 models of {cells} cells, solved at once, need about");
    assert!(stderr.contains(&named), "{stderr}");
    assert!(!dir.join("two").exists());

    let base = one.replace("cells = 20", &format!("cells = {cells}"));
    std::fs::write(dir.join("base.toml"), base).unwrap();
    let sweep = "base = \"base.toml\"\n[vary]\n\"load.t1\" = [2.0, 2.5]\n[metrics]\nphi = { field = \"phi\", Z = 1.0, t = 6.0 }\n";
    std::fs::write(dir.join("sweep.toml"), sweep).unwrap();
    let (status, stderr) = limited("sweep sweep.toml --jobs 1 --out serial");
    assert_eq!(status, Some(1), "{stderr}");
    assert!(stderr.contains("took the limit of 5 internal steps"), "{stderr}");
    let (status, stderr) = limited("sweep sweep.toml --jobs 2 --out parallel");
    assert_eq!(status, Some(2), "{stderr}");
    assert_eq!(stderr.trim_end().lines().count(), 1, "{stderr}");
    let named = format!("sweep.toml: --jobs: 2 scenes at once (--jobs 2), each counted as the largest (scene 0, {cells} cells), need about");
    assert!(stderr.contains(&named), "{stderr}");
    assert!(!dir.join("parallel").exists());
}
