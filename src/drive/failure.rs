//! Why a run stopped before its end, what kind of failure that is, and what to tell the user.

use super::cancel::signal_name;
use crate::discretisation::BoundaryError;
use crate::scene::number;
use crate::sundials::{Error, FlagKind};

/// Why a run stopped before its end.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum Stop {
    /// SUNDIALS gave up.
    #[error("{0}")]
    Solver(#[from] Error),
    /// The run took `limit` internal steps without reaching its end (counted by the driver: in
    /// one-step mode SUNDIALS' own limit applies per call, i.e. never).
    #[error("took the limit of {limit} internal steps ([solver] max_steps)")]
    StepLimit {
        /// The limit.
        limit: u64,
    },
    /// The run's [`super::Cancel`] handle was set (by `signal`) and the run stopped between steps.
    #[error("stopped by {}", signal_name(*signal))]
    Interrupted {
        /// The signal's number.
        signal: i32,
    },
    /// The prescribed displacement rate cannot be delivered through the muscle face (at Z = 0).
    #[error("at t = {}, Z = 0: {error}", number(*t))]
    Infeasible {
        /// When.
        t: f64,
        /// Why the face cannot deliver it.
        #[source]
        error: BoundaryError,
    },
    /// The porosity left the physical range (J <= 0 or zero porosity, phi <= -Phi_0) at Z.
    #[error(
        "at t = {}, Z = {}: phi = {phi:e} left the physical range phi > {floor} (zero porosity or J <= 0)",
        number(*t),
        number(*z)
    )]
    OutOfRange {
        /// When.
        t: f64,
        /// Where.
        z: f64,
        /// The porosity there.
        phi: f64,
        /// The least porosity allowed, -min(Phi_0, 1).
        floor: f64,
    },
    /// Fibril breaking softened the loading envelope at Z (its slope reached zero): the diffusion
    /// problem is ill-posed from t on.
    #[error(
        "at t = {}, Z = {}: fibril breaking softens the tendon (the loading envelope's slope ds'/dJ reached zero): the problem is ill-posed from here on",
        number(*t),
        number(*z)
    )]
    IllPosed {
        /// When.
        t: f64,
        /// Where.
        z: f64,
    },
    /// `restarts` steps since the last mode switch ended on roots that switched nothing, the last
    /// of them of the event function at Z (`event` says which): it hovers at zero and the run
    /// would make no progress.
    #[error(
        "at t = {}, Z = {}: {restarts} steps since the last switch ended on events that switched nothing, the last of {event}",
        number(*t),
        number(*z)
    )]
    EventStall {
        /// When.
        t: f64,
        /// Where.
        z: f64,
        /// Which event function, in words.
        event: String,
        /// How many such steps.
        restarts: u64,
    },
}

/// The kinds of [`Stop`], each with its advice: every decision about a failure (its advice, its
/// status in run.json, whether it was a request) is made on its kind.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum FailureKind {
    /// SUNDIALS' own step limit within one call.
    TooMuchWork,
    /// The driver's step limit (`[solver] max_steps`).
    StepLimit,
    /// SUNDIALS could not meet the tolerances in double precision.
    TooMuchAccuracy,
    /// Repeated error test failures.
    ErrorTest,
    /// Repeated nonlinear (Newton) convergence failures.
    Convergence,
    /// Any other SUNDIALS failure.
    Solver,
    /// The run was cancelled ([`Stop::Interrupted`]).
    Interrupted,
    /// [`Stop::Infeasible`].
    Infeasible,
    /// [`Stop::OutOfRange`].
    OutOfRange,
    /// [`Stop::IllPosed`].
    IllPosed,
    /// [`Stop::EventStall`].
    EventStall,
}

impl FailureKind {
    /// What to tell a user whose run failed so.
    pub fn advice(self) -> &'static str {
        match self {
            FailureKind::Infeasible => {
                "the prescribed shortening (or extension) is faster than the tendon can drain: slow it down"
            }
            FailureKind::OutOfRange => "the load drives the tendon beyond zero porosity: reduce the compression",
            FailureKind::IllPosed => {
                "beyond this load the fibrils break faster than they stiffen: lower the load or raise failure_strain"
            }
            FailureKind::EventStall => {
                "an event function hovers at zero without switching anything: try the other [solver] method, or another atol"
            }
            FailureKind::StepLimit | FailureKind::TooMuchWork => "raise [solver] max_steps, or loosen rtol/atol",
            FailureKind::Convergence | FailureKind::ErrorTest => {
                "loosen rtol/atol or use more cells; check the load is reachable"
            }
            FailureKind::TooMuchAccuracy => "rtol/atol are below what double precision can deliver: loosen them",
            FailureKind::Interrupted => "the run was stopped on request; run it again for the whole result",
            FailureKind::Solver => "see the SUNDIALS message; try looser tolerances or a different [solver] method",
        }
    }
}

impl crate::exit::Classified for Stop {
    fn class(&self) -> crate::exit::ErrorClass {
        crate::exit::ErrorClass::Solver
    }
}

impl Stop {
    /// What kind of failure this is.
    pub fn kind(&self) -> FailureKind {
        match self {
            Stop::Solver(e) => match e.kind() {
                FlagKind::TooMuchWork => FailureKind::TooMuchWork,
                FlagKind::TooMuchAccuracy => FailureKind::TooMuchAccuracy,
                FlagKind::ErrorTest => FailureKind::ErrorTest,
                FlagKind::Convergence => FailureKind::Convergence,
                FlagKind::Other => FailureKind::Solver,
            },
            Stop::StepLimit { .. } => FailureKind::StepLimit,
            Stop::Interrupted { .. } => FailureKind::Interrupted,
            Stop::Infeasible { .. } => FailureKind::Infeasible,
            Stop::OutOfRange { .. } => FailureKind::OutOfRange,
            Stop::IllPosed { .. } => FailureKind::IllPosed,
            Stop::EventStall { .. } => FailureKind::EventStall,
        }
    }

    /// What to tell the user.
    pub fn advice(&self) -> &'static str {
        self.kind().advice()
    }

    /// A short label recorded in run.json (SUNDIALS' flag name for solver failures).
    pub fn flag_name(&self) -> &str {
        match self {
            Stop::Solver(e) => e.flag_name(),
            Stop::StepLimit { .. } => "MAX_STEPS",
            Stop::Interrupted { .. } => "INTERRUPTED",
            Stop::Infeasible { .. } => "INFEASIBLE_RATE",
            Stop::OutOfRange { .. } => "PHI_OUT_OF_RANGE",
            Stop::IllPosed { .. } => "ILL_POSED",
            Stop::EventStall { .. } => "EVENT_STALL",
        }
    }

    /// The line that reports `model`'s failed run, on the command line and in a sweep's table: a
    /// solver failure at the time reached; any other stop with its own time and place (they are in
    /// its message); an interruption without advice.
    pub fn report(&self, model: &str, t_reached: f64) -> String {
        match (self.kind(), self.found_after(t_reached)) {
            (FailureKind::Interrupted, _) => format!("{model}: {self} at t = {}", number(t_reached)),
            (_, true) => format!("{model}: {} ({})", self.message(t_reached), self.advice()),
            (
                FailureKind::Infeasible | FailureKind::OutOfRange | FailureKind::IllPosed | FailureKind::EventStall,
                _,
            ) => {
                format!("{model}: stopped {self} ({})", self.advice())
            }
            _ => format!("{model}: solver failed at t = {}: {self} ({})", number(t_reached), self.advice()),
        }
    }

    /// The stop in words, as run.json records it. A cause found by the step after the last state
    /// kept (an infeasible rate, a porosity out of range) is led by that state's time, `t_reached`:
    /// the results, and their volume balance, end there.
    pub fn message(&self, t_reached: f64) -> String {
        if self.found_after(t_reached) {
            format!("stopped at t = {} (the last state kept); the step after it failed {self}", number(t_reached))
        } else {
            self.to_string()
        }
    }

    /// Whether the stop's own time is past the last state kept.
    fn found_after(&self, t_reached: f64) -> bool {
        match self {
            Stop::Infeasible { t, .. } | Stop::OutOfRange { t, .. } => *t > t_reached,
            _ => false,
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::sundials::Module;

    fn flag(module: Module, flag: i32, name: &str) -> Stop {
        let (function, name, message) = ("IDASolve", name.into(), String::new());
        Stop::Solver(Error::Flag { module, function, flag, name, message })
    }

    /// Repeated convergence or error-test failures (the flags of ida.h and cvode.h) are advised as
    /// such, with the failure line's form; an unknown flag points to SUNDIALS' message.
    #[test]
    fn convergence_failures_get_their_advice() {
        for (module, value, name) in [
            (Module::Ida, -4, "IDA_CONV_FAIL"),
            (Module::Cvode, -4, "CV_CONV_FAILURE"),
            (Module::Ida, -3, "IDA_ERR_FAIL"),
            (Module::Cvode, -3, "CV_ERR_FAILURE"),
        ] {
            let stop = flag(module, value, name);
            assert_eq!(stop.advice(), "loosen rtol/atol or use more cells; check the load is reachable", "{name}");
        }
        assert_eq!(
            flag(Module::Ida, -4, "IDA_CONV_FAIL").report("FIB", 0.5),
            "FIB: solver failed at t = 0.5: IDASolve failed with IDA_CONV_FAIL \
             (loosen rtol/atol or use more cells; check the load is reachable)"
        );
        assert!(flag(Module::Ida, -12, "IDA_LINESEARCH_FAIL").advice().starts_with("see the SUNDIALS message"));
    }

    #[test]
    fn the_driver_s_own_stops_are_reported_in_their_words() {
        let limit = Stop::StepLimit { limit: 10 };
        assert_eq!(limit.kind(), FailureKind::StepLimit);
        assert_eq!(limit.flag_name(), "MAX_STEPS");
        assert!(limit
            .report("NH", 2.0)
            .ends_with("([solver] max_steps) (raise [solver] max_steps, or loosen rtol/atol)"));
        let stop = Stop::Interrupted { signal: 2 };
        assert_eq!(stop.report("FIB", 1.5), "FIB: stopped by SIGINT at t = 1.5");
        assert_eq!(stop.flag_name(), "INTERRUPTED");
        let ill = Stop::IllPosed { t: 3.0, z: 0.25 };
        assert!(ill.report("FIB", 3.0).starts_with("FIB: stopped at t = 3, Z = 0.25: fibril breaking"));
        let event = "cell 1: on the envelope, its rate d phi/dt falling through zero".to_string();
        let stall = Stop::EventStall { t: 65.5, z: 0.0375, event, restarts: 100 };
        assert_eq!(stall.flag_name(), "EVENT_STALL");
        assert!(stall.report("FIB", 65.5).starts_with(
            "FIB: stopped at t = 65.5, Z = 0.0375: 100 steps since the last switch ended on events that switched nothing, the last of cell 1: on the envelope"
        ));
    }

    /// Every message in a chain, the error's own first, walking `source()`.
    fn chain(error: &dyn std::error::Error) -> Vec<String> {
        std::iter::successors(Some(error), |e| e.source()).map(|e| e.to_string()).collect()
    }

    /// A solver stop reaches the SUNDIALS error it wraps through `source()`, and an infeasible
    /// boundary reaches the law's missing preimage; each message contains the one below it.
    #[test]
    fn wrapped_errors_are_reachable_through_source() {
        let stop = flag(Module::Ida, -4, "IDA_CONV_FAIL");
        let inner = std::error::Error::source(&stop).and_then(|e| e.downcast_ref::<Error>());
        assert!(matches!(inner, Some(Error::Flag { flag: -4, .. })), "{inner:?}");
        assert_eq!(chain(&stop), ["IDASolve failed with IDA_CONV_FAIL"; 2]);

        let missing = crate::physics::NoPreimage {
            law: "NH",
            s_star: 2.0,
            bound: crate::physics::StressBound::Below { stress: -1.0 },
        };
        let stop = Stop::Infeasible { t: 0.5, error: BoundaryError::Unreachable(missing.clone()) };
        let messages = chain(&stop);
        assert_eq!(messages.len(), 3, "{messages:?}");
        let deepest = std::error::Error::source(&stop).and_then(|e| e.source());
        assert_eq!(deepest.and_then(|e| e.downcast_ref::<crate::physics::NoPreimage>()), Some(&missing));
        assert!(messages[0].starts_with("at t = 0.5, Z = 0: "), "{}", messages[0]);
        assert!(messages.windows(2).all(|w| w[0].ends_with(&w[1])), "{messages:?}");
        assert_eq!(messages[2], missing.to_string());
    }
}
