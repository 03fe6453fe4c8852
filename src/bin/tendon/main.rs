//! The `tendon` command line: a thin layer over the library. This file parses the arguments and
//! dispatches to a module per command; each command's failure carries its exit status.

/// Print a line to stdout; a closed pipe (e.g. `| head`) must not stop a run before it writes its files.
macro_rules! say {
    ($($arg:tt)*) => {{
        use std::io::Write;
        let _ = writeln!(std::io::stdout().lock(), $($arg)*);
    }};
}

mod args;
mod bench;
mod common;
mod compare;
mod converge;
mod crosscheck;
mod fit;
mod laws;
mod peers;
mod plot;
mod run;
mod stress;
mod sweep;

use args::{Cli, Command};
use clap::Parser;
use common::{EXIT_INPUT, EXIT_OUTPUT};
use std::process::ExitCode;

/// The first line of a clap error; one ending in a colon ("the following required arguments were not
/// provided:") takes the indented lines below it, so the missing argument is named.
fn first_line(text: &str) -> String {
    let mut lines = text.lines();
    let first = lines.next().unwrap_or_default().trim_start_matches("error: ").trim_end();
    if !first.ends_with(':') {
        return first.to_string();
    }
    let listed: Vec<&str> =
        lines.take_while(|l| l.starts_with(char::is_whitespace) && !l.trim().is_empty()).map(str::trim).collect();
    format!("{first} {}", listed.join(", "))
}

/// The values clap would list below its first line ("[possible values: ...]"), for an invalid one.
fn allowed_values(e: &clap::Error) -> String {
    use clap::error::{ContextKind, ContextValue};
    match e.get(ContextKind::ValidValue) {
        Some(ContextValue::Strings(values)) if !values.is_empty() => format!(": allowed: {}", values.join(", ")),
        _ => String::new(),
    }
}

fn main() -> ExitCode {
    // Panics are caught below and reported in one line; the default hook would print a backtrace hint.
    std::panic::set_hook(Box::new(|_| {}));
    let cli = match Cli::try_parse() {
        Ok(cli) => cli,
        Err(e) if !e.use_stderr() => e.exit(),
        Err(e) => {
            // clap's own error in one line, with the status of every other bad input.
            let text = e.render().to_string();
            eprintln!("tendon: {}{} (see --help)", first_line(&text), allowed_values(&e));
            return ExitCode::from(EXIT_INPUT);
        }
    };
    if let Err(e) = tendon::stop::catch_file_size_signal() {
        eprintln!("tendon: cannot handle SIGXFSZ: {e}");
        return ExitCode::from(EXIT_OUTPUT);
    }
    let outcome = std::panic::catch_unwind(|| match cli.command {
        Command::Run(args) => run::run(args),
        Command::Laws(args) => laws::laws(args),
        Command::Compare(args) => compare::compare(args),
        Command::Plot(args) => plot::plot(args),
        Command::Crosscheck(args) => crosscheck::crosscheck(args),
        Command::Converge(args) => converge::converge(args),
        Command::Stress(args) => stress::stress(args),
        Command::Bench(args) => bench::bench(args),
        Command::Sweep(args) => sweep::sweep(args),
        Command::Fit(args) => fit::fit(args),
    });
    match outcome {
        Ok(Ok(())) => ExitCode::SUCCESS,
        Ok(Err(failure)) => {
            eprintln!("tendon: {}", failure.message);
            ExitCode::from(failure.code)
        }
        Err(payload) => {
            let message = payload
                .downcast_ref::<&str>()
                .map(|s| s.to_string())
                .or_else(|| payload.downcast_ref::<String>().cloned())
                .unwrap_or_default();
            eprintln!("tendon: internal error: {message} (please report this)");
            ExitCode::from(101)
        }
    }
}
