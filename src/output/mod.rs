//! What a run writes: derived quantities (only those asked for), CSV tables and run.json.

mod laws;
mod sampler;
mod table;
mod write;

pub use laws::{write_laws, LAWS_COLUMNS};
pub use sampler::{Sampler, StepExtremes, STEP_COLUMNS};
pub use table::{write_atomic, Table};
pub use write::{advice, claim_folder, write_results, write_results_with, WriteError};
