//! Parameter sweeps: many scenes from one base scenario, reduced to metrics, on all cores
//! ([`run::run`]) or as the shards of a SLURM job array ([`slurm`], [`merge`]).
//!
//! `spec` reads and expands the sweep file, `metrics` says what each scene must compute and reduces
//! its results, `run` executes scenes (resumably, keyed by each scene's content) and writes the
//! tables, `slurm` maps a sweep onto a job array.

pub mod figure;
mod file;
pub mod metrics;
pub mod run;
pub mod slurm;
pub mod spec;
mod tables;

pub use metrics::{Integral, Metric, MetricKind};
pub use run::{run, Options, Report, Row, Summary};
pub use slurm::{sbatch_script, Shard};
pub use spec::{read, Planned, Sweep};
pub use tables::merge;

/// A sweep file that cannot be run: the file, the key (a path or a section), the scene when it is
/// one scene's values that fail, and what is wrong.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
#[error("{file}{}: {message}", place(.key, *.scene))]
pub struct SweepError {
    /// The sweep file, or the base scenario.
    pub file: String,
    /// The key.
    pub key: String,
    /// The expanded scene it concerns, if one.
    pub scene: Option<usize>,
    /// What is wrong and what is allowed.
    pub message: String,
}

/// The key and the scene of a [`SweepError`], each after ": " where there is one.
fn place(key: &str, scene: Option<usize>) -> String {
    let key = if key.is_empty() { String::new() } else { format!(": {key}") };
    key + &scene.map_or_else(String::new, |i| format!(": scene {i}"))
}

impl crate::exit::Classified for SweepError {
    fn class(&self) -> crate::exit::ErrorClass {
        crate::exit::ErrorClass::Input
    }
}
