//! The sweep's job script on a real SLURM (Debian's slurm-wlm with munge): a one-node cluster on this
//! machine, started and stopped by `tests/slurm/cluster.sh`, runs the printed `sbatch` script; the
//! table its merge job writes must equal a local `--jobs 2` run's, row for row.
//!
//! Needs root and the packages (`.ci/run` installs them). In CI a missing piece fails the test; outside
//! CI, without slurm-wlm, it is skipped with the reason printed.

use crate::common;

use std::path::{Path, PathBuf};
use std::process::Command;
use std::time::{Duration, Instant};

use common::tendon;

fn cluster_script() -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).join("tests/slurm/cluster.sh")
}

/// Stops the daemons (by the pids the script recorded) however the test ends.
struct Cluster {
    dir: PathBuf,
}

impl Drop for Cluster {
    fn drop(&mut self) {
        let _ = Command::new(cluster_script()).arg("stop").arg(&self.dir).status();
    }
}

fn found(exe: &str) -> bool {
    std::env::var_os("PATH")
        .map(|p| std::env::split_paths(&p).chain([PathBuf::from("/usr/sbin")]).any(|d| d.join(exe).is_file()))
        .unwrap_or(false)
}

/// Why this machine cannot run the cluster, if it cannot.
fn unavailable() -> Option<String> {
    let missing: Vec<&str> =
        ["munged", "slurmctld", "slurmd", "sbatch", "sinfo"].into_iter().filter(|e| !found(e)).collect();
    if !missing.is_empty() {
        return Some(format!("{} not installed (apt-get install slurm-wlm munge)", missing.join(", ")));
    }
    let uid = Command::new("id").arg("-u").output().ok().map(|o| String::from_utf8_lossy(&o.stdout).trim().to_string());
    if uid.as_deref() != Some("0") {
        return Some("not root (slurmd runs the jobs as their submitter)".into());
    }
    None
}

fn table_without_wall(path: &Path) -> Vec<Vec<String>> {
    let mut reader = csv::Reader::from_path(path).unwrap_or_else(|e| panic!("{}: {e}", path.display()));
    let header: Vec<String> = reader.headers().unwrap().iter().map(String::from).collect();
    let wall = header.iter().position(|h| h == "wall_seconds").unwrap();
    let keep = |r: Vec<String>| r.into_iter().enumerate().filter(|(i, _)| *i != wall).map(|(_, v)| v).collect();
    std::iter::once(keep(header))
        .chain(reader.records().map(|r| keep(r.unwrap().iter().map(String::from).collect())))
        .collect()
}

fn tail(path: &Path) -> String {
    std::fs::read_to_string(path).map(|t| t.lines().rev().take(5).collect::<Vec<_>>().join(" | ")).unwrap_or_default()
}

#[test]
fn the_printed_job_script_runs_on_slurm_and_its_merge_equals_a_local_run() {
    if let Some(why) = unavailable() {
        assert!(std::env::var_os("CI").is_none(), "the SLURM test cannot run in CI: {why}");
        eprintln!("skipped: the SLURM test needs {why}");
        return;
    }
    let dir = std::env::temp_dir().join(format!("tendon-slurm-{}", std::process::id()));
    let _ = std::fs::remove_dir_all(&dir);
    std::fs::create_dir_all(&dir).unwrap();
    // Ports away from SLURM's defaults, different for concurrent test runs.
    let port = 20_000 + (std::process::id() % 20_000) as u16 * 2;
    let cluster = Cluster { dir: dir.join("cluster") };
    let started = Command::new(cluster_script()).arg("start").arg(&cluster.dir).arg(port.to_string()).output().unwrap();
    assert!(
        started.status.success(),
        "the SLURM daemons did not start: {}",
        String::from_utf8_lossy(&started.stderr).trim()
    );
    let conf = cluster.dir.join("slurm.conf");

    // Six tiny scenes (20 cells), FIB and NH metrics.
    std::fs::write(
        dir.join("base.toml"),
        "models = [\"FIB\", \"NH\"]\n[load]\nkind = \"load-unload\"\ns_star = 0.069\nt1 = 1.0\nt2 = 3.0\n\
         [mesh]\ncells = 20\n[output]\nprobes = [1.0]\n",
    )
    .unwrap();
    let sweep = dir.join("small.toml");
    std::fs::write(
        &sweep,
        "base = \"base.toml\"\n[vary]\n\"load.s_star\" = [0.01, 0.069]\n\"material.theta_0\" = [0.25, 0.3, 0.35]\n\
         [metrics]\nR_c_end = { field = \"R_c\", Z = 1.0, t = 3.0 }\nnh_phi = { field = \"phi\", Z = 1.0, t = 1.0, model = \"NH\" }\n\
         net_strain = { integral = \"abs_phi\" }\nnet_flux = { integral = \"abs_Q\" }\n",
    )
    .unwrap();
    let local = dir.join("local");
    let run = crate::common::limited(tendon().arg("sweep").arg(&sweep).arg("--out").arg(&local).args(["--jobs", "2"]));
    assert!(run.status.success(), "{}", String::from_utf8_lossy(&run.stderr));

    let on_slurm = dir.join("slurm");
    let printed = crate::common::limited(tendon().current_dir(&dir).args([
        "sweep",
        "small.toml",
        "--out",
        "slurm",
        "--sbatch",
        "--array-size",
        "3",
        "--time",
        "00:05:00",
    ]));
    assert!(printed.status.success(), "{}", String::from_utf8_lossy(&printed.stderr));
    let script = dir.join("job.sh");
    std::fs::write(&script, &printed.stdout).unwrap();
    let text = String::from_utf8_lossy(&printed.stdout);
    assert!(text.contains("#SBATCH --array=1-3") && text.contains(&format!("OUT='{}'", on_slurm.display())), "{text}");

    // Submitted from elsewhere: the script's absolute paths must not depend on the directory.
    let submitted = Command::new("timeout")
        .args(["300", "sbatch", "--wait"])
        .arg(&script)
        .current_dir(std::env::temp_dir())
        .env("SLURM_CONF", &conf)
        .output()
        .unwrap();
    assert!(
        submitted.status.success(),
        "sbatch --wait: {} {}; slurmctld: {}",
        String::from_utf8_lossy(&submitted.stdout).trim(),
        String::from_utf8_lossy(&submitted.stderr).trim(),
        tail(&cluster.dir.join("slurmctld.log"))
    );
    // The merge is its own job, queued to start after the array.
    let deadline = Instant::now() + Duration::from_secs(120);
    let merged = on_slurm.join("sweep.csv");
    while !merged.exists() {
        assert!(
            Instant::now() < deadline,
            "the merge job wrote no sweep.csv; queue: {}; slurmctld: {}",
            String::from_utf8_lossy(&Command::new("squeue").env("SLURM_CONF", &conf).output().unwrap().stdout),
            tail(&cluster.dir.join("slurmctld.log"))
        );
        std::thread::sleep(Duration::from_millis(200));
    }
    for k in 1..=3 {
        assert!(on_slurm.join(format!("shards/shard-{k}-of-3.json")).exists(), "shard {k} wrote no report");
    }
    let (expected, got) = (table_without_wall(&local.join("sweep.csv")), table_without_wall(&merged));
    assert_eq!(expected.len(), 7, "a header and six scenes");
    assert_eq!(got, expected);
    drop(cluster);
    let _ = std::fs::remove_dir_all(&dir);
}
