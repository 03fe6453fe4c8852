//! The documentation against the tool, so that it cannot rot unnoticed:
//! - every relative link of README.md and docs/*.md names a file that exists, and an anchor
//!   (`#...`) a heading of that file; no line is over 200 characters;
//! - every long flag of every command (from `tendon <command> --help`) appears in README.md or docs/;
//! - every scenario key, from the shipped scenarios and from the lists the parser itself gives in its
//!   messages, appears in docs/scenarios.md (sweep keys in docs/sweeps.md), and the complete scenario
//!   examples of README.md and docs/scenarios.md are valid scenarios.
//!
//! Keys are documented by their dotted TOML path in backquotes (`material.E_f`, `load.phases.shape`),
//! the path a sweep varies. Three kinds of value are documented once for all their places: a profile
//! along Z (its keys in the *Profiles along Z* section), a figure's options (`plot.<figure>.t`), and a
//! law set (`laws.sets`: the `[material]` keys).

use std::collections::BTreeSet;
use std::io::Read;
use std::path::{Path, PathBuf};
use std::process::{Command, Stdio};
use std::time::{Duration, Instant};
use tendon::scenario::Scenario;
use tendon::scene::Overrides;

mod commands;
mod keys;

const ROOT: &str = env!("CARGO_MANIFEST_DIR");

fn read(path: &Path) -> String {
    std::fs::read_to_string(path).unwrap_or_else(|e| panic!("{}: {e}", path.display()))
}

/// README.md and every docs/*.md.
fn documents() -> Vec<PathBuf> {
    let mut docs: Vec<PathBuf> = std::fs::read_dir(Path::new(ROOT).join("docs"))
        .unwrap()
        .map(|e| e.unwrap().path())
        .filter(|p| p.extension().is_some_and(|x| x == "md"))
        .collect();
    docs.sort();
    docs.insert(0, Path::new(ROOT).join("README.md"));
    docs
}

/// Every document's text, one after another (where flags may be documented).
fn all_text() -> String {
    documents().iter().map(|d| read(d)).collect::<Vec<_>>().join("\n")
}

/// The lines of Markdown text outside fenced code blocks, with inline code removed: what can hold
/// links and headings.
fn prose(text: &str) -> Vec<String> {
    let mut fenced = false;
    let mut lines = Vec::new();
    for line in text.lines() {
        if line.trim_start().starts_with("```") {
            fenced = !fenced;
            continue;
        }
        if !fenced {
            // Inline code spans: every other piece between backquotes.
            lines.push(line.split('`').step_by(2).collect::<Vec<_>>().join(""));
        }
    }
    lines
}

/// The targets of the Markdown links and images (`](target)`) and HTML images (`src="target"`).
fn links(text: &str) -> Vec<String> {
    let mut out = Vec::new();
    for line in prose(text) {
        let mut rest = line.as_str();
        while let Some(i) = rest.find("](") {
            rest = &rest[i + 2..];
            if let Some(end) = rest.find(')') {
                out.push(rest[..end].trim().to_string());
                rest = &rest[end..];
            }
        }
        let mut rest = line.as_str();
        while let Some(i) = rest.find("src=\"") {
            rest = &rest[i + 5..];
            if let Some(end) = rest.find('"') {
                out.push(rest[..end].to_string());
                rest = &rest[end..];
            }
        }
    }
    out
}

/// GitHub's anchor of a heading: lower case, letters, digits, `-` and `_` kept, spaces made `-`,
/// the rest dropped.
fn slug(heading: &str) -> String {
    heading
        .trim()
        .to_lowercase()
        .chars()
        .filter_map(|c| match c {
            ' ' => Some('-'),
            c if c.is_alphanumeric() || c == '-' || c == '_' => Some(c),
            _ => None,
        })
        .collect()
}

/// The anchors of a document's headings (a repeated heading gets `-1`, `-2`, ... as on GitHub).
fn anchors(text: &str) -> BTreeSet<String> {
    let mut fenced = false;
    let mut seen = BTreeSet::new();
    for line in text.lines() {
        if line.trim_start().starts_with("```") {
            fenced = !fenced;
            continue;
        }
        if fenced || !line.starts_with('#') {
            continue;
        }
        let base = slug(line.trim_start_matches('#'));
        let mut anchor = base.clone();
        let mut n = 0;
        while seen.contains(&anchor) {
            n += 1;
            anchor = format!("{base}-{n}");
        }
        seen.insert(anchor);
    }
    seen
}

/// The dead links of one document, each as `file: target (why)`.
fn dead_links(doc: &Path) -> Vec<String> {
    let text = read(doc);
    let mut dead = Vec::new();
    for target in links(&text) {
        if target.contains("://") || target.starts_with("mailto:") {
            continue;
        }
        let (file, anchor) = target.split_once('#').unwrap_or((&target, ""));
        let path = if file.is_empty() { doc.to_path_buf() } else { doc.parent().unwrap().join(file) };
        let name = doc.strip_prefix(ROOT).unwrap_or(doc).display().to_string();
        if !path.exists() {
            dead.push(format!("{name}: {target} (no such file)"));
        } else if !anchor.is_empty()
            && path.extension().is_some_and(|x| x == "md")
            && !anchors(&read(&path)).contains(anchor)
        {
            dead.push(format!("{name}: {target} (no such heading)"));
        }
    }
    dead
}

#[test]
fn every_relative_link_resolves_to_a_file_and_a_heading() {
    let docs = documents();
    assert!(docs.len() >= 8, "README.md and the manual: {docs:?}");
    let dead: Vec<String> = docs.iter().flat_map(|d| dead_links(d)).collect();
    assert!(dead.is_empty(), "dead links:\n{}", dead.join("\n"));
}

#[test]
fn no_line_of_the_documents_is_over_200_characters() {
    let mut long = Vec::new();
    for doc in documents() {
        for (i, line) in read(&doc).lines().enumerate() {
            if line.chars().count() > 200 {
                long.push(format!("{}:{}", doc.strip_prefix(ROOT).unwrap_or(&doc).display(), i + 1));
            }
        }
    }
    assert!(long.is_empty(), "lines over 200 characters: {long:?}");
}

#[test]
fn the_link_check_sees_dead_links_and_headings() {
    let doc = std::env::temp_dir().join(format!("tendon-docs-{}.md", std::process::id()));
    std::fs::write(
        &doc,
        "# A `[load]` heading, and more\n\n[ok](#a-load-heading-and-more) [gone](no-such-file.md) \
         [bad](#no-such-heading)\n\n```sh\n# not a heading\n[not](a-link)\n```\n<img src=\"missing.png\">\n",
    )
    .unwrap();
    let dead = dead_links(&doc);
    std::fs::remove_file(&doc).unwrap();
    assert_eq!(dead.len(), 3, "{dead:?}");
    assert!(dead[0].contains("no-such-file.md") && dead[1].contains("#no-such-heading"), "{dead:?}");
    assert!(dead[2].contains("missing.png"), "{dead:?}");
}

/// `tendon ARGS` with a time limit: its standard output (it must succeed).
fn tendon(args: &[&str]) -> String {
    let mut child = Command::new(env!("CARGO_BIN_EXE_tendon"))
        .args(args)
        .stdout(Stdio::piped())
        .stderr(Stdio::null())
        .spawn()
        .unwrap();
    let mut stdout = child.stdout.take().unwrap();
    let reader = std::thread::spawn(move || {
        let mut text = String::new();
        stdout.read_to_string(&mut text).map(|_| text)
    });
    let deadline = Instant::now() + Duration::from_secs(60);
    let status = loop {
        if let Some(status) = child.try_wait().unwrap() {
            break status;
        }
        if Instant::now() > deadline {
            let _ = child.kill();
            let _ = child.wait();
            panic!("tendon {args:?} took more than 60 s");
        }
        std::thread::sleep(Duration::from_millis(20));
    };
    assert!(status.success(), "tendon {args:?}: {status}");
    reader.join().unwrap().unwrap()
}

/// The subcommands a `--help` text lists under `Commands:` (without `help`).
fn subcommands(help: &str) -> Vec<String> {
    help.lines()
        .skip_while(|l| !l.starts_with("Commands:"))
        .skip(1)
        .take_while(|l| !l.trim().is_empty())
        .filter_map(|l| l.split_whitespace().next())
        .filter(|c| *c != "help")
        .map(str::to_string)
        .collect()
}

/// The long flags (`--name`) a text mentions.
fn long_flags(text: &str) -> BTreeSet<String> {
    let mut flags = BTreeSet::new();
    let mut rest = text;
    while let Some(i) = rest.find("--") {
        let name: String = rest[i + 2..].chars().take_while(|c| c.is_ascii_alphanumeric() || *c == '-').collect();
        if name.starts_with(|c: char| c.is_ascii_lowercase()) {
            flags.insert(format!("--{name}"));
        }
        rest = &rest[i + 2 + name.len()..];
    }
    flags
}

/// Whether `text` mentions `flag` itself (not only a longer flag it begins).
fn mentions(text: &str, flag: &str) -> bool {
    text.match_indices(flag)
        .any(|(i, _)| !text[i + flag.len()..].starts_with(|c: char| c.is_ascii_alphanumeric() || c == '-' || c == '_'))
}

#[test]
fn every_long_flag_of_every_command_is_documented() {
    let commands = subcommands(&tendon(&["--help"]));
    assert!(commands.len() >= 9, "tendon --help lists its commands: {commands:?}");
    let mut missing = Vec::new();
    let text = all_text();
    let mut seen = 0;
    let mut queue: Vec<Vec<String>> = commands.into_iter().map(|c| vec![c]).collect();
    while let Some(command) = queue.pop() {
        let mut args: Vec<&str> = command.iter().map(String::as_str).collect();
        args.push("--help");
        let help = tendon(&args);
        queue.extend(subcommands(&help).into_iter().map(|s| [command.clone(), vec![s]].concat()));
        for flag in long_flags(&help) {
            seen += 1;
            if flag != "--help" && flag != "--version" && !mentions(&text, &flag) {
                missing.push(format!("tendon {} {flag}", command.join(" ")));
            }
        }
    }
    assert!(seen >= 30, "the help texts name their flags ({seen} seen)");
    assert!(missing.is_empty(), "flags in no document:\n{}", missing.join("\n"));
    assert!(!mentions("--cells-max and --cellsx", "--cells") && mentions("`--cells N`", "--cells"));
}
