//! SLURM job arrays: a sweep's shards, from `--shard K/N` or from the array task's environment, and
//! the job script that runs them and merges their tables in a dependent job.

use std::path::Path;

/// The K-th (1-based) of N deterministic parts of a sweep.
#[derive(Debug, Clone, Copy, PartialEq, Eq, serde::Serialize, serde::Deserialize)]
pub struct Shard {
    pub k: usize,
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
    pub executable: &'a Path,
    pub sweep: &'a Path,
    pub out: &'a Path,
    pub array_size: usize,
    pub time: &'a str,
    pub cpus_per_task: usize,
    pub name: &'a str,
}

/// Single-quote a path for the shell.
fn quoted(p: &Path) -> String {
    format!("'{}'", p.display().to_string().replace('\'', r"'\''"))
}

/// An `sbatch` script: an array of `array_size` tasks, each running its shard of the sweep into the
/// output folder, the first also submitting the merge as a job that starts when the array has ended
/// (however its tasks ended, so the merge reports what is missing).
pub fn sbatch_script(o: &ScriptOptions) -> String {
    let (exe, sweep, out) = (quoted(o.executable), quoted(o.sweep), quoted(o.out));
    let logs = o.out.join("slurm");
    format!(
        r#"#!/bin/bash
# A tendon sweep as a SLURM job array: {name}, {array} shards.
# Submit with: sbatch THIS_FILE     (tendon {version})
#SBATCH --job-name=tendon-{name}
#SBATCH --array=1-{array}
#SBATCH --time={time}
#SBATCH --cpus-per-task={cpus}
#SBATCH --output={logs}/task-%A_%a.out
set -euo pipefail
TENDON={exe}
SWEEP={sweep}
OUT={out}
# The first task queues the merge, to start once every task of this array has ended.
if [ "$SLURM_ARRAY_TASK_ID" = "$SLURM_ARRAY_TASK_MIN" ]; then
  sbatch --job-name=tendon-{name}-merge --dependency=afterany:"$SLURM_ARRAY_JOB_ID" --time={time} \
    --output={logs}/merge-%j.out --wrap "$(printf '%q ' "$TENDON" sweep merge "$OUT")"
fi
# The shard comes from SLURM_ARRAY_TASK_ID and SLURM_ARRAY_TASK_COUNT.
exec "$TENDON" sweep "$SWEEP" --out "$OUT" --jobs "${{SLURM_CPUS_PER_TASK:-1}}"
"#,
        name = o.name,
        array = o.array_size,
        version = env!("CARGO_PKG_VERSION"),
        time = o.time,
        cpus = o.cpus_per_task,
        logs = logs.display(),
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
