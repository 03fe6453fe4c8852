//! Why a comparison could not be made, told with the file and what is allowed.

use super::{is_key, TIME_COLUMN, Z_COLUMN};

/// Why a comparison could not be made.
#[derive(Debug, thiserror::Error)]
pub enum CompareError {
    /// The file could not be opened or read.
    #[error("cannot read {file}: {source}")]
    Unreadable {
        /// The file.
        file: String,
        /// Why it cannot be read.
        source: std::io::Error,
    },
    /// Not valid CSV, or a row does not fit the header.
    #[error("{file}{}: {message}", line.map_or_else(String::new, |line| format!(", line {line}")))]
    Malformed {
        /// The file.
        file: String,
        /// The line, if the problem has one.
        line: Option<u64>,
        /// What is wrong.
        message: String,
    },
    /// The header has no `t` column.
    #[error(
        "{file}: {}",
        if found.is_empty() {
            format!("no header row with a `{TIME_COLUMN}` column")
        } else {
            format!("no `{TIME_COLUMN}` column in the header (columns: {})", found.join(", "))
        }
    )]
    MissingTimeColumn {
        /// The file.
        file: String,
        /// The columns it has.
        found: Vec<String>,
    },
    /// A requested quantity is not in one of the files.
    #[error("column `{column}` is not in {file}")]
    MissingColumn {
        /// The column asked for.
        column: String,
        /// The file.
        file: String,
    },
    /// A compared or key column appears twice in the header.
    #[error("{file}: column `{column}` appears more than once")]
    DuplicateColumn {
        /// The column.
        column: String,
        /// The file.
        file: String,
    },
    /// A compared or key cell is not a number (keys must also be finite).
    #[error(
        "{file}, line {line}, column `{column}`: `{value}` is not a {}",
        if is_key(column) { "finite number" } else { "number" }
    )]
    NonNumeric {
        /// The file.
        file: String,
        /// The line.
        line: u64,
        /// The column.
        column: String,
        /// The text found.
        value: String,
    },
    /// Two rows of a file at the same key (`t`, or `t` and `Z`): which one counts is not known.
    #[error(
        "{file}, lines {first_line} and {second_line}: two rows at t = {t}{} (each key may appear once: remove one of them)",
        z.map_or_else(String::new, |z| format!(", Z = {z}"))
    )]
    DuplicateKey {
        /// The file.
        file: String,
        /// The first row's line.
        first_line: u64,
        /// The second row's line.
        second_line: u64,
        /// The time they share.
        t: f64,
        /// The Z they share, if any.
        z: Option<f64>,
    },
    /// One file has a `Z` column and the other does not.
    #[error(
        "{with_z} has a `{Z_COLUMN}` column but {without_z} does not: \
         compare fields with fields and averages with averages"
    )]
    ZColumnMismatch {
        /// The input with a Z column.
        with_z: String,
        /// The input without one.
        without_z: String,
    },
    /// No quantity is present in both files.
    #[error("{reference} and {other} have no numeric quantity column in common")]
    NoCommonColumns {
        /// The reference's name.
        reference: String,
        /// The other input's name.
        other: String,
    },
    /// Every reference point is outside the other file's range.
    #[error(
        "{}",
        if *skipped == 0 {
            format!("{reference} has no data rows to compare")
        } else {
            format!("no point of {reference} lies within the t/Z range of {other} ({skipped} points skipped)")
        }
    )]
    NoOverlap {
        /// The reference's name.
        reference: String,
        /// The other input's name.
        other: String,
        /// The reference points outside the other's range.
        skipped: usize,
    },
    /// Unusable options (bad tolerance, empty column list, a key column requested).
    #[error("invalid options: {0}")]
    InvalidOptions(String),
}

impl crate::exit::Classified for CompareError {
    fn class(&self) -> crate::exit::ErrorClass {
        crate::exit::ErrorClass::Input
    }
}
