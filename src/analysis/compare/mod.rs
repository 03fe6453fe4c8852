//! Compare two CSV result files, to validate another integrator (or another
//! program: MATLAB, Python) against a reference run.
//!
//! Files have a header row. `t` is always a key column; `Z` is one too when
//! present (fields and probe files), absent in averages files. Every other
//! column is a quantity (`phi`, `stress`, `R_c`, `s_avg`, ...). Because the
//! files may come from other programs, column order, whitespace around header
//! names and extra columns in the other file do not matter: the quantities
//! of the reference (or those requested) are compared.
//!
//! The other file is evaluated at the reference file's `(t, Z)` points,
//! linearly in `Z` within a time and linearly in `t` between the two
//! bracketing times, so the two runs need not share output times or meshes.
//! Reference points outside the other file's `t` or `Z` range are never
//! extrapolated.
//!
//! A comparison never passes what it did not compare: reference points or
//! quantities the other file lacks fail it unless a partial comparison is
//! allowed (they are listed either way), and a value that is not finite
//! (NaN, inf) in a compared column of either file always fails it.

mod error;
mod interpolate;
mod read;
mod report;
#[cfg(test)]
mod tests;

pub use error::CompareError;
pub use interpolate::resample;
pub use read::KeyedTable;
pub use report::format_report;

use interpolate::OtherIndex;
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
    /// Largest acceptable `max_abs` in any column.
    pub tol: Option<f64>,
    /// Reference points and quantities the other file lacks are listed but
    /// do not fail the comparison.
    pub allow_partial: bool,
}

/// Error of one quantity, other minus reference, over the compared points.
#[derive(Debug, Clone, PartialEq)]
pub struct ColumnError {
    /// The quantity's column name.
    pub column: String,
    /// `max |other - reference|`; infinite where either value is not finite,
    /// so a blown-up run never passes.
    pub max_abs: f64,
    /// `max_abs / max |reference|` over the column: a relative error that does
    /// not blow up where the reference passes through zero (0 when both are 0,
    /// infinite when only the reference is identically 0).
    pub max_rel: f64,
    /// Root mean square of `other - reference` (reported as "RMS").
    pub l2: f64,
    /// Reference point where `max_abs` occurs (the first one on ties).
    pub at_t: f64,
    /// Its Z, for a table with a Z column.
    pub at_z: Option<f64>,
    /// The reference's value there.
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
    /// The other input's name.
    pub other: String,
    /// One entry per compared quantity, in the reference file's column order
    /// (or the requested order).
    pub columns: Vec<ColumnError>,
    /// Reference points at which the other file was evaluated.
    pub points: usize,
    /// Reference points not compared: outside the other file's `t` or `Z` range, or in its gaps.
    pub skipped: usize,
    /// Reference times with skipped points outside the other file's range, and how many points
    /// each, in time order.
    pub missing_times: Vec<(f64, usize)>,
    /// Skipped points inside the other file's `t` and `Z` range, where its rows at the bracketing
    /// times do not reach their `Z`: per reference time, in time order.
    pub in_gaps: Vec<Gap>,
    /// Quantities of the reference (or requested) that the other file lacks.
    pub missing_columns: Vec<String>,
    /// Compared columns, of either file, holding a value that is not finite.
    pub non_finite: Vec<NonFinite>,
    /// The tolerance from [`CompareOptions`], shown in the report.
    pub tol: Option<f64>,
    /// Whether missing points and quantities are allowed ([`CompareOptions::allow_partial`]).
    pub allow_partial: bool,
}

/// Reference points of one time that fall in a gap of the other file.
#[derive(Debug, Clone, PartialEq)]
pub struct Gap {
    /// The reference time.
    pub t: f64,
    /// The smallest and largest `Z` of those points.
    pub z: (f64, f64),
    /// How many points.
    pub points: usize,
}

/// The first value that is not finite in a compared column.
#[derive(Debug, Clone, PartialEq)]
pub struct NonFinite {
    /// The file it is in.
    pub file: String,
    /// The column.
    pub column: String,
    /// The line of the first such value.
    pub line: u64,
    /// Its time.
    pub t: f64,
    /// Its Z, for a table with a Z column.
    pub z: Option<f64>,
    /// The value.
    pub value: f64,
    /// How many values of the column are not finite.
    pub count: usize,
}

impl fmt::Display for NonFinite {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        write!(f, "{}, line {}, column `{}`: {} at t = {}", self.file, self.line, self.column, self.value, self.t)?;
        if let Some(z) = self.z {
            write!(f, ", Z = {z}")?;
        }
        if self.count > 1 {
            write!(f, " ({} values of the column are not finite)", self.count)?;
        }
        Ok(())
    }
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
    pub fn within(&self, tol: f64) -> bool {
        self.columns.iter().all(|c| c.max_abs <= tol)
    }

    /// What the other file lacks: its missing reference points (with their
    /// times, the first few) and quantities, one line each.
    pub fn gaps(&self) -> Vec<String> {
        /// Times listed before the rest are only counted.
        const SHOWN: usize = 8;
        let mut gaps = Vec::new();
        let total = self.skipped + self.points;
        let in_gaps: usize = self.in_gaps.iter().map(|g| g.points).sum();
        let outside = self.skipped - in_gaps;
        let points = |n: usize| format!("{n} point{}", if n == 1 { "" } else { "s" });
        if outside > 0 {
            let mut times: Vec<String> = self
                .missing_times
                .iter()
                .take(SHOWN)
                .map(|&(t, n)| format!("{} ({})", report::general(t), points(n)))
                .collect();
            if self.missing_times.len() > SHOWN {
                times.push(format!("and {} more times", self.missing_times.len() - SHOWN));
            }
            gaps.push(format!(
                "{} of {} reference points are missing from {} (outside its t or Z range): t = {}",
                outside,
                total,
                self.other,
                times.join(", ")
            ));
        }
        if in_gaps > 0 {
            let mut at: Vec<String> = self
                .in_gaps
                .iter()
                .take(SHOWN)
                .map(|g| {
                    let z = if g.z.0 == g.z.1 {
                        format!("Z = {}", report::general(g.z.0))
                    } else {
                        format!("Z in [{}, {}]", report::general(g.z.0), report::general(g.z.1))
                    };
                    format!("t = {}, {z} ({})", report::general(g.t), points(g.points))
                })
                .collect();
            if self.in_gaps.len() > SHOWN {
                at.push(format!("and {} more times", self.in_gaps.len() - SHOWN));
            }
            gaps.push(format!(
                "{in_gaps} of {total} reference points fall in gaps of {} (inside its t and Z range, \
                 but its rows at the nearest times do not reach that Z): {}",
                self.other,
                at.join("; ")
            ));
        }
        if !self.missing_columns.is_empty() {
            let names: Vec<String> = self.missing_columns.iter().map(|c| format!("`{c}`")).collect();
            gaps.push(format!("{} lacks the reference's column {}", self.other, names.join(", ")));
        }
        gaps
    }

    /// Why the comparison fails, one line each; empty when it passes: every
    /// compared value finite, nothing missing (unless allowed), every column
    /// within the tolerance (when one is given).
    pub fn failures(&self) -> Vec<String> {
        let mut failures: Vec<String> = self.non_finite.iter().map(|n| format!("not finite: {n}")).collect();
        if !self.allow_partial {
            failures.extend(self.gaps());
        }
        if let Some(tol) = self.tol {
            // max_abs is never NaN (a non-finite value makes it infinite).
            let over = self.columns.iter().filter(|c| c.max_abs > tol).count();
            if over > 0 {
                failures.push(format!(
                    "{over} of {} columns have max abs > tol {}",
                    self.columns.len(),
                    report::scientific(tol, 3)
                ));
            }
        }
        failures
    }

    /// No failure: see [`Comparison::failures`].
    pub fn passes(&self) -> bool {
        self.failures().is_empty()
    }
}

/// `a > b`, with infinity and NaN above everything.
fn exceeds(a: f64, b: f64) -> bool {
    let rank = |x: f64| if x.is_nan() { f64::INFINITY } else { x };
    rank(a) > rank(b)
}

fn is_key(name: &str) -> bool {
    name == TIME_COLUMN || name == Z_COLUMN
}

/// Read both files and compare them: see [`compare_tables`].
pub fn compare_files(reference: &Path, other: &Path, opts: &CompareOptions) -> Result<Comparison, CompareError> {
    let reference = KeyedTable::from_path(reference)?;
    let other = KeyedTable::from_path(other)?;
    compare_tables(&reference, &other, opts)
}

/// Evaluate `other` at each `(t, Z)` point of `reference` and collect the
/// error of each compared quantity.
pub fn compare_tables(
    reference: &KeyedTable,
    other: &KeyedTable,
    opts: &CompareOptions,
) -> Result<Comparison, CompareError> {
    if let Some(tol) = opts.tol.filter(|tol| !(tol.is_finite() && *tol >= 0.0)) {
        return Err(CompareError::InvalidOptions(format!("tolerance must be a finite number >= 0, got {tol}")));
    }
    match (reference.has_z(), other.has_z()) {
        (true, false) => {
            return Err(CompareError::ZColumnMismatch {
                with_z: reference.source().to_string(),
                without_z: other.source().to_string(),
            })
        }
        (false, true) => {
            return Err(CompareError::ZColumnMismatch {
                with_z: other.source().to_string(),
                without_z: reference.source().to_string(),
            })
        }
        _ => {}
    }
    for table in [reference, other] {
        table.unique_keys()?;
    }
    let (names, missing_columns) = column_selection(reference, other, opts)?;
    let mut quantities = Vec::with_capacity(names.len());
    let mut non_finite = Vec::new();
    for name in &names {
        quantities.push((reference.quantity(name)?, other.quantity(name)?));
        non_finite.extend([reference, other].iter().filter_map(|table| table.non_finite(name)));
    }

    let index = OtherIndex::new(other);
    let reference_t = reference.key(TIME_COLUMN).unwrap_or(&[]);
    let reference_z = reference.key(Z_COLUMN);
    let mut stats = vec![Accumulator::default(); names.len()];
    let (mut points, mut skipped) = (0, 0);
    let mut missing_times: Vec<(f64, usize)> = Vec::new();
    let mut in_gaps: Vec<Gap> = Vec::new();
    for (row, &t) in reference_t.iter().enumerate() {
        let z = reference_z.map(|zs| zs[row]);
        let Some(stencil) = index.stencil(t, z) else {
            skipped += 1;
            if index.covers(t, z) {
                let z = z.unwrap_or(0.0);
                match in_gaps.iter_mut().find(|gap| gap.t == t) {
                    Some(gap) => {
                        gap.z = (gap.z.0.min(z), gap.z.1.max(z));
                        gap.points += 1;
                    }
                    None => in_gaps.push(Gap { t, z: (z, z), points: 1 }),
                }
                continue;
            }
            match missing_times.iter_mut().find(|(time, _)| *time == t) {
                Some((_, n)) => *n += 1,
                None => missing_times.push((t, 1)),
            }
            continue;
        };
        points += 1;
        for (acc, (reference_values, other_values)) in stats.iter_mut().zip(&quantities) {
            acc.add(row, reference_values[row], stencil.apply(other_values));
        }
    }
    if points == 0 {
        return Err(CompareError::NoOverlap {
            reference: reference.source().to_string(),
            other: other.source().to_string(),
            skipped,
        });
    }
    let columns = names
        .into_iter()
        .zip(stats)
        .map(|(column, acc)| acc.finish(column, reference_t, reference_z, points))
        .collect();
    Ok(Comparison {
        reference: reference.source().to_string(),
        other: other.source().to_string(),
        columns,
        points,
        skipped,
        missing_times: {
            missing_times.sort_by(|a, b| a.0.total_cmp(&b.0));
            missing_times
        },
        in_gaps: {
            in_gaps.sort_by(|a, b| a.t.total_cmp(&b.t));
            in_gaps
        },
        missing_columns,
        non_finite,
        tol: opts.tol,
        allow_partial: opts.allow_partial,
    })
}

/// The quantities to compare (the requested ones, or every quantity of the
/// reference that the other file has), and those the other file lacks.
fn column_selection(
    reference: &KeyedTable,
    other: &KeyedTable,
    opts: &CompareOptions,
) -> Result<(Vec<String>, Vec<String>), CompareError> {
    let mut wanted: Vec<String> = Vec::new();
    match &opts.columns {
        None => {
            for name in reference.columns().iter().map(String::as_str) {
                let quantity = !is_key(name) && reference.column(name).is_some() && !reference.is_text(name);
                if quantity && !wanted.iter().any(|n| n == name) {
                    wanted.push(name.to_string());
                }
            }
        }
        Some(requested) => {
            for name in requested.iter().map(|n| n.trim()).filter(|n| !n.is_empty()) {
                if is_key(name) {
                    return Err(CompareError::InvalidOptions(format!(
                        "`{name}` is a key column, not a quantity to compare"
                    )));
                }
                if reference.column(name).is_none() {
                    return Err(CompareError::MissingColumn {
                        column: name.to_string(),
                        file: reference.source().to_string(),
                    });
                }
                if !wanted.iter().any(|n| n == name) {
                    wanted.push(name.to_string());
                }
            }
            if wanted.is_empty() {
                return Err(CompareError::InvalidOptions("the column list is empty".to_string()));
            }
        }
    }
    let (names, missing): (Vec<String>, Vec<String>) =
        wanted.into_iter().partition(|name| other.column(name).is_some());
    if names.is_empty() {
        return Err(match (&opts.columns, missing.first()) {
            (Some(_), Some(column)) => {
                CompareError::MissingColumn { column: column.clone(), file: other.source().to_string() }
            }
            _ => CompareError::NoCommonColumns {
                reference: reference.source().to_string(),
                other: other.source().to_string(),
            },
        });
    }
    Ok((names, missing))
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
        let error = if reference.is_finite() && other.is_finite() { (other - reference).abs() } else { f64::INFINITY };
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
