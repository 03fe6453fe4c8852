//! The README's commands, run as a newcomer would run them: the set-up run, the first scenario with
//! `--plot`, and every example of the command table in order, from a copy of the repository's
//! scenarios, each under a time limit; and the README's set-up against what `.ci/run` installs and runs.

use super::{read, ROOT};
use std::path::Path;
use std::process::{Command, Stdio};
use std::time::{Duration, Instant};

/// One command can take this long (the slowest, `stress` and `bench`, take under 20 s here).
const LIMIT: Duration = Duration::from_secs(240);

/// The README's fenced blocks of a language, in order.
fn blocks(readme: &str, language: &str) -> Vec<String> {
    let mut blocks = Vec::new();
    let mut current: Option<String> = None;
    for line in readme.lines() {
        match (&mut current, line.trim_start().strip_prefix("```")) {
            (None, Some(tag)) if tag == language => current = Some(String::new()),
            (Some(_), Some(_)) => blocks.push(current.take().unwrap()),
            (Some(text), None) => {
                text.push_str(line);
                text.push('\n');
            }
            _ => {}
        }
    }
    blocks
}

/// The examples of the command table, in order: the last cell of each row, unquoted.
fn table_examples(readme: &str) -> Vec<String> {
    let section = readme.split("\n## Commands\n").nth(1).expect("a Commands section");
    section
        .lines()
        .take_while(|l| !l.starts_with("## "))
        .filter(|l| l.starts_with("| `"))
        .map(|l| {
            let cell = l.trim_end().trim_end_matches('|').rsplit('|').next().unwrap().trim();
            cell.trim_matches('`').to_string()
        })
        .collect()
}

/// Runs `line` with bash in `dir`, with the tested executable first on PATH as `tendon`; fails the
/// test (after killing the command's whole process group) if it runs past [`LIMIT`] or exits non-zero.
fn shell(dir: &Path, line: &str) -> String {
    use std::os::unix::process::CommandExt;
    let bin = Path::new(env!("CARGO_BIN_EXE_tendon")).parent().unwrap();
    let path = format!("{}:{}", bin.display(), std::env::var("PATH").unwrap_or_default());
    let mut child = Command::new("bash")
        .args(["-c", line])
        .current_dir(dir)
        .env("PATH", path)
        .stdout(Stdio::piped())
        .stderr(Stdio::piped())
        .process_group(0)
        .spawn()
        .unwrap_or_else(|e| panic!("{line}: cannot start bash: {e}"));
    let pipe =
        |p: Box<dyn std::io::Read + Send>| std::thread::spawn(move || std::io::read_to_string(p).unwrap_or_default());
    let stdout = pipe(Box::new(child.stdout.take().unwrap()));
    let stderr = pipe(Box::new(child.stderr.take().unwrap()));
    let deadline = Instant::now() + LIMIT;
    let status = loop {
        if let Some(status) = child.try_wait().unwrap() {
            break status;
        }
        if Instant::now() > deadline {
            let _ = Command::new("kill").args(["-KILL", &format!("-{}", child.id())]).status();
            let _ = child.wait();
            panic!("{line}: still running after {LIMIT:?}, killed");
        }
        std::thread::sleep(Duration::from_millis(20));
    };
    let (stdout, stderr) = (stdout.join().unwrap(), stderr.join().unwrap());
    assert!(status.success(), "{line}: {status}\n{stdout}\n{stderr}");
    stdout + &stderr
}

/// The value of `column` in the row of a CSV whose `t` and `Z` are given.
fn value_at(csv: &Path, column: &str, t: f64, z: f64) -> f64 {
    let text = read(csv);
    let mut lines = text.lines();
    let header: Vec<&str> = lines.next().unwrap().split(',').collect();
    let index =
        |name: &str| header.iter().position(|h| *h == name).unwrap_or_else(|| panic!("{}: no {name}", csv.display()));
    let (it, iz, ic) = (index("t"), index("Z"), index(column));
    lines
        .map(|l| l.split(',').map(|v| v.parse::<f64>().unwrap()).collect::<Vec<_>>())
        .find(|row| (row[it] - t).abs() < 1e-12 && (row[iz] - z).abs() < 1e-12)
        .unwrap_or_else(|| panic!("{}: no row at t = {t}, Z = {z}", csv.display()))[ic]
}

#[test]
fn the_readme_commands_run_as_written_in_order() {
    let readme = read(&Path::new(ROOT).join("README.md"));
    let dir = crate::common::scratch("docs", "readme-commands");
    shell(&dir, &format!("cp -a '{}/scenarios' .", ROOT));

    // Set up: the `cargo run --release --` line is the tool run from its build.
    let sh = blocks(&readme, "sh");
    let run =
        sh[0].lines().find_map(|l| l.strip_prefix("cargo run --release -- ")).expect("the set-up's cargo run line");
    let run = run.split('#').next().unwrap().trim();
    let printed = shell(&dir, &format!("tendon {run}"));
    let wrote = readme.lines().find(|l| l.starts_with("wrote ")).expect("the set-up's printed 'wrote' line");
    assert!(printed.contains(wrote), "README says {wrote:?}; the run printed:\n{printed}");
    // "R_c(Z = 1, t = 21) = 0.2546", as the README states it.
    let stated: f64 = readme
        .split("R_c(Z = 1, t = 21) = ")
        .nth(1)
        .and_then(|rest| rest.split_whitespace().next())
        .and_then(|v| v.parse().ok())
        .expect("the README's R_c(Z = 1, t = 21) value");
    let r_c = value_at(&dir.join("out/fig6b_load_unload_long/fib_probes.csv"), "R_c", 21.0, 1.0);
    assert!((r_c - stated).abs() <= 5e-5, "R_c(1, 21) = {r_c}, README says {stated}");

    // The first scenario, saved as first.toml and run with --plot.
    std::fs::write(dir.join("first.toml"), &blocks(&readme, "toml")[0]).unwrap();
    assert!(readme.contains("`tendon run first.toml --plot`"));
    shell(&dir, "tendon run first.toml --plot");
    assert!(dir.join("out/first/figures/probes.png").is_file(), "no out/first/figures/probes.png");

    let examples = table_examples(&readme);
    assert!(examples.len() >= 13, "the command table has {} examples", examples.len());
    for example in &examples {
        assert!(example.contains("tendon "), "{example:?} is not a tendon command");
        shell(&dir, example);
    }
    // What the examples said they would write.
    for file in ["out/fine/fib_probes.csv", "out/ref/fib_probes.csv", "lhs.sh", "out/fig7_shards/sweep.csv"] {
        assert!(dir.join(file).is_file(), "the examples wrote no {file}");
    }
    std::fs::remove_dir_all(&dir).unwrap();
}

/// The packages a line `apt-get install -y a b c` names.
fn apt_packages(text: &str) -> Vec<String> {
    text.lines()
        .filter_map(|l| l.split("apt-get install -y ").nth(1))
        .flat_map(|rest| rest.split('#').next().unwrap().split_whitespace().map(str::to_string).collect::<Vec<_>>())
        .collect()
}

#[test]
fn the_readme_set_up_is_what_ci_installs_and_runs() {
    let readme = read(&Path::new(ROOT).join("README.md"));
    let ci = read(&Path::new(ROOT).join(".ci/run"));
    let ci_packages: Vec<&str> = ci
        .lines()
        .find_map(|l| l.strip_prefix("packages=\""))
        .expect(".ci/run's packages= line")
        .trim_end_matches('"')
        .split_whitespace()
        .collect();
    let mut readme_packages = apt_packages(&readme);
    readme_packages.sort();
    let mut ci_sorted = ci_packages.clone();
    ci_sorted.sort();
    assert_eq!(readme_packages, ci_sorted, "the README's apt-get lines and .ci/run's packages differ");
    let test_command = ci.lines().rev().find(|l| !l.trim().is_empty()).unwrap().trim();
    let sh = blocks(&readme, "sh");
    assert!(
        sh[0].lines().any(|l| l.split('#').next().unwrap().trim() == test_command),
        "the README's set-up does not run .ci/run's test command {test_command:?}"
    );
}
