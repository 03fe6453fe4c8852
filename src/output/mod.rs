//! What a run writes: derived quantities (only those asked for), CSV tables and run.json.

mod atomic;
mod folder;
mod laws;
mod sampler;
pub mod table;
mod write;

pub use atomic::{remove_dead_leftovers, write_atomic, write_atomic_unsynced};
pub use folder::ResultSet;
pub use laws::{write_laws, LAWS_COLUMNS};
pub use sampler::{Sampler, StepExtremes, STEP_COLUMNS};
pub use table::Table;
pub use write::{
    advice, content_hash, failure_line, fnv1a, scene_content, write_results, write_results_with, WriteError,
};
