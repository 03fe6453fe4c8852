//! Root-finding (events) in both integrators: y' = -y from y = 1 has y = e^-t, so g = y - 1/2 (and,
//! with IDA, g = y' + 1/2) vanishes at t = ln 2, and g = t - 0.3 at t = 0.3.

use super::*;

const ONE: LinearSolverKind = LinearSolverKind::Band { upper: 0, lower: 0 };

/// y' = -y with two event functions, the first times `scale`; `panic_at` makes the root function
/// panic past that time.
struct Decay {
    panic_at: f64,
    scale: f64,
}

impl Decay {
    fn new() -> Self {
        Decay { panic_at: f64::INFINITY, scale: 1.0 }
    }
}

impl OdeEquations for Decay {
    fn rhs(&mut self, _t: f64, y: &[f64], out: &mut [f64]) -> CallbackResult {
        out[0] = -y[0];
        Ok(())
    }
    fn jacobian(&mut self, _t: f64, _y: &[f64], sink: &mut dyn MatrixSink) -> CallbackResult {
        sink.set(0, 0, -1.0);
        Ok(())
    }
    fn root_count(&self) -> usize {
        2
    }
    fn roots(&mut self, t: f64, y: &[f64], out: &mut [f64]) -> CallbackResult {
        assert!(t < self.panic_at, "root function at t = {t}");
        out[0] = self.scale * (y[0] - 0.5);
        out[1] = t - 0.3;
        Ok(())
    }
}

impl DaeEquations for Decay {
    fn residual(&mut self, _t: f64, y: &[f64], yp: &[f64], out: &mut [f64]) -> CallbackResult {
        out[0] = yp[0] + y[0];
        Ok(())
    }
    fn jacobian(&mut self, _t: f64, cj: f64, _y: &[f64], _yp: &[f64], sink: &mut dyn MatrixSink) -> CallbackResult {
        sink.set(0, 0, 1.0 + cj);
        Ok(())
    }
    fn root_count(&self) -> usize {
        2
    }
    fn roots(&mut self, t: f64, _y: &[f64], yp: &[f64], out: &mut [f64]) -> CallbackResult {
        assert!(t < self.panic_at, "root function at t = {t}");
        out[0] = self.scale * (yp[0] + 0.5);
        out[1] = t - 0.3;
        Ok(())
    }
}

/// Step to t = 1, collecting (t, root info) at every step that ends at a root.
fn events(mut step: impl FnMut() -> Result<(Step, Vec<i32>), Error>) -> Vec<(f64, Vec<i32>)> {
    let mut found = Vec::new();
    loop {
        let (s, info) = step().unwrap();
        if s.root {
            found.push((s.t, info));
        }
        if s.reached_stop {
            return found;
        }
    }
}

/// The events CVODE finds on `decay` from y = 1 to t = 1.
fn cvode_events(decay: Decay) -> Vec<(f64, Vec<i32>)> {
    let mut cv = Cvode::new(1, decay, ONE, &test_tolerances(), Kernels::Rust).unwrap();
    cv.reinit(0.0, &[1.0]).unwrap();
    cv.set_stop_time(1.0).unwrap();
    events(|| {
        let s = cv.step(1.0)?;
        Ok((s, if s.root { cv.root_info()? } else { Vec::new() }))
    })
}

/// The events IDA finds on `decay` from y = 1, y' = -1 to t = 1.
fn ida_events(decay: Decay) -> Vec<(f64, Vec<i32>)> {
    let mut ida = Ida::new(&[true], decay, ONE, &test_tolerances(), Kernels::Rust).unwrap();
    ida.reinit(0.0, &[1.0], &[-1.0]).unwrap();
    ida.set_stop_time(1.0).unwrap();
    events(|| {
        let s = ida.step(1.0)?;
        Ok((s, if s.root { ida.root_info()? } else { Vec::new() }))
    })
}

/// `direction`: how the first event function crosses zero (y - 1/2 falls, y' + 1/2 rises).
fn check(found: &[(f64, Vec<i32>)], direction: i32, what: &str) {
    assert_eq!(found.len(), 2, "{what}: {found:?}");
    assert!((found[0].0 - 0.3).abs() < 1e-12 && found[0].1 == [0, 1], "{what}: {found:?}");
    // The first crosses zero at ln 2, located on the interpolant (held to the tolerances).
    assert!((found[1].0 - 2f64.ln()).abs() < 1e-8 && found[1].1 == [direction, 0], "{what}: {found:?}");
}

#[test]
fn cvode_stops_at_each_root_and_says_which() {
    check(&cvode_events(Decay::new()), -1, "CVODE");
}

#[test]
fn ida_stops_at_each_root_with_y_prime_in_the_event_function() {
    check(&ida_events(Decay::new()), 1, "IDA");
}

/// An event function of size 1e-200 (as phi - eps_f with eps_f = 1e-200 at rest): the product of
/// its values on either side of the root underflows, yet the crossing is found where it is.
#[test]
fn tiny_event_functions_are_located_as_unit_ones() {
    check(&cvode_events(Decay { scale: 1e-200, ..Decay::new() }), -1, "CVODE");
    check(&ida_events(Decay { scale: 1e-200, ..Decay::new() }), 1, "IDA");
}

#[test]
fn a_panicking_root_function_stops_the_integrator_with_its_message() {
    let mut cv =
        Cvode::new(1, Decay { panic_at: 0.1, ..Decay::new() }, ONE, &test_tolerances(), Kernels::Rust).unwrap();
    cv.reinit(0.0, &[1.0]).unwrap();
    let mut ida =
        Ida::new(&[true], Decay { panic_at: 0.1, ..Decay::new() }, ONE, &test_tolerances(), Kernels::Rust).unwrap();
    ida.reinit(0.0, &[1.0], &[-1.0]).unwrap();
    let outcomes =
        [(0..100).try_for_each(|_| cv.step(1.0).map(drop)), (0..100).try_for_each(|_| ida.step(1.0).map(drop))];
    for outcome in outcomes {
        match outcome {
            Err(Error::Panic { callback: "root function", message }) => {
                assert!(message.starts_with("root function at t = "))
            }
            other => panic!("{other:?}"),
        }
    }
}
