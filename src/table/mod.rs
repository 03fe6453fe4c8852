//! The one table type: numbers under named columns, held column-wise; its CSV form written at
//! full precision ([`Table::write_csv`]) and read back leniently ([`Table::read_csv`], in `read`).
//!
//! Invariants: every column holds [`Table::len`] values; a table that was read also keeps, per
//! row, the source line it came from and, per column, what its cells were (numbers, empty cells,
//! text), so that a cell that is not a number is reported, by line, only when its column is used.

pub mod atomic;
mod read;

pub use read::{read_capped, read_to_string_capped, ReadError, DATA_FILE_CAP};

pub use atomic::{write_atomic, write_atomic_unsynced};
use std::path::Path;

/// The first cell of a column that is not a number: its line and text (empty for an empty cell).
#[derive(Debug, Clone, PartialEq)]
pub struct BadCell {
    /// Its line, 1-based.
    pub line: u64,
    /// Its text.
    pub text: String,
}

/// What reading found in one column's cells (all numbers for a table built in memory).
#[derive(Debug, Clone, PartialEq, Default)]
struct Cells {
    numbers: usize,
    /// The first empty cell, and the first non-empty cell that is not a number.
    empty: Option<BadCell>,
    text: Option<BadCell>,
    /// The cells as written, kept for the columns the reader was asked to keep as text.
    strings: Option<Vec<String>>,
}

/// A column asked for by name that cannot serve as numbers.
#[derive(Debug, Clone, PartialEq)]
pub enum ColumnError {
    /// No column of that name.
    Missing {
        /// The column.
        column: String,
    },
    /// Two columns of that name.
    Duplicate {
        /// The column.
        column: String,
    },
    /// A cell that is not a number.
    NotANumber {
        /// The column.
        column: String,
        /// Its first cell that is not a number.
        cell: BadCell,
    },
}

/// A column moved out of a table ([`Table::into_columns`]).
#[derive(Debug, Clone, PartialEq)]
pub enum Column {
    /// Its values (a cell that was not a number is NaN).
    Numbers(Vec<f64>),
    /// The cells of a label column, as written.
    Text(Vec<String>),
}

/// Whether an empty cell may stand for a missing value (NaN) in a column of numbers.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Empty {
    /// An empty cell is NaN.
    IsNan,
    /// An empty cell is an error.
    IsError,
}

/// Rows of f64 under named columns (module documentation).
#[derive(Debug, Clone, PartialEq, Default)]
pub struct Table {
    source: String,
    names: Vec<String>,
    values: Vec<Vec<f64>>,
    cells: Vec<Cells>,
    /// Source line of each row; empty for a table built in memory (row i is then line i + 2, where
    /// its CSV form puts it).
    lines: Vec<u64>,
}

impl Table {
    /// An empty table with these columns.
    pub fn new(columns: Vec<String>) -> Self {
        let n = columns.len();
        Self { names: columns, values: vec![Vec::new(); n], cells: vec![Cells::default(); n], ..Self::default() }
    }

    /// A table from in-memory columns (name, values); `source` names it in messages.
    pub fn from_columns(source: &str, columns: Vec<(String, Vec<f64>)>) -> Result<Table, ReadError> {
        let rows = columns.first().map_or(0, |(_, v)| v.len());
        if let Some((name, values)) = columns.iter().find(|(_, v)| v.len() != rows) {
            return Err(ReadError::Malformed {
                file: source.to_string(),
                line: None,
                message: format!("column `{name}` has {} values, the first column {rows}", values.len()),
            });
        }
        let (names, values): (Vec<String>, Vec<Vec<f64>>) =
            columns.into_iter().map(|(name, values)| (name.trim().to_string(), values)).unzip();
        let mut table = Table::new(names);
        for (cells, v) in table.cells.iter_mut().zip(&values) {
            cells.numbers = v.len();
        }
        table.values = values;
        table.source = source.to_string();
        Ok(table)
    }

    /// The same table, named `source` in messages.
    pub fn named(mut self, source: &str) -> Table {
        self.source = source.to_string();
        self
    }

    /// A table whose column `label` holds text, one entry a row ([`Self::push_labelled_row`]), and
    /// the others numbers.
    pub fn labelled(columns: Vec<String>, label: usize) -> Self {
        let mut table = Self::new(columns);
        table.cells[label].strings = Some(Vec::new());
        table
    }

    /// A row of a [`Self::labelled`] table: its label and the other columns' numbers, in order (the
    /// label column reads as NaN where numbers are asked for).
    pub fn push_labelled_row(&mut self, label: &str, row: &[f64]) {
        debug_assert_eq!(row.len() + 1, self.names.len());
        let k = self.cells.iter().position(|c| c.strings.is_some()).expect("a labelled table");
        let (before, after) = row.split_at(k);
        for ((column, cells), &v) in
            self.values.iter_mut().zip(&mut self.cells).zip(before.iter().chain([&f64::NAN]).chain(after))
        {
            column.push(v);
            match &mut cells.strings {
                Some(strings) => strings.push(label.to_string()),
                None => cells.numbers += 1,
            }
        }
    }

    /// Append a row, one value per column.
    pub fn push_row(&mut self, row: &[f64]) {
        debug_assert_eq!(row.len(), self.names.len());
        for ((column, cells), &v) in self.values.iter_mut().zip(&mut self.cells).zip(row) {
            column.push(v);
            cells.numbers += 1;
        }
    }

    /// The number of rows.
    pub fn len(&self) -> usize {
        self.values.first().map_or(0, Vec::len)
    }

    /// Whether it has no rows.
    pub fn is_empty(&self) -> bool {
        self.len() == 0
    }

    /// The column names, in file order.
    pub fn columns(&self) -> &[String] {
        &self.names
    }

    /// Where the table came from (a file's path, or the name given to [`Table::from_columns`]).
    pub fn source(&self) -> &str {
        &self.source
    }

    /// The source line of row `row`.
    pub fn line(&self, row: usize) -> u64 {
        self.lines.get(row).copied().unwrap_or(row as u64 + 2)
    }

    fn index(&self, name: &str) -> Option<usize> {
        self.names.iter().position(|c| c == name)
    }

    /// The values of the first column called `name`; a cell that was not a number reads as NaN.
    pub fn column(&self, name: &str) -> Option<&[f64]> {
        self.index(name).map(|k| self.values[k].as_slice())
    }

    /// The values of column `k` (in file order).
    pub fn column_at(&self, k: usize) -> Option<&[f64]> {
        self.values.get(k).map(Vec::as_slice)
    }

    /// Each row, copied out (the table is held column-wise).
    pub fn rows(&self) -> impl Iterator<Item = Vec<f64>> + '_ {
        (0..self.len()).map(|i| self.values.iter().map(|c| c[i]).collect())
    }

    /// Every value, column by column.
    pub fn values(&self) -> impl Iterator<Item = f64> + '_ {
        self.values.iter().flatten().copied()
    }

    /// A column that serves as numbers: present, not duplicated, every cell a number (an empty one
    /// as `empty` says).
    pub fn numbers(&self, name: &str, empty: Empty) -> Result<&[f64], ColumnError> {
        let k = self.index(name).ok_or_else(|| ColumnError::Missing { column: name.to_string() })?;
        if self.names.iter().filter(|c| *c == name).count() > 1 {
            return Err(ColumnError::Duplicate { column: name.to_string() });
        }
        if let Some(cell) = self.first_bad(k, empty) {
            return Err(ColumnError::NotANumber { column: name.to_string(), cell: cell.clone() });
        }
        Ok(&self.values[k])
    }

    fn first_bad(&self, k: usize, empty: Empty) -> Option<&BadCell> {
        let c = &self.cells[k];
        let empty = c.empty.as_ref().filter(|_| empty == Empty::IsError);
        match (empty, c.text.as_ref()) {
            (Some(a), Some(b)) => Some(if a.line <= b.line { a } else { b }),
            (a, b) => a.or(b),
        }
    }

    /// The first cell, by line, that is not a number in any column but those named in `except`.
    pub fn first_bad_cell(&self, except: &[&str], empty: Empty) -> Option<(&str, &BadCell)> {
        (0..self.names.len())
            .filter(|&k| !except.contains(&self.names[k].as_str()))
            .filter_map(|k| Some((self.names[k].as_str(), self.first_bad(k, empty)?)))
            .min_by_key(|(_, cell)| cell.line)
    }

    /// The cells of a column the reader kept as text.
    pub fn text(&self, name: &str) -> Option<&[String]> {
        self.index(name).and_then(|k| self.cells[k].strings.as_deref())
    }

    /// Whether column `name` is a label or a note, never a quantity: some cell is not a number and
    /// none is.
    pub fn is_text(&self, name: &str) -> bool {
        self.index(name).is_some_and(|k| self.cells[k].numbers == 0 && self.first_bad(k, Empty::IsError).is_some())
    }

    /// The columns moved out, in file order: each name with its numbers, or its text where
    /// [`Self::write_csv`] writes text (a label column), so that a caller takes them without a copy.
    pub fn into_columns(self) -> impl Iterator<Item = (String, Column)> {
        self.names.into_iter().zip(self.values).zip(self.cells).map(|((name, values), cells)| {
            match cells.strings.filter(|_| cells.numbers == 0) {
                Some(text) => (name, Column::Text(text)),
                None => (name, Column::Numbers(values)),
            }
        })
    }

    /// Write as CSV with full precision (shortest round-trip form, so values read back exactly),
    /// atomically: into a temporary file beside `path`, flushed to the disk, then renamed over it.
    pub fn write_csv(&self, path: &Path) -> std::io::Result<()> {
        write_atomic(path, |w| self.to_csv(w))
    }

    /// The CSV text of [`Self::write_csv`], into `w` (a result set's writer, which flushes its files
    /// together at its commit).
    pub fn to_csv(&self, w: &mut impl std::io::Write) -> std::io::Result<()> {
        let mut csv = csv::Writer::from_writer(w);
        csv.write_record(&self.names).map_err(csv_io)?;
        let mut buf = Vec::with_capacity(self.names.len());
        for i in 0..self.len() {
            buf.clear();
            // A column of text only (a label) is written as its text.
            buf.extend(self.values.iter().zip(&self.cells).map(|(c, cells)| {
                match cells.strings.as_ref().filter(|_| cells.numbers == 0).and_then(|s| s.get(i)) {
                    Some(text) => text.clone(),
                    None => format!("{:?}", c[i]),
                }
            }));
            csv.write_record(&buf).map_err(csv_io)?;
        }
        csv.flush()
    }
}

/// The I/O error under a CSV error, so that a full disk is still told as one (StorageFull, ...).
fn csv_io(e: csv::Error) -> std::io::Error {
    match e.into_kind() {
        csv::ErrorKind::Io(e) => e,
        other => std::io::Error::other(format!("{other:?}")),
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// A table built in memory: empty until a row is pushed; every pushed value a number; `named`
    /// changes only the name messages give.
    #[test]
    fn a_table_in_memory_counts_its_rows_and_keeps_its_name() {
        let mut table = Table::new(vec!["t".into(), "phi".into()]);
        assert_eq!((table.is_empty(), table.len()), (true, 0));
        table.push_row(&[0.0, 0.5]);
        assert!(!table.is_empty() && table.len() == 1);
        let named = table.clone().named("run/fib_fields.csv");
        assert_eq!(named.source(), "run/fib_fields.csv");
        assert_eq!((named.columns(), named.column("phi")), (table.columns(), Some(&[0.5][..])));
    }

    /// A column read as text (words only) is text until a number is pushed under it; one that holds a
    /// number already stays a quantity.
    #[test]
    fn a_pushed_number_makes_a_text_column_a_quantity() {
        let mut table = Table::read_csv("label,mixed\nfoo,bar\nbaz,3\n".as_bytes(), "t.csv", &[]).unwrap();
        assert!(table.is_text("label") && !table.is_text("mixed"));
        table.push_row(&[2.0, 4.0]);
        assert!(!table.is_text("label") && !table.is_text("mixed"));
        assert_eq!(table.column("label").unwrap()[2], 2.0);
    }

    /// The columns the reader was asked to keep as text give their cells as written; the others none.
    #[test]
    fn text_columns_keep_their_cells_as_written() {
        let table = Table::read_csv("label,x\n foo ,1\n2.50,2\n".as_bytes(), "t.csv", &["label"]).unwrap();
        assert_eq!(table.text("label"), Some(&["foo".to_string(), "2.50".to_string()][..]));
        assert_eq!((table.text("x"), table.text("y")), (None, None));
    }

    /// Moved out, a labelled table's label column is its text and the others their numbers, in file
    /// order, as its CSV form writes them.
    #[test]
    fn a_labelled_table_moves_out_as_text_and_numbers() {
        let mut table = Table::labelled(vec!["t".into(), "parameter".into(), "dphi".into()], 1);
        table.push_labelled_row("material.E_f", &[1.0, -0.5]);
        table.push_labelled_row("material.nu", &[1.0, 0.25]);
        let columns: Vec<_> = table.into_columns().collect();
        let expected = vec![
            ("t".to_string(), Column::Numbers(vec![1.0, 1.0])),
            ("parameter".to_string(), Column::Text(vec!["material.E_f".into(), "material.nu".into()])),
            ("dphi".to_string(), Column::Numbers(vec![-0.5, 0.25])),
        ];
        assert_eq!(columns, expected);
    }

    /// A table built in memory gives its rows the lines its CSV form puts them on (the header is line
    /// 1), and its values column by column.
    #[test]
    fn a_table_in_memory_has_its_csv_lines_and_its_values_by_column() {
        let mut table = Table::new(vec!["t".into(), "phi".into()]);
        table.push_row(&[0.0, 0.5]);
        table.push_row(&[1.0, 0.25]);
        assert_eq!((table.line(0), table.line(1)), (2, 3));
        assert_eq!(table.values().collect::<Vec<_>>(), [0.0, 1.0, 0.5, 0.25]);
        let read = Table::read_csv("# a comment\nt,phi\n\n0.0,0.5\n1.0,0.25\n".as_bytes(), "t.csv", &[]).unwrap();
        assert_eq!((read.line(0), read.line(1)), (4, 5));
    }

    /// A column with an empty cell and a word is reported at whichever comes first, by line (an empty
    /// cell only where empty cells are errors).
    #[test]
    fn the_first_bad_cell_by_line_is_reported() {
        for (text, line, cell) in [("x,y\n,1\nfoo,2\n", 2, ""), ("x,y\nfoo,1\n,2\n", 2, "foo")] {
            let table = Table::read_csv(text.as_bytes(), "t.csv", &[]).unwrap();
            let expected = BadCell { line, text: cell.to_string() };
            assert_eq!(
                table.numbers("x", Empty::IsError),
                Err(ColumnError::NotANumber { column: "x".into(), cell: expected }),
                "{text:?}"
            );
            assert_eq!(table.first_bad_cell(&[], Empty::IsError).map(|(c, b)| (c, b.line)), Some(("x", line)));
        }
        let table = Table::read_csv("x,y\n,1\nfoo,2\n".as_bytes(), "t.csv", &[]).unwrap();
        let word = BadCell { line: 3, text: "foo".into() };
        assert_eq!(table.numbers("x", Empty::IsNan), Err(ColumnError::NotANumber { column: "x".into(), cell: word }));
    }
}
