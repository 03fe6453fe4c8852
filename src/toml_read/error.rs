//! What went wrong reading a document, as data: where (path and line) and what (the problem).

use super::{Node, Path, Segment};
use std::fmt;

/// An error about one key of the document.
#[derive(Debug, Clone, PartialEq)]
pub struct Error {
    /// The key's path.
    pub path: Path,
    /// 1-based; `None` when the document gave no position (a key that is missing everywhere).
    pub line: Option<usize>,
    /// What is wrong.
    pub problem: Problem,
    /// Whether `path` and `line` are set: serde's visitors raise errors without knowing where,
    /// and the node they were reading from locates them on the way out.
    pub(super) located: bool,
}

/// What is wrong, in the document's terms.
#[derive(Debug, Clone, PartialEq)]
pub enum Problem {
    /// The text is not TOML.
    Syntax(String),
    /// A value of the wrong type: what was asked (`a number`) and what was written (`the string "x"`).
    Type {
        /// What was asked.
        expected: &'static str,
        /// What was written.
        found: String,
    },
    /// A key the table does not take, and the keys it does.
    UnknownField {
        /// The key.
        field: String,
        /// The keys the table takes.
        allowed: &'static [&'static str],
    },
    /// A key the table needs.
    MissingField(&'static str),
    /// A name that is not one of the allowed ones.
    UnknownVariant {
        /// The name written.
        variant: String,
        /// The names allowed.
        allowed: &'static [&'static str],
    },
    /// Anything else, in its own words.
    Custom(String),
}

impl Error {
    fn unlocated(problem: Problem) -> Self {
        Error { path: Path::default(), line: None, problem, located: false }
    }

    /// The error located at `node` unless it already is: a missing key at the table that lacks it
    /// (its header's line), anything else at the node itself.
    pub(super) fn at(mut self, node: &Node) -> Self {
        if self.located {
            return self;
        }
        self.path = match &self.problem {
            Problem::MissingField(field) => node.path.with(Segment::Key(field.to_string())),
            _ => node.path.clone(),
        };
        // A visitor that refused a value's type did not see how it was written.
        if let Problem::Type { found, .. } = &mut self.problem {
            if found.is_empty() {
                *found = node.found();
            }
        }
        self.line = node.line;
        self.located = true;
        self
    }
}

/// `"a", "b" or "c"`.
pub fn alternatives(names: &[&str]) -> String {
    let quoted: Vec<String> = names.iter().map(|n| format!("\"{n}\"")).collect();
    match quoted.split_last() {
        Some((last, rest)) if !rest.is_empty() => format!("{} or {last}", rest.join(", ")),
        _ => quoted.join(""),
    }
}

impl fmt::Display for Problem {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match self {
            Problem::Syntax(message) | Problem::Custom(message) => f.write_str(message),
            Problem::Type { expected, found } => write!(f, "expected {expected}, found {found}"),
            Problem::UnknownField { allowed: [], .. } => f.write_str("unknown key"),
            Problem::UnknownField { allowed, .. } => write!(f, "unknown key: allowed here: {}", allowed.join(", ")),
            Problem::MissingField(_) => f.write_str("missing"),
            Problem::UnknownVariant { variant, allowed } => {
                write!(f, "\"{variant}\" is not allowed: must be {}", alternatives(allowed))
            }
        }
    }
}

/// `line 4: [material] nu: expected a number, found the string "a"`.
impl fmt::Display for Error {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        if let Some(line) = self.line {
            write!(f, "line {line}: ")?;
        }
        if !self.path.0.is_empty() {
            write!(f, "{}: ", self.path)?;
        }
        write!(f, "{}", self.problem)
    }
}

impl std::error::Error for Error {}

/// The visitors' descriptions of what they take, kept once each for the process's life (there are
/// as many as the program has visitors).
fn interned(text: String) -> &'static str {
    static SEEN: std::sync::Mutex<Vec<&'static str>> = std::sync::Mutex::new(Vec::new());
    let mut seen = SEEN.lock().unwrap_or_else(|e| e.into_inner());
    match seen.iter().find(|s| **s == text) {
        Some(s) => s,
        None => {
            let s: &'static str = Box::leak(text.into_boxed_str());
            seen.push(s);
            s
        }
    }
}

impl serde::de::Error for Error {
    fn custom<T: fmt::Display>(message: T) -> Self {
        Error::unlocated(Problem::Custom(message.to_string()))
    }

    /// A visitor's own type (`a number or a table`), what was found named at the node.
    fn invalid_type(_: serde::de::Unexpected, expected: &dyn serde::de::Expected) -> Self {
        Error::unlocated(Problem::Type { expected: interned(expected.to_string()), found: String::new() })
    }

    fn invalid_value(_: serde::de::Unexpected, expected: &dyn serde::de::Expected) -> Self {
        Self::invalid_type(serde::de::Unexpected::Other(""), expected)
    }

    fn unknown_field(field: &str, allowed: &'static [&'static str]) -> Self {
        Error::unlocated(Problem::UnknownField { field: field.to_string(), allowed })
    }

    fn missing_field(field: &'static str) -> Self {
        Error::unlocated(Problem::MissingField(field))
    }

    fn unknown_variant(variant: &str, allowed: &'static [&'static str]) -> Self {
        Error::unlocated(Problem::UnknownVariant { variant: variant.to_string(), allowed })
    }
}
