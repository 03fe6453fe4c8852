//! A run's output folder is one result set, whole or untouched: interruption (SIGINT, SIGTERM,
//! SIGKILL), a full disk, a file size limit, concurrent runs and --force never leave a mix of two
//! runs' files, and what dead runs left behind is removed by the next run. Also the checks made
//! before the solve: a writable folder, a mesh that fits in memory.

use crate::common;

use std::collections::BTreeMap;
use std::path::{Path, PathBuf};
use std::process::{Child, Command, Output, Stdio};
use std::time::Duration;

mod durability;
mod faults;
mod ownership;

/// A scene of the paper (figure 6b's load) with probes and averages.
fn scene(models: &str, cells: usize, extra_output: &str) -> String {
    format!(
        r#"
models = {models}
[load]
kind = "load-unload"
s_star = 0.069
t1 = 3.0
t2 = 21.0
[mesh]
cells = {cells}
[output]
times = [0.0, 0.5, 1.0, 3.0, 6.0, 21.0]
probes = [0.0, 1.0]
probe_fields = ["phi"]
averages = true
{extra_output}
"#
    )
}

/// A scene whose solve lasts seconds (6,400 cells, both models), to be interrupted.
fn long_scene() -> String {
    scene(r#"["FIB", "NH"]"#, 6400, "")
}

fn scratch(name: &str) -> PathBuf {
    common::scratch("sets", name)
}

fn write_scene(dir: &Path, name: &str, text: &str) -> PathBuf {
    let file = dir.join(format!("{name}.toml"));
    std::fs::write(&file, text).unwrap();
    file
}

fn tendon(args: &[&str]) -> Command {
    let mut c = Command::new(env!("CARGO_BIN_EXE_tendon"));
    c.args(args);
    c
}

fn run(scene: &Path, out: &Path, more: &[&str]) -> Output {
    let mut args = vec!["run", scene.to_str().unwrap(), "--out", out.to_str().unwrap()];
    args.extend_from_slice(more);
    common::limited(&mut tendon(&args))
}

fn stderr(o: &Output) -> String {
    String::from_utf8_lossy(&o.stderr).into_owned()
}

/// Every file of a folder and its bytes.
fn contents(dir: &Path) -> BTreeMap<String, Vec<u8>> {
    std::fs::read_dir(dir)
        .unwrap()
        .map(|e| e.unwrap())
        .filter(|e| e.file_type().unwrap().is_file())
        .map(|e| (e.file_name().to_string_lossy().into_owned(), std::fs::read(e.path()).unwrap()))
        .collect()
}

/// Names in `dir` that a run leaves only while it runs: staging folders, temporary files.
fn leftovers(dir: &Path) -> Vec<String> {
    let mut names = Vec::new();
    for entry in walk(dir) {
        let name = entry.file_name().unwrap().to_string_lossy().into_owned();
        if name.contains(".staging-") || name.contains(".old-") || name.ends_with(".tmp") {
            names.push(entry.display().to_string());
        }
    }
    names
}

fn walk(dir: &Path) -> Vec<PathBuf> {
    let mut all = Vec::new();
    for entry in std::fs::read_dir(dir).into_iter().flatten().flatten() {
        let path = entry.path();
        if path.is_dir() {
            all.extend(walk(&path));
        }
        all.push(path);
    }
    all
}

/// The folder holds exactly one run's set: run.json's files and nothing of another run.
fn assert_whole(out: &Path) {
    let json: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(out.join("run.json")).unwrap()).unwrap();
    let mut listed: Vec<String> = json["models"]
        .as_array()
        .unwrap()
        .iter()
        .flat_map(|m| m["files"].as_array().unwrap().iter().map(|f| f.as_str().unwrap().to_string()))
        .collect();
    listed.push("run.json".into());
    listed.sort();
    let present: Vec<String> = contents(out).into_keys().filter(|n| n != "notes.txt").collect();
    assert_eq!(present, listed, "{}", out.display());
    for (name, bytes) in contents(out) {
        if name.ends_with(".csv") {
            let text = String::from_utf8(bytes).unwrap();
            assert!(text.ends_with('\n'), "{name} is cut short");
        }
    }
}

/// Wait until a path beside or in the target appears (the run has claimed the folder, or is
/// writing), or the child has ended. True when it appeared; a child that does neither within
/// [`common::LIMIT`] is killed and the test fails.
fn wait_for(child: &mut Child, appeared: impl Fn() -> bool) -> bool {
    let deadline = std::time::Instant::now() + common::LIMIT;
    loop {
        if appeared() {
            return true;
        }
        if child.try_wait().unwrap().is_some() {
            return false;
        }
        if std::time::Instant::now() > deadline {
            let _ = child.kill();
            panic!("tendon run: neither wrote nor ended within {:?}, killed", common::LIMIT);
        }
        std::thread::sleep(Duration::from_millis(1));
    }
}

fn staging_of(parent: &Path, name: &str) -> Option<PathBuf> {
    std::fs::read_dir(parent)
        .ok()?
        .flatten()
        .map(|e| e.path())
        .find(|p| p.file_name().unwrap().to_string_lossy().starts_with(&format!(".{name}.staging-")))
}

fn spawn(scene: &Path, out: &Path, more: &[&str]) -> Child {
    let mut args = vec!["run", scene.to_str().unwrap(), "--out", out.to_str().unwrap()];
    args.extend_from_slice(more);
    tendon(&args).stdout(Stdio::piped()).stderr(Stdio::piped()).spawn().unwrap()
}

/// A spawned run's output once it ends, within [`common::LIMIT`].
fn finish(child: Child) -> Output {
    common::wait_within(child, common::LIMIT, "tendon run")
}

fn signal(child: &Child, name: &str) {
    let status = Command::new("kill").args([&format!("-{name}"), &child.id().to_string()]).status().unwrap();
    assert!(status.success());
}

/// SIGINT or SIGTERM while solving: what was computed is written as a partial, whole set, run.json
/// says where and why it stopped, and the exit status is 128 + the signal.
fn stop_while_solving(name: &str, status: i32) {
    let dir = scratch(&format!("stop-{name}"));
    let file = write_scene(&dir, "long", &long_scene());
    let out = dir.join("out");
    let mut child = spawn(&file, &out, &[]);
    assert!(wait_for(&mut child, || staging_of(&dir, "out").is_some()), "the run ended before it was signalled");
    signal(&child, name);
    let o = finish(child);
    assert_eq!(o.status.code(), Some(status), "{}", stderr(&o));
    assert!(stderr(&o).contains(&format!("stopped by {name}")), "{}", stderr(&o));
    assert_whole(&out);
    let json: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(out.join("run.json")).unwrap()).unwrap();
    assert_eq!(json["status"], "interrupted");
    for model in json["models"].as_array().unwrap() {
        assert_eq!(model["status"], "interrupted", "{model}");
        assert_eq!(model["flag"], "INTERRUPTED");
        assert!(model["advice"].as_str().unwrap().contains("run it again for the whole result"), "{model}");
        assert!(model["message"].as_str().unwrap().contains(name));
        let t_reached = model["t_reached"].as_f64().unwrap();
        assert!((0.0..21.0).contains(&t_reached), "{t_reached}");
        // Only rows up to where it stopped, and the first (t = 0) is there.
        let probes =
            std::fs::read_to_string(out.join(format!("{}_probes.csv", model["name"].as_str().unwrap().to_lowercase())))
                .unwrap();
        let times: Vec<f64> = probes.lines().skip(1).map(|l| l.split(',').next().unwrap().parse().unwrap()).collect();
        assert_eq!(times[0], 0.0);
        assert!(times.iter().all(|&t| t <= t_reached), "{times:?} past {t_reached}");
    }
    assert!(leftovers(&dir).is_empty(), "{:?}", leftovers(&dir));
}

#[test]
fn sigint_while_solving_writes_a_partial_result_and_exits_130() {
    stop_while_solving("SIGINT", 130);
}

#[test]
fn sigterm_while_solving_writes_a_partial_result_and_exits_143() {
    stop_while_solving("SIGTERM", 143);
}

/// SIGINT or SIGTERM during a sweep of 20 scenes, once the first is done: no more scenes start,
/// the tables are written with the scenes done, the message says how many and where and how to
/// resume, and the exit status is 128 + the signal; the same command again runs only the rest.
fn stop_a_sweep(name: &str, status: i32) {
    let dir = scratch(&format!("sweep-stop-{name}"));
    write_scene(&dir, "base", &scene(r#"["FIB"]"#, 800, ""));
    let values: Vec<String> = (0..20).map(|k| format!("{:?}", 2.0 + 0.05 * k as f64)).collect();
    let sweep = format!(
        "base = \"base.toml\"\n[vary]\n\"load.t1\" = [{}]\n[metrics]\nphi = {{ field = \"phi\", Z = 1.0, t = 21.0 }}\n",
        values.join(", ")
    );
    std::fs::write(dir.join("sweep.toml"), sweep).unwrap();
    let out = dir.join("out");
    let sweep_run = || {
        let mut command = tendon(&["sweep", "sweep.toml", "--out", "out", "--jobs", "1"]);
        command.current_dir(&dir).env_remove("SLURM_CPUS_PER_TASK").env_remove("SLURM_ARRAY_TASK_ID");
        command.stdout(Stdio::piped()).stderr(Stdio::piped());
        command
    };
    let mut child = sweep_run().spawn().unwrap();
    // The stored outcomes (not the temporary files they are written through).
    let done = |d: &Path| {
        let names = std::fs::read_dir(d.join("results")).into_iter().flatten().flatten().map(|e| e.file_name());
        names.filter(|n| n.to_string_lossy().ends_with(".json") && !n.to_string_lossy().starts_with('.')).count()
    };
    assert!(wait_for(&mut child, || done(&out) > 0), "the sweep ended before a scene was done");
    signal(&child, name);
    let o = finish(child);
    assert_eq!(o.status.code(), Some(status), "{}", stderr(&o));
    let rows = std::fs::read_to_string(out.join("sweep.csv")).unwrap().lines().count() - 1;
    assert!((1..20).contains(&rows), "{rows} rows");
    let told = format!("stopped by {name}: {rows} of 20 scenes are done, their rows in out/sweep.csv (0 failed)");
    assert!(stderr(&o).contains(&told), "{told:?} not in {}", stderr(&o));
    assert!(stderr(&o).contains("run the same command again"), "{}", stderr(&o));
    let report: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(out.join("sweep.json")).unwrap()).unwrap();
    assert_eq!(report["missing"].as_array().unwrap().len(), 20 - rows);
    // An interrupted scene's outcome is not stored: the results are the rows.
    assert_eq!(done(&out), rows);
    let again = common::wait_within(sweep_run().spawn().unwrap(), common::LIMIT, "tendon sweep");
    let said = String::from_utf8_lossy(&again.stdout);
    assert!(again.status.success(), "{}", stderr(&again));
    assert!(said.contains(&format!("20 scenes: {} run, {rows} reused, 0 failed", 20 - rows)), "{said}");
}

#[test]
fn sigint_during_a_sweep_keeps_the_scenes_done_and_says_how_to_resume() {
    stop_a_sweep("SIGINT", 130);
}

#[test]
fn sigterm_during_a_sweep_keeps_the_scenes_done_and_says_how_to_resume() {
    stop_a_sweep("SIGTERM", 143);
}

/// A large write (20,000 cells, two fields at 40 times: 0.8 million rows) that takes a while.
fn big_write_scene() -> String {
    let times: Vec<String> = (0..40).map(|k| format!("{:e}", 1e-4 * k as f64)).collect();
    format!(
        r#"
models = ["FIB"]
[load]
kind = "constant"
s_star = 0.069
t_end = 4e-3
[mesh]
cells = 20000
[output]
times = [{}]
fields = ["phi", "stress"]
"#,
        times.join(", ")
    )
}

#[test]
fn a_kill_while_writing_leaves_the_earlier_set_whole_and_the_next_run_removes_the_leftovers() {
    let dir = scratch("kill-writing");
    let small = write_scene(&dir, "small", &scene(r#"["FIB", "NH"]"#, 50, ""));
    let big = write_scene(&dir, "big", &big_write_scene());
    let out = dir.join("out");
    assert_eq!(run(&small, &out, &[]).status.code(), Some(0));
    let before = contents(&out);
    let mut child = spawn(&big, &out, &["--force"]);
    // Writing has begun once the fields file's temporary appears in the staging folder.
    let writing = wait_for(&mut child, || {
        staging_of(&dir, "out").is_some_and(|s| walk(&s).iter().any(|p| p.to_string_lossy().contains("fields")))
    });
    signal(&child, "KILL");
    let o = finish(child);
    assert!(writing, "the run ended before writing: {}", stderr(&o));
    // The kill lands before the swap (the earlier set, untouched) or after it (the new set, whole).
    let after = contents(&out);
    if after != before {
        assert_whole(&out);
        assert!(after.contains_key("fib_fields.csv") && !after.contains_key("nh_probes.csv"));
    }
    // The next run of the small scene removes the dead run's staging folder and temporary files.
    assert_eq!(run(&small, &out, &["--force"]).status.code(), Some(0));
    assert_eq!(contents(&out).keys().collect::<Vec<_>>(), before.keys().collect::<Vec<_>>());
    assert!(leftovers(&dir).is_empty(), "{:?}", leftovers(&dir));
}

#[test]
fn sigint_while_writing_finishes_the_set_and_exits_130() {
    let dir = scratch("int-writing");
    let big = write_scene(&dir, "big", &big_write_scene());
    let out = dir.join("out");
    let mut child = spawn(&big, &out, &[]);
    let writing = wait_for(&mut child, || {
        staging_of(&dir, "out").is_some_and(|s| walk(&s).iter().any(|p| p.to_string_lossy().contains("fields")))
    });
    signal(&child, "INT");
    let o = finish(child);
    assert!(writing, "the run ended before writing: {}", stderr(&o));
    assert_eq!(o.status.code(), Some(130), "{}", stderr(&o));
    assert!(stderr(&o).contains("are complete"), "{}", stderr(&o));
    assert_whole(&out);
    let json: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(out.join("run.json")).unwrap()).unwrap();
    assert_eq!(json["status"], "completed");
    // Every requested time, every point: 40 times of 20,002 rows.
    let rows = std::fs::read_to_string(out.join("fib_fields.csv")).unwrap().lines().count();
    assert_eq!(rows, 1 + 40 * 20002);
    assert!(leftovers(&dir).is_empty(), "{:?}", leftovers(&dir));
}

#[test]
fn a_kill_while_solving_leaves_the_target_untouched() {
    let dir = scratch("kill-solving");
    let small = write_scene(&dir, "small", &scene(r#"["FIB"]"#, 50, ""));
    let long = write_scene(&dir, "long", &long_scene());
    let out = dir.join("out");
    assert_eq!(run(&small, &out, &[]).status.code(), Some(0));
    let before = contents(&out);
    let mut child = spawn(&long, &out, &["--force"]);
    assert!(wait_for(&mut child, || staging_of(&dir, "out").is_some()));
    signal(&child, "KILL");
    finish(child);
    assert_eq!(contents(&out), before);
    assert!(staging_of(&dir, "out").is_some(), "a killed run cannot clean up");
    assert_eq!(run(&small, &out, &[]).status.code(), Some(0));
    assert!(leftovers(&dir).is_empty(), "{:?}", leftovers(&dir));
}

#[test]
fn a_second_run_into_a_busy_folder_fails_at_once_with_status_3() {
    let dir = scratch("concurrent");
    let long = write_scene(&dir, "long", &long_scene());
    let other = write_scene(&dir, "other", &scene(r#"["NH"]"#, 50, ""));
    let out = dir.join("out");
    let mut first = spawn(&long, &out, &[]);
    assert!(wait_for(&mut first, || staging_of(&dir, "out").is_some()));
    let second = run(&other, &out, &[]);
    let still_running = first.try_wait().unwrap().is_none();
    signal(&first, "INT");
    let first = finish(first);
    assert!(still_running, "the first run ended before the second started");
    assert_eq!(second.status.code(), Some(3), "{}", stderr(&second));
    assert!(stderr(&second).contains(&format!("being written by another tendon run (pid {})", first_pid(&dir))));
    // Only the first run's set: its models, not the second's.
    assert_eq!(first.status.code(), Some(130));
    assert_whole(&out);
    let json: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(out.join("run.json")).unwrap()).unwrap();
    assert_eq!(json["scene"], "long");
}

/// The pid the lock file names (the first run's).
fn first_pid(dir: &Path) -> String {
    std::fs::read_to_string(dir.join(".out.lock")).unwrap().trim().to_string()
}

#[test]
fn force_over_another_scene_replaces_the_set_as_a_whole_and_keeps_the_users_files() {
    let dir = scratch("force");
    let first = write_scene(&dir, "first", &scene(r#"["FIB", "NH"]"#, 50, r#"fields = ["phi"]"#));
    let second = write_scene(&dir, "second", &scene(r#"["FIB"]"#, 60, ""));
    let out = dir.join("out");
    assert_eq!(run(&first, &out, &["--plot", "--format", "svg"]).status.code(), Some(0));
    assert!(out.join("figures").is_dir());
    std::fs::write(out.join("notes.txt"), "mine").unwrap();
    let before = contents(&out);
    // Without --force: refused, untouched, and told how the content differs.
    let refused = run(&second, &out, &[]);
    assert_eq!(refused.status.code(), Some(3));
    assert!(stderr(&refused).contains("different in mesh, models, output"), "{}", stderr(&refused));
    assert_eq!(contents(&out), before);
    // With --force: only the second scene's files (no nh_*, no fib_fields.csv, no old figures).
    let forced = run(&second, &out, &["--force"]);
    assert_eq!(forced.status.code(), Some(0), "{}", stderr(&forced));
    assert_whole(&out);
    let names: Vec<String> = contents(&out).into_keys().collect();
    assert_eq!(names, ["fib_averages.csv", "fib_probes.csv", "notes.txt", "run.json"]);
    assert!(!out.join("figures").exists());
    assert_eq!(std::fs::read_to_string(out.join("notes.txt")).unwrap(), "mine");
    // `tendon plot` draws only what the new set allows: no profiles from an old fields file.
    let plotted = common::limited(&mut tendon(&["plot", out.to_str().unwrap(), "--format", "svg"]));
    assert_eq!(plotted.status.code(), Some(0), "{}", stderr(&plotted));
    assert!(!out.join("figures/profiles.svg").exists());
    assert!(leftovers(&dir).is_empty(), "{:?}", leftovers(&dir));
}

#[test]
fn a_scene_is_its_resolved_content_not_its_file_name() {
    let dir = scratch("identity");
    let text = scene(r#"["FIB"]"#, 50, "");
    let a = write_scene(&dir, "a", &text);
    let b = write_scene(&dir, "b", &format!("# the same scene, commented\n{text}"));
    let out = dir.join("out");
    assert_eq!(run(&a, &out, &[]).status.code(), Some(0));
    let json: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(out.join("run.json")).unwrap()).unwrap();
    let hash = json["scene_hash"].as_str().unwrap().to_string();
    assert_eq!(hash.len(), 16);
    // The same content under another name and comments: the same scene, the same hash.
    assert_eq!(run(&b, &out, &[]).status.code(), Some(0));
    let json: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(out.join("run.json")).unwrap()).unwrap();
    assert_eq!(json["scene_hash"], hash.as_str());
    // The same file with a command-line override is other content.
    let o = run(&a, &out, &["--cells", "60"]);
    assert_eq!(o.status.code(), Some(3));
    assert!(stderr(&o).contains("different in mesh"), "{}", stderr(&o));
}

#[test]
fn leftovers_of_dead_runs_are_removed_and_a_live_runs_kept() {
    let dir = scratch("stale");
    let file = write_scene(&dir, "s", &scene(r#"["FIB"]"#, 50, ""));
    let out = dir.join("out");
    assert_eq!(run(&file, &out, &[]).status.code(), Some(0));
    // pid_max on Linux is at most 2^22: pid 4999999 cannot be running; this test's pid is.
    let dead_staging = dir.join(".out.staging-4999999");
    std::fs::create_dir(&dead_staging).unwrap();
    std::fs::write(dead_staging.join("fib_fields.csv"), "t,Z,phi\n").unwrap();
    let dead_tmp = out.join(".fib_fields.csv.4999999.tmp");
    std::fs::write(&dead_tmp, "t,Z").unwrap();
    let live_tmp = out.join(format!(".fib_fields.csv.{}-0.tmp", std::process::id()));
    std::fs::write(&live_tmp, "t,Z").unwrap();
    let live_staging = dir.join(format!(".out.staging-{}", std::process::id()));
    std::fs::create_dir(&live_staging).unwrap();
    assert_eq!(run(&file, &out, &[]).status.code(), Some(0));
    assert!(!dead_staging.exists() && !dead_tmp.exists());
    assert!(live_staging.exists());
    // A live writer's temporary file is neither removed nor carried into the new set.
    assert!(!out.join(live_tmp.file_name().unwrap()).exists());
    assert_whole(&out);
    // A set that a run killed between the two renames of a swap left aside comes back.
    std::fs::remove_dir(&live_staging).unwrap();
    let aside = dir.join(".out.old-4999999");
    std::fs::rename(&out, &aside).unwrap();
    let refused = run(&file, &out, &["--cells", "60"]);
    assert_eq!(refused.status.code(), Some(3), "the restored set is another content: {}", stderr(&refused));
    assert!(!aside.exists());
    assert_whole(&out);
}

/// A first run beside a dead run's staging folder: the folder is removed (not taken for a set), and
/// the run writes its own.
#[test]
fn a_dead_runs_staging_beside_a_new_target_is_removed() {
    let dir = scratch("stale-first");
    let file = write_scene(&dir, "s", &scene(r#"["FIB"]"#, 50, ""));
    let dead_staging = dir.join(".out.staging-4999999");
    std::fs::create_dir(&dead_staging).unwrap();
    std::fs::write(dead_staging.join("fib_fields.csv"), "t,Z,phi\n").unwrap();
    let o = run(&file, &dir.join("out"), &[]);
    assert_eq!(o.status.code(), Some(0), "{}", stderr(&o));
    assert!(!dead_staging.exists());
    assert_whole(&dir.join("out"));
}

/// An existing folder with no run.json and only the user's files is free: the run uses it and
/// keeps them. One whose run.json cannot be read (here a folder) is refused with that error.
#[test]
fn an_existing_folder_is_free_unless_it_holds_results() {
    let dir = scratch("existing");
    let file = write_scene(&dir, "s", &scene(r#"["FIB"]"#, 50, ""));
    let out = dir.join("out");
    std::fs::create_dir(&out).unwrap();
    assert_eq!(run(&file, &out, &[]).status.code(), Some(0));
    std::fs::remove_dir_all(&out).unwrap();
    std::fs::create_dir(&out).unwrap();
    std::fs::write(out.join("notes.txt"), "mine").unwrap();
    let o = run(&file, &out, &[]);
    assert_eq!(o.status.code(), Some(0), "{}", stderr(&o));
    assert_whole(&out);
    assert_eq!(std::fs::read_to_string(out.join("notes.txt")).unwrap(), "mine");
    let unreadable = dir.join("unreadable");
    std::fs::create_dir_all(unreadable.join("run.json")).unwrap();
    let o = run(&file, &unreadable, &[]);
    assert_eq!(o.status.code(), Some(3), "{}", stderr(&o));
    let expected = format!("cannot write {}: Is a directory", unreadable.join("run.json").display());
    assert!(stderr(&o).contains(&expected), "{}", stderr(&o));
}

/// A refusal names the keys in which the scenes differ, and only those: the same models on another
/// mesh differ in the mesh alone.
#[test]
fn a_refusal_names_only_the_keys_that_differ() {
    let dir = scratch("differs");
    let first = write_scene(&dir, "first", &scene(r#"["FIB", "NH"]"#, 50, ""));
    let out = dir.join("out");
    assert_eq!(run(&first, &out, &[]).status.code(), Some(0));
    let o = run(&first, &out, &["--cells", "60"]);
    assert_eq!(o.status.code(), Some(3));
    assert!(stderr(&o).contains(", different in mesh); choose another --out"), "{}", stderr(&o));
}

/// Mount a tmpfs of `options` at `dir/disk`; None (with the reason printed) where that is not possible.
fn mount_tmpfs(dir: &Path, options: &str) -> Option<Mounted> {
    let disk = dir.join("disk");
    std::fs::create_dir(&disk).unwrap();
    let o = Command::new("mount").args(["-t", "tmpfs", "-o", options, "tmpfs", disk.to_str().unwrap()]).output();
    match o {
        Ok(o) if o.status.success() => Some(Mounted(disk)),
        Ok(o) => {
            println!("skipped: cannot mount a tmpfs ({})", String::from_utf8_lossy(&o.stderr).trim());
            None
        }
        Err(e) => {
            println!("skipped: cannot run mount: {e}");
            None
        }
    }
}

struct Mounted(PathBuf);

impl Drop for Mounted {
    fn drop(&mut self) {
        let _ = Command::new("umount").arg(&self.0).status();
    }
}
