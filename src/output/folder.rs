//! A run's output folder as one result set, whole or untouched.
//!
//! [`ResultSet::claim`] locks the target against other runs (an advisory lock on `.<name>.lock`
//! beside it, held until the set is dropped), removes what dead runs left, refuses another scene's
//! results unless forced, and makes a fresh staging folder `.<name>.staging-<pid>` beside the target,
//! which proves the place writable before any work. The run writes into the staging folder;
//! [`ResultSet::commit`] flushes it to the disk, swaps it with the target in one rename (Linux's
//! `RENAME_EXCHANGE`) and then removes the earlier set. Until that rename the target keeps its
//! earlier results, whole; after it, only the new ones, also after a power cut.
//!
//! The tool owns only what it wrote: run.json (a fit's fit.json), the files it lists and the figures
//! listed in `figures/.tendon-figures`. Everything else in the folder is the user's and is
//! hard-linked into the new set; a user's file at a name the run writes is refused before the solve.
//! An incomplete set of the same scene as a complete earlier one goes beside it instead.

use super::WriteError;
use crate::table::atomic::{alive, remove_dead_leftovers, temp_owner};
use serde_json::Value;
use std::fs::File;
use std::io::Write;
use std::os::unix::fs::MetadataExt;
use std::path::{Path, PathBuf};

/// How much of a result set's commit waits for the disk.
#[derive(Debug, Clone, Copy, Default, PartialEq, Eq, clap::ValueEnum)]
pub enum Durability {
    /// The new set's files and folders are flushed to the disk before the swap and the parent folder
    /// after it: after a power cut the target holds the earlier set or the new one, whole, and a set
    /// reported written is on the disk.
    #[default]
    Full,
    /// Nothing is flushed: a killed run still leaves the earlier set whole (the swap is one rename),
    /// but a power cut in the seconds before the file system writes the set out may leave its files
    /// empty or short.
    None,
}

/// A claimed output folder; dropping it without [`ResultSet::commit`] removes the staging folder and
/// leaves the target as it was.
pub struct ResultSet {
    /// The target as the user named it (for messages).
    shown: PathBuf,
    /// The target, absolute (symbolic links resolved: the set replaces what they point to).
    target: PathBuf,
    staging: PathBuf,
    earlier: Earlier,
    _lock: File,
    committed: bool,
    durability: Durability,
}

/// What the target held before the run.
#[derive(Default)]
struct Earlier {
    /// The earlier set's own files, from its run.json: replaced with the set, never carried.
    listed: Vec<String>,
    /// Whether it is a run of the same content.
    same_scene: bool,
    /// Whether that run completed.
    complete: bool,
}

impl Earlier {
    /// Whether an incomplete new set would replace a complete set of the same scene.
    fn keeps_its_place(&self) -> bool {
        self.same_scene && self.complete
    }
}

/// The folder a run's figures go in, part of its result set.
const FIGURES: &str = "figures";

/// The list of the figures tendon drew, in their folder (one file name a line).
pub const DRAWN: &str = ".tendon-figures";

/// Whether `name` in a result folder is a run's own file (replaced with the set, never carried).
fn is_result_file(name: &str, listed: &[String]) -> bool {
    name == "run.json" || listed.iter().any(|l| l == name)
}

/// The figures tendon drew into the folder `figures` (none when it has no list).
pub fn drawn(figures: &Path) -> Vec<String> {
    std::fs::read_to_string(figures.join(DRAWN)).map(|t| t.lines().map(String::from).collect()).unwrap_or_default()
}

/// Add `names` to the list of figures drawn into the folder `figures`.
pub fn record_drawn(figures: &Path, names: &[String]) -> std::io::Result<()> {
    let mut all = drawn(figures);
    all.extend(names.iter().cloned());
    all.sort();
    all.dedup();
    all.retain(|n| figures.join(n).is_file());
    crate::table::write_atomic(&figures.join(DRAWN), |w| all.iter().try_for_each(|n| writeln!(w, "{n}")))
}

fn io(path: &Path) -> impl FnOnce(std::io::Error) -> WriteError + '_ {
    move |error| WriteError::Io { path: path.to_path_buf(), error }
}

/// The files that record a result set: a run's run.json, a fit's fit.json (which lists its files
/// in `files`).
const MANIFESTS: [&str; 2] = ["run.json", "fit.json"];

/// The names of a previous set's files and its content hash, from its manifest.
fn previous(manifest: &Value) -> (Vec<String>, Option<&str>) {
    let models = manifest.get("models").and_then(Value::as_array).map(Vec::as_slice).unwrap_or_default();
    let files = models
        .iter()
        .filter_map(|m| m.get("files").and_then(Value::as_array))
        .chain(manifest.get("files").and_then(Value::as_array))
        .flatten()
        .filter_map(|f| f.as_str().map(String::from))
        .collect();
    let hash = manifest.get("scene_hash").or_else(|| manifest.get("fit_hash"));
    (files, hash.and_then(Value::as_str))
}

impl ResultSet {
    /// Claim `dir` for a run whose resolved content is `content` (hash `hash`, see
    /// [`super::content_hash`]): lock it, clean up after dead runs, check that it is free for this
    /// scene (or `force`), and make the staging folder.
    /// `writes` names the files the run may write: a file of that name that no earlier run listed is
    /// the user's, and the claim is refused (even with `force`) rather than overwrite it.
    pub fn claim(dir: &Path, content: &Value, hash: &str, writes: &[String], force: bool) -> Result<Self, WriteError> {
        let unusable = |why: String| WriteError::Unusable { dir: dir.to_path_buf(), why };
        let target = match std::fs::metadata(dir) {
            Ok(m) if !m.is_dir() => return Err(unusable("it is not a folder (--out names a folder)".into())),
            Ok(_) => std::fs::canonicalize(dir).map_err(io(dir))?,
            Err(e) if e.kind() == std::io::ErrorKind::NotFound => {
                let parent = dir.parent().filter(|p| !p.as_os_str().is_empty()).unwrap_or(Path::new("."));
                std::fs::create_dir_all(parent).map_err(io(parent))?;
                let name = dir.file_name().ok_or_else(|| unusable("it has no folder name".into()))?;
                std::fs::canonicalize(parent).map_err(io(parent))?.join(name)
            }
            Err(e) => return Err(io(dir)(e)),
        };
        let (Some(parent), Some(name)) = (target.parent(), target.file_name()) else {
            return Err(unusable("the root cannot be replaced as a whole".into()));
        };
        if std::env::current_dir().is_ok_and(|cwd| cwd.starts_with(&target)) {
            return Err(unusable(
                "it is or holds the current folder, which a result set cannot replace: use a subfolder such as out/"
                    .into(),
            ));
        }
        let name = name.to_string_lossy().into_owned();
        let lock = lock(&parent.join(format!(".{name}.lock")), dir)?;
        remove_dead_staging(parent, &name, &target);
        let exists = target.exists();
        if exists
            && std::fs::metadata(parent).map_err(io(parent))?.dev()
                != std::fs::metadata(&target).map_err(io(dir))?.dev()
        {
            return Err(unusable(
                "it is a mount point, and a result set is replaced by renaming its folder: use a folder inside it"
                    .into(),
            ));
        }
        let earlier =
            if exists { check_previous(dir, &target, content, hash, writes, force)? } else { Earlier::default() };
        let staging = parent.join(format!(".{name}.staging-{}", std::process::id()));
        if staging.exists() {
            // A dead run's with our pid (pids are reused).
            std::fs::remove_dir_all(&staging).map_err(io(&staging))?;
        }
        std::fs::create_dir(&staging).map_err(io(dir))?;
        let set = Self {
            shown: dir.to_path_buf(),
            target,
            staging,
            earlier,
            _lock: lock,
            committed: false,
            durability: Durability::Full,
        };
        set.check_writable()?;
        Ok(set)
    }

    /// Write one byte into the staging folder and take its block, and ask whether the target (whose
    /// earlier files the commit removes) is writable, so that a read-only or full place is found
    /// before the solve. The target itself is not written: a run killed now leaves it as it was.
    fn check_writable(&self) -> Result<(), WriteError> {
        let path = self.staging.join(format!(".writable.{}.tmp", std::process::id()));
        let written = File::create(&path).and_then(|mut f| f.write_all(b"\n").and_then(|()| reserve(&f)));
        let _ = std::fs::remove_file(&path);
        written.map_err(io(&self.shown))?;
        if self.target.exists() {
            rustix::fs::access(&self.target, rustix::fs::Access::WRITE_OK).map_err(|e| io(&self.shown)(e.into()))?;
        }
        Ok(())
    }

    /// This set, committed with `durability` (the default is [`Durability::Full`]).
    pub fn with_durability(mut self, durability: Durability) -> Self {
        self.durability = durability;
        self
    }

    /// Where the run writes its files until [`ResultSet::commit`].
    pub fn staging(&self) -> &Path {
        &self.staging
    }

    /// An error of writing into the staging folder, told with the file's place in the target.
    pub fn in_target(&self, error: WriteError) -> WriteError {
        match error {
            WriteError::Io { path, error } => {
                let path = path.strip_prefix(&self.staging).map_or(path.clone(), |file| self.shown.join(file));
                WriteError::Io { path, error }
            }
            other => other,
        }
    }

    /// Swap the staging folder into place in one rename, then remove the earlier set; the user's
    /// files of the target are carried over first. An incomplete set (`complete` false) of the same
    /// scene as a complete earlier set goes beside the target instead, as `<name>.partial-<k>`.
    /// Returns the folder that holds the new set.
    ///
    /// Why a power cut leaves the target whole or untouched (with [`Durability::Full`]): the files are written without waiting
    /// for the disk, and before the rename the commit waits until every file of the new set
    /// (its bytes and its size) and every folder of it (its entries) is on the disk. A rename is
    /// one step of the file system's journal, and it is issued only after that flush: a rename that
    /// survives a power cut finds a whole set behind it, and one that is lost leaves the earlier set
    /// in place, untouched (it is removed only after the rename). The parent folder is flushed last,
    /// so that a run that reports its set written has it on the disk.
    pub fn commit(&mut self, complete: bool) -> Result<PathBuf, WriteError> {
        let parent = self.target.parent().expect("claimed targets have a parent").to_path_buf();
        if !complete && self.earlier.keeps_its_place() && self.target.exists() {
            self.flush()?;
            let beside = self.put_beside(&parent)?;
            self.committed = true;
            self.flush_folder(&parent);
            return Ok(self.shown.with_file_name(beside.file_name().expect("named")));
        }
        if self.target.exists() {
            self.carry_over()?;
            self.flush()?;
            match rustix::fs::renameat_with(
                rustix::fs::CWD,
                &self.staging,
                rustix::fs::CWD,
                &self.target,
                rustix::fs::RenameFlags::EXCHANGE,
            ) {
                // The staging path now holds the earlier set.
                Ok(()) => self.committed = true,
                Err(e) if e == rustix::io::Errno::INVAL || e == rustix::io::Errno::NOSYS => {
                    // A file system without the exchange: move the earlier set aside first (a run killed
                    // between the two renames leaves it there, and the next run puts it back).
                    let old = parent.join(format!(".{}.old-{}", self.name(), std::process::id()));
                    std::fs::rename(&self.target, &old).map_err(io(&self.shown))?;
                    if let Err(e) = std::fs::rename(&self.staging, &self.target) {
                        let _ = std::fs::rename(&old, &self.target);
                        return Err(io(&self.shown)(e));
                    }
                    self.committed = true;
                    let _ = std::fs::rename(&old, &self.staging);
                }
                Err(e) => return Err(io(&self.shown)(e.into())),
            }
            // The earlier set: what cannot be removed now, the next run removes (its owner is gone).
            let _ = std::fs::remove_dir_all(&self.staging);
        } else {
            self.flush()?;
            std::fs::rename(&self.staging, &self.target).map_err(io(&self.shown))?;
            self.committed = true;
        }
        self.flush_folder(&parent);
        Ok(self.shown.clone())
    }

    /// Wait until the staging folder is on the disk: the data of each file this run wrote or copied,
    /// and the entries of each folder. All at once, on threads, so that the file system commits
    /// them together rather than one journal commit a file. A file of more than one link is the
    /// earlier set's or the user's, carried over by a hard link (an entry, flushed with its
    /// folder): its bytes are not this run's to flush.
    fn flush(&self) -> Result<(), WriteError> {
        if self.durability == Durability::None {
            return Ok(());
        }
        let mut items = Vec::new();
        staged(&self.staging, &mut items).map_err(|e| self.in_target(io(&self.staging)(e)))?;
        let per_thread = items.len().div_ceil(FLUSHERS).max(1);
        let first_failure =
            |part: &[(PathBuf, bool)]| part.iter().find_map(|item| flush_one(item).err().map(|e| (item.0.clone(), e)));
        let failed = std::thread::scope(|scope| {
            let flushers: Vec<_> = items
                .chunks(per_thread)
                .map(|part| (part, std::thread::Builder::new().spawn_scoped(scope, move || first_failure(part))))
                .collect();
            // A part that no thread could be had for is flushed here.
            flushers.into_iter().find_map(|(part, flusher)| match flusher {
                Ok(flusher) => flusher.join().unwrap_or_else(|panic| std::panic::resume_unwind(panic)),
                Err(_) => first_failure(part),
            })
        });
        match failed {
            Some((path, error)) => Err(self.in_target(io(&path)(error))),
            None => Ok(()),
        }
    }

    /// Flush a folder's entries after a rename in it. The rename is done: a failed flush cannot undo
    /// it (the entry reaches the disk with the file system's next commit).
    fn flush_folder(&self, dir: &Path) {
        if self.durability == Durability::Full {
            let _ = File::open(dir).and_then(|d| d.sync_all());
        }
    }

    /// Rename the staging folder to the first free `<name>.partial-<k>` beside the target.
    fn put_beside(&self, parent: &Path) -> Result<PathBuf, WriteError> {
        for k in 1.. {
            let beside = parent.join(format!("{}.partial-{k}", self.name()));
            let renamed = rustix::fs::renameat_with(
                rustix::fs::CWD,
                &self.staging,
                rustix::fs::CWD,
                &beside,
                rustix::fs::RenameFlags::NOREPLACE,
            );
            match renamed {
                Ok(()) => return Ok(beside),
                Err(e) if e == rustix::io::Errno::EXIST => continue,
                // Without the flag: a plain rename onto a name that is free now.
                Err(e) if (e == rustix::io::Errno::INVAL || e == rustix::io::Errno::NOSYS) && !beside.exists() => {
                    return std::fs::rename(&self.staging, &beside).map(|()| beside.clone()).map_err(io(&beside));
                }
                Err(e) if e == rustix::io::Errno::INVAL || e == rustix::io::Errno::NOSYS => continue,
                Err(e) => return Err(io(&beside)(e.into())),
            }
        }
        unreachable!("some partial-<k> is free")
    }

    fn name(&self) -> String {
        self.target.file_name().map(|n| n.to_string_lossy().into_owned()).unwrap_or_default()
    }

    /// Hard-link the target's files that the tool does not own into the staging folder, and the
    /// figures it drew when the earlier set is a complete one of the same scene (a rerun keeps them
    /// until it redraws them).
    fn carry_over(&self) -> Result<(), WriteError> {
        for entry in std::fs::read_dir(&self.target).map_err(io(&self.shown))?.flatten() {
            let name = entry.file_name().to_string_lossy().into_owned();
            if name == FIGURES && entry.path().is_dir() {
                self.carry_figures(&entry.path())?;
            } else if !is_result_file(&name, &self.earlier.listed) && temp_owner(&name).is_none() {
                self.link(&entry.path(), &self.staging.join(&name))?;
            }
        }
        Ok(())
    }

    fn carry_figures(&self, figures: &Path) -> Result<(), WriteError> {
        let drawn = drawn(figures);
        let into = self.staging.join(FIGURES);
        let mut kept = Vec::new();
        for entry in std::fs::read_dir(figures).map_err(io(figures))?.flatten() {
            let name = entry.file_name().to_string_lossy().into_owned();
            let ours = drawn.contains(&name);
            if name == DRAWN || temp_owner(&name).is_some() || (ours && !self.earlier.keeps_its_place()) {
                continue;
            }
            std::fs::create_dir_all(&into).map_err(io(&into))?;
            self.link(&entry.path(), &into.join(&name))?;
            if ours {
                kept.push(name);
            }
        }
        if !kept.is_empty() {
            record_drawn(&into, &kept).map_err(io(&into.join(DRAWN)))?;
        }
        Ok(())
    }

    /// Hard-link `old` (a folder: its tree) at `new`, copying where links are not possible. A
    /// name the new set already has stops the commit: the user's file is never replaced.
    fn link(&self, old: &Path, new: &Path) -> Result<(), WriteError> {
        if new.exists() {
            return Err(WriteError::Unusable {
                dir: self.shown.clone(),
                why: format!("the run wrote {}, which is the user's file in it: move it", new.display()),
            });
        }
        if old.is_dir() {
            std::fs::create_dir(new).map_err(io(new))?;
            for entry in std::fs::read_dir(old).map_err(io(old))?.flatten() {
                self.link(&entry.path(), &new.join(entry.file_name()))?;
            }
            return Ok(());
        }
        std::fs::hard_link(old, new).or_else(|_| std::fs::copy(old, new).map(|_| ())).map_err(io(old))
    }
}

impl Drop for ResultSet {
    fn drop(&mut self) {
        if !self.committed {
            let _ = std::fs::remove_dir_all(&self.staging);
        }
    }
}

/// The most threads that flush a staging folder at once.
const FLUSHERS: usize = 16;

/// The folders under `dir` (itself included), each with `true`, and the files in them of one link,
/// with `false`: what [`ResultSet::flush`] flushes.
fn staged(dir: &Path, items: &mut Vec<(PathBuf, bool)>) -> std::io::Result<()> {
    items.push((dir.to_path_buf(), true));
    for entry in std::fs::read_dir(dir)? {
        let entry = entry?;
        let kind = entry.file_type()?;
        if kind.is_dir() {
            staged(&entry.path(), items)?;
        } else if kind.is_file() && entry.metadata()?.nlink() == 1 {
            items.push((entry.path(), false));
        }
    }
    Ok(())
}

/// Flush one file's data (and its size) or one folder's entries to the disk.
fn flush_one((path, folder): &(PathBuf, bool)) -> std::io::Result<()> {
    let file = File::open(path)?;
    if *folder {
        file.sync_all()
    } else {
        file.sync_data()
    }
}

/// Take the blocks of `file`'s bytes now, so that a full disk is found at once; where the file
/// system cannot (no `fallocate`), flush it, which finds it too, waiting for the disk.
fn reserve(file: &File) -> std::io::Result<()> {
    let len = file.metadata()?.len();
    match rustix::fs::fallocate(file, rustix::fs::FallocateFlags::empty(), 0, len) {
        Ok(()) => Ok(()),
        Err(e) if e == rustix::io::Errno::OPNOTSUPP || e == rustix::io::Errno::NOSYS => file.sync_all(),
        Err(e) => Err(e.into()),
    }
}

/// Take the advisory lock of a target (at once or not at all) and write our pid into it.
fn lock(path: &Path, dir: &Path) -> Result<File, WriteError> {
    let mut file = File::options().read(true).write(true).create(true).truncate(false).open(path).map_err(io(dir))?;
    match file.try_lock() {
        Ok(()) => {}
        Err(std::fs::TryLockError::WouldBlock) => {
            let pid = std::fs::read_to_string(path).ok().and_then(|s| s.trim().parse().ok());
            return Err(WriteError::Busy { dir: dir.to_path_buf(), pid });
        }
        Err(std::fs::TryLockError::Error(e)) => return Err(io(path)(e)),
    }
    file.set_len(0).and_then(|()| writeln!(file, "{}", std::process::id())).map_err(io(path))?;
    Ok(file)
}

/// Remove the staging folders of dead runs into `target` (and put back an earlier set that a run
/// killed mid-swap left aside), and the temporary files of dead writers inside the target.
fn remove_dead_staging(parent: &Path, name: &str, target: &Path) {
    let (staging, old) = (format!(".{name}.staging-"), format!(".{name}.old-"));
    for entry in std::fs::read_dir(parent).into_iter().flatten().flatten() {
        let file = entry.file_name().to_string_lossy().into_owned();
        let (owner, aside) = match (file.strip_prefix(&staging), file.strip_prefix(&old)) {
            (Some(pid), _) => (pid.parse::<u32>(), false),
            (_, Some(pid)) => (pid.parse::<u32>(), true),
            _ => continue,
        };
        if owner.is_ok_and(|pid| !alive(pid)) {
            if aside && !target.exists() {
                let _ = std::fs::rename(entry.path(), target);
            } else {
                let _ = std::fs::remove_dir_all(entry.path());
            }
        }
    }
    remove_dead_leftovers(target);
    remove_dead_leftovers(&target.join(FIGURES));
}

/// Check that an existing target is free for a run of `content`: empty, this scene's results, or
/// (with `force`) another scene's; never a folder holding folders a run does not write, nor a user's
/// file at a name the run `writes`. Returns what the earlier set was.
fn check_previous(
    dir: &Path,
    target: &Path,
    content: &Value,
    hash: &str,
    writes: &[String],
    force: bool,
) -> Result<Earlier, WriteError> {
    let mut previous_json: Option<Value> = None;
    let mut manifest = None;
    for name in MANIFESTS {
        let path = target.join(name);
        match std::fs::read_to_string(&path) {
            Ok(text) => {
                previous_json = Some(serde_json::from_str(&text).unwrap_or(Value::Null));
                manifest = Some(name);
                break;
            }
            Err(e) if e.kind() == std::io::ErrorKind::NotFound => {}
            Err(e) => return Err(io(&path)(e)),
        }
    }
    let (mut listed, previous_hash) = previous_json.as_ref().map(previous).unwrap_or_default();
    // A fit's manifest is its own file; a run's run.json always is.
    listed.extend(manifest.filter(|m| *m != "run.json").map(String::from));
    let mut results = Vec::new();
    let mut users = Vec::new();
    for entry in std::fs::read_dir(target).map_err(io(dir))?.flatten() {
        let name = entry.file_name().to_string_lossy().into_owned();
        let kind = entry.file_type().map_err(io(dir))?;
        if kind.is_dir() && name != FIGURES {
            return Err(WriteError::Unusable {
                dir: dir.to_path_buf(),
                why: format!("it holds the folder {name}/, which no run writes: choose another --out"),
            });
        }
        if is_result_file(&name, &listed) {
            results.push(name);
        } else if writes.contains(&name) {
            users.push(name);
        }
    }
    if !users.is_empty() {
        return Err(WriteError::Unusable {
            dir: dir.to_path_buf(),
            why: format!(
                "it holds {}, which this run writes and no earlier run listed as its own: move it or choose another --out",
                users.join(", ")
            ),
        });
    }
    let earlier = Earlier {
        listed,
        same_scene: previous_hash == Some(hash),
        complete: previous_json
            .as_ref()
            .and_then(|v| v.get("status"))
            .is_some_and(|s| s == "completed" || s == "converged"),
    };
    if force || results.is_empty() || earlier.same_scene {
        return Ok(earlier);
    }
    Err(WriteError::Occupied {
        dir: dir.to_path_buf(),
        other: previous_json
            .as_ref()
            .and_then(|v| v.get("scene"))
            .and_then(Value::as_str)
            .map_or_else(|| format!("unknown (no readable run.json beside {})", results.join(", ")), String::from),
        differs: previous_json.as_ref().map(|v| differing_keys(v, content)).unwrap_or_default(),
    })
}

/// The keys of the resolved content in which an earlier run.json differs from `content`.
fn differing_keys(run_json: &Value, content: &Value) -> Vec<String> {
    let Some(content) = content.as_object() else { return Vec::new() };
    content
        .iter()
        .filter(|(key, value)| {
            let earlier = match key.as_str() {
                // run.json lists each model's results; the content only its name.
                "models" => run_json
                    .get("models")
                    .and_then(Value::as_array)
                    .map(|ms| Value::Array(ms.iter().filter_map(|m| m.get("name").cloned()).collect::<Vec<_>>())),
                _ => run_json.get(key.as_str()).cloned(),
            };
            earlier.as_ref() != Some(*value)
        })
        .map(|(key, _)| key.clone())
        .collect()
}

#[cfg(test)]
mod tests {
    use super::*;

    /// A run's own files are run.json and what the earlier set listed; everything else is the
    /// user's and is carried into the new set, names like a model's tables included.
    #[test]
    fn result_files_are_the_runs_own_and_the_rest_is_the_users() {
        let listed = vec!["steps.log".to_string(), "fib_fields.csv".to_string()];
        for name in ["run.json", "steps.log", "fib_fields.csv"] {
            assert!(is_result_file(name, &listed), "{name}");
        }
        for name in ["notes.txt", "laws.csv", "fib_my_analysis.csv", "nh_probes.csv", "figures"] {
            assert!(!is_result_file(name, &listed), "{name}");
        }
        assert!(!is_result_file("steps.log", &[]));
    }

    /// A failed rerun of the same scene goes beside the complete set; a forced run of other content
    /// replaces it even when it failed (its user asked for that content).
    #[test]
    fn an_incomplete_set_of_the_same_scene_goes_beside_a_complete_one() {
        let root = std::env::temp_dir().join(format!("tendon-folder-unit-{}", std::process::id()));
        let _ = std::fs::remove_dir_all(&root);
        std::fs::create_dir_all(&root).unwrap();
        let dir = root.join("out");
        let content = serde_json::json!({"models": []});
        let write = |set: &ResultSet, hash: &str, status: &str| {
            let json = serde_json::json!({"scene_hash": hash, "status": status, "models": [{"files": ["fib_x.csv"]}]});
            std::fs::write(set.staging().join("run.json"), json.to_string()).unwrap();
            std::fs::write(set.staging().join("fib_x.csv"), status).unwrap();
        };
        let writes = ["run.json".to_string(), "fib_x.csv".to_string()];
        let mut set = ResultSet::claim(&dir, &content, "a", &writes, false).unwrap();
        write(&set, "a", "completed");
        assert_eq!(set.commit(true).unwrap(), dir);
        drop(set);
        for k in 1..=2 {
            let mut set = ResultSet::claim(&dir, &content, "a", &writes, false).unwrap();
            write(&set, "a", "failed");
            assert_eq!(set.commit(false).unwrap(), root.join(format!("out.partial-{k}")));
            assert_eq!(std::fs::read_to_string(dir.join("fib_x.csv")).unwrap(), "completed");
            assert_eq!(std::fs::read_to_string(root.join(format!("out.partial-{k}/fib_x.csv"))).unwrap(), "failed");
        }
        let mut set = ResultSet::claim(&dir, &content, "b", &writes, true).unwrap();
        write(&set, "b", "failed");
        assert_eq!(set.commit(false).unwrap(), dir);
        assert_eq!(std::fs::read_to_string(dir.join("fib_x.csv")).unwrap(), "failed");
        drop(set);
        std::fs::remove_dir_all(&root).unwrap();
    }
}
