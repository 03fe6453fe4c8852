//! What kind of failure an error is, for whoever reports it: each error type of the crate says its
//! own class ([`Classified`]), and the command line turns a class into its exit status in one place
//! ([`ErrorClass::exit_status`], the statuses the README documents).

/// The three ways a command can fail.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum ErrorClass {
    /// The run could not be carried out to its end (a solver failure, a stop before the end).
    Solver,
    /// Bad input: a scenario, a flag value, a file to read.
    Input,
    /// The results could not be written (or a folder could not be claimed).
    Output,
}

impl ErrorClass {
    /// The process exit status of a command that failed so: 1, 2 or 3.
    pub const fn exit_status(self) -> u8 {
        match self {
            ErrorClass::Solver => 1,
            ErrorClass::Input => 2,
            ErrorClass::Output => 3,
        }
    }
}

/// An error that knows its class.
pub trait Classified: std::error::Error {
    /// The class, which sets the exit status.
    fn class(&self) -> ErrorClass;
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_classes_have_the_documented_statuses() {
        let statuses: Vec<u8> =
            [ErrorClass::Solver, ErrorClass::Input, ErrorClass::Output].map(ErrorClass::exit_status).into();
        assert_eq!(statuses, [1, 2, 3]);
    }
}
