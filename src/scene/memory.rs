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
    let solvers = scene.models.len().max(1) as u64;
    solver_bytes(cells).saturating_mul(solvers).saturating_add(table_bytes(scene, cells))
}

/// The memory a reference run of `scene` at its mesh needs (`reference_meshes`): its runs go in
/// parallel, one a thread, the finest first, so as many finest solvers at once as there are threads
/// (at most its two, at rtol and 10 rtol, per model), and every run's tables are kept until all end.
pub fn reference_bytes_needed(scene: &Scene, meshes: &[usize], threads: usize) -> u64 {
    let finest = meshes.iter().copied().max().unwrap_or(scene.cells);
    let at_once = threads.clamp(1, 2 * scene.models.len().max(1)) as u64;
    // The finest and the coarsest run twice: at rtol and at 10 rtol.
    let tables = meshes
        .iter()
        .chain([meshes.iter().max(), meshes.iter().min()].into_iter().flatten())
        .fold(0u64, |sum, &cells| sum.saturating_add(table_bytes(scene, cells)));
    solver_bytes(finest).saturating_mul(at_once).saturating_add(tables)
}

fn solver_bytes(cells: usize) -> u64 {
    (cells as u64).saturating_mul(BYTES_PER_CELL)
}

/// Every model's output tables on `cells` cells. Saturating: a product too large for u64 is too large
/// for any machine, and must not wrap to a small one that passes.
fn table_bytes(scene: &Scene, cells: usize) -> u64 {
    let product = |factors: &[u64]| factors.iter().fold(1u64, |p, &f| p.saturating_mul(f));
    let cells = cells as u64;
    let out = &scene.output;
    let rows = out.times.as_ref().map_or(1, |t| t.len() as u64);
    let columns = |n: usize| 2u64.saturating_add(n as u64);
    let fields =
        if out.fields.is_empty() { 0 } else { product(&[rows, cells.saturating_add(2), columns(out.fields.len())]) };
    let probes = product(&[rows, out.probes.len() as u64, columns(out.probe_fields.len())]);
    product(&[scene.models.len() as u64, fields.saturating_add(probes), 8])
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

/// Refuse a reference run (`tendon run --reference`) on `meshes` that would not fit in memory, its
/// runs on a thread a core (the pool's default; asking the pool itself would start its threads, whose
/// reservations `bytes_available` already counts).
pub fn check_reference(scene: &Scene, meshes: &[usize], file: &str) -> Result<(), SceneError> {
    let threads = std::thread::available_parallelism().map_or(1, |n| n.get());
    let counted = format!(
        "the {} runs of a reference run (up to {} cells, {} at once)",
        6 * scene.models.len().max(1),
        meshes.iter().max().unwrap_or(&scene.cells),
        threads.clamp(1, 2 * scene.models.len().max(1))
    );
    let needed = reference_bytes_needed(scene, meshes, threads);
    refuse(needed, &counted, file, "--reference", "use fewer cells")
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

#[cfg(test)]
mod tests {
    use super::*;
    use crate::scene::Overrides;

    fn scene(models: &str, fields: &str) -> Scene {
        let text = format!(
            "models = {models}\n[load]\nkind = \"load-unload\"\ns_star = 0.069\nt1 = 0.5\nt2 = 1.0\n[mesh]\ncells = 64\n\
             [output]\naverages = true\ntimes = [0.0, 0.5, 1.0]\nfields = {fields}\n"
        );
        Scene::from_toml(&text, "s.toml", "s", &Overrides::default()).unwrap()
    }

    #[test]
    fn a_reference_run_counts_its_finest_solvers_at_once_and_every_runs_tables() {
        let meshes = [1000, 2000, 4000, 8000];
        // No tables but the probes' (none here): the solvers alone, two finest at once on two threads.
        let bare = scene("[\"FIB\"]", "[]");
        assert_eq!(reference_bytes_needed(&bare, &meshes, 2), 2 * 8000 * BYTES_PER_CELL);
        assert_eq!(reference_bytes_needed(&bare, &meshes, 1), 8000 * BYTES_PER_CELL);
        // Two models: up to four finest solvers at once, never more threads than that.
        let two = scene("[\"FIB\", \"NH\"]", "[]");
        assert_eq!(reference_bytes_needed(&two, &meshes, 16), 4 * 8000 * BYTES_PER_CELL);
        // One field at 3 times: (cells + 2) x 3 columns x 3 rows x 8 bytes for each of the six runs.
        let field = scene("[\"FIB\"]", "[\"phi\"]");
        let table = |cells: u64| (cells + 2) * 3 * 3 * 8;
        let tables = table(1000) + table(2000) + table(4000) + 2 * table(8000) + table(1000);
        assert_eq!(reference_bytes_needed(&field, &meshes, 2), 2 * 8000 * BYTES_PER_CELL + tables);
    }
}
