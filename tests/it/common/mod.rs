//! Helpers shared by the integration tests; each test binary uses some of them.
#![allow(dead_code)]

use std::path::PathBuf;
use std::process::Command;
use tendon::scene::{Overrides, Scene};

/// The tendon executable of this build.
pub fn tendon() -> Command {
    Command::new(env!("CARGO_BIN_EXE_tendon"))
}

/// Runs tendon with `args`, which must succeed (its stderr is the panic message otherwise).
pub fn tendon_ok(args: &[&str]) {
    let out = tendon().args(args).output().unwrap();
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

/// Runs tendon with `args` under a time limit, from the crate root: a run still going after `limit`
/// is killed and the test fails (a hang fails rather than stalls CI). Its output is returned whatever
/// its exit status.
pub fn tendon_within(args: &[&str], limit: std::time::Duration) -> std::process::Output {
    tendon_within_in(std::path::Path::new(env!("CARGO_MANIFEST_DIR")), args, limit)
}

/// [`tendon_within`], run from the folder `dir`.
pub fn tendon_within_in(dir: &std::path::Path, args: &[&str], limit: std::time::Duration) -> std::process::Output {
    use std::io::Read;
    use std::process::Stdio;
    let mut child = tendon()
        .args(args)
        .current_dir(dir)
        .stdout(Stdio::piped())
        .stderr(Stdio::piped())
        .spawn()
        .unwrap_or_else(|e| panic!("{args:?}: cannot start tendon: {e}"));
    // Drained on threads, so that a full pipe never blocks the child.
    let drain = |mut pipe: Box<dyn Read + Send>| {
        std::thread::spawn(move || {
            let mut bytes = Vec::new();
            pipe.read_to_end(&mut bytes).map(|_| bytes).unwrap_or_default()
        })
    };
    let stdout = drain(Box::new(child.stdout.take().expect("piped")));
    let stderr = drain(Box::new(child.stderr.take().expect("piped")));
    let deadline = std::time::Instant::now() + limit;
    let status = loop {
        if let Some(status) = child.try_wait().expect("wait on tendon") {
            break status;
        }
        if std::time::Instant::now() > deadline {
            let _ = child.kill();
            let _ = child.wait();
            panic!("{args:?}: still running after {limit:?}, killed");
        }
        std::thread::sleep(std::time::Duration::from_millis(5));
    };
    std::process::Output { status, stdout: stdout.join().unwrap(), stderr: stderr.join().unwrap() }
}
