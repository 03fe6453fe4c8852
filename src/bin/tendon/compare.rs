//! `tendon compare`.

use crate::args::CompareArgs;
use crate::common::*;

pub fn compare(args: CompareArgs) -> Result<(), Failure> {
    use tendon::analysis::compare::{compare_files, format_report, CompareOptions};
    if let Some(tol) = args.tol.filter(|tol| !(tol.is_finite() && *tol >= 0.0)) {
        return Err(Failure::input(format!("--tol: {tol} is not allowed: must be a finite number >= 0")));
    }
    let opts = CompareOptions { columns: args.columns, tol: args.tol, allow_partial: args.allow_partial };
    let comparison = compare_files(&args.reference, &args.other, &opts).map_err(Failure::of)?;
    say!("{}", format_report(&comparison).trim_end());
    let failures = comparison.failures();
    match failures.first() {
        None => Ok(()),
        Some(first) => Err(Failure {
            code: EXIT_SOLVER,
            message: format!(
                "{} fails against {}: {first}{}",
                args.other.display(),
                args.reference.display(),
                match failures.len() {
                    1 => String::new(),
                    2 => " (and 1 more failure, listed above)".to_string(),
                    n => format!(" (and {} more failures, listed above)", n - 1),
                }
            ),
        }),
    }
}
