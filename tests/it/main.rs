//! The integration tests, one test crate (linked once), a module per suite; each module's doc says
//! what it checks against what.

mod architecture;
mod bad_input;
mod bench;
mod breaking;
mod cli;
mod common;
mod compare;
mod content_identity;
mod crosscheck;
mod cyclic_aliasing;
mod displacement;
mod docs;
mod edges;
mod flags;
mod gallery;
mod heterogeneous;
mod independent;
mod kernels;
mod paper;
mod physics;
mod plot;
mod protocol;
mod recruitment;
mod result_sets;
mod sbatch;
mod scenario_props;
mod sensitivity;
mod slurm;
mod sparse;
mod stress;
mod stress_laws_only;
mod sweep;
mod sweep_props;
mod verification;
mod wall_value;
