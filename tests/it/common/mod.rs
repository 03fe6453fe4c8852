//! Helpers shared by the integration tests; each test binary uses some of them.
#![allow(dead_code)]

use std::io::Read;
use std::path::{Path, PathBuf};
use std::process::{Child, Command, Output, Stdio};
use std::time::{Duration, Instant};
use tendon::scene::{Overrides, Scene};

/// The tendon executable of this build.
pub fn tendon() -> Command {
    Command::new(env!("CARGO_BIN_EXE_tendon"))
}

/// Runs tendon with `args`, which must succeed (its stderr is the panic message otherwise).
pub fn tendon_ok(args: &[&str]) {
    let out = limited(tendon().args(args));
    assert!(out.status.success(), "{args:?}: {}", String::from_utf8_lossy(&out.stderr));
}

/// A fresh, empty folder `tendon-<tag>-<pid>-<name>` under the system temp dir.
pub fn scratch(tag: &str, name: &str) -> PathBuf {
    let dir = std::env::temp_dir().join(format!("tendon-{tag}-{}-{name}", std::process::id()));
    let _ = std::fs::remove_dir_all(&dir);
    std::fs::create_dir_all(&dir).unwrap();
    dir
}

/// The folder `tendon-<tag>-<pid>` under the system temp dir (created, kept), where [`scene`] reads
/// its scenes from: files a scene names are looked for there.
pub fn scene_dir(tag: &str) -> PathBuf {
    let dir = std::env::temp_dir().join(format!("tendon-{tag}-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    dir
}

/// A scene from TOML text, as if read from `scene_dir(tag)/scene.toml`; an invalid one panics with
/// its message.
pub fn scene(tag: &str, text: &str) -> Scene {
    let file = scene_dir(tag).join("scene.toml");
    Scene::from_toml(text, &file.display().to_string(), tag, &Overrides::default()).unwrap_or_else(|e| panic!("{e}"))
}

/// The base scene of the bad-input and edge tests: figure 6's load-unload of FIB (s* = 0.069 GPa on
/// [0, 3], released to t = 6) on `cells` cells, with probes at Z = 1 at t = 1 and 6, and the lines
/// `material` (none when empty) as its `[material]`.
pub fn load_unload(cells: usize, material: &str) -> String {
    let material = if material.is_empty() { String::new() } else { format!("[material]\n{material}\n") };
    format!(
        "models = [\"FIB\"]\n{material}[load]\nkind = \"load-unload\"\ns_star = 0.069\nt1 = 3.0\nt2 = 6.0\n\
         [mesh]\ncells = {cells}\n[output]\ntimes = [1.0, 6.0]\nprobes = [1.0]\n"
    )
}

/// How long a test's run of the executable may take unless the test says otherwise: a run still
/// going after it is killed and the test fails (a hang fails rather than stalls CI).
pub const LIMIT: Duration = Duration::from_secs(300);

/// Runs tendon with `args` under a time limit, from the crate root: a run still going after `limit`
/// is killed and the test fails. Its output is returned whatever its exit status.
pub fn tendon_within(args: &[&str], limit: Duration) -> Output {
    tendon_within_in(Path::new(env!("CARGO_MANIFEST_DIR")), args, limit)
}

/// [`tendon_within`], run from the folder `dir`.
pub fn tendon_within_in(dir: &Path, args: &[&str], limit: Duration) -> Output {
    output_within(tendon().args(args).current_dir(dir), limit)
}

/// `command`'s output under [`LIMIT`].
pub fn limited(command: &mut Command) -> Output {
    output_within(command, LIMIT)
}

/// Runs `command` (the executable, or a shell or wrapper that runs it) with its output piped: a run
/// still going after `limit` is killed and the test fails. Its output whatever its exit status.
pub fn output_within(command: &mut Command, limit: Duration) -> Output {
    let child = command
        .stdin(Stdio::null())
        .stdout(Stdio::piped())
        .stderr(Stdio::piped())
        .spawn()
        .unwrap_or_else(|e| panic!("{command:?}: cannot start: {e}"));
    wait_within(child, limit, &format!("{command:?}"))
}

/// Waits for `child` (its stdout and stderr piped, or not captured) for at most `limit`, then kills it
/// and fails the test naming it `what`. Its output whatever its exit status.
pub fn wait_within(mut child: Child, limit: Duration, what: &str) -> Output {
    // Drained on threads, so that a full pipe never blocks the child.
    let drain = |pipe: Option<Box<dyn Read + Send>>| {
        std::thread::spawn(move || {
            let mut bytes = Vec::new();
            pipe.map(|mut p| p.read_to_end(&mut bytes));
            bytes
        })
    };
    let stdout = drain(child.stdout.take().map(|p| Box::new(p) as Box<dyn Read + Send>));
    let stderr = drain(child.stderr.take().map(|p| Box::new(p) as Box<dyn Read + Send>));
    let deadline = Instant::now() + limit;
    let status = loop {
        if let Some(status) = child.try_wait().expect("wait on the child") {
            break status;
        }
        if Instant::now() > deadline {
            let _ = child.kill();
            let _ = child.wait();
            panic!("{what}: still running after {limit:?}, killed");
        }
        std::thread::sleep(Duration::from_millis(5));
    };
    Output { status, stdout: stdout.join().unwrap(), stderr: stderr.join().unwrap() }
}

/// The limit really ends a process that runs too long, and fails the test at once.
#[test]
fn the_time_limit_kills_a_process_that_runs_too_long() {
    let started = Instant::now();
    let failed = std::panic::catch_unwind(|| output_within(Command::new("sleep").arg("30"), Duration::from_secs(1)));
    let message = failed.expect_err("a 30 s sleep passed a 1 s limit");
    let message = message.downcast_ref::<String>().expect("a formatted panic message");
    assert!(message.contains("still running after 1s, killed"), "{message}");
    assert!(started.elapsed() < Duration::from_secs(10), "the limit waited {:?}", started.elapsed());
}
