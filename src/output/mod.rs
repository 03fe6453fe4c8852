//! What a run writes: derived quantities (only those asked for), CSV tables and run.json.

mod folder;
mod laws;
mod report;
mod write;

pub use folder::ResultSet;
pub use laws::{write_laws, LAWS_COLUMNS};
pub use report::model_report;
pub use write::{content_hash, fnv1a, scene_content, write_results, write_results_with, WriteError};
