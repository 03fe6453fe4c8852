//! What a run writes: derived quantities (only those asked for), CSV tables and run.json.

mod folder;
mod laws;
mod report;
mod write;

pub use folder::{drawn, record_drawn, Durability, ResultSet, DRAWN};
pub use laws::{tabulate_laws, write_laws, LawRows, LAWS_COLUMNS};
pub use report::model_report;
pub use write::{
    content_hash, fnv1a, planned_files, run_record, scene_content, write_results, write_results_with, WriteError,
};
