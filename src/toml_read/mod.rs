//! TOML read once into a tree that keeps where each key and value was written, and a serde
//! [`Deserializer`](serde::Deserializer) over it whose errors are data, not text: the key's path in
//! the scenario's form (`[laws.sets[1]] E_m`), its line, what was asked (a number, a list, the
//! variants of an enum) and what was found (the string "x", a date-time).
//!
//! Serde structs read a section through [`Node::read`], or [`Node::read_seed`] where the keys a
//! table takes are data (a distribution's parameters, named by its registry row). A value refused
//! later, by a check of its range, finds its line with [`Node::line_of`].

mod de;
mod error;
mod values;

pub use error::{alternatives, Error, Problem};
pub use values::{Entries, Finite, NumberOr};

use std::fmt;

/// One step of a path: a key of a table or an index of a list.
#[derive(Debug, Clone, PartialEq, Eq)]
pub enum Segment {
    /// A table's key.
    Key(String),
    /// An array's index.
    Index(usize),
}

/// Where a node sits in the document, from the root.
#[derive(Debug, Clone, Default, PartialEq, Eq)]
pub struct Path(pub Vec<Segment>);

impl Path {
    fn with(&self, segment: Segment) -> Path {
        let mut path = self.clone();
        path.0.push(segment);
        path
    }

    /// A key in the scenario's form (`[section] key`, `[laws.sets[1]] E_m`, `models`) as a path;
    /// anything after a space in the key's name (`rtol (from --rtol)`) is not a path.
    pub fn parse(key: &str) -> Option<Path> {
        let (section, leaf) = match key.strip_prefix('[') {
            Some(rest) => match rest.split_once("] ") {
                Some((section, leaf)) => (section, leaf),
                None => (rest.strip_suffix(']')?, ""),
            },
            None => ("", key),
        };
        if leaf.contains(' ') || section.contains(' ') {
            return None;
        }
        let mut path = Vec::new();
        for part in section.split('.').chain(leaf.split('.')).filter(|p| !p.is_empty()) {
            let mut pieces = part.split('[');
            path.push(Segment::Key(pieces.next()?.to_string()));
            for index in pieces {
                path.push(Segment::Index(index.strip_suffix(']')?.parse().ok()?));
            }
        }
        Some(Path(path))
    }
}

/// `[section] key` as a scenario names it: every key but the last is the section, an index follows
/// its list (`[output] times[1]`, `[load.phases[0]] duration`).
impl fmt::Display for Path {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        let mut parts: Vec<String> = Vec::new();
        for (k, segment) in self.0.iter().enumerate() {
            match segment {
                // A section's key that holds a dot (a sweep's varied path) is quoted, as TOML does;
                // the leaf stays as written (`[vary] load.s_star`).
                Segment::Key(key) if key.contains('.') && k + 1 < self.0.len() => parts.push(format!("\"{key}\"")),
                Segment::Key(key) => parts.push(key.clone()),
                Segment::Index(i) => match parts.last_mut() {
                    Some(last) => last.push_str(&format!("[{i}]")),
                    None => parts.push(format!("[{i}]")),
                },
            }
        }
        match parts.split_last() {
            None => Ok(()),
            Some((leaf, [])) => write!(f, "{leaf}"),
            Some((leaf, section)) => write!(f, "[{}] {leaf}", section.join(".")),
        }
    }
}

/// A value as TOML has it.
#[derive(Debug, Clone, PartialEq)]
pub enum Value {
    /// A string.
    String(String),
    /// An integer.
    Integer(i64),
    /// A float.
    Float(f64),
    /// A boolean.
    Boolean(bool),
    /// A date or time, as written.
    Datetime(String),
    /// An array.
    Array(Vec<Node>),
    /// Its entries in file order.
    Table(Vec<(String, Node)>),
}

/// A value of the document with its path, the line it was written on, and its text as written.
#[derive(Debug, Clone, PartialEq)]
pub struct Node {
    /// The value.
    pub value: Value,
    path: Path,
    /// 1-based; the line of the node's key where it has one (a table's header), else of the value.
    line: Option<usize>,
    /// The value's text in the file (a table's: empty).
    written: String,
    /// The byte offset of the value in the file.
    start: Option<usize>,
}

/// The start of each line, to turn byte offsets into line numbers.
struct Lines(Vec<usize>);

impl Lines {
    fn new(text: &str) -> Self {
        Lines(std::iter::once(0).chain(text.match_indices('\n').map(|(i, _)| i + 1)).collect())
    }

    fn of(&self, span: Option<std::ops::Range<usize>>) -> Option<usize> {
        span.map(|s| self.0.partition_point(|&start| start <= s.start))
    }
}

/// The tree of a parsed document.
struct Builder<'a> {
    text: &'a str,
    lines: Lines,
}

impl Builder<'_> {
    fn item(&self, item: &toml_edit::Item, path: Path, key_line: Option<usize>) -> Option<Node> {
        use toml_edit::Item;
        match item {
            Item::None => None,
            Item::Value(v) => Some(self.value(v, path, key_line)),
            Item::Table(t) => {
                let line = key_line.or(self.lines.of(t.span()));
                let entries = t.iter().filter_map(|(k, item)| {
                    let key_line = t.key(k).and_then(|k| self.lines.of(k.span()));
                    self.item(item, path.with(Segment::Key(k.to_string())), key_line).map(|n| (k.to_string(), n))
                });
                Some(self.node(Value::Table(entries.collect()), path, line, None))
            }
            Item::ArrayOfTables(a) => {
                let tables = a.iter().enumerate().filter_map(|(i, t)| {
                    let line = self.lines.of(t.span());
                    self.item(&Item::Table(t.clone()), path.with(Segment::Index(i)), line)
                });
                let line = key_line.or(self.lines.of(a.span()));
                Some(self.node(Value::Array(tables.collect()), path, line, None))
            }
        }
    }

    fn value(&self, v: &toml_edit::Value, path: Path, key_line: Option<usize>) -> Node {
        use toml_edit::Value as V;
        let value = match v {
            V::String(s) => Value::String(s.value().clone()),
            V::Integer(i) => Value::Integer(*i.value()),
            V::Float(x) => Value::Float(*x.value()),
            V::Boolean(b) => Value::Boolean(*b.value()),
            V::Datetime(d) => Value::Datetime(d.value().to_string()),
            V::Array(a) => Value::Array(
                a.iter().enumerate().map(|(i, v)| self.value(v, path.with(Segment::Index(i)), None)).collect(),
            ),
            V::InlineTable(t) => Value::Table(
                t.iter()
                    .map(|(k, v)| {
                        let key_line = t.key(k).and_then(|k| self.lines.of(k.span()));
                        (k.to_string(), self.value(v, path.with(Segment::Key(k.to_string())), key_line))
                    })
                    .collect(),
            ),
        };
        let line = key_line.or(self.lines.of(v.span()));
        self.node(value, path, line, v.span())
    }

    fn node(&self, value: Value, path: Path, line: Option<usize>, span: Option<std::ops::Range<usize>>) -> Node {
        let written = span.clone().and_then(|s| self.text.get(s)).unwrap_or_default().to_string();
        Node { value, path, line, written, start: span.map(|s| s.start) }
    }
}

/// Parse TOML text into its tree (the root table). A syntax error names its line; a number that
/// does not fit (`cells = 18446744073709551616`, `E_m = 1e400`) also names its key.
pub fn parse(text: &str) -> Result<Node, Error> {
    let builder = Builder { text, lines: Lines::new(text) };
    let document = match toml_edit::ImDocument::parse(text) {
        Ok(d) => d,
        Err(e) => return Err(syntax(&builder, &e)),
    };
    Ok(builder.item(document.as_item(), Path::default(), None).expect("the root is a table"))
}

/// The error of a document that does not parse. The parser refuses a number out of range without
/// naming the key: the key is the one whose value starts there once the number is replaced by 0.
fn syntax(builder: &Builder, e: &toml_edit::TomlError) -> Error {
    let message = e.message().trim().replace('\n', " ");
    let line = builder.lines.of(e.span());
    let mut error = Error { path: Path::default(), line, problem: Problem::Syntax(message.clone()), located: true };
    let Some((span, rest)) = e.span().and_then(|s| Some((s.clone(), builder.text.get(s.start..)?))) else {
        return error;
    };
    let number_end = rest
        .find(|c: char| !(c.is_ascii_alphanumeric() || "+-._".contains(c)))
        .map_or(builder.text.len(), |n| span.start + n);
    let number = &builder.text[span.start..number_end];
    let too_large = number.starts_with(|c: char| c.is_ascii_digit() || c == '+' || c == '-');
    if !too_large {
        return error;
    }
    let patched = format!("{}0{}", &builder.text[..span.start], &builder.text[number_end..]);
    let Ok(document) = toml_edit::ImDocument::parse(patched.as_str()) else { return error };
    let patched_builder = Builder { text: &patched, lines: Lines::new(&patched) };
    let root = patched_builder.item(document.as_item(), Path::default(), None).expect("the root is a table");
    if let Some(node) = root.at_offset(span.start) {
        let what = if number.contains(['.', 'e', 'E']) { "a finite number" } else { "an integer in [-2^63, 2^63)" };
        error.path = node.path.clone();
        error.problem = Problem::Custom(format!("{number} is not allowed: must be {what}"));
    }
    error
}

impl Node {
    /// The node (not a table) whose value starts at byte `offset` of the text.
    fn at_offset(&self, offset: usize) -> Option<&Node> {
        match &self.value {
            Value::Table(entries) => entries.iter().find_map(|(_, n)| n.at_offset(offset)),
            Value::Array(items) if self.start != Some(offset) => items.iter().find_map(|n| n.at_offset(offset)),
            _ => (self.start == Some(offset)).then_some(self),
        }
    }

    /// The node as `T`, through serde; a failure is located at the node it concerns.
    pub fn read<T: serde::de::DeserializeOwned>(&self) -> Result<T, Error> {
        T::deserialize(de::NodeDeserializer(self))
    }

    /// The node through `seed` (a table whose keys are data), failures located as by [`Self::read`].
    pub fn read_seed<'de, S: serde::de::DeserializeSeed<'de>>(&self, seed: S) -> Result<S::Value, Error> {
        seed.deserialize(de::NodeDeserializer(self))
    }

    /// Its path from the document's root.
    pub fn path(&self) -> &Path {
        &self.path
    }

    /// Its line, 1-based, where known.
    pub fn line(&self) -> Option<usize> {
        self.line
    }

    /// The value's text as written in the file.
    pub fn written(&self) -> &str {
        &self.written
    }

    /// The entry `key` of a table.
    pub fn get(&self, key: &str) -> Option<&Node> {
        self.entries()?.iter().find(|(k, _)| k == key).map(|(_, n)| n)
    }

    /// A table's entries in file order.
    pub fn entries(&self) -> Option<&[(String, Node)]> {
        match &self.value {
            Value::Table(entries) => Some(entries),
            _ => None,
        }
    }

    /// Its items, if an array.
    pub fn as_array(&self) -> Option<&[Node]> {
        match &self.value {
            Value::Array(items) => Some(items),
            _ => None,
        }
    }

    /// Its text, if a string.
    pub fn as_str(&self) -> Option<&str> {
        match &self.value {
            Value::String(s) => Some(s),
            _ => None,
        }
    }

    /// Its value, if an integer.
    pub fn as_integer(&self) -> Option<i64> {
        match self.value {
            Value::Integer(i) => Some(i),
            _ => None,
        }
    }

    /// A float, or an integer as one.
    pub fn as_number(&self) -> Option<f64> {
        match self.value {
            Value::Float(x) => Some(x),
            Value::Integer(i) => Some(i as f64),
            _ => None,
        }
    }

    /// Its value, if a boolean.
    pub fn as_bool(&self) -> Option<bool> {
        match self.value {
            Value::Boolean(b) => Some(b),
            _ => None,
        }
    }

    /// The node at `path` below this one (the root's: anywhere in the document).
    pub fn at(&self, path: &Path) -> Option<&Node> {
        let mut node = self;
        for segment in &path.0[self.path.0.len().min(path.0.len())..] {
            node = match segment {
                Segment::Key(k) => node.get(k)?,
                Segment::Index(i) => node.as_array()?.get(*i)?,
            };
        }
        Some(node)
    }

    /// The line of the key at `path` (`[section] key` form, see [`Path::parse`]), or of its nearest
    /// enclosing table where the key itself is not written (a missing key: its section's header; none
    /// for a missing top-level key).
    pub fn line_of(&self, key: &str) -> Option<usize> {
        let path = Path::parse(key)?;
        (1..=path.0.len()).rev().find_map(|n| self.at(&Path(path.0[..n].to_vec())).and_then(Node::line))
    }

    /// An error about this node.
    pub fn error(&self, problem: Problem) -> Error {
        Error { path: self.path.clone(), line: self.line, problem, located: true }
    }

    /// What the node is, in a message's words: `the string "x"`, `the integer 5`, `a list`.
    pub fn found(&self) -> String {
        match &self.value {
            Value::String(_) => format!("the string {}", self.written),
            Value::Integer(_) => format!("the integer {}", self.written),
            Value::Float(_) => format!("the number {}", self.written),
            Value::Boolean(b) => b.to_string(),
            Value::Datetime(d) => format!("the date-time {d}"),
            Value::Array(_) => "a list".into(),
            Value::Table(_) => "a table".into(),
        }
    }

    /// The same table without the entries `keys` (a section read in two parts).
    pub fn without(&self, keys: &[&str]) -> Node {
        self.filtered(|k| !keys.contains(&k))
    }

    /// The same table with only the entries `keys`.
    pub fn only(&self, keys: &[&str]) -> Node {
        self.filtered(|k| keys.contains(&k))
    }

    fn filtered(&self, keep: impl Fn(&str) -> bool) -> Node {
        let mut node = self.clone();
        if let Value::Table(entries) = &mut node.value {
            entries.retain(|(k, _)| keep(k));
        }
        node
    }
}

/// The value as written in the file.
impl fmt::Display for Node {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        f.write_str(&self.written)
    }
}

#[cfg(test)]
mod tests;
