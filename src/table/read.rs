//! Reading a table from CSV written by this tool or by other programs (MATLAB, Python, C, Fortran).

use super::{BadCell, Cells, Table};
use std::fs::File;
use std::io::Read;
use std::path::Path;

/// A table that could not be read at all.
#[derive(Debug, thiserror::Error)]
pub enum ReadError {
    /// The file cannot be read.
    #[error("{file}: cannot read: {source}")]
    Unreadable {
        /// The file.
        file: String,
        /// Why it cannot be read.
        source: std::io::Error,
    },
    /// The file is not a table.
    #[error("{file}: {}{message}", line.map_or_else(String::new, |line| format!("line {line}: ")))]
    Malformed {
        /// The file.
        file: String,
        /// The line, if the problem has one.
        line: Option<u64>,
        /// What is wrong.
        message: String,
    },
}

/// The size cap on a data file a scene names (a table of a few million rows fits well within it);
/// it stops a file like `/dev/zero` from being read until memory runs out.
pub const DATA_FILE_CAP: u64 = 256 << 20;

/// The bytes of the file at `path`, refused once they exceed `cap` (only `cap + 1` are ever read);
/// the refusal is an error of kind `InvalidData` whose text names the cap.
pub fn read_capped(path: &Path, cap: u64) -> std::io::Result<Vec<u8>> {
    let mut data = Vec::new();
    File::open(path)?.take(cap.saturating_add(1)).read_to_end(&mut data)?;
    if data.len() as u64 > cap {
        let message = format!("larger than {} MiB, the cap for a data file", cap >> 20);
        return Err(std::io::Error::new(std::io::ErrorKind::InvalidData, message));
    }
    Ok(data)
}

/// [`read_capped`] for a text file, which must be UTF-8 (as [`std::fs::read_to_string`] requires).
pub fn read_to_string_capped(path: &Path, cap: u64) -> std::io::Result<String> {
    String::from_utf8(read_capped(path, cap)?)
        .map_err(|_| std::io::Error::new(std::io::ErrorKind::InvalidData, "stream did not contain valid UTF-8"))
}

impl Table {
    /// Read a CSV file; the columns named in `text_columns` also keep their cells as strings. A
    /// regular file is read whole (its size is known); anything else (a device, a pipe) through the
    /// [`DATA_FILE_CAP`], so that a stream like `/dev/zero` is refused rather than read for ever.
    pub fn from_path(path: &Path, text_columns: &[&str]) -> Result<Table, ReadError> {
        let file = path.display().to_string();
        let unreadable = |source| ReadError::Unreadable { file: file.clone(), source };
        if std::fs::metadata(path).map_err(unreadable)?.is_file() {
            Table::read_csv(File::open(path).map_err(unreadable)?, &file, text_columns)
        } else {
            Table::read_csv(&read_capped(path, DATA_FILE_CAP).map_err(unreadable)?[..], &file, text_columns)
        }
    }

    /// A data file the user supplies, read as [`Table::from_path`] reads one, refused past `cap` bytes.
    pub fn from_path_capped(path: &Path, cap: u64) -> Result<Table, ReadError> {
        let file = path.display().to_string();
        let data = read_capped(path, cap).map_err(|source| ReadError::Unreadable { file: file.clone(), source })?;
        Table::read_csv(&data[..], &file, &[])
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

#[cfg(test)]
mod tests {
    use super::*;
    use std::error::Error;

    fn read(text: &str) -> Table {
        Table::read_csv(text.as_bytes(), "t.csv", &[]).unwrap()
    }

    fn malformed(text: &str) -> (Option<u64>, String) {
        match Table::read_csv(text.as_bytes(), "t.csv", &[]).unwrap_err() {
            ReadError::Malformed { file, line, message } => {
                assert_eq!(file, "t.csv");
                (line, message)
            }
            other => panic!("{other}"),
        }
    }

    /// What the documentation tolerates, each on its own: a byte-order mark, whitespace, blank and
    /// comment lines, numpy's commented header, empty trailing columns, Fortran exponents, NaN and Inf.
    #[test]
    fn files_written_by_other_programs_read_as_their_numbers() {
        let table = read("\u{feff} t , phi \r\n\r\n# a comment\n 0 , 1.5D-01 \n1,2d0,,\n2,NaN\n3,-inf\n");
        assert_eq!(table.columns(), ["t", "phi"]);
        assert_eq!(table.column("t").unwrap(), [0.0, 1.0, 2.0, 3.0]);
        let phi = table.column("phi").unwrap();
        assert_eq!((phi[0], phi[1], phi[3]), (0.15, 2.0, f64::NEG_INFINITY));
        assert!(phi[2].is_nan());
        assert_eq!((0..4).map(|r| table.line(r)).collect::<Vec<_>>(), [4, 5, 6, 7]);
        assert_eq!(table.numbers("phi", crate::table::Empty::IsError).map(<[f64]>::len), Ok(4));
        // numpy.savetxt's header is a comment; a plain header after it wins.
        let numpy = read("# t,phi\n0,0.5\n1,0.25\n");
        assert_eq!(
            (numpy.columns(), numpy.column("phi").unwrap()),
            (&["t".to_string(), "phi".into()][..], &[0.5, 0.25][..])
        );
        assert_eq!(numpy.line(0), 2);
        let plain = read("# x,y\nt,phi\n0,0.5\n");
        assert_eq!((plain.columns(), plain.len()), (&["t".to_string(), "phi".into()][..], 1));
        // A commented header followed by words is not a header: the words are.
        let words = read("# x,y\na,b\n0,1\n");
        assert_eq!((words.columns(), words.len()), (&["a".to_string(), "b".into()][..], 1));
        // No header at all: no columns. A word in a number column reads as NaN, counted as text.
        assert!(read("").columns().is_empty() && read("# only a comment\n\n").columns().is_empty());
        let word = read("x\n1\nfoo\n");
        assert!(word.column("x").unwrap()[1].is_nan() && !word.is_text("x"));
    }

    /// A column with an empty header is dropped, and its cells with it.
    #[test]
    fn an_unnamed_column_is_dropped() {
        let table = read("t,,phi\n0,9,0.5\n1,,0.25\n");
        assert_eq!(table.columns(), ["t", "phi"]);
        assert_eq!(table.column("phi").unwrap(), [0.5, 0.25]);
        assert_eq!(table.values().count(), 4);
    }

    /// Rows that do not fit the header are refused with their line (counted over blank lines and CRLF
    /// endings, the header being line 1): more non-empty fields, or a named column left out.
    #[test]
    fn rows_that_do_not_fit_the_header_are_refused_with_their_line() {
        let (line, message) = malformed("t,phi\r\n\r\n0,1\r\n1,2,3\r\n");
        assert_eq!((line, message.as_str()), (Some(4), "3 fields, but the header has 2 columns"));
        let (line, message) = malformed("t,phi,D\n0,1,2\n\n\n1,2\n");
        assert_eq!((line, message.as_str()), (Some(5), "2 fields, but the header has 3 columns (`D` is missing)"));
        // An unnamed column may be left out; empty trailing fields are not extra ones.
        assert_eq!(read("t,phi,\n0,1\n1,2,\n").len(), 2);
        // Invalid UTF-8 is the csv crate's error, with the line it is on.
        let bad = Table::read_csv(&b"t,phi\n0,1\n1,\xff\n"[..], "t.csv", &[]).unwrap_err();
        assert!(matches!(bad, ReadError::Malformed { line: Some(3), .. }), "{bad}");
        assert!(bad.to_string().starts_with("t.csv: line 3: "), "{bad}");
        assert!(bad.source().is_none());
    }

    /// A file that cannot be opened names itself and keeps the I/O error as its source; a file on disk
    /// reads as its text does, and `read_header` gives the names alone.
    #[test]
    fn files_are_read_from_disk_and_an_unreadable_one_is_named() {
        let dir = std::env::temp_dir().join(format!("tendon-read-{}", std::process::id()));
        std::fs::create_dir_all(&dir).unwrap();
        let file = dir.join("run.csv");
        std::fs::write(&file, "# written by hand\nt,phi\n0,0.5\n1,x\n").unwrap();
        let table = Table::from_path(&file, &["phi"]);
        let header = Table::read_header(&file);
        let missing = Table::from_path(&dir.join("absent.csv"), &[]).unwrap_err();
        let missing_header = Table::read_header(&dir.join("absent.csv")).unwrap_err();
        std::fs::remove_dir_all(&dir).unwrap();
        let table = table.unwrap();
        assert_eq!(table.source(), file.display().to_string());
        assert_eq!(
            (table.column("t").unwrap(), table.text("phi").unwrap()),
            (&[0.0, 1.0][..], &["0.5".to_string(), "x".into()][..])
        );
        assert_eq!(header.unwrap(), ["t", "phi"]);
        for error in [missing, missing_header] {
            assert!(matches!(error, ReadError::Unreadable { .. }), "{error}");
            let message = error.to_string();
            assert!(message.starts_with(&format!("{}: cannot read: ", dir.join("absent.csv").display())), "{message}");
            let source = error.source().expect("the I/O error");
            assert_eq!(source.downcast_ref::<std::io::Error>().map(|e| e.kind()), Some(std::io::ErrorKind::NotFound));
        }
        let without_line = ReadError::Malformed { file: "t.csv".into(), line: None, message: "bad".into() };
        assert_eq!(without_line.to_string(), "t.csv: bad");
    }
}
