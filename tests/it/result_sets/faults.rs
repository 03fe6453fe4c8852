//! Faults of the file system and of the scene before and during the write: a full disk, a read-only folder, a file size limit, no atomic exchange, and scenes refused before any folder is made.

use super::*;

#[test]
fn a_full_disk_gives_status_3_and_keeps_the_earlier_set() {
    let dir = scratch("full");
    let Some(mounted) = mount_tmpfs(&dir, "size=144k") else { return };
    let disk = mounted.0.clone();
    let small = write_scene(&dir, "small", &scene(r#"["FIB", "NH"]"#, 50, ""));
    let big = write_scene(&dir, "big", &scene(r#"["FIB", "NH"]"#, 400, r#"fields = ["phi", "stress", "U"]"#));
    let out = disk.join("out");
    assert_eq!(run(&small, &out, &[]).status.code(), Some(0));
    let before = contents(&out);
    let o = run(&big, &out, &["--force"]);
    assert_eq!(o.status.code(), Some(3), "{}", stderr(&o));
    let message = stderr(&o);
    assert!(message.contains("No space left on device") && message.contains("the disk is full"), "{message}");
    assert!(message.contains("keeps what it held before"), "{message}");
    assert_eq!(message.lines().filter(|l| l.starts_with("tendon:")).count(), 1, "{message}");
    assert_eq!(contents(&out), before);
    assert!(leftovers(&disk).is_empty(), "{:?}", leftovers(&disk));
}

#[test]
fn a_read_only_folder_is_found_before_the_solve() {
    let dir = scratch("read-only");
    let Some(mounted) = mount_tmpfs(&dir, "ro,size=16k") else { return };
    let file = write_scene(&dir, "s", &long_scene());
    let o = run(&file, &mounted.0.join("out"), &[]);
    assert_eq!(o.status.code(), Some(3), "{}", stderr(&o));
    assert!(stderr(&o).contains("Read-only file system"), "{}", stderr(&o));
    // Nothing was solved: no summary line.
    assert!(String::from_utf8_lossy(&o.stdout).is_empty());
}

/// An --out below a file: the folder's own error (not found is the only error that makes a folder).
#[test]
fn an_out_below_a_file_is_refused_with_the_folders_error() {
    let dir = scratch("below-a-file");
    let file = write_scene(&dir, "s", &long_scene());
    std::fs::write(dir.join("plain"), "mine").unwrap();
    let out = dir.join("plain/out");
    let o = run(&file, &out, &[]);
    assert_eq!(o.status.code(), Some(3), "{}", stderr(&o));
    let expected = format!("cannot write {}: Not a directory", out.display());
    assert!(stderr(&o).contains(&expected), "{}", stderr(&o));
    assert_eq!(std::fs::read_to_string(dir.join("plain")).unwrap(), "mine");
    assert!(String::from_utf8_lossy(&o.stdout).is_empty());
}

/// A disk with one block left, which the lock file takes: the staging folder (an entry, no block)
/// can be made, its one byte cannot be written, and that is found before the solve.
#[test]
fn a_disk_already_full_is_found_before_the_solve() {
    let dir = scratch("already-full");
    let Some(mounted) = mount_tmpfs(&dir, "size=8k") else { return };
    let file = write_scene(&dir, "s", &long_scene());
    std::fs::write(mounted.0.join("filler"), vec![0u8; 4096]).unwrap();
    let o = run(&file, &mounted.0.join("out"), &[]);
    assert_eq!(o.status.code(), Some(3), "{}", stderr(&o));
    let expected = format!("cannot write {}: No space left on device", mounted.0.join("out").display());
    assert!(stderr(&o).contains(&expected), "{}", stderr(&o));
    assert!(String::from_utf8_lossy(&o.stdout).is_empty(), "solved first: {}", String::from_utf8_lossy(&o.stdout));
    assert!(!mounted.0.join("out").exists(), "{}", stderr(&o));
}

/// `tendon run` with renameat2's RENAME_EXCHANGE (flag 2) refused with `errno`, as a file system
/// without the exchange refuses it (EINVAL) or a kernel older than 3.15 (ENOSYS): a seccomp filter
/// set by Debian's python3-seccomp before exec. None where that package is missing.
fn run_without_exchange(scene: &Path, out: &Path, errno: &str) -> Option<Output> {
    let filter = format!(
        "import errno, os, sys, seccomp\n\
         f = seccomp.SyscallFilter(seccomp.ALLOW)\n\
         f.add_rule(seccomp.ERRNO(errno.{errno}), 'renameat2', seccomp.Arg(4, seccomp.MASKED_EQ, 2, 2))\n\
         f.load()\n\
         os.execv(sys.argv[1], sys.argv[1:])"
    );
    let o = common::limited(
        Command::new("/usr/bin/python3")
            .args(["-c", &filter, env!("CARGO_BIN_EXE_tendon"), "run", scene.to_str().unwrap()])
            .args(["--out", out.to_str().unwrap()]),
    );
    if String::from_utf8_lossy(&o.stderr).contains("No module named 'seccomp'") {
        assert!(std::env::var_os("CI").is_none(), "CI installs python3-seccomp");
        println!("skipped: no python3-seccomp");
        return None;
    }
    Some(o)
}

/// Without the exchange (EINVAL, ENOSYS) the earlier set is moved aside, the new one renamed in and
/// the old removed: the folder holds the new set whole, the user's file, and nothing left beside
/// it. Any other error of the exchange is reported (status 3) and the earlier set kept.
#[test]
fn without_the_atomic_exchange_the_set_is_still_replaced_whole() {
    let dir = scratch("no-exchange");
    let first = write_scene(&dir, "first", &scene(r#"["FIB"]"#, 50, r#"fields = ["phi"]"#));
    let out = dir.join("out");
    assert_eq!(run(&first, &out, &[]).status.code(), Some(0));
    std::fs::write(out.join("notes.txt"), "mine").unwrap();
    let before = contents(&out);
    let Some(refused) = run_without_exchange(&first, &out, "EIO") else { return };
    assert_eq!(refused.status.code(), Some(3), "{}", stderr(&refused));
    assert!(stderr(&refused).contains("Input/output error"), "{}", stderr(&refused));
    assert_eq!(contents(&out), before);
    assert!(leftovers(&dir).is_empty(), "{:?}", leftovers(&dir));
    for errno in ["EINVAL", "ENOSYS"] {
        let (o, moved) = moved_into(&dir, || run_without_exchange(&first, &out, errno).unwrap());
        assert_eq!(o.status.code(), Some(0), "{errno}: {}", stderr(&o));
        // The earlier set went aside under the name a later run looks for, should this one be killed
        // between the two renames (`.out.old-<pid>`, put back when the target is missing).
        let aside = moved.iter().filter(|n| n.strip_prefix(".out.old-").is_some_and(|p| p.parse::<u32>().is_ok()));
        assert_eq!(aside.count(), 1, "{errno}: moved into the parent: {moved:?}");
        assert_whole(&out);
        assert_eq!(std::fs::read_to_string(out.join("notes.txt")).unwrap(), "mine");
        // The same scene gives the same tables (run.json differs in its timings).
        let now = contents(&out);
        fn tables(c: &BTreeMap<String, Vec<u8>>) -> Vec<(&String, &Vec<u8>)> {
            c.iter().filter(|(n, _)| n.ends_with(".csv")).collect()
        }
        assert!(tables(&now) == tables(&before), "{errno}: other tables");
        assert!(now.keys().eq(before.keys()), "{errno}: {:?}", now.keys());
        assert!(leftovers(&dir).is_empty(), "{errno}: {:?}", leftovers(&dir));
    }
}

/// What `f` returns, and the names moved into `dir` while it ran (inotify's IN_MOVED_TO).
fn moved_into<T>(dir: &Path, f: impl FnOnce() -> T) -> (T, Vec<String>) {
    use rustix::fs::inotify;
    let fd = inotify::init(inotify::CreateFlags::NONBLOCK | inotify::CreateFlags::CLOEXEC).unwrap();
    inotify::add_watch(&fd, dir, inotify::WatchFlags::MOVED_TO).unwrap();
    let value = f();
    let mut buffer = [std::mem::MaybeUninit::uninit(); 1 << 14];
    let mut events = inotify::Reader::new(&fd, &mut buffer);
    let mut names = Vec::new();
    // Non-blocking: the read fails (EAGAIN) once every event is taken.
    while let Ok(event) = events.next() {
        names.extend(event.file_name().map(|n| n.to_string_lossy().into_owned()));
    }
    (value, names)
}

/// `tendon ARGS...` through a shell that sets a limit first.
fn limited(limit: &str, args: &[&str]) -> Output {
    common::limited(
        Command::new("sh")
            .args(["-c", &format!(r#"{limit} && exec "$0" "$@""#), env!("CARGO_BIN_EXE_tendon")])
            .args(args),
    )
}

#[test]
fn a_file_size_limit_gives_status_3_not_death_by_sigxfsz() {
    let dir = scratch("ulimit");
    let file = write_scene(&dir, "s", &scene(r#"["FIB"]"#, 400, r#"fields = ["phi", "stress", "U"]"#));
    let out = dir.join("out");
    // 40 blocks (20 or 40 KiB, by the shell's unit): run.json and the probes fit, the fields do not.
    let o = limited("ulimit -f 40", &["run", file.to_str().unwrap(), "--out", out.to_str().unwrap()]);
    assert_eq!(o.status.code(), Some(3), "{:?} {}", o.status, stderr(&o));
    assert!(stderr(&o).contains("File too large") && stderr(&o).contains("ulimit -f"), "{}", stderr(&o));
    assert!(!out.exists());
    assert!(leftovers(&dir).is_empty(), "{:?}", leftovers(&dir));
    // Every command: `tendon laws` too exits 3 instead of dying.
    let laws = concat!(env!("CARGO_MANIFEST_DIR"), "/scenarios/fig2_stress_laws_nu03.toml");
    let o = limited("ulimit -f 1", &["laws", laws, "--out", dir.join("laws").to_str().unwrap()]);
    assert_eq!(o.status.code(), Some(3), "{:?} {}", o.status, stderr(&o));
    assert!(stderr(&o).contains("File too large"), "{}", stderr(&o));
}

#[test]
fn reference_without_times_exits_2_and_leaves_no_folder() {
    let dir = scratch("reference");
    let text = scene(r#"["FIB"]"#, 50, "").replace("times = [0.0, 0.5, 1.0, 3.0, 6.0, 21.0]\n", "");
    let file = write_scene(&dir, "s", &text);
    let out = dir.join("out");
    let o = run(&file, &out, &["--reference"]);
    assert_eq!(o.status.code(), Some(2), "{}", stderr(&o));
    assert!(stderr(&o).contains("[output] times"));
    assert!(!out.exists());
    assert_eq!(std::fs::read_dir(&dir).unwrap().count(), 1, "only the scene file");
}

#[test]
fn reference_on_a_mesh_that_cannot_be_halved_three_times_exits_2() {
    let dir = scratch("reference-cells");
    let file = write_scene(&dir, "s", &scene(r#"["FIB"]"#, 50, ""));
    let out = dir.join("out");
    let o = run(&file, &out, &["--reference"]);
    assert_eq!(o.status.code(), Some(2), "{}", stderr(&o));
    assert!(stderr(&o).contains("[mesh] cells") && stderr(&o).contains("multiple of 8"), "{}", stderr(&o));
    assert_eq!(stderr(&o).trim().lines().count(), 1, "{}", stderr(&o));
    assert!(!out.exists());
}

#[test]
fn out_naming_a_file_is_one_clear_line() {
    let dir = scratch("dev-null");
    let file = write_scene(&dir, "s", &scene(r#"["FIB"]"#, 50, ""));
    let o = run(&file, Path::new("/dev/null"), &[]);
    assert_eq!(o.status.code(), Some(3));
    assert_eq!(
        stderr(&o).trim(),
        "tendon: cannot write results to /dev/null: it is not a folder (--out names a folder)"
    );
    // The current folder cannot be swapped away under the shell that runs the command.
    let o = common::limited(tendon(&["run", file.to_str().unwrap(), "--out", "."]).current_dir(&dir));
    assert_eq!(o.status.code(), Some(3));
    assert!(stderr(&o).contains("current folder"), "{}", stderr(&o));
    assert!(file.exists() && std::fs::read_dir(&dir).unwrap().count() == 1, "nothing written beside the scene");
}

#[test]
fn a_mesh_beyond_the_machines_memory_exits_2_naming_mesh_cells() {
    let dir = scratch("memory");
    let file = write_scene(&dir, "s", &scene(r#"["FIB"]"#, 50, ""));
    let big = write_scene(&dir, "big", &scene(r#"["FIB"]"#, 10_000_000_000, ""));
    let out = dir.join("out");
    let o = run(&big, &out, &[]);
    assert_eq!(o.status.code(), Some(2), "{:?} {}", o.status, stderr(&o));
    assert!(stderr(&o).contains("big.toml:9: [mesh] cells: 10000000000 cells need about"), "{}", stderr(&o));
    let o = run(&file, &out, &["--cells", "4294967297"]);
    assert_eq!(o.status.code(), Some(2), "{:?} {}", o.status, stderr(&o));
    assert!(stderr(&o).contains("[mesh] cells (from --cells): 4294967297 cells"), "{}", stderr(&o));
    // The check counts the address-space limit: 2 million cells need about 2 GB, more than 400 MB.
    let o = limited(
        "ulimit -v 400000",
        &["run", file.to_str().unwrap(), "--out", out.to_str().unwrap(), "--cells", "2000000"],
    );
    assert_eq!(o.status.code(), Some(2), "{:?} {}", o.status, stderr(&o));
    assert!(stderr(&o).contains("[mesh] cells (from --cells): 2000000 cells"), "{}", stderr(&o));
    assert!(!out.exists());
    // A reference run holds its finest mesh twice at once (at rtol and 10 rtol, on two threads): 160,000
    // cells pass the single run's check under this limit, and the reference's twice that does not.
    if std::thread::available_parallelism().map_or(1, |n| n.get()) < 2 {
        return;
    }
    let o = limited(
        "ulimit -v 400000",
        &["run", file.to_str().unwrap(), "--out", out.to_str().unwrap(), "--cells", "160000", "--reference"],
    );
    assert_eq!(o.status.code(), Some(2), "{:?} {}", o.status, stderr(&o));
    assert!(stderr(&o).contains("--reference: the 6 runs of a reference run (up to 160000 cells"), "{}", stderr(&o));
    assert!(!out.exists());
}
