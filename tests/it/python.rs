//! The Python package (`python/`): built into a virtual environment with maturin and checked by its
//! own pytest suite (`python/tests/`: the API against the command line's messages and files, the
//! semi-discrete system integrated by scipy against `tendon::run`). Needs the environment `.ci/run`
//! makes (`target/python/venv` with maturin, pytest, numpy, scipy, pandas and matplotlib; another one by
//! `TENDON_PYTHON_VENV`). In CI a missing piece fails the test; outside CI it is skipped with the
//! reason printed. The package is a member of the root workspace: its build shares `target/` and reuses the
//! library and dependencies that `cargo build --release` compiled.

use crate::common::output_within;
use std::path::{Path, PathBuf};
use std::process::Command;
use std::time::Duration;

const ROOT: &str = env!("CARGO_MANIFEST_DIR");

/// The virtual environment, if it has what the suite needs; else why not.
fn venv() -> Result<PathBuf, String> {
    let venv = std::env::var_os("TENDON_PYTHON_VENV")
        .map(PathBuf::from)
        .unwrap_or_else(|| Path::new(ROOT).join("target/python/venv"));
    let python = venv.join("bin/python");
    if !python.is_file() {
        return Err(format!("no virtual environment at {} (.ci/run makes it)", venv.display()));
    }
    if !venv.join("bin/maturin").is_file() {
        return Err(format!("{} has no maturin", venv.display()));
    }
    let check = Command::new(&python).args(["-c", "import pytest, numpy, scipy, pandas, matplotlib"]).output();
    match check {
        Ok(out) if out.status.success() => Ok(venv),
        Ok(out) => Err(format!("{}: {}", python.display(), String::from_utf8_lossy(&out.stderr).trim())),
        Err(e) => Err(format!("{}: cannot start: {e}", python.display())),
    }
}

#[test]
fn the_python_package_builds_and_passes_its_tests() {
    let venv = match venv() {
        Ok(venv) => venv,
        Err(why) => {
            assert!(std::env::var_os("CI").is_none(), "the Python test cannot run in CI: {why}");
            eprintln!("skipped: {why}");
            return;
        }
    };
    let bin = venv.join("bin");
    let path = std::env::join_paths(
        std::iter::once(bin.clone()).chain(std::env::split_paths(&std::env::var_os("PATH").unwrap_or_default())),
    )
    .unwrap();
    let build = output_within(
        Command::new(bin.join("maturin"))
            .args(["develop", "--release", "--manifest-path", "python/Cargo.toml"])
            .current_dir(ROOT)
            .env("VIRTUAL_ENV", &venv)
            .env("PATH", &path),
        Duration::from_secs(1800),
    );
    assert!(build.status.success(), "maturin develop: {}", String::from_utf8_lossy(&build.stderr));
    let tests = output_within(
        Command::new(bin.join("python"))
            .args(["-m", "pytest", "-q", "-p", "no:cacheprovider", "python/tests"])
            .current_dir(ROOT)
            .env("TENDON_EXE", env!("CARGO_BIN_EXE_tendon")),
        Duration::from_secs(600),
    );
    let stdout = String::from_utf8_lossy(&tests.stdout);
    assert!(tests.status.success(), "pytest failed:\n{stdout}\n{}", String::from_utf8_lossy(&tests.stderr));
    assert!(!stdout.contains("skipped"), "pytest skipped tests:\n{stdout}");
}
