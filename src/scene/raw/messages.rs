//! serde's and toml's errors in the scenario's words: the key, its line, what was expected.

use super::*;

/// A toml or serde diagnostic as one line in the scenario's words: the line, the key, what was
/// expected and what was found (`[mesh] cells: expected a positive integer, found the string "fifty"`).
pub(super) fn toml_error(text: &str, file: &str, e: &serde_path_to_error::Error<toml::de::Error>) -> SceneError {
    let inner = e.inner();
    // Counted in bytes: a span need not fall on a character boundary of the text.
    let line = inner
        .span()
        .filter(|_| !text.is_empty())
        .map(|s| text.as_bytes()[..s.start.min(text.len())].iter().filter(|&&b| b == b'\n').count() + 1);
    let file = line.map_or(file.to_string(), |l| format!("{file}:{l}"));
    let message = inner.message().replace('\n', " ");
    let message = message.trim();
    let mut key = key_of(e.path(), None);
    let message = if let Some((found, expected)) = type_mismatch(message) {
        format!("expected {}, found {}", expected_words(expected), found_words(found))
    } else if let Some(field) = quoted_after(message, "missing field ") {
        key = key_of(e.path(), Some(field));
        "missing".to_string()
    } else if let Some(field) = quoted_after(message, "unknown field ") {
        // The path ends at the unknown key already, except in flattened tables.
        let at_field =
            matches!(e.path().iter().next_back(), Some(serde_path_to_error::Segment::Map { key }) if key == field);
        if !at_field {
            key = key_of(e.path(), Some(field));
        }
        let allowed = message.split_once(", expected ").map_or(String::new(), |(_, rest)| {
            format!(": allowed here: {}", rest.trim_start_matches("one of ").replace('`', ""))
        });
        format!("unknown key{allowed}")
    } else {
        message.to_string()
    };
    SceneError { file, key, message }
}

/// The line of `[section] key` (or `[section[n]] key`, the n-th `[[section]]`) in `text`, by scanning
/// the section's lines: a section read as a plain table has lost the spans toml gives serde.
pub(super) fn key_line(text: &str, key: &str) -> Option<usize> {
    let (section, leaf) = key.strip_prefix('[')?.split_once("] ")?;
    let leaf = leaf.split('[').next()?;
    let (header, nth) = match section.split_once('[') {
        Some((name, index)) => (format!("[[{name}]]"), index.trim_end_matches(']').parse().ok()?),
        None => (format!("[{section}]"), 0),
    };
    let (mut occurrence, mut inside) = (0, false);
    for (i, line) in text.lines().enumerate() {
        let line = line.split('#').next().unwrap_or_default().trim();
        if line.starts_with('[') {
            inside = line == header && occurrence == nth;
            occurrence += usize::from(line == header);
        } else if inside && line.split('=').next().map(str::trim) == Some(leaf) {
            return Some(i + 1);
        }
    }
    None
}

/// `[section] key` from a serde path such as `laws.sets[1].E_m` (`[laws.sets[1]] E_m`), with `leaf`
/// appended when given.
pub(super) fn key_of(path: &serde_path_to_error::Path, leaf: Option<&str>) -> String {
    use serde_path_to_error::Segment;
    let mut parts: Vec<String> = Vec::new();
    for segment in path.iter() {
        match segment {
            Segment::Map { key } => parts.push(key.clone()),
            Segment::Seq { index } => match parts.last_mut() {
                Some(last) => last.push_str(&format!("[{index}]")),
                None => parts.push(format!("[{index}]")),
            },
            Segment::Enum { .. } | Segment::Unknown => {}
        }
    }
    parts.extend(leaf.map(str::to_string));
    match parts.split_last() {
        None => String::new(),
        Some((leaf, [])) => leaf.clone(),
        Some((leaf, section)) => format!("[{}] {leaf}", section.join(".")),
    }
}

/// (found, expected) of serde's "invalid type: string \"x\", expected f64" (or "invalid value").
pub(super) fn type_mismatch(message: &str) -> Option<(&str, &str)> {
    let rest = message.strip_prefix("invalid type: ").or_else(|| message.strip_prefix("invalid value: "))?;
    rest.rsplit_once(", expected ")
}

/// The name in backquotes after `prefix`.
pub(super) fn quoted_after<'a>(message: &'a str, prefix: &str) -> Option<&'a str> {
    message.strip_prefix(prefix)?.strip_prefix('`')?.split('`').next()
}

/// Serde's name of the expected Rust type, in the scenario's words. Every integer key of a
/// scenario is a positive count or order.
pub(super) fn expected_words(expected: &str) -> String {
    match expected {
        "i64" | "u64" | "u32" | "usize" => "a positive integer".into(),
        "f64" => "a number".into(),
        "a sequence" => "a list".into(),
        "a boolean" => "true or false".into(),
        "a map" => "a table".into(),
        other if other.starts_with("struct ") => "a table".into(),
        other => other.into(),
    }
}

/// Serde's description of the value found, in the scenario's words.
pub(super) fn found_words(found: &str) -> String {
    let value = |prefix: &str| found.strip_prefix(prefix).map(|v| v.trim_matches('`').to_string());
    if let Some(v) = value("string ") {
        format!("the string {v}")
    } else if let Some(v) = value("integer ") {
        format!("the integer {v}")
    } else if let Some(v) = value("floating point ") {
        format!("the number {v}")
    } else if let Some(v) = value("boolean ") {
        v
    } else {
        match found {
            "sequence" => "a list".into(),
            "map" => "a table".into(),
            other => other.into(),
        }
    }
}
