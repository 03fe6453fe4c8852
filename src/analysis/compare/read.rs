//! Reading result tables: CSV from this tool or from other programs, or columns in memory.

use super::{CompareError, NonFinite, TIME_COLUMN, Z_COLUMN};
use std::fs::File;
use std::io::Read;
use std::path::Path;

/// First cell of a column that did not parse; reported only if the column is used.
#[derive(Debug, Clone, PartialEq)]
struct BadCell {
    line: u64,
    text: String,
}

#[derive(Debug, Clone, PartialEq)]
pub(super) struct Column {
    name: String,
    values: Vec<f64>,
    bad: Option<BadCell>,
    /// Cells that parsed: none (with a bad cell) marks a text column.
    numbers: usize,
}

impl Column {
    fn new(name: String, values: Vec<f64>) -> Column {
        let numbers = values.len();
        Column { name, values, bad: None, numbers }
    }

    /// A label or note column, never a quantity.
    pub(super) fn is_text(&self) -> bool {
        self.bad.is_some() && self.numbers == 0
    }
}

/// A results table keyed by `t` (and `Z` if present), held column-wise.
#[derive(Debug, Clone, PartialEq)]
pub struct Table {
    pub(super) source: String,
    columns: Vec<Column>,
    /// Source line of each row, for error messages.
    pub(super) lines: Vec<u64>,
}

impl Table {
    /// Table from in-memory columns (name, values); `source` names it in
    /// errors. Row `i` is reported as line `i + 2`, as if written as CSV.
    pub fn from_columns(source: &str, columns: Vec<(String, Vec<f64>)>) -> Result<Table, CompareError> {
        let rows = columns.first().map_or(0, |(_, v)| v.len());
        if let Some((name, values)) = columns.iter().find(|(_, v)| v.len() != rows) {
            return Err(CompareError::Malformed {
                file: source.to_string(),
                line: None,
                message: format!("column `{name}` has {} values, the first column {rows}", values.len()),
            });
        }
        let columns = columns.into_iter().map(|(name, values)| Column::new(name.trim().to_string(), values)).collect();
        let lines = (0..rows as u64).map(|i| i + 2).collect();
        Table::checked(source, columns, lines)
    }

    /// Read a CSV file.
    pub fn from_path(path: &Path) -> Result<Table, CompareError> {
        let file =
            File::open(path).map_err(|source| CompareError::Unreadable { file: path.display().to_string(), source })?;
        Table::read_csv(file, &path.display().to_string())
    }

    /// Read CSV text; `source` names it in errors.
    ///
    /// Tolerated: whitespace around names and values, a UTF-8 byte-order
    /// mark, blank lines, `#` comment lines, a header written as a comment
    /// (`# t,Z,phi`, as numpy's `savetxt` does) when no plain header follows,
    /// empty trailing columns, Fortran `D` exponents, `NaN`/`Inf`. A cell that
    /// is not a number is an error only if its column is compared.
    pub fn read_csv<R: Read>(mut reader: R, source: &str) -> Result<Table, CompareError> {
        // Held whole so that line numbers can be counted from byte offsets:
        // the csv crate's own line count skips blank lines and CRLF endings.
        let mut data = Vec::new();
        reader
            .read_to_end(&mut data)
            .map_err(|source_error| CompareError::Unreadable { file: source.to_string(), source: source_error })?;
        let body = data.strip_prefix(b"\xef\xbb\xbf").unwrap_or(&data);
        let mut line_of = LineCounter::new(body);
        let mut csv_reader =
            csv::ReaderBuilder::new().has_headers(false).flexible(true).trim(csv::Trim::All).from_reader(body);
        let mut header: Option<Vec<String>> = None;
        let mut commented_header: Option<Vec<String>> = None;
        let mut columns: Vec<Column> = Vec::new();
        let mut lines = Vec::new();
        for record in csv_reader.records() {
            let record = record.map_err(|e| csv_error(e, source, body))?;
            let line = line_of.at(record.position().map_or(0, csv::Position::byte));
            let fields: Vec<&str> = record.iter().collect();
            if fields.iter().all(|f| f.is_empty()) {
                continue;
            }
            if let Some(comment) = fields[0].strip_prefix('#') {
                if header.is_none() {
                    let mut names: Vec<String> = fields.iter().map(|f| f.to_string()).collect();
                    names[0] = comment.trim().to_string();
                    commented_header = Some(names);
                }
                continue;
            }
            if header.is_none() {
                let numeric = fields.iter().all(|f| f.is_empty() || parse_number(f).is_some());
                let (names, is_data) = match commented_header.take() {
                    Some(names) if numeric => (names, true),
                    _ => (fields.iter().map(|f| f.to_string()).collect(), false),
                };
                columns = empty_columns(&names);
                header = Some(names);
                if !is_data {
                    continue;
                }
            }
            let names = header.as_deref().unwrap_or(&[]);
            push_row(&mut columns, names, &fields, line, source)?;
            lines.push(line);
        }
        if header.is_none() {
            return Err(CompareError::MissingTimeColumn { file: source.to_string(), found: Vec::new() });
        }
        Table::checked(source, columns, lines)
    }

    /// Validate the key columns: `t` must exist, keys must be finite numbers.
    fn checked(source: &str, columns: Vec<Column>, lines: Vec<u64>) -> Result<Table, CompareError> {
        let table = Table { source: source.to_string(), columns, lines };
        if table.find(TIME_COLUMN).is_none() {
            return Err(CompareError::MissingTimeColumn {
                file: table.source.clone(),
                found: table.column_names().map(str::to_string).collect(),
            });
        }
        for key in [TIME_COLUMN, Z_COLUMN] {
            let Some(column) = table.find(key) else {
                continue;
            };
            table.unique(key)?;
            table.numeric(column)?;
            if let Some(row) = column.values.iter().position(|v| !v.is_finite()) {
                return Err(CompareError::NonNumeric {
                    file: table.source.clone(),
                    line: table.lines[row],
                    column: key.to_string(),
                    value: column.values[row].to_string(),
                });
            }
        }
        Ok(table)
    }

    /// Name used for this table in errors and reports.
    pub fn source(&self) -> &str {
        &self.source
    }

    /// Column names in file order.
    pub fn column_names(&self) -> impl Iterator<Item = &str> {
        self.columns.iter().map(|c| c.name.as_str())
    }

    /// Values of a column, if present and entirely numeric.
    pub fn column(&self, name: &str) -> Option<&[f64]> {
        self.find(name).filter(|c| c.bad.is_none()).map(|c| c.values.as_slice())
    }

    /// Number of data rows.
    pub fn len(&self) -> usize {
        self.lines.len()
    }

    pub fn is_empty(&self) -> bool {
        self.lines.is_empty()
    }

    /// The first value of column `name` that is not finite, if any.
    pub(super) fn non_finite(&self, name: &str) -> Option<NonFinite> {
        let values = &self.find(name)?.values;
        let row = values.iter().position(|v| !v.is_finite())?;
        Some(NonFinite {
            file: self.source.clone(),
            column: name.to_string(),
            line: self.lines[row],
            t: self.key(TIME_COLUMN).map_or(f64::NAN, |t| t[row]),
            z: self.key(Z_COLUMN).map(|z| z[row]),
            value: values[row],
            count: values.iter().filter(|v| !v.is_finite()).count(),
        })
    }

    /// Whether this is a fields/probe table (keyed by `t` and `Z`).
    pub fn has_z(&self) -> bool {
        self.find(Z_COLUMN).is_some()
    }

    pub(super) fn find(&self, name: &str) -> Option<&Column> {
        self.columns.iter().find(|c| c.name == name)
    }

    fn unique(&self, name: &str) -> Result<(), CompareError> {
        if self.columns.iter().filter(|c| c.name == name).count() > 1 {
            return Err(CompareError::DuplicateColumn { column: name.to_string(), file: self.source.clone() });
        }
        Ok(())
    }

    fn numeric<'a>(&self, column: &'a Column) -> Result<&'a [f64], CompareError> {
        match &column.bad {
            Some(bad) => Err(CompareError::NonNumeric {
                file: self.source.clone(),
                line: bad.line,
                column: column.name.clone(),
                value: bad.text.clone(),
            }),
            None => Ok(&column.values),
        }
    }

    /// A compared column: present, not duplicated, numeric.
    pub(super) fn quantity(&self, name: &str) -> Result<&[f64], CompareError> {
        let column = self
            .find(name)
            .ok_or_else(|| CompareError::MissingColumn { column: name.to_string(), file: self.source.clone() })?;
        self.unique(name)?;
        self.numeric(column)
    }

    pub(super) fn key(&self, name: &str) -> Option<&[f64]> {
        self.find(name).map(|c| c.values.as_slice())
    }
}

/// One empty column per named header entry (unnamed ones are dropped).
fn empty_columns(names: &[String]) -> Vec<Column> {
    names.iter().filter(|n| !n.is_empty()).map(|n| Column::new(n.clone(), Vec::new())).collect()
}

/// Append one data row; unnamed (empty-header) columns are ignored.
fn push_row(
    columns: &mut [Column],
    names: &[String],
    fields: &[&str],
    line: u64,
    source: &str,
) -> Result<(), CompareError> {
    let malformed = |message: String| CompareError::Malformed { file: source.to_string(), line: Some(line), message };
    if fields.len() > names.len() && fields[names.len()..].iter().any(|f| !f.is_empty()) {
        return Err(malformed(format!("{} fields, but the header has {} columns", fields.len(), names.len())));
    }
    let mut column = columns.iter_mut();
    for (i, name) in names.iter().enumerate() {
        if name.is_empty() {
            continue;
        }
        let Some(column) = column.next() else {
            break;
        };
        let Some(text) = fields.get(i) else {
            return Err(malformed(format!(
                "{} fields, but the header has {} columns (`{name}` is missing)",
                fields.len(),
                names.len()
            )));
        };
        let value = match parse_number(text) {
            Some(value) => {
                column.numbers += 1;
                value
            }
            None => {
                if column.bad.is_none() {
                    column.bad = Some(BadCell { line, text: text.to_string() });
                }
                f64::NAN
            }
        };
        column.values.push(value);
    }
    Ok(())
}

/// A number as Rust, C, MATLAB or Python write it, or a Fortran `1.0D-03`.
fn parse_number(text: &str) -> Option<f64> {
    text.parse()
        .ok()
        .or_else(|| text.contains(['D', 'd']).then(|| text.replace(['D', 'd'], "e").parse().ok()).flatten())
}

fn csv_error(error: csv::Error, source: &str, data: &[u8]) -> CompareError {
    let line = error.position().map(|p| LineCounter::new(data).at(p.byte()));
    CompareError::Malformed { file: source.to_string(), line, message: error.to_string() }
}

/// 1-based line numbers of record starts, counted from byte offsets.
struct LineCounter<'a> {
    data: &'a [u8],
    /// Byte up to which newlines have been counted, and the line there.
    pos: usize,
    line: u64,
}

impl<'a> LineCounter<'a> {
    fn new(data: &'a [u8]) -> Self {
        LineCounter { data, pos: 0, line: 1 }
    }

    /// Line of the record starting at `byte` (offsets must not decrease).
    /// The csv crate may report a record as starting on the end of the
    /// previous line or on blank lines before it, so those are skipped.
    fn at(&mut self, byte: u64) -> u64 {
        let mut start = usize::try_from(byte).unwrap_or(usize::MAX).min(self.data.len());
        while matches!(self.data.get(start), Some(b'\r' | b'\n')) {
            start += 1;
        }
        if start >= self.pos {
            let newlines = self.data[self.pos..start].iter().filter(|&&b| b == b'\n').count();
            self.line += newlines as u64;
            self.pos = start;
        }
        self.line
    }
}
