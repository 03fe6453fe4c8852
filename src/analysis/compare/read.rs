//! The tables a comparison reads: [`Table`]s checked to be keyed by `t` (and `Z` if present).

use super::{CompareError, NonFinite, KEY_MATCH_REL, TIME_COLUMN, Z_COLUMN};
use crate::table::Table;
use crate::table::{ColumnError, Empty, ReadError};
use std::ops::Deref;
use std::path::Path;

/// A results table whose key columns are sound: `t` exists, and `t` and `Z` (if present) are
/// unique, numeric and finite. Every other column is read as it is ([`Table`]).
#[derive(Debug, Clone, PartialEq)]
pub struct KeyedTable(Table);

impl Deref for KeyedTable {
    type Target = Table;
    fn deref(&self) -> &Table {
        &self.0
    }
}

impl From<ReadError> for CompareError {
    fn from(e: ReadError) -> Self {
        match e {
            ReadError::Unreadable { file, source } => CompareError::Unreadable { file, source },
            ReadError::Malformed { file, line, message } => CompareError::Malformed { file, line, message },
        }
    }
}

impl KeyedTable {
    /// Table from in-memory columns (name, values); `source` names it in errors. Row `i` is
    /// reported as line `i + 2`, as if written as CSV.
    pub fn from_columns(source: &str, columns: Vec<(String, Vec<f64>)>) -> Result<KeyedTable, CompareError> {
        KeyedTable::new(Table::from_columns(source, columns)?)
    }

    /// Read a CSV file ([`Table::read_csv`] says what it tolerates).
    pub fn from_path(path: &Path) -> Result<KeyedTable, CompareError> {
        KeyedTable::new(Table::from_path(path, &[])?)
    }

    /// Read CSV text; `source` names it in errors.
    pub fn read_csv<R: std::io::Read>(reader: R, source: &str) -> Result<KeyedTable, CompareError> {
        KeyedTable::new(Table::read_csv(reader, source, &[])?)
    }

    /// Check the key columns of `table`.
    pub fn new(table: Table) -> Result<KeyedTable, CompareError> {
        if table.column(TIME_COLUMN).is_none() {
            return Err(CompareError::MissingTimeColumn {
                file: table.source().to_string(),
                found: table.columns().to_vec(),
            });
        }
        let table = KeyedTable(table);
        for key in [TIME_COLUMN, Z_COLUMN] {
            let Some(values) = table.column(key) else {
                continue;
            };
            table.quantity(key)?;
            if let Some(row) = values.iter().position(|v| !v.is_finite()) {
                return Err(CompareError::NonNumeric {
                    file: table.source().to_string(),
                    line: table.line(row),
                    column: key.to_string(),
                    value: values[row].to_string(),
                });
            }
        }
        Ok(table)
    }

    /// The first value of column `name` that is not finite, if any.
    pub(super) fn non_finite(&self, name: &str) -> Option<NonFinite> {
        let values = self.column(name)?;
        let row = values.iter().position(|v| !v.is_finite())?;
        Some(NonFinite {
            file: self.source().to_string(),
            column: name.to_string(),
            line: self.line(row),
            t: self.key(TIME_COLUMN).map_or(f64::NAN, |t| t[row]),
            z: self.key(Z_COLUMN).map(|z| z[row]),
            value: values[row],
            count: values.iter().filter(|v| !v.is_finite()).count(),
        })
    }

    /// Refuse two rows at the same key (`t`, and `Z` when the table has it): keys that match as
    /// the comparison matches them (within [`KEY_MATCH_REL`] of the larger key and the column's
    /// span), so that no row silently hides another. The error names the first such pair.
    pub(super) fn unique_keys(&self) -> Result<(), CompareError> {
        let t = self.key(TIME_COLUMN).unwrap_or(&[]);
        let z = self.key(Z_COLUMN);
        let span = |v: &[f64]| {
            let (lo, hi) = v.iter().fold((f64::INFINITY, f64::NEG_INFINITY), |(lo, hi), &x| (lo.min(x), hi.max(x)));
            if lo <= hi {
                hi - lo
            } else {
                0.0
            }
        };
        let same = |a: f64, b: f64, span: f64| (a - b).abs() <= KEY_MATCH_REL * a.abs().max(b.abs()).max(span);
        let (t_span, z_span) = (span(t), z.map_or(0.0, span));
        let mut order: Vec<usize> = (0..t.len()).collect();
        order.sort_by(|&a, &b| t[a].total_cmp(&t[b]).then(a.cmp(&b)));
        // Runs of matching times, each then checked for matching positions.
        let mut start = 0;
        let mut duplicate: Option<(usize, usize)> = None;
        while start < order.len() {
            let mut end = start + 1;
            while end < order.len() && same(t[order[end - 1]], t[order[end]], t_span) {
                end += 1;
            }
            let mut run = order[start..end].to_vec();
            let pair = match z {
                None => (run.len() > 1).then(|| (run[0], run[1])),
                Some(z) => {
                    run.sort_by(|&a, &b| z[a].total_cmp(&z[b]).then(a.cmp(&b)));
                    run.windows(2).find(|w| same(z[w[0]], z[w[1]], z_span)).map(|w| (w[0], w[1]))
                }
            };
            if let Some((a, b)) = pair {
                let pair = (a.min(b), a.max(b));
                if duplicate.is_none_or(|d| pair.1 < d.1) {
                    duplicate = Some(pair);
                }
            }
            start = end;
        }
        match duplicate {
            None => Ok(()),
            Some((first, second)) => Err(CompareError::DuplicateKey {
                file: self.source().to_string(),
                first_line: self.line(first),
                second_line: self.line(second),
                t: t[first],
                z: z.map(|z| z[first]),
            }),
        }
    }

    /// Whether this is a fields/probe table (keyed by `t` and `Z`).
    pub fn has_z(&self) -> bool {
        self.column(Z_COLUMN).is_some()
    }

    /// A compared column: present, not duplicated, every cell a number.
    pub(super) fn quantity(&self, name: &str) -> Result<&[f64], CompareError> {
        let file = || self.source().to_string();
        self.numbers(name, Empty::IsError).map_err(|e| match e {
            ColumnError::Missing { column } => CompareError::MissingColumn { column, file: file() },
            ColumnError::Duplicate { column } => CompareError::DuplicateColumn { column, file: file() },
            ColumnError::NotANumber { column, cell } => {
                CompareError::NonNumeric { file: file(), line: cell.line, column, value: cell.text }
            }
        })
    }

    pub(super) fn key(&self, name: &str) -> Option<&[f64]> {
        self.column(name)
    }
}
