//! The one atomic file writer, and the removal of what dead runs left behind.
//!
//! Every file goes through a temporary sibling `.<name>.<pid>-<n>.tmp` that is renamed into place, so
//! a reader never sees half a file and a failed write never destroys the previous one. A process
//! killed while writing leaves its temporary file; the pid in the name lets a later writer see that its
//! owner is gone and remove it.

use std::io::Write;
use std::path::{Path, PathBuf};
use std::sync::atomic::{AtomicUsize, Ordering};

/// Write a file through a temporary sibling and rename it into place (after an fsync), so a crash,
/// a full disk or Ctrl-C never leaves a half-written file and never destroys the previous one.
pub fn write_atomic(
    path: &Path,
    fill: impl FnOnce(&mut std::io::BufWriter<std::fs::File>) -> std::io::Result<()>,
) -> std::io::Result<()> {
    write_through_temporary(path, true, fill)
}

/// [`write_atomic`] without the fsync: for a file that is only a cache (a file torn by a power cut
/// does not parse and is made again), and for a file of a result set's staging folder, which the
/// set's commit flushes together with the others before it swaps them into place.
pub fn write_atomic_unsynced(
    path: &Path,
    fill: impl FnOnce(&mut std::io::BufWriter<std::fs::File>) -> std::io::Result<()>,
) -> std::io::Result<()> {
    write_through_temporary(path, false, fill)
}

fn write_through_temporary(
    path: &Path,
    sync: bool,
    fill: impl FnOnce(&mut std::io::BufWriter<std::fs::File>) -> std::io::Result<()>,
) -> std::io::Result<()> {
    let dir = path.parent().filter(|p| !p.as_os_str().is_empty()).unwrap_or(Path::new("."));
    remove_dead_leftovers(dir);
    let tmp = temp_path(path);
    let result = (|| {
        let mut w = std::io::BufWriter::new(std::fs::File::create(&tmp)?);
        fill(&mut w)?;
        w.flush()?;
        if sync {
            w.get_ref().sync_all()?;
        }
        std::fs::rename(&tmp, path)
    })();
    if result.is_err() {
        let _ = std::fs::remove_file(&tmp);
    }
    result
}

/// `.<name>.<pid>-<n>.tmp` beside `path`: the pid names the owner, the counter keeps threads apart.
fn temp_path(path: &Path) -> PathBuf {
    static COUNTER: AtomicUsize = AtomicUsize::new(0);
    let n = COUNTER.fetch_add(1, Ordering::Relaxed);
    let name = path.file_name().map(|n| n.to_string_lossy().into_owned()).unwrap_or_default();
    path.with_file_name(format!(".{name}.{}-{n}.tmp", std::process::id()))
}

/// The pid that owns a temporary file `.<name>.<pid>[-<n>].tmp` (the form without the counter is that
/// of earlier versions).
pub(crate) fn temp_owner(name: &str) -> Option<u32> {
    let rest = name.strip_prefix('.')?.strip_suffix(".tmp")?;
    rest.rsplit('.').next()?.split('-').next()?.parse().ok()
}

/// Whether a process with this pid may still be running (without /proc we cannot tell: assume so).
pub(crate) fn alive(pid: u32) -> bool {
    pid == std::process::id() || !Path::new("/proc/self").exists() || Path::new("/proc").join(pid.to_string()).exists()
}

/// Remove the temporary files in `dir` whose owner process is gone (best effort: a file that cannot
/// be removed stays for a later run).
pub fn remove_dead_leftovers(dir: &Path) {
    let Ok(entries) = std::fs::read_dir(dir) else { return };
    for entry in entries.flatten() {
        let name = entry.file_name().to_string_lossy().into_owned();
        if temp_owner(&name).is_some_and(|pid| !alive(pid)) {
            let _ = std::fs::remove_file(entry.path());
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn leftover_names_give_their_owner() {
        assert_eq!(temp_owner(".fib_fields.csv.1234-7.tmp"), Some(1234));
        assert_eq!(temp_owner(".fib_fields.csv.1234.tmp"), Some(1234));
        assert_eq!(temp_owner("fib_fields.csv"), None);
        assert_eq!(temp_owner(".notes.txt.tmp"), None);
    }

    #[test]
    fn a_dead_writers_temporary_file_is_removed_and_a_live_ones_kept() {
        let dir = std::env::temp_dir().join(format!("tendon-atomic-{}", std::process::id()));
        std::fs::create_dir_all(&dir).unwrap();
        // pid_max on Linux is at most 2^22: this pid cannot be running.
        let dead = dir.join(".a.csv.4999999-0.tmp");
        let live = dir.join(format!(".b.csv.{}-0.tmp", std::process::id()));
        std::fs::write(&dead, "x").unwrap();
        std::fs::write(&live, "x").unwrap();
        write_atomic(&dir.join("c.csv"), |w| w.write_all(b"1\n")).unwrap();
        assert!(!dead.exists());
        assert!(live.exists());
        assert_eq!(std::fs::read_to_string(dir.join("c.csv")).unwrap(), "1\n");
        std::fs::remove_dir_all(&dir).unwrap();
    }
}
