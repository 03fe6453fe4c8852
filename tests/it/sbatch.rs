//! `tendon sweep --sbatch` with hostile values: every path spliced into the script reaches bash and
//! sbatch intact (spaces, quotes, `$`, backticks, newlines), and bad array shapes or time limits are
//! refused in one line with status 2 before anything is written.

use crate::common::{scratch, tendon_within};
use std::path::Path;
use std::process::Command;
use std::time::Duration;

const SWEEP: &str = "scenarios/sweeps/fig7_three_loads.toml";

fn nul_split(bytes: &[u8]) -> Vec<String> {
    bytes.split(|&b| b == 0).filter(|a| !a.is_empty()).map(|a| String::from_utf8_lossy(a).into_owned()).collect()
}

#[test]
fn hostile_paths_reach_bash_and_sbatch_intact() {
    let dir = scratch("sbatch", "hostile");
    let out = dir.join("a b 'single' \"double\" $HOME `id` $(id) %j\nsecond line");
    let out_text = out.to_str().unwrap();
    let run =
        tendon_within(&["sweep", SWEEP, "--sbatch", "--array-size", "2", "--out", out_text], Duration::from_secs(60));
    assert!(run.status.success(), "{}", String::from_utf8_lossy(&run.stderr));
    let script = String::from_utf8(run.stdout).unwrap();
    let file = dir.join("job.sh");
    std::fs::write(&file, &script).unwrap();
    let syntax = Command::new("bash").arg("-n").arg(&file).output().unwrap();
    assert!(syntax.status.success(), "bash -n: {}\n{script}", String::from_utf8_lossy(&syntax.stderr));
    for line in script.lines().filter(|l| l.starts_with("#SBATCH")) {
        assert!(!line.contains("second line") && !line.contains('$'), "{line}");
    }

    // Run it with sbatch a stub and the sweep replaced by printing its arguments.
    let stubs = dir.join("stubs");
    std::fs::create_dir_all(&stubs).unwrap();
    let stub = stubs.join("sbatch");
    std::fs::write(&stub, "#!/bin/bash\nprintf '%s\\0' \"$@\" > \"$STUB_OUT\"\n").unwrap();
    use std::os::unix::fs::PermissionsExt;
    std::fs::set_permissions(&stub, std::fs::Permissions::from_mode(0o755)).unwrap();
    let printing = script.replace("exec \"$TENDON\" sweep", "exec printf '%s\\0' \"$TENDON\" sweep");
    assert_ne!(printing, script);
    let stubbed = dir.join("stubbed.sh");
    std::fs::write(&stubbed, printing).unwrap();
    let sbatch_args = dir.join("sbatch.args");
    let path = format!("{}:{}", stubs.display(), std::env::var("PATH").unwrap_or_default());
    let ran = Command::new("timeout")
        .arg("60")
        .arg("bash")
        .arg(&stubbed)
        .env("PATH", path)
        .env("STUB_OUT", &sbatch_args)
        .env("SLURM_ARRAY_TASK_ID", "1")
        .env("SLURM_ARRAY_TASK_MIN", "1")
        .env("SLURM_ARRAY_JOB_ID", "7")
        .env_remove("SLURM_CPUS_PER_TASK")
        .output()
        .unwrap();
    assert!(ran.status.success(), "{}", String::from_utf8_lossy(&ran.stderr));
    // The task's output went to its log under the output folder.
    let log = std::fs::read(out.join("slurm").join("task-7_1.out")).unwrap();
    let exe = env!("CARGO_BIN_EXE_tendon");
    let task = nul_split(&log);
    assert_eq!(task[0], std::fs::canonicalize(exe).unwrap().to_str().unwrap().to_string());
    assert!(task[2].ends_with("fig7_three_loads.toml"), "{task:?}");
    assert_eq!(
        task[1..].iter().map(String::as_str).filter(|a| !a.ends_with(".toml")).collect::<Vec<_>>(),
        ["sweep", "--out", out_text]
    );

    let merge = nul_split(&std::fs::read(&sbatch_args).unwrap());
    let logs = out.join("slurm").display().to_string().replace('%', "%%");
    assert!(merge.contains(&format!("--output={logs}/merge-%j.out")), "{merge:?}");
    let wrap = merge.last().unwrap();
    let wrapped = Command::new("bash").arg("-c").arg(format!("printf '%s\\0' {wrap}")).output().unwrap();
    assert_eq!(nul_split(&wrapped.stdout)[1..], ["sweep".to_string(), "merge".into(), out_text.into()]);
    std::fs::remove_dir_all(&dir).unwrap();
}

#[test]
fn bad_array_shapes_and_time_limits_are_refused_before_any_work() {
    let dir = scratch("sbatch", "refused");
    let out = dir.join("out");
    for (flag, value, allowed) in [
        ("--array-size", "0", "at least 1"),
        ("--cpus-per-task", "0", "at least 1"),
        ("--time", "1h", "minutes:seconds"),
        ("--time", "01:00:00\n#SBATCH --mem=1T", "days-hours"),
        ("--time", "", "hours:minutes:seconds"),
    ] {
        let args = ["sweep", SWEEP, "--sbatch", "--out", out.to_str().unwrap(), flag, value];
        let run = tendon_within(&args, Duration::from_secs(60));
        let stderr = String::from_utf8_lossy(&run.stderr);
        assert_eq!(run.status.code(), Some(2), "{flag} {value:?}: {stderr}");
        assert_eq!(stderr.trim_end().lines().count(), 1, "{stderr}");
        assert!(stderr.starts_with(&format!("tendon: {flag}: ")) && stderr.contains(allowed), "{stderr}");
        assert!(run.stdout.is_empty() && !Path::new(&out).exists(), "{flag} {value:?}");
    }
    std::fs::remove_dir_all(&dir).unwrap();
}

/// The job script leaves the threads to the command, which reads SLURM_CPUS_PER_TASK itself: a bad
/// value inside a job is refused in one line naming that variable (the script once passed it on as
/// `--jobs`, and the message named the flag), exit 2, before any scene runs.
#[test]
fn a_bad_cpu_count_inside_a_job_is_named_as_the_environment_variable() {
    let dir = scratch("sbatch", "cpus");
    let out = dir.join("out");
    let run = tendon_within(&["sweep", SWEEP, "--sbatch", "--out", out.to_str().unwrap()], Duration::from_secs(60));
    assert!(run.status.success(), "{}", String::from_utf8_lossy(&run.stderr));
    let script = String::from_utf8(run.stdout).unwrap();
    assert!(!script.contains("--jobs"), "{script}");
    let file = dir.join("job.sh");
    std::fs::write(&file, &script).unwrap();
    // sbatch (the merge the first task queues) is a stub that does nothing.
    let stubs = dir.join("stubs");
    std::fs::create_dir_all(&stubs).unwrap();
    std::fs::write(stubs.join("sbatch"), "#!/bin/sh\n").unwrap();
    use std::os::unix::fs::PermissionsExt;
    std::fs::set_permissions(stubs.join("sbatch"), std::fs::Permissions::from_mode(0o755)).unwrap();
    let path = format!("{}:{}", stubs.display(), std::env::var("PATH").unwrap_or_default());
    let task = crate::common::output_within(
        Command::new("bash")
            .arg(&file)
            .env("PATH", path)
            .env("SLURM_ARRAY_TASK_ID", "1")
            .env("SLURM_ARRAY_TASK_MIN", "1")
            .env("SLURM_ARRAY_TASK_COUNT", "3")
            .env("SLURM_ARRAY_JOB_ID", "7")
            .env("SLURM_CPUS_PER_TASK", "four"),
        Duration::from_secs(60),
    );
    let stderr = String::from_utf8_lossy(&task.stderr);
    assert_eq!(task.status.code(), Some(2), "{stderr}");
    assert_eq!(stderr.trim_end().lines().count(), 1, "{stderr}");
    assert!(
        stderr.starts_with("tendon: the environment variable SLURM_CPUS_PER_TASK: \"four\" is not allowed"),
        "{stderr}"
    );
    assert!(!out.join("results").exists() && !out.join("shards").exists(), "a scene ran");
    std::fs::remove_dir_all(&dir).unwrap();
}
