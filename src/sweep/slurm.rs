//! SLURM job arrays: a sweep's shards, from `--shard K/N` or from the array task's environment, and
//! the job script that runs them and merges their tables in a dependent job.

use std::path::Path;

/// The K-th (1-based) of N deterministic parts of a sweep.
#[derive(Debug, Clone, Copy, PartialEq, Eq, serde::Serialize, serde::Deserialize)]
pub struct Shard {
    /// This shard, 0-based.
    pub k: usize,
    /// Shards in all.
    pub n: usize,
}

impl std::str::FromStr for Shard {
    type Err = String;

    fn from_str(s: &str) -> Result<Self, String> {
        let bad = || format!("\"{s}\" is not allowed: must be K/N with 1 <= K <= N, e.g. 2/8");
        let (k, n) = s.split_once('/').ok_or_else(bad)?;
        let (k, n): (usize, usize) = (k.trim().parse().map_err(|_| bad())?, n.trim().parse().map_err(|_| bad())?);
        if k == 0 || k > n {
            return Err(bad());
        }
        Ok(Shard { k, n })
    }
}

impl std::fmt::Display for Shard {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        write!(f, "{}/{}", self.k, self.n)
    }
}

impl Shard {
    /// Whether the scene at `position` (among the sweep's distinct scenes, in index order) is this
    /// shard's: round robin, so every shard gets the same number of scenes to within one and a share
    /// of every region of the parameter space (the costly corners are spread over the shards).
    pub fn owns(&self, position: usize) -> bool {
        position % self.n == self.k - 1
    }

    /// The shard of a SLURM array task: task ids from `SLURM_ARRAY_TASK_MIN` (default 0) in steps of
    /// one, `SLURM_ARRAY_TASK_COUNT` of them (or MAX - MIN + 1). `None` outside an array task.
    pub fn from_env(var: impl Fn(&str) -> Option<String>) -> Result<Option<Shard>, String> {
        let Some(id) = var("SLURM_ARRAY_TASK_ID") else { return Ok(None) };
        let number = |name: &str| -> Result<Option<usize>, String> {
            var(name)
                .map(|v| v.trim().parse().map_err(|_| format!("{name} = \"{v}\" is not a task number")))
                .transpose()
        };
        let id = number("SLURM_ARRAY_TASK_ID")?.ok_or_else(|| format!("SLURM_ARRAY_TASK_ID = \"{id}\""))?;
        let min = number("SLURM_ARRAY_TASK_MIN")?.unwrap_or(0);
        let n = match (number("SLURM_ARRAY_TASK_COUNT")?, number("SLURM_ARRAY_TASK_MAX")?) {
            (Some(count), _) => count,
            (None, Some(max)) if max >= min => max - min + 1,
            _ => return Err("SLURM_ARRAY_TASK_ID is set but neither SLURM_ARRAY_TASK_COUNT nor SLURM_ARRAY_TASK_MAX: give --shard K/N".into()),
        };
        if id < min || id - min >= n {
            return Err(format!(
                "SLURM_ARRAY_TASK_ID = {id} is outside the array {min}..{}: use a contiguous array, or give --shard K/N",
                min + n - 1
            ));
        }
        Ok(Some(Shard { k: id - min + 1, n }))
    }
}

/// What the job script needs: absolute paths and the array's shape.
pub struct ScriptOptions<'a> {
    /// The `tendon` executable the jobs run.
    pub executable: &'a Path,
    /// The sweep file.
    pub sweep: &'a Path,
    /// The output folder.
    pub out: &'a Path,
    /// Array tasks (shards).
    pub array_size: usize,
    /// Each task's time limit.
    pub time: &'a str,
    /// Each task's cores.
    pub cpus_per_task: usize,
    /// The job's name.
    pub name: &'a str,
}

/// `text` single-quoted for the shell: every byte arrives as it is (spaces, quotes, `$`, backticks,
/// newlines), a single quote as `'\''`.
pub fn shell_quoted(text: &str) -> String {
    format!("'{}'", text.replace('\'', r"'\''"))
}

fn quoted(p: &Path) -> String {
    shell_quoted(&p.display().to_string())
}

/// A path sbatch reads literally in an `#SBATCH` line: no whitespace, quotes, `%`, backslash or
/// newline (sbatch splits and unquotes directives itself, and a newline would end the line).
fn plain_for_directive(p: &Path) -> bool {
    p.to_str().is_some_and(|s| s.chars().all(|c| c.is_ascii_alphanumeric() || "/._+,:@=-~".contains(c)))
}

/// A job name fit for an `#SBATCH` line: other characters become `_`.
fn job_name(name: &str) -> String {
    name.chars().map(|c| if c.is_ascii_alphanumeric() || "._-".contains(c) { c } else { '_' }).collect()
}

/// Check a SLURM time limit (`man sbatch`, `--time`): "minutes", "minutes:seconds",
/// "hours:minutes:seconds", "days-hours", "days-hours:minutes" or "days-hours:minutes:seconds",
/// each field digits.
pub fn check_time(time: &str) -> Result<(), String> {
    let digits = |f: &str| !f.is_empty() && f.len() <= 9 && f.bytes().all(|b| b.is_ascii_digit());
    let ok = match time.split_once('-') {
        Some((days, rest)) => digits(days) && (1..=3).contains(&rest.split(':').count()) && rest.split(':').all(digits),
        None => (1..=3).contains(&time.split(':').count()) && time.split(':').all(digits),
    };
    if ok {
        Ok(())
    } else {
        Err(format!(
            "--time: \"{}\" is not allowed: give a SLURM time limit, minutes, minutes:seconds, \
             hours:minutes:seconds, days-hours, days-hours:minutes or days-hours:minutes:seconds (e.g. 01:30:00)",
            time.escape_debug()
        ))
    }
}

/// An `sbatch` script: an array of `array_size` tasks, each running its shard of the sweep into the
/// output folder, the first also submitting the merge as a job that starts when the array has ended
/// (however its tasks ended, so the merge reports what is missing). Every path is quoted for the
/// shell; the tasks' log path goes in an `#SBATCH` line only when sbatch reads it literally, else
/// each task sends its output there itself. `time` must have passed [`check_time`].
pub fn sbatch_script(o: &ScriptOptions) -> String {
    let (exe, sweep, out) = (quoted(o.executable), quoted(o.sweep), quoted(o.out));
    let logs = o.out.join("slurm");
    let name = job_name(o.name);
    let (directive, redirect) = if plain_for_directive(&logs) {
        (format!("#SBATCH --output={}/task-%A_%a.out\n", logs.display()), String::new())
    } else {
        (
            String::new(),
            "# The output folder's path cannot be written in an #SBATCH line: each task sends its output there.\n\
             exec >>\"$OUT/slurm/task-${SLURM_ARRAY_JOB_ID}_${SLURM_ARRAY_TASK_ID}.out\" 2>&1\n"
                .to_string(),
        )
    };
    // sbatch reads `%` in --output as a pattern: `%%` is a literal one.
    let merge_log = shell_quoted(&format!("{}/merge-%j.out", logs.display().to_string().replace('%', "%%")));
    format!(
        r#"#!/bin/bash
# A tendon sweep as a SLURM job array: {name}, {array} shards.
# Submit with: sbatch THIS_FILE     (tendon {version})
#SBATCH --job-name=tendon-{name}
#SBATCH --array=1-{array}
#SBATCH --time={time}
#SBATCH --cpus-per-task={cpus}
{directive}set -euo pipefail
TENDON={exe}
SWEEP={sweep}
OUT={out}
{redirect}# The first task queues the merge, to start once every task of this array has ended.
if [ "$SLURM_ARRAY_TASK_ID" = "$SLURM_ARRAY_TASK_MIN" ]; then
  sbatch --job-name=tendon-{name}-merge --dependency=afterany:"$SLURM_ARRAY_JOB_ID" --time={time}     --output={merge_log} --wrap "$(printf '%q ' "$TENDON" sweep merge "$OUT")"
fi
# The shard comes from SLURM_ARRAY_TASK_ID and SLURM_ARRAY_TASK_COUNT, the threads from SLURM_CPUS_PER_TASK.
exec "$TENDON" sweep "$SWEEP" --out "$OUT"
"#,
        array = o.array_size,
        version = env!("CARGO_PKG_VERSION"),
        time = o.time,
        cpus = o.cpus_per_task,
    )
}

#[cfg(test)]
mod tests {
    use super::*;
    use std::collections::HashMap;

    #[test]
    fn shards_parse_and_split_the_scenes_round_robin_into_balanced_disjoint_parts() {
        assert_eq!("2/8".parse::<Shard>(), Ok(Shard { k: 2, n: 8 }));
        for bad in ["0/3", "4/3", "1", "a/b", "1/0"] {
            assert!(bad.parse::<Shard>().is_err(), "{bad}");
        }
        let n = 4;
        let mut owners = vec![0; 10];
        let mut sizes = vec![0; n];
        for k in 1..=n {
            for (p, owner) in owners.iter_mut().enumerate() {
                if (Shard { k, n }).owns(p) {
                    *owner += 1;
                    sizes[k - 1] += 1;
                }
            }
        }
        assert!(owners.iter().all(|&o| o == 1), "{owners:?}");
        assert_eq!(sizes, vec![3, 3, 2, 2]);
    }

    #[test]
    fn time_limits_follow_sbatch_formats() {
        for good in ["0", "30", "30:00", "01:30:00", "2-0", "2-12", "2-12:30", "2-12:30:00"] {
            assert_eq!(check_time(good), Ok(()), "{good}");
        }
        for bad in ["", "1h", "1:2:3:4", "-1", "1-", "1-2:3:4:5", "01:00:00\n#SBATCH --x", "1 0", "1:", "infinite"] {
            let message = check_time(bad).unwrap_err();
            assert!(message.starts_with("--time: ") && !message.contains('\n'), "{message}");
        }
    }

    #[test]
    fn quoted_strings_reach_bash_intact() {
        let hostile = "a b 'c' \"d\" $HOME `id` $(id) \\ \n e\t%";
        let out = std::process::Command::new("bash")
            .args(["-c", &format!("printf '%s' {}", shell_quoted(hostile))])
            .output()
            .expect("bash runs");
        assert_eq!(String::from_utf8_lossy(&out.stdout), hostile);
        assert_eq!(job_name("lhs 1000\n#x"), "lhs_1000__x");
    }

    #[test]
    fn the_shard_comes_from_the_array_task_environment() {
        let env = |pairs: &[(&str, &str)]| {
            let map: HashMap<String, String> = pairs.iter().map(|(a, b)| (a.to_string(), b.to_string())).collect();
            Shard::from_env(move |k| map.get(k).cloned())
        };
        assert_eq!(env(&[]), Ok(None));
        let task = [("SLURM_ARRAY_TASK_ID", "3"), ("SLURM_ARRAY_TASK_MIN", "1"), ("SLURM_ARRAY_TASK_COUNT", "4")];
        assert_eq!(env(&task), Ok(Some(Shard { k: 3, n: 4 })));
        let by_max = [("SLURM_ARRAY_TASK_ID", "0"), ("SLURM_ARRAY_TASK_MIN", "0"), ("SLURM_ARRAY_TASK_MAX", "9")];
        assert_eq!(env(&by_max), Ok(Some(Shard { k: 1, n: 10 })));
        assert!(env(&[("SLURM_ARRAY_TASK_ID", "2")]).is_err());
        let outside = [("SLURM_ARRAY_TASK_ID", "7"), ("SLURM_ARRAY_TASK_MIN", "1"), ("SLURM_ARRAY_TASK_COUNT", "4")];
        assert!(env(&outside).unwrap_err().contains("outside"));
    }
}
