//! Reading a table from CSV written by this tool or by other programs (MATLAB, Python, C, Fortran).

use super::{BadCell, Cells, Table};
use std::fmt;
use std::fs::File;
use std::io::Read;
use std::path::Path;

/// A table that could not be read at all.
#[derive(Debug)]
pub enum ReadError {
    Unreadable { file: String, source: std::io::Error },
    Malformed { file: String, line: Option<u64>, message: String },
}

impl fmt::Display for ReadError {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match self {
            Self::Unreadable { file, source } => write!(f, "{file}: cannot read: {source}"),
            Self::Malformed { file, line: Some(line), message } => write!(f, "{file}: line {line}: {message}"),
            Self::Malformed { file, line: None, message } => write!(f, "{file}: {message}"),
        }
    }
}

impl std::error::Error for ReadError {
    fn source(&self) -> Option<&(dyn std::error::Error + 'static)> {
        match self {
            Self::Unreadable { source, .. } => Some(source),
            Self::Malformed { .. } => None,
        }
    }
}

impl Table {
    /// Read a CSV file; the columns named in `text_columns` also keep their cells as strings.
    pub fn from_path(path: &Path, text_columns: &[&str]) -> Result<Table, ReadError> {
        let file =
            File::open(path).map_err(|source| ReadError::Unreadable { file: path.display().to_string(), source })?;
        Table::read_csv(file, &path.display().to_string(), text_columns)
    }

    /// Read CSV text; `source` names it in messages.
    ///
    /// Tolerated: whitespace around names and values, a UTF-8 byte-order mark, blank lines, `#`
    /// comment lines, a header written as a comment (`# t,Z,phi`, as numpy's `savetxt` does) when
    /// no plain header follows, empty trailing columns, Fortran `D` exponents, `NaN`/`Inf`. A cell
    /// that is not a number reads as NaN and is an error only where its column is used
    /// ([`Table::numbers`]). A file with no header is a table with no columns.
    pub fn read_csv<R: Read>(reader: R, source: &str, text_columns: &[&str]) -> Result<Table, ReadError> {
        Table::read(reader, source, text_columns, false)
    }

    /// The column names of a CSV file, read as [`Table::read_csv`] reads them; no row is parsed.
    pub fn read_header(path: &Path) -> Result<Vec<String>, ReadError> {
        let file =
            File::open(path).map_err(|source| ReadError::Unreadable { file: path.display().to_string(), source })?;
        Ok(Table::read(file, &path.display().to_string(), &[], true)?.names)
    }

    fn read<R: Read>(
        mut reader: R,
        source: &str,
        text_columns: &[&str],
        header_only: bool,
    ) -> Result<Table, ReadError> {
        // Held whole so that line numbers can be counted from byte offsets:
        // the csv crate's own line count skips blank lines and CRLF endings.
        let mut data = Vec::new();
        reader
            .read_to_end(&mut data)
            .map_err(|source_error| ReadError::Unreadable { file: source.to_string(), source: source_error })?;
        let body = data.strip_prefix(b"\xef\xbb\xbf").unwrap_or(&data);
        let mut line_of = LineCounter::new(body);
        let mut csv_reader =
            csv::ReaderBuilder::new().has_headers(false).flexible(true).trim(csv::Trim::All).from_reader(body);
        let mut header: Option<Vec<String>> = None;
        let mut commented_header: Option<Vec<String>> = None;
        let mut table = Table { source: source.to_string(), ..Table::default() };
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
                table.start(&names, text_columns);
                header = Some(names);
                if header_only {
                    break;
                }
                if !is_data {
                    continue;
                }
            }
            table.push_fields(header.as_deref().unwrap_or(&[]), &fields, line)?;
        }
        Ok(table)
    }

    /// One empty column per named header entry (unnamed ones are dropped).
    fn start(&mut self, header: &[String], text_columns: &[&str]) {
        self.names = header.iter().filter(|n| !n.is_empty()).cloned().collect();
        self.values = vec![Vec::new(); self.names.len()];
        self.cells = self
            .names
            .iter()
            .map(|n| Cells { strings: text_columns.contains(&n.as_str()).then(Vec::new), ..Cells::default() })
            .collect();
    }

    /// Append one data row; unnamed (empty-header) columns are ignored.
    fn push_fields(&mut self, header: &[String], fields: &[&str], line: u64) -> Result<(), ReadError> {
        let malformed = |message: String| ReadError::Malformed { file: self.source.clone(), line: Some(line), message };
        if fields.len() > header.len() && fields[header.len()..].iter().any(|f| !f.is_empty()) {
            return Err(malformed(format!("{} fields, but the header has {} columns", fields.len(), header.len())));
        }
        let named = header.iter().enumerate().filter(|(_, name)| !name.is_empty());
        if let Some((_, name)) = named.clone().find(|(i, _)| *i >= fields.len()) {
            return Err(malformed(format!(
                "{} fields, but the header has {} columns (`{name}` is missing)",
                fields.len(),
                header.len()
            )));
        }
        for (((i, _), values), cells) in named.zip(&mut self.values).zip(&mut self.cells) {
            let text = fields[i];
            let bad = |slot: &mut Option<BadCell>| {
                slot.get_or_insert_with(|| BadCell { line, text: text.to_string() });
            };
            let value = match parse_number(text) {
                Some(value) => {
                    cells.numbers += 1;
                    value
                }
                None => {
                    bad(if text.is_empty() { &mut cells.empty } else { &mut cells.text });
                    f64::NAN
                }
            };
            values.push(value);
            if let Some(strings) = &mut cells.strings {
                strings.push(text.to_string());
            }
        }
        self.lines.push(line);
        Ok(())
    }
}

/// A number as Rust, C, MATLAB or Python write it, or a Fortran `1.0D-03`.
fn parse_number(text: &str) -> Option<f64> {
    text.parse()
        .ok()
        .or_else(|| text.contains(['D', 'd']).then(|| text.replace(['D', 'd'], "e").parse().ok()).flatten())
}

fn csv_error(error: csv::Error, source: &str, data: &[u8]) -> ReadError {
    let line = error.position().map(|p| LineCounter::new(data).at(p.byte()));
    ReadError::Malformed { file: source.to_string(), line, message: error.to_string() }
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
