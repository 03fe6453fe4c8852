//! An in-memory table of numbers with named columns, and its CSV form.

use super::write_atomic;
use std::path::Path;

/// Rows of f64 under named columns, stored row-major.
#[derive(Debug, Clone, PartialEq, Default)]
pub struct Table {
    pub columns: Vec<String>,
    data: Vec<f64>,
}

impl Table {
    pub fn new(columns: Vec<String>) -> Self {
        Self { columns, data: Vec::new() }
    }

    pub fn push_row(&mut self, row: &[f64]) {
        debug_assert_eq!(row.len(), self.columns.len());
        self.data.extend_from_slice(row);
    }

    pub fn len(&self) -> usize {
        if self.columns.is_empty() {
            0
        } else {
            self.data.len() / self.columns.len()
        }
    }

    pub fn is_empty(&self) -> bool {
        self.len() == 0
    }

    pub fn rows(&self) -> impl Iterator<Item = &[f64]> {
        self.data.chunks_exact(self.columns.len().max(1))
    }

    /// A column by name.
    pub fn column(&self, name: &str) -> Option<Vec<f64>> {
        let k = self.columns.iter().position(|c| c == name)?;
        Some(self.rows().map(|r| r[k]).collect())
    }

    /// Write as CSV with full precision (shortest round-trip form, so values read back exactly),
    /// atomically: into a temporary file beside `path`, then renamed over it.
    pub fn write_csv(&self, path: &Path) -> std::io::Result<()> {
        write_atomic(path, |w| {
            let mut csv = csv::Writer::from_writer(w);
            csv.write_record(&self.columns).map_err(csv_io)?;
            let mut buf = Vec::with_capacity(self.columns.len());
            for row in self.rows() {
                buf.clear();
                buf.extend(row.iter().map(|v| format!("{v:?}")));
                csv.write_record(&buf).map_err(csv_io)?;
            }
            csv.flush()
        })
    }
}

/// The I/O error under a CSV error, so that a full disk is still told as one (StorageFull, ...).
fn csv_io(e: csv::Error) -> std::io::Error {
    match e.into_kind() {
        csv::ErrorKind::Io(e) => e,
        other => std::io::Error::other(format!("{other:?}")),
    }
}
