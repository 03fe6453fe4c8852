//! What a commit waits for, seen in the system calls (`strace -y` names the file behind each
//! flushed descriptor): with `--durability full` every file of the new set and the staging folder
//! are on the disk before the swap, and the parent folder is flushed after it; with `none`, nothing
//! is. Skipped where strace is missing or cannot trace.

use super::*;

/// One flush or rename, completed: the call's name and the text of its arguments.
struct Call {
    name: String,
    args: String,
}

/// `tendon run` under strace; the flushes and renames in the order they completed. None (with the
/// reason printed) where strace cannot run.
fn traced(scene: &Path, out: &Path, more: &[&str]) -> Option<(Output, Vec<Call>)> {
    let log = out.with_extension("strace");
    let mut args = vec!["-f", "-y", "-o", log.to_str().unwrap(), "-e", "trace=fsync,fdatasync,syncfs,rename,renameat2"];
    args.extend(["--", env!("CARGO_BIN_EXE_tendon"), "run", scene.to_str().unwrap(), "--out", out.to_str().unwrap()]);
    args.extend_from_slice(more);
    let o = match Command::new("strace").args(&args).stdin(Stdio::null()).output() {
        Ok(o) => o,
        Err(e) => {
            println!("skipped: cannot run strace: {e}");
            return None;
        }
    };
    let Ok(text) = std::fs::read_to_string(&log) else {
        println!("skipped: strace wrote no log: {}", stderr(&o));
        return None;
    };
    // A call that blocks while another thread runs is split: "PID name(args <unfinished ...>", later
    // "PID <... name resumed>) = 0". It counts where it completed.
    let mut pending: BTreeMap<String, Call> = BTreeMap::new();
    let mut calls = Vec::new();
    for line in text.lines() {
        let Some((pid, rest)) = line.split_once(' ') else { continue };
        let rest = rest.trim_start();
        if let Some(head) = rest.strip_suffix(" <unfinished ...>") {
            if let Some((name, args)) = head.split_once('(') {
                pending.insert(pid.to_string(), Call { name: name.into(), args: args.into() });
            }
        } else if rest.starts_with("<... ") {
            let call = pending.remove(pid).expect("a resumed call was begun");
            if rest.ends_with("= 0") {
                calls.push(call);
            }
        } else if let Some((name, args)) = rest.split_once('(') {
            if rest.ends_with("= 0") {
                calls.push(Call { name: name.into(), args: args.into() });
            }
        }
    }
    Some((o, calls))
}

/// Whether `call` flushes the file or folder at `path` (`-y` prints it as `fd<path>`).
fn flushes(call: &Call, path: &Path) -> bool {
    matches!(call.name.as_str(), "fsync" | "fdatasync") && call.args.contains(&format!("<{}>", path.display()))
}

#[test]
fn the_new_set_is_on_the_disk_before_the_swap_and_none_flushes_nothing() {
    let dir = std::fs::canonicalize(scratch("durability")).unwrap();
    let file = write_scene(&dir, "s", &scene(r#"["FIB", "NH"]"#, 20, ""));
    let out = dir.join("out");
    assert_eq!(run(&file, &out, &[]).status.code(), Some(0));
    // A rerun of the same scene swaps its set with the earlier one.
    let Some((o, calls)) = traced(&file, &out, &[]) else { return };
    if !o.status.success() {
        println!("skipped: strace could not trace: {}", stderr(&o));
        return;
    }
    assert_whole(&out);
    let swap = calls
        .iter()
        .position(|c| c.name == "renameat2" && c.args.contains(".out.staging-") && c.args.contains("RENAME_EXCHANGE"))
        .expect("the set is swapped in one exchange");
    // The staging folder's name is the first argument of the exchange.
    let staging = calls[swap].args.split('"').nth(1).map(PathBuf::from).unwrap();
    let before = &calls[..swap];
    for name in contents(&out).keys() {
        assert!(before.iter().any(|c| flushes(c, &staging.join(name))), "{name} was not flushed before the swap");
    }
    assert!(before.iter().any(|c| flushes(c, &staging)), "the staging folder was not flushed before the swap");
    assert!(calls[swap..].iter().any(|c| flushes(c, &dir)), "the parent folder was not flushed after the swap");
    // Each file once: the writers leave the flushing to the commit (the writability probe flushes
    // only where the file system cannot take its block at once).
    let flushed = calls
        .iter()
        .filter(|c| (c.name == "fsync" || c.name == "fdatasync") && !c.args.contains("/.writable."))
        .count();
    assert_eq!(flushed, contents(&out).len() + 2, "the set's files, its folder and the parent");

    let Some((o, calls)) = traced(&file, &out, &["--durability", "none"]) else { return };
    assert_eq!(o.status.code(), Some(0), "{}", stderr(&o));
    assert_whole(&out);
    assert!(calls.iter().any(|c| c.name == "renameat2"), "the set is still swapped in one rename");
    let flushes: Vec<&str> = calls
        .iter()
        .filter(|c| c.name != "renameat2" && c.name != "rename" && !c.args.contains("/.writable."))
        .map(|c| c.args.as_str())
        .collect();
    assert!(flushes.is_empty(), "--durability none flushed {flushes:?}");
    assert!(leftovers(&dir).is_empty(), "{:?}", leftovers(&dir));
}

#[test]
fn an_unknown_durability_is_refused_naming_the_allowed_values() {
    let dir = scratch("durability-bad");
    let file = write_scene(&dir, "s", &scene(r#"["NH"]"#, 10, ""));
    let out = dir.join("out");
    let o = run(&file, &out, &["--durability", "some"]);
    assert_eq!(o.status.code(), Some(2), "{}", stderr(&o));
    assert!(stderr(&o).contains("--durability") && stderr(&o).contains("allowed: full, none"), "{}", stderr(&o));
    assert!(!out.exists());
}
