//! Compare two CSV result files, to validate another integrator (or another
//! program: MATLAB, Python) against a reference run.
//!
//! Files have a header row. `t` is always a key column; `Z` is one too when
//! present (fields and probe files), absent in averages files. Every other
//! column is a quantity (`phi`, `stress`, `R_c`, `s_avg`, ...). Because the
//! files may come from other programs, column order, whitespace around header
//! names and columns present in only one file do not matter: the quantities
//! present in both (or those requested) are compared.
//!
//! The other file is evaluated at the reference file's `(t, Z)` points,
//! linearly in `Z` within a time and linearly in `t` between the two
//! bracketing times, so the two runs need not share output times or meshes.
//! Reference points outside the other file's `t` or `Z` range are skipped and
//! counted, never extrapolated.

mod interpolate;
mod read;
mod report;
#[cfg(test)]
mod tests;

pub use interpolate::resample;
pub use read::Table;
pub use report::format_report;

use interpolate::OtherIndex;
use std::error::Error;
use std::fmt;
use std::path::Path;

/// Name of the time key column.
pub const TIME_COLUMN: &str = "t";
/// Name of the (Lagrangian) position key column, present in fields files.
pub const Z_COLUMN: &str = "Z";

/// Keys closer than this, relative to the larger of the two keys and the
/// other file's span of that key, count as the same time or position: output
/// times written by different programs differ in the last bits.
pub const KEY_MATCH_REL: f64 = 1e-12;

/// What to compare and the pass/fail threshold.
#[derive(Debug, Clone, Default, PartialEq)]
pub struct CompareOptions {
    /// Quantities to compare; `None` compares every quantity in both files
    /// (columns of text, with no numeric cell, are left out).
    pub columns: Option<Vec<String>>,
    /// Largest acceptable `max_abs` in any column; only reported here (the
    /// caller decides the exit status with [`Comparison::passes`]).
    pub tol: Option<f64>,
}

/// Error of one quantity, other minus reference, over the compared points.
#[derive(Debug, Clone, PartialEq)]
pub struct ColumnError {
    pub column: String,
    /// `max |other - reference|`; infinite where only one value is NaN, or an
    /// infinity meets anything but the same infinity, so a blown-up run never
    /// passes (NaN in both at the same point counts as agreement).
    pub max_abs: f64,
    /// `max_abs / max |reference|` over the column: a relative error that does
    /// not blow up where the reference passes through zero (0 when both are 0,
    /// infinite when only the reference is identically 0).
    pub max_rel: f64,
    /// Root mean square of `other - reference` (reported as "RMS").
    pub l2: f64,
    /// Reference point where `max_abs` occurs (the first one on ties).
    pub at_t: f64,
    pub at_z: Option<f64>,
    pub reference_value: f64,
    /// The other file's (interpolated) value there.
    pub other_value: f64,
    /// Number of points compared.
    pub points: usize,
}

/// Result of comparing two tables.
#[derive(Debug, Clone, PartialEq)]
pub struct Comparison {
    /// Names of the two inputs (file paths), for the report.
    pub reference: String,
    pub other: String,
    /// One entry per compared quantity, in the reference file's column order
    /// (or the requested order).
    pub columns: Vec<ColumnError>,
    /// Reference points at which the other file was evaluated.
    pub points: usize,
    /// Reference points outside the other file's `t` or `Z` range.
    pub skipped: usize,
    /// The tolerance from [`CompareOptions`], shown in the report.
    pub tol: Option<f64>,
}

impl Comparison {
    /// The column with the largest `max_abs` (non-finite counts as largest).
    pub fn worst(&self) -> Option<&ColumnError> {
        self.columns.iter().reduce(|a, b| if exceeds(b.max_abs, a.max_abs) { b } else { a })
    }

    /// Largest `max_abs` over all columns (NaN never occurs: see [`ColumnError::max_abs`]).
    pub fn max_abs(&self) -> f64 {
        self.worst().map_or(0.0, |c| c.max_abs)
    }

    /// True when every column's `max_abs` is at most `tol`.
    pub fn passes(&self, tol: f64) -> bool {
        self.columns.iter().all(|c| c.max_abs <= tol)
    }
}

/// `a > b`, with infinity and NaN above everything.
fn exceeds(a: f64, b: f64) -> bool {
    let rank = |x: f64| if x.is_nan() { f64::INFINITY } else { x };
    rank(a) > rank(b)
}

/// Why a comparison could not be made.
#[derive(Debug)]
pub enum CompareError {
    /// The file could not be opened or read.
    Unreadable { file: String, source: std::io::Error },
    /// Not valid CSV, or a row does not fit the header.
    Malformed { file: String, line: Option<u64>, message: String },
    /// The header has no `t` column.
    MissingTimeColumn { file: String, found: Vec<String> },
    /// A requested quantity is not in one of the files.
    MissingColumn { column: String, file: String },
    /// A compared or key column appears twice in the header.
    DuplicateColumn { column: String, file: String },
    /// A compared or key cell is not a number (keys must also be finite).
    NonNumeric { file: String, line: u64, column: String, value: String },
    /// One file has a `Z` column and the other does not.
    ZColumnMismatch { with_z: String, without_z: String },
    /// No quantity is present in both files.
    NoCommonColumns { reference: String, other: String },
    /// Every reference point is outside the other file's range.
    NoOverlap { reference: String, other: String, skipped: usize },
    /// Unusable options (bad tolerance, empty column list, a key column requested).
    InvalidOptions(String),
}

impl fmt::Display for CompareError {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match self {
            Self::Unreadable { file, source } => write!(f, "cannot read {file}: {source}"),
            Self::Malformed { file, line: Some(line), message } => write!(f, "{file}, line {line}: {message}"),
            Self::Malformed { file, line: None, message } => write!(f, "{file}: {message}"),
            Self::MissingTimeColumn { file, found } if found.is_empty() => {
                write!(f, "{file}: no header row with a `{TIME_COLUMN}` column")
            }
            Self::MissingTimeColumn { file, found } => {
                write!(f, "{file}: no `{TIME_COLUMN}` column in the header (columns: {})", found.join(", "))
            }
            Self::MissingColumn { column, file } => {
                write!(f, "column `{column}` is not in {file}")
            }
            Self::DuplicateColumn { column, file } => {
                write!(f, "{file}: column `{column}` appears more than once")
            }
            Self::NonNumeric { file, line, column, value } => write!(
                f,
                "{file}, line {line}, column `{column}`: `{value}` is not a {}",
                if is_key(column) { "finite number" } else { "number" }
            ),
            Self::ZColumnMismatch { with_z, without_z } => write!(
                f,
                "{with_z} has a `{Z_COLUMN}` column but {without_z} does not: \
                 compare fields with fields and averages with averages"
            ),
            Self::NoCommonColumns { reference, other } => {
                write!(f, "{reference} and {other} have no numeric quantity column in common")
            }
            Self::NoOverlap { reference, skipped: 0, .. } => write!(f, "{reference} has no data rows to compare"),
            Self::NoOverlap { reference, other, skipped } => write!(
                f,
                "no point of {reference} lies within the t/Z range of {other} \
                 ({skipped} points skipped)"
            ),
            Self::InvalidOptions(message) => write!(f, "invalid options: {message}"),
        }
    }
}

impl Error for CompareError {
    fn source(&self) -> Option<&(dyn Error + 'static)> {
        match self {
            Self::Unreadable { source, .. } => Some(source),
            _ => None,
        }
    }
}

fn is_key(name: &str) -> bool {
    name == TIME_COLUMN || name == Z_COLUMN
}

/// Read both files and compare them: see [`compare_tables`].
pub fn compare_files(reference: &Path, other: &Path, opts: &CompareOptions) -> Result<Comparison, CompareError> {
    let reference = Table::from_path(reference)?;
    let other = Table::from_path(other)?;
    compare_tables(&reference, &other, opts)
}

/// Evaluate `other` at each `(t, Z)` point of `reference` and collect the
/// error of each compared quantity.
pub fn compare_tables(reference: &Table, other: &Table, opts: &CompareOptions) -> Result<Comparison, CompareError> {
    if let Some(tol) = opts.tol.filter(|tol| !(tol.is_finite() && *tol >= 0.0)) {
        return Err(CompareError::InvalidOptions(format!("tolerance must be a finite number >= 0, got {tol}")));
    }
    match (reference.has_z(), other.has_z()) {
        (true, false) => {
            return Err(CompareError::ZColumnMismatch {
                with_z: reference.source.clone(),
                without_z: other.source.clone(),
            })
        }
        (false, true) => {
            return Err(CompareError::ZColumnMismatch {
                with_z: other.source.clone(),
                without_z: reference.source.clone(),
            })
        }
        _ => {}
    }
    let names = column_selection(reference, other, opts)?;
    let mut quantities = Vec::with_capacity(names.len());
    for name in &names {
        quantities.push((reference.quantity(name)?, other.quantity(name)?));
    }

    let index = OtherIndex::new(other);
    let reference_t = reference.key(TIME_COLUMN).unwrap_or(&[]);
    let reference_z = reference.key(Z_COLUMN);
    let mut stats = vec![Accumulator::default(); names.len()];
    let (mut points, mut skipped) = (0, 0);
    for (row, &t) in reference_t.iter().enumerate() {
        let z = reference_z.map(|zs| zs[row]);
        let Some(stencil) = index.stencil(t, z) else {
            skipped += 1;
            continue;
        };
        points += 1;
        for (acc, (reference_values, other_values)) in stats.iter_mut().zip(&quantities) {
            acc.add(row, reference_values[row], stencil.apply(other_values));
        }
    }
    if points == 0 {
        return Err(CompareError::NoOverlap {
            reference: reference.source.clone(),
            other: other.source.clone(),
            skipped,
        });
    }
    let columns = names
        .into_iter()
        .zip(stats)
        .map(|(column, acc)| acc.finish(column, reference_t, reference_z, points))
        .collect();
    Ok(Comparison {
        reference: reference.source.clone(),
        other: other.source.clone(),
        columns,
        points,
        skipped,
        tol: opts.tol,
    })
}

/// The requested quantities, or all quantities present in both tables.
fn column_selection(reference: &Table, other: &Table, opts: &CompareOptions) -> Result<Vec<String>, CompareError> {
    let Some(requested) = &opts.columns else {
        let common: Vec<String> = reference
            .column_names()
            .filter(|name| {
                let quantity = |table: &Table| table.find(name).is_some_and(|c| !c.is_text());
                !is_key(name) && quantity(reference) && quantity(other)
            })
            .fold(Vec::new(), |mut names, name| {
                if !names.iter().any(|n: &String| n == name) {
                    names.push(name.to_string());
                }
                names
            });
        if common.is_empty() {
            return Err(CompareError::NoCommonColumns {
                reference: reference.source.clone(),
                other: other.source.clone(),
            });
        }
        return Ok(common);
    };
    let mut names: Vec<String> = Vec::new();
    for name in requested.iter().map(|n| n.trim()).filter(|n| !n.is_empty()) {
        if is_key(name) {
            return Err(CompareError::InvalidOptions(format!("`{name}` is a key column, not a quantity to compare")));
        }
        for table in [reference, other] {
            if table.find(name).is_none() {
                return Err(CompareError::MissingColumn { column: name.to_string(), file: table.source.clone() });
            }
        }
        if !names.iter().any(|n| n == name) {
            names.push(name.to_string());
        }
    }
    if names.is_empty() {
        return Err(CompareError::InvalidOptions("the column list is empty".to_string()));
    }
    Ok(names)
}

/// Running error statistics of one quantity.
#[derive(Debug, Clone)]
struct Accumulator {
    max_abs: f64,
    at_row: usize,
    reference_value: f64,
    other_value: f64,
    sum_squares: f64,
    max_reference: f64,
}

impl Default for Accumulator {
    fn default() -> Self {
        Accumulator {
            // Below any error, so the first point sets the location.
            max_abs: -1.0,
            at_row: 0,
            reference_value: f64::NAN,
            other_value: f64::NAN,
            sum_squares: 0.0,
            max_reference: 0.0,
        }
    }
}

impl Accumulator {
    fn add(&mut self, row: usize, reference: f64, other: f64) {
        // Both undefined (NaN) at the same point counts as agreement.
        let error = if reference == other || (reference.is_nan() && other.is_nan()) {
            0.0
        } else if reference.is_finite() && other.is_finite() {
            (other - reference).abs()
        } else {
            f64::INFINITY
        };
        if error > self.max_abs {
            self.max_abs = error;
            self.at_row = row;
            self.reference_value = reference;
            self.other_value = other;
        }
        self.sum_squares += error * error;
        if reference.abs() > self.max_reference {
            self.max_reference = reference.abs();
        }
    }

    fn finish(self, column: String, t: &[f64], z: Option<&[f64]>, points: usize) -> ColumnError {
        let max_rel = if self.max_abs == 0.0 {
            0.0
        } else if self.max_abs.is_infinite() || self.max_reference == 0.0 {
            f64::INFINITY
        } else {
            self.max_abs / self.max_reference
        };
        ColumnError {
            column,
            max_abs: self.max_abs,
            max_rel,
            l2: (self.sum_squares / points as f64).sqrt(),
            at_t: t[self.at_row],
            at_z: z.map(|z| z[self.at_row]),
            reference_value: self.reference_value,
            other_value: self.other_value,
            points,
        }
    }
}
