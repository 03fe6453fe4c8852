//! Whether the machine can hold a scene's run, checked before anything is allocated (an allocation
//! that fails aborts the process, so it must not be attempted).

use super::{Scene, SceneError};

/// What a run holds per cell, in bytes: measured as the growth of the peak resident size from
/// 100,000 to 400,000 cells (`/usr/bin/time -f %M tendon run ... --cells N`): 380 bytes a cell for
/// the band paths and 530 for the sparse ones (the integrators' vectors, the Jacobian and its
/// factors, the discretisation's scratch); twice the larger, for the peaks between.
pub const BYTES_PER_CELL: u64 = 1024;

/// The memory a run of `scene` on `cells` cells (its own, or a study's largest mesh) needs: the
/// solver's per cell for each model (`tendon run` solves them at once), and the output tables of every
/// model, which are known in advance when the output times are (with every internal step they grow
/// with the steps, which cannot be known).
pub fn bytes_needed(scene: &Scene, cells: usize) -> u64 {
    // Saturating: a product too large for u64 is too large for any machine, and must not wrap to a
    // small one that passes.
    let product = |factors: &[u64]| factors.iter().fold(1u64, |p, &f| p.saturating_mul(f));
    let cells = cells as u64;
    let out = &scene.output;
    let rows = out.times.as_ref().map_or(1, |t| t.len() as u64);
    let columns = |n: usize| 2u64.saturating_add(n as u64);
    let fields =
        if out.fields.is_empty() { 0 } else { product(&[rows, cells.saturating_add(2), columns(out.fields.len())]) };
    let probes = product(&[rows, out.probes.len() as u64, columns(out.probe_fields.len())]);
    let tables = product(&[scene.models.len() as u64, fields.saturating_add(probes), 8]);
    let solvers = scene.models.len().max(1) as u64;
    product(&[solvers, cells, BYTES_PER_CELL]).saturating_add(tables)
}

/// The memory this process can still take: the least of the system's available memory
/// (`MemAvailable`), the cgroup's limit less its use, and the address-space limit (`ulimit -v`) less
/// what the process maps and what its worker threads will reserve. `None` where none of them can be read.
pub fn bytes_available() -> Option<u64> {
    let read = |path: &str| std::fs::read_to_string(path).ok();
    // "Key:   N kB" lines of /proc files.
    let kb = |text: &Option<String>, key: &str| -> Option<u64> {
        let line = text.as_ref()?.lines().find(|l| l.starts_with(key))?;
        Some(line[key.len()..].trim().trim_end_matches("kB").trim().parse::<u64>().ok()? * 1024)
    };
    let number = |text: Option<String>| text.and_then(|t| t.trim().parse::<u64>().ok());
    let system = kb(&read("/proc/meminfo"), "MemAvailable:");
    let cgroup = number(read("/sys/fs/cgroup/memory.max"))
        .map(|max| max.saturating_sub(number(read("/sys/fs/cgroup/memory.current")).unwrap_or(0)));
    let address_space = read("/proc/self/limits").and_then(|limits| {
        let line = limits.lines().find(|l| l.starts_with("Max address space"))?;
        let soft = line["Max address space".len()..].split_whitespace().next()?.parse::<u64>().ok()?;
        let mapped = kb(&read("/proc/self/status"), "VmSize:").unwrap_or(0);
        Some(soft.saturating_sub(mapped).saturating_sub(thread_reserve()))
    });
    [system, cgroup, address_space].into_iter().flatten().min()
}

/// The address space a run's worker threads reserve beyond what they use, counted against
/// `ulimit -v` only (it is reserved, not resident): a thread stack and a malloc arena each (glibc
/// reserves 64 MiB an arena, on a thread's first allocation), for a pool of one thread a core. An
/// arena reserved before the mesh is allocated leaves too little for it, and that allocation aborts.
fn thread_reserve() -> u64 {
    const ARENA: u64 = 64 << 20;
    const STACK: u64 = 2 << 20;
    let threads = std::thread::available_parallelism().map_or(1, |n| n.get()) as u64;
    threads.saturating_mul(ARENA + STACK)
}

/// Refuse a run of `scene` on `cells` cells (its own, or a study's largest mesh) that would not fit
/// in memory, naming `[mesh] cells` (or `--cells` when `from_flag`) and the models counted.
pub fn check(scene: &Scene, cells: usize, file: &str, from_flag: bool) -> Result<(), SceneError> {
    let counted = match scene.models.len() {
        0 | 1 => format!("{cells} cells"),
        n => format!("{n} models of {cells} cells, solved at once,"),
    };
    let key = if from_flag { "[mesh] cells (from --cells)" } else { "[mesh] cells" };
    refuse(bytes_needed(scene, cells), &counted, file, key, "use fewer cells")
}

/// Refuse a sweep whose `jobs` scenes run at once would not fit in memory: each counted as its
/// largest scene, `largest` (the sweep's scene `index`), named with the key `--jobs`.
pub fn check_sweep(largest: &Scene, index: usize, jobs: usize, file: &str) -> Result<(), SceneError> {
    let needed = bytes_needed(largest, largest.cells).saturating_mul(jobs as u64);
    let counted = format!(
        "{jobs} scenes at once (--jobs {jobs}), each counted as the largest (scene {index}, {} cells),",
        largest.cells
    );
    refuse(needed, &counted, file, "--jobs", "use fewer --jobs or fewer cells")
}

fn refuse(needed: u64, counted: &str, file: &str, key: &str, remedy: &str) -> Result<(), SceneError> {
    let Some(available) = bytes_available() else { return Ok(()) };
    if needed <= available {
        return Ok(());
    }
    let gb = |b: u64| b as f64 / 1e9;
    Err(SceneError {
        file: file.to_string(),
        key: key.to_string(),
        message: format!(
            "{counted} need about {:.2} GB ({BYTES_PER_CELL} bytes a cell and the output tables), and this process can take {:.2} GB: {remedy}",
            gb(needed),
            gb(available)
        ),
    })
}
