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

use std::error::Error;
use std::fmt;
use std::fs::File;
use std::io::Read;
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

/// First cell of a column that did not parse; reported only if the column is used.
#[derive(Debug, Clone, PartialEq)]
struct BadCell {
    line: u64,
    text: String,
}

#[derive(Debug, Clone, PartialEq)]
struct Column {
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
    fn is_text(&self) -> bool {
        self.bad.is_some() && self.numbers == 0
    }
}

/// A results table keyed by `t` (and `Z` if present), held column-wise.
#[derive(Debug, Clone, PartialEq)]
pub struct Table {
    source: String,
    columns: Vec<Column>,
    /// Source line of each row, for error messages.
    lines: Vec<u64>,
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

    /// Whether this is a fields/probe table (keyed by `t` and `Z`).
    pub fn has_z(&self) -> bool {
        self.find(Z_COLUMN).is_some()
    }

    fn find(&self, name: &str) -> Option<&Column> {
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
    fn quantity(&self, name: &str) -> Result<&[f64], CompareError> {
        let column = self
            .find(name)
            .ok_or_else(|| CompareError::MissingColumn { column: name.to_string(), file: self.source.clone() })?;
        self.unique(name)?;
        self.numeric(column)
    }

    fn key(&self, name: &str) -> Option<&[f64]> {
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

/// The other table's `column` evaluated at the points (t, Z) by the same interpolation as
/// [`compare_tables`]; `None` where a point lies outside the other table's range.
pub fn resample(other: &Table, t: &[f64], z: Option<&[f64]>, column: &str) -> Result<Vec<Option<f64>>, CompareError> {
    let values = other.quantity(column)?;
    let index = OtherIndex::new(other);
    Ok(t.iter()
        .enumerate()
        .map(|(row, &t)| index.stencil(t, z.map(|zs| zs[row])).map(|stencil| stencil.apply(values)))
        .collect())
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

/// Rows of the other table at one output time, sorted by `Z`.
#[derive(Debug)]
struct TimeSlice {
    t: f64,
    z: Vec<f64>,
    rows: Vec<usize>,
}

/// The other table arranged for interpolation.
#[derive(Debug)]
struct OtherIndex {
    slices: Vec<TimeSlice>,
    has_z: bool,
    t_span: f64,
}

impl OtherIndex {
    /// Sort rows by `(t, Z)`; repeated `(t, Z)` rows (a restarted run writing
    /// a time twice) keep the one written last.
    fn new(table: &Table) -> OtherIndex {
        let t = table.key(TIME_COLUMN).unwrap_or(&[]);
        let z = table.key(Z_COLUMN);
        let z_of = |row: usize| z.map_or(0.0, |z| z[row]);
        let mut order: Vec<usize> = (0..t.len()).collect();
        // Stable: equal keys stay in file order, so the last is the latest.
        order.sort_by(|&a, &b| t[a].total_cmp(&t[b]).then(z_of(a).total_cmp(&z_of(b))));
        let mut slices: Vec<TimeSlice> = Vec::new();
        for row in order {
            let slice = match slices.last_mut() {
                Some(slice) if slice.t == t[row] => slice,
                _ => {
                    slices.push(TimeSlice { t: t[row], z: Vec::new(), rows: Vec::new() });
                    let last = slices.len() - 1;
                    &mut slices[last]
                }
            };
            match (slice.z.last(), slice.rows.last_mut()) {
                (Some(&last_z), Some(last_row)) if last_z == z_of(row) => *last_row = row,
                _ => {
                    slice.z.push(z_of(row));
                    slice.rows.push(row);
                }
            }
        }
        let t_span = match (slices.first(), slices.last()) {
            (Some(first), Some(last)) => last.t - first.t,
            _ => 0.0,
        };
        OtherIndex { slices, has_z: z.is_some(), t_span }
    }

    /// Rows and weights giving the other table's value at `(t, Z)`, or `None`
    /// outside its range.
    fn stencil(&self, t: f64, z: Option<f64>) -> Option<Stencil> {
        let mut stencil = Stencil::default();
        match locate(&self.slices, |s| s.t, t, self.t_span)? {
            Bracket::At(i) => self.add_slice(&mut stencil, i, z, 1.0)?,
            Bracket::Between(i, theta) => {
                self.add_slice(&mut stencil, i, z, 1.0 - theta)?;
                self.add_slice(&mut stencil, i + 1, z, theta)?;
            }
        }
        Some(stencil)
    }

    fn add_slice(&self, stencil: &mut Stencil, i: usize, z: Option<f64>, weight: f64) -> Option<()> {
        let slice = &self.slices[i];
        let z = match z {
            Some(z) if self.has_z => z,
            _ => {
                stencil.push(slice.rows[0], weight);
                return Some(());
            }
        };
        let span = slice.z[slice.z.len() - 1] - slice.z[0];
        match locate(&slice.z, |&z| z, z, span)? {
            Bracket::At(j) => stencil.push(slice.rows[j], weight),
            Bracket::Between(j, theta) => {
                stencil.push(slice.rows[j], weight * (1.0 - theta));
                stencil.push(slice.rows[j + 1], weight * theta);
            }
        }
        Some(())
    }
}

/// Where a key falls among sorted keys.
enum Bracket {
    /// Matches entry `i` (within [`KEY_MATCH_REL`]).
    At(usize),
    /// Strictly between entries `i` and `i + 1`, at fraction `theta`.
    Between(usize, f64),
}

fn locate<T>(items: &[T], key: impl Fn(&T) -> f64, x: f64, span: f64) -> Option<Bracket> {
    let after = items.partition_point(|item| key(item) < x);
    let same = |i: usize| {
        let k = key(&items[i]);
        (k - x).abs() <= KEY_MATCH_REL * k.abs().max(x.abs()).max(span)
    };
    let nearest = [after.checked_sub(1), Some(after)]
        .into_iter()
        .flatten()
        .filter(|&i| i < items.len() && same(i))
        .min_by(|&a, &b| (key(&items[a]) - x).abs().total_cmp(&(key(&items[b]) - x).abs()));
    if let Some(i) = nearest {
        return Some(Bracket::At(i));
    }
    if after == 0 || after == items.len() {
        return None;
    }
    let (lo, hi) = (key(&items[after - 1]), key(&items[after]));
    Some(Bracket::Between(after - 1, (x - lo) / (hi - lo)))
}

/// At most four (row, weight) pairs: bilinear interpolation.
#[derive(Debug, Default)]
struct Stencil {
    terms: [(usize, f64); 4],
    len: usize,
}

impl Stencil {
    fn push(&mut self, row: usize, weight: f64) {
        if let Some(term) = self.terms.get_mut(self.len) {
            *term = (row, weight);
            self.len += 1;
        }
    }

    fn apply(&self, values: &[f64]) -> f64 {
        self.terms[..self.len].iter().map(|&(row, weight)| weight * values[row]).sum()
    }
}

/// A readable, aligned table of the comparison, one line per quantity.
pub fn format_report(comparison: &Comparison) -> String {
    let mut out = String::new();
    out.push_str(&format!(
        "reference: {}\nother:     {}\ncompared at {} reference points",
        comparison.reference, comparison.other, comparison.points
    ));
    if comparison.skipped > 0 {
        out.push_str(&format!("; {} skipped (outside the other file's t or Z range)", comparison.skipped));
    }
    out.push('\n');
    out.push_str("error = other - reference; max rel = max abs / max |reference|; RMS over the points\n\n");

    let has_z = comparison.columns.iter().any(|c| c.at_z.is_some());
    let mut header = vec!["column", "max abs", "max rel", "RMS", "at t"];
    if has_z {
        header.push("at Z");
    }
    header.extend(["reference", "other"]);
    if comparison.tol.is_some() {
        header.push("verdict");
    }
    let mut rows: Vec<Vec<String>> = vec![header.iter().map(|h| h.to_string()).collect()];
    for c in &comparison.columns {
        let mut row = vec![
            c.column.clone(),
            scientific(c.max_abs, 3),
            scientific(c.max_rel, 3),
            scientific(c.l2, 3),
            general(c.at_t),
        ];
        if has_z {
            row.push(c.at_z.map_or_else(|| "-".to_string(), general));
        }
        row.push(scientific(c.reference_value, 6));
        row.push(scientific(c.other_value, 6));
        if let Some(tol) = comparison.tol {
            row.push(if c.max_abs <= tol { "ok" } else { "FAIL" }.to_string());
        }
        rows.push(row);
    }
    let widths: Vec<usize> =
        (0..rows[0].len()).map(|i| rows.iter().map(|r| r[i].chars().count()).max().unwrap_or(0)).collect();
    for row in &rows {
        let cells: Vec<String> = row
            .iter()
            .zip(&widths)
            .enumerate()
            .map(|(i, (cell, &width))| if i == 0 { format!("{cell:<width$}") } else { format!("{cell:>width$}") })
            .collect();
        out.push_str(&cells.join("  "));
        out.push('\n');
    }
    if let Some(tol) = comparison.tol {
        let failed = comparison.columns.iter().filter(|c| c.max_abs > tol).count();
        if failed == 0 {
            out.push_str(&format!("\nPASS: every max abs <= tol {}\n", scientific(tol, 3)));
        } else {
            out.push_str(&format!(
                "\nFAIL: {failed} of {} columns have max abs > tol {}\n",
                comparison.columns.len(),
                scientific(tol, 3)
            ));
        }
    }
    out
}

fn scientific(value: f64, digits: usize) -> String {
    format!("{value:.digits$e}")
}

/// Six significant digits, without an exponent for ordinary magnitudes.
fn general(value: f64) -> String {
    let rounded: f64 = format!("{value:.5e}").parse().unwrap_or(value);
    if rounded == 0.0 || (1e-4..1e6).contains(&rounded.abs()) {
        rounded.to_string()
    } else {
        format!("{rounded:e}")
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// Smooth test field with |f_ZZ| <= 4 and |f_tt| <= 2 for t >= 0, Z in [0, 1].
    fn smooth(t: f64, z: f64) -> f64 {
        (2.0 * z + 0.3).sin() * (-t).exp() + 0.5 * t * t * z
    }

    const F_ZZ_MAX: f64 = 4.0;
    const F_TT_MAX: f64 = 2.0;

    /// Grid `start + i * step` covering `[lo, hi]`.
    fn covering(start: f64, step: f64, hi: f64) -> Vec<f64> {
        let mut grid = Vec::new();
        let mut i = 0.0;
        loop {
            let x = start + i * step;
            grid.push(x);
            if x >= hi {
                return grid;
            }
            i += 1.0;
        }
    }

    /// A fields table `t, Z, phi` on the tensor grid.
    fn field_table(source: &str, ts: &[f64], zs: &[f64], f: impl Fn(f64, f64) -> f64) -> Table {
        let (mut t, mut z, mut phi) = (Vec::new(), Vec::new(), Vec::new());
        for &ti in ts {
            for &zj in zs {
                t.push(ti);
                z.push(zj);
                phi.push(f(ti, zj));
            }
        }
        Table::from_columns(source, vec![("t".into(), t), ("Z".into(), z), ("phi".into(), phi)]).expect("valid table")
    }

    /// Reference grid: t = i/10 (11 times), Z = j/20 (21 points), exact decimals.
    fn reference_grid() -> (Vec<f64>, Vec<f64>) {
        let ts = (0..=10).map(|i| f64::from(i) / 10.0).collect();
        let zs = (0..=20).map(|j| f64::from(j) / 20.0).collect();
        (ts, zs)
    }

    fn table_from_text(source: &str, text: &str) -> Result<Table, CompareError> {
        Table::read_csv(text.as_bytes(), source)
    }

    fn compare_text(reference: &str, other: &str, opts: &CompareOptions) -> Result<Comparison, CompareError> {
        compare_tables(&table_from_text("ref.csv", reference)?, &table_from_text("other.csv", other)?, opts)
    }

    fn only(comparison: &Comparison, column: &str) -> ColumnError {
        comparison.columns.iter().find(|c| c.column == column).cloned().expect("column compared")
    }

    #[test]
    fn planted_bump_is_found_with_its_size_and_place() {
        let (ts, zs) = reference_grid();
        let reference = field_table("ref", &ts, &zs, smooth);
        // Finer, offset grid in both t and Z, and a Gaussian bump of height
        // 1e-3 centred on the reference node (t, Z) = (0.6, 0.35).
        let (ht, hz) = (0.0031, 0.0029);
        let other_t = covering(-0.0017, ht, 1.0);
        let other_z = covering(-0.0011, hz, 1.0);
        let (t0, z0, width) = (0.6, 0.35, 0.01);
        let bump = |t: f64, z: f64| 1e-3 * (-((t - t0) / width).powi(2) - ((z - z0) / width).powi(2)).exp();
        let other = field_table("other", &other_t, &other_z, |t, z| smooth(t, z) + bump(t, z));
        let result = compare_tables(&reference, &other, &CompareOptions::default()).unwrap();
        let phi = only(&result, "phi");

        // Interpolation error of the smooth part and of the bump (peak
        // curvature 2e-3 / width^2 = 20 in each direction).
        let smooth_bound = ht * ht / 8.0 * F_TT_MAX + hz * hz / 8.0 * F_ZZ_MAX;
        let bump_bound = (ht * ht + hz * hz) / 8.0 * 20.0;
        assert!((phi.max_abs - 1e-3).abs() <= smooth_bound + bump_bound, "max_abs {:e}", phi.max_abs);
        assert_eq!(phi.at_t, 0.6);
        assert_eq!(phi.at_z, Some(0.35));
        assert_eq!(phi.reference_value, smooth(0.6, 0.35));
        assert!((phi.other_value - phi.reference_value - phi.max_abs).abs() < 1e-15);
        assert_eq!(phi.points, 11 * 21);
        assert_eq!(result.points, 11 * 21);
        assert_eq!(result.skipped, 0);
        let max_reference = ts.iter().flat_map(|&t| zs.iter().map(move |&z| smooth(t, z).abs())).fold(0.0, f64::max);
        assert!((phi.max_rel - phi.max_abs / max_reference).abs() < 1e-18);
        // One point carries the bump: RMS ~ 1e-3 / sqrt(231).
        let rms_bump = 1e-3 / (231.0_f64).sqrt();
        assert!((phi.l2 - rms_bump).abs() < smooth_bound + bump_bound, "RMS {:e}", phi.l2);
        assert!(!result.passes(1e-4));
        assert!(result.passes(1.1e-3));
    }

    /// Largest error when the smooth field alone is sampled with steps (ht, hz).
    fn interpolation_error(ht: f64, hz: f64) -> f64 {
        let (ts, zs) = reference_grid();
        let reference = field_table("ref", &ts, &zs, smooth);
        let other_t = covering(-0.37 * ht, ht, 1.0);
        let other_z = covering(-0.41 * hz, hz, 1.0);
        let other = field_table("other", &other_t, &other_z, smooth);
        compare_tables(&reference, &other, &CompareOptions::default()).unwrap().max_abs()
    }

    #[test]
    fn interpolation_alone_is_second_order() {
        let (ht, hz) = (0.0131, 0.0137);
        let coarse = interpolation_error(ht, hz);
        let bound = ht * ht / 8.0 * F_TT_MAX + hz * hz / 8.0 * F_ZZ_MAX;
        assert!(coarse <= bound, "error {coarse:e} above bound {bound:e}");
        assert!(coarse > bound / 50.0, "suspiciously exact: {coarse:e}");
        let fine = interpolation_error(ht / 2.0, hz / 2.0);
        assert!(fine <= bound / 4.0);
        let ratio = coarse / fine;
        assert!((2.5..6.5).contains(&ratio), "halving the steps gave ratio {ratio}");
    }

    #[test]
    fn identical_tables_agree_exactly() {
        let (ts, zs) = reference_grid();
        let a = field_table("a", &ts, &zs, smooth);
        let result = compare_tables(&a, &a.clone(), &CompareOptions::default()).unwrap();
        let phi = only(&result, "phi");
        assert_eq!((phi.max_abs, phi.max_rel, phi.l2), (0.0, 0.0, 0.0));
        assert!(result.passes(0.0));
    }

    #[test]
    fn averages_files_interpolate_in_time_only() {
        let reference_t: Vec<f64> = (0..=20).map(|i| f64::from(i) / 20.0).collect();
        let h = 0.013;
        let other_t = covering(-0.004, h, 1.0);
        let column = |ts: &[f64], f: fn(f64) -> f64| ts.iter().map(|&t| f(t)).collect::<Vec<_>>();
        let linear = |t: f64| 3.0 - 2.0 * t;
        let decay = |t: f64| (-t).exp();
        let reference = Table::from_columns(
            "ref",
            vec![
                ("t".into(), reference_t.clone()),
                ("s_avg".into(), column(&reference_t, linear)),
                ("R_c".into(), column(&reference_t, decay)),
            ],
        )
        .unwrap();
        let mut bumped = column(&other_t, decay);
        let k = other_t.iter().position(|&t| t > 0.5).unwrap();
        let other = Table::from_columns(
            "other",
            vec![
                ("t".into(), other_t.clone()),
                ("R_c".into(), bumped.clone()),
                ("s_avg".into(), column(&other_t, linear)),
            ],
        )
        .unwrap();
        let result = compare_tables(&reference, &other, &CompareOptions::default()).unwrap();
        assert!(!reference.has_z());
        let s_avg = only(&result, "s_avg");
        assert!(s_avg.max_abs < 1e-14, "linear data must be reproduced");
        assert_eq!(s_avg.at_z, None);
        let r_c = only(&result, "R_c");
        assert!(r_c.max_abs <= h * h / 8.0);
        // Column order follows the reference file.
        let names: Vec<&str> = result.columns.iter().map(|c| c.column.as_str()).collect();
        assert_eq!(names, ["s_avg", "R_c"]);

        // A spike on the other file's node just after t = 0.5, seen by the
        // reference point t = 0.5 through the interpolation weight.
        bumped[k] += 1e-3;
        let other = Table::from_columns("other", vec![("t".into(), other_t.clone()), ("R_c".into(), bumped)]).unwrap();
        let opts = CompareOptions { columns: Some(vec!["R_c".into()]), tol: None };
        let r_c = only(&compare_tables(&reference, &other, &opts).unwrap(), "R_c");
        let weight = (0.5 - other_t[k - 1]) / (other_t[k] - other_t[k - 1]);
        assert_eq!(r_c.at_t, 0.5);
        assert!((r_c.max_abs - 1e-3 * weight).abs() <= h * h / 8.0);
    }

    const REFERENCE_CSV: &str = "t,Z,phi,stress\n\
        0,0,0.1,10\n0,1,0.2,20\n1,0,0.3,30\n1,1,0.4,40\n";

    #[test]
    fn column_order_and_header_whitespace_do_not_matter() {
        let other = " stress , phi ,Z,  t \n\
            40,0.4,1,1\n30,0.3,0,1\n20,0.2,1,0\n10,0.1,0,0\n";
        let result = compare_text(REFERENCE_CSV, other, &CompareOptions::default()).unwrap();
        let names: Vec<&str> = result.columns.iter().map(|c| c.column.as_str()).collect();
        assert_eq!(names, ["phi", "stress"]);
        assert_eq!(result.max_abs(), 0.0);
        assert_eq!(result.points, 4);
    }

    #[test]
    fn only_common_or_requested_columns_are_compared() {
        let reference = "t,Z,phi,extra_ref,stress\n0,0,0.1,7,10\n0,1,0.2,7,20\n";
        let other = "t,Z,R_c,stress,phi,label\n0,0,5,11,0.1,a\n0,1,5,20,0.2,b\n";
        let result = compare_text(reference, other, &CompareOptions::default()).unwrap();
        let names: Vec<&str> = result.columns.iter().map(|c| c.column.as_str()).collect();
        assert_eq!(names, ["phi", "stress"]);
        let stress = only(&result, "stress");
        assert_eq!(stress.max_abs, 1.0);
        assert_eq!((stress.at_t, stress.at_z), (0.0, Some(0.0)));
        assert_eq!(stress.max_rel, 1.0 / 20.0);

        let opts = CompareOptions { columns: Some(vec![" phi ".into(), "phi".into()]), tol: Some(0.0) };
        let result = compare_text(reference, other, &opts).unwrap();
        assert_eq!(result.columns.len(), 1);
        assert_eq!(result.columns[0].column, "phi");
        assert!(result.passes(0.0));
    }

    #[test]
    fn reference_points_outside_the_other_range_are_skipped() {
        let (ts, zs) = reference_grid();
        let reference = field_table("ref", &ts, &zs, smooth);
        // Other covers t in [0, 0.55] and Z in [0.1, 1]: inside are
        // t = 0..0.5 (6 times) times Z = 0.1..1 (19 points).
        let other_t = covering(0.0, 0.005, 0.55);
        let other_z = covering(0.1, 0.01, 1.0);
        let other = field_table("other", &other_t, &other_z, smooth);
        let result = compare_tables(&reference, &other, &CompareOptions::default()).unwrap();
        assert_eq!(result.points, 6 * 19);
        assert_eq!(result.skipped, 11 * 21 - 6 * 19);
        assert!(format_report(&result).contains(&format!("{} skipped", result.skipped)));
    }

    #[test]
    fn nearly_equal_times_count_as_the_same_time() {
        // 0.1 + 0.2 != 0.3 in binary, but it is the same output time:
        // without matching, the reference point would fall outside the range.
        let reference = format!("t,phi\n0,1\n{},2\n", 0.1 + 0.2);
        let other = "t,phi\n0,1\n0.3,2.5\n";
        let result = compare_text(&reference, other, &CompareOptions::default()).unwrap();
        assert_eq!(result.skipped, 0);
        assert_eq!(result.points, 2);
        assert_eq!(only(&result, "phi").max_abs, 0.5);
    }

    #[test]
    fn row_order_is_free_and_repeated_rows_keep_the_last() {
        // Other is shuffled and writes t = 1 twice (a restart): the later wins.
        let other = "t,Z,phi,stress\n1,1,9,9\n0,1,0.2,20\n1,0,0.3,30\n\
            0,0,0.1,10\n1,1,0.4,40\n";
        let result = compare_text(REFERENCE_CSV, other, &CompareOptions::default()).unwrap();
        assert_eq!(result.max_abs(), 0.0);
    }

    #[test]
    fn non_finite_values_fail_the_comparison() {
        let other = "t,Z,phi,stress\n0,0,0.1,10\n0,1,NaN,20\n1,0,0.3,30\n1,1,0.4,Inf\n";
        let result = compare_text(REFERENCE_CSV, other, &CompareOptions::default()).unwrap();
        let phi = only(&result, "phi");
        assert_eq!(phi.max_abs, f64::INFINITY);
        assert_eq!((phi.at_t, phi.at_z), (0.0, Some(1.0)));
        assert!(phi.other_value.is_nan());
        assert_eq!(only(&result, "stress").max_abs, f64::INFINITY);
        assert!(!result.passes(1e300));
        assert_eq!(result.worst().map(|c| c.column.as_str()), Some("phi"));
    }

    #[test]
    fn files_from_other_programs_are_read() {
        // numpy.savetxt header, comments, BOM, CRLF, blank lines, trailing
        // commas, Fortran exponents, a text column that is not compared.
        let numpy = "\u{feff}# t,Z,phi,stress\r\n0,0,1.0D-01,10\r\n\r\n0,1,0.2,20\r\n\
            # restart\r\n1,0,0.3,30\r\n1,1,0.4,40\r\n";
        let result = compare_text(REFERENCE_CSV, numpy, &CompareOptions::default()).unwrap();
        assert_eq!(result.max_abs(), 0.0);
        assert_eq!(result.columns.len(), 2);

        let matlab = "# written by a MATLAB script\nt,Z,phi,stress,note,\n\
            0,0,0.1,10,ok,\n0,1,0.2,20,ok,\n1,0,0.3,30,bad,\n1,1,0.4,40,ok,\n";
        let result = compare_text(REFERENCE_CSV, matlab, &CompareOptions::default()).unwrap();
        assert_eq!(result.max_abs(), 0.0);
    }

    #[test]
    fn compares_files_on_disk() {
        let dir = std::env::temp_dir().join(format!("tendon-compare-test-{}", std::process::id()));
        std::fs::create_dir_all(&dir).unwrap();
        let reference = dir.join("reference.csv");
        let other = dir.join("other.csv");
        std::fs::write(&reference, REFERENCE_CSV).unwrap();
        std::fs::write(&other, "Z,t,phi,stress\n0,0,0.1,10\n1,0,0.2,20\n0,1,0.3,30\n1,1,0.45,40\n").unwrap();
        let opts = CompareOptions { columns: None, tol: Some(0.01) };
        let result = compare_files(&reference, &other, &opts);
        let missing = compare_files(&dir.join("absent.csv"), &other, &opts);
        std::fs::remove_dir_all(&dir).unwrap();

        let result = result.unwrap();
        assert_eq!(result.reference, reference.display().to_string());
        let phi = only(&result, "phi");
        assert!((phi.max_abs - 0.05).abs() < 1e-15);
        assert_eq!((phi.at_t, phi.at_z), (1.0, Some(1.0)));
        assert!(!result.passes(0.01));
        let report = format_report(&result);
        assert!(report.contains("FAIL"));

        let error = missing.unwrap_err();
        assert!(matches!(error, CompareError::Unreadable { .. }));
        assert!(error.to_string().contains("absent.csv"), "{error}");
        assert!(error.source().is_some());
    }

    #[test]
    fn report_is_an_aligned_table() {
        let other = "t,Z,phi,stress\n0,0,0.1,10\n0,1,0.2,20.5\n1,0,0.3,30\n1,1,0.4003,40\n";
        let opts = CompareOptions { columns: None, tol: Some(1e-3) };
        let result = compare_text(REFERENCE_CSV, other, &opts).unwrap();
        let report = format_report(&result);
        for word in ["column", "max abs", "max rel", "RMS", "at t", "at Z", "reference", "other", "phi", "stress"] {
            assert!(report.contains(word), "missing {word}:\n{report}");
        }
        let table: Vec<&str> = report.lines().skip_while(|l| !l.starts_with("column")).take(3).collect();
        assert_eq!(table.len(), 3, "{report}");
        assert!(table.iter().all(|l| l.len() == table[0].len()), "{report}");
        assert!(table[1].starts_with("phi ") && table[1].ends_with("ok"), "{report}");
        assert!(table[2].starts_with("stress ") && table[2].ends_with("FAIL"), "{report}");
        assert!(report.contains("5.000e-1"), "{report}");
        assert!(report.contains("FAIL: 1 of 2 columns"), "{report}");
        assert!(!report.contains("skipped"));

        let averages = "t,R_c\n0,1\n1,2\n";
        let result = compare_text(averages, averages, &CompareOptions::default()).unwrap();
        let report = format_report(&result);
        assert!(!report.contains("at Z") && !report.contains("verdict"), "{report}");
    }

    #[test]
    fn error_missing_time_column_names_the_file() {
        let error = table_from_text("run.csv", "time,Z,phi\n0,0,1\n").unwrap_err();
        assert!(matches!(error, CompareError::MissingTimeColumn { .. }));
        let message = error.to_string();
        assert!(message.contains("run.csv") && message.contains("`t`"), "{message}");
        assert!(message.contains("time, Z, phi"), "{message}");
        let empty = table_from_text("empty.csv", "").unwrap_err();
        assert!(empty.to_string().contains("empty.csv"));
    }

    #[test]
    fn error_requested_column_missing_names_column_and_file() {
        let opts = |c: &str| CompareOptions { columns: Some(vec![c.into()]), tol: None };
        let other = "t,Z,phi\n0,0,0.1\n";
        let error = compare_text(REFERENCE_CSV, other, &opts("stress")).unwrap_err();
        assert!(
            matches!(&error, CompareError::MissingColumn { column, file } if column == "stress" && file == "other.csv"),
            "{error}"
        );
        assert!(error.to_string().contains("`stress`") && error.to_string().contains("other.csv"));
        let error = compare_text(REFERENCE_CSV, other, &opts("sigma")).unwrap_err();
        assert!(matches!(&error, CompareError::MissingColumn { file, .. } if file == "ref.csv"));
    }

    #[test]
    fn error_non_numeric_value_names_file_line_and_column() {
        let other = "t,Z,phi,stress\n0,0,0.1,10\n0,1,abc,20\n";
        let error = compare_text(REFERENCE_CSV, other, &CompareOptions::default()).unwrap_err();
        match &error {
            CompareError::NonNumeric { file, line, column, value } => {
                assert_eq!((file.as_str(), *line, column.as_str(), value.as_str()), ("other.csv", 3, "phi", "abc"))
            }
            other => panic!("unexpected {other}"),
        }
        let message = error.to_string();
        assert!(message.contains("other.csv, line 3, column `phi`"), "{message}");

        // Keys are checked when read, and must be finite.
        let error = table_from_text("k.csv", "t,phi\n0,1\n\nx,2\n").unwrap_err();
        assert!(error.to_string().contains("k.csv, line 4, column `t`"), "{error}");
        let error = table_from_text("k.csv", "t,Z,phi\n0,nan,1\n").unwrap_err();
        assert!(matches!(error, CompareError::NonNumeric { ref column, .. } if column == "Z"));
        // An empty cell is not a number either; lines count blank lines and CRLF.
        let other = "t,Z,phi\r\n\r\n0,0,1\r\n0,1,\r\n";
        let error = compare_text(REFERENCE_CSV, other, &CompareOptions::default()).unwrap_err();
        assert!(matches!(error, CompareError::NonNumeric { line: 4, .. }), "{error}");
    }

    #[test]
    fn text_columns_are_left_out_unless_requested() {
        let reference = "t,phi,label\n0,1,start\n1,2,end\n";
        let other = "t,label,phi\n0,a,1\n1,b,2\n";
        let result = compare_text(reference, other, &CompareOptions::default()).unwrap();
        assert_eq!(result.columns.len(), 1);
        assert_eq!(result.columns[0].column, "phi");
        let opts = CompareOptions { columns: Some(vec!["label".into()]), tol: None };
        let error = compare_text(reference, other, &opts).unwrap_err();
        assert!(matches!(&error, CompareError::NonNumeric { file, line: 2, .. } if file == "ref.csv"), "{error}");
    }

    #[test]
    fn nan_in_both_files_counts_as_agreement() {
        let reference = "t,R_c\n0,NaN\n1,2\n";
        let other = "t,R_c\n0,nan\n1,2\n";
        let result = compare_text(reference, other, &CompareOptions::default()).unwrap();
        assert_eq!(result.max_abs(), 0.0);
        // Interpolating next to a NaN gives NaN, which fails against a number.
        let reference = "t,R_c\n0.5,1\n";
        let result = compare_text(reference, other, &CompareOptions::default()).unwrap();
        assert_eq!(result.max_abs(), f64::INFINITY);
    }

    #[test]
    fn error_no_overlapping_points() {
        let other = "t,Z,phi\n5,0,1\n5,1,1\n6,0,1\n6,1,1\n";
        let error = compare_text(REFERENCE_CSV, other, &CompareOptions::default()).unwrap_err();
        assert!(matches!(error, CompareError::NoOverlap { skipped: 4, .. }), "{error}");
        assert!(error.to_string().contains("other.csv"));
        // A header-only file has no points either.
        let error = compare_text("t,phi\n", "t,phi\n0,1\n", &CompareOptions::default()).unwrap_err();
        assert!(matches!(error, CompareError::NoOverlap { skipped: 0, .. }), "{error}");
    }

    #[test]
    fn error_no_common_columns_and_key_mismatch() {
        let error = compare_text("t,phi\n0,1\n", "t,stress\n0,1\n", &CompareOptions::default()).unwrap_err();
        assert!(matches!(error, CompareError::NoCommonColumns { .. }), "{error}");
        let error = compare_text(REFERENCE_CSV, "t,phi\n0,1\n", &CompareOptions::default()).unwrap_err();
        assert!(matches!(&error, CompareError::ZColumnMismatch { with_z, .. } if with_z == "ref.csv"), "{error}");
    }

    #[test]
    fn error_malformed_rows_and_duplicate_columns() {
        let error = table_from_text("m.csv", "t,Z,phi\n0,0,1\n0,1\n").unwrap_err();
        assert!(matches!(error, CompareError::Malformed { line: Some(3), .. }), "{error}");
        assert!(error.to_string().starts_with("m.csv, line 3"), "{error}");
        let error = table_from_text("m.csv", "t,phi\n0,1,2\n").unwrap_err();
        assert!(matches!(error, CompareError::Malformed { line: Some(2), .. }));
        let error = compare_text(REFERENCE_CSV, "t,Z,phi,phi\n0,0,1,2\n", &CompareOptions::default()).unwrap_err();
        assert!(matches!(error, CompareError::DuplicateColumn { .. }), "{error}");
        let error = Table::from_columns("mem", vec![("t".into(), vec![0.0]), ("phi".into(), vec![])]).unwrap_err();
        assert!(error.to_string().contains("`phi`"), "{error}");
    }

    #[test]
    fn error_invalid_options() {
        for opts in [
            CompareOptions { columns: None, tol: Some(-1.0) },
            CompareOptions { columns: None, tol: Some(f64::NAN) },
            CompareOptions { columns: Some(vec!["Z".into()]), tol: None },
            CompareOptions { columns: Some(vec![" ".into()]), tol: None },
        ] {
            let error = compare_text(REFERENCE_CSV, REFERENCE_CSV, &opts).unwrap_err();
            assert!(matches!(error, CompareError::InvalidOptions(_)), "{error}");
        }
    }
}
