//! Regression tests of the wrapper's safety checks: what safe code can hand the integrators is
//! refused with an error instead of reaching SUNDIALS. The FFI halves run under valgrind (docs/testing.md,
//! *Miri and valgrind*), which also sees what the plain runs cannot: a write past a vector or a use after free.

use super::*;

fn tolerances() -> Tolerances {
    Tolerances { rtol: 1e-8, atol: 1e-10, max_steps: 1000, ..Tolerances::default() }
}

const TRIDIAGONAL: LinearSolverKind = LinearSolverKind::Band { upper: 1, lower: 1 };

/// y' = -y on n unknowns, from y = 1, one step taken.
fn cvode(n: usize, kernels: Kernels) -> Cvode<impl OdeEquations> {
    let rhs = Box::new(|_t: f64, y: &[f64], dy: &mut [f64]| {
        dy.iter_mut().zip(y).for_each(|(d, y)| *d = -y);
        Ok(())
    });
    let jacobian = Box::new(move |_t: f64, _y: &[f64], jac: &mut dyn MatrixSink| {
        (0..n).for_each(|i| jac.set(i, i, -1.0));
        Ok(())
    });
    let mut cv = Cvode::new(n, OdeClosures(rhs, jacobian), TRIDIAGONAL, &tolerances(), kernels).unwrap();
    cv.reinit(0.0, &vec![1.0; n]).unwrap();
    cv.step(1.0).unwrap();
    cv
}

/// y' + y = 0 as a DAE on n unknowns, from y = 1, one step taken.
fn ida(n: usize, kernels: Kernels) -> Ida<impl DaeEquations> {
    let residual = Box::new(|_t: f64, y: &[f64], yp: &[f64], r: &mut [f64]| {
        r.iter_mut().zip(y.iter().zip(yp)).for_each(|(r, (y, yp))| *r = yp + y);
        Ok(())
    });
    let jacobian = Box::new(move |_t: f64, cj: f64, _y: &[f64], _yp: &[f64], jac: &mut dyn MatrixSink| {
        (0..n).for_each(|i| jac.set(i, i, 1.0 + cj));
        Ok(())
    });
    let mut ida =
        Ida::new(&vec![true; n], DaeClosures(residual, jacobian), TRIDIAGONAL, &tolerances(), kernels).unwrap();
    ida.reinit(0.0, &vec![1.0; n], &vec![-1.0; n]).unwrap();
    ida.step(1.0).unwrap();
    ida
}

fn assert_refused<T>(result: Result<T, Error>, what: &str, expected: &str) {
    match result {
        Err(Error::Argument { message, .. }) => assert!(message.contains(expected), "{what}: {message}"),
        Err(e) => panic!("{what}: {e}, expected an argument error"),
        Ok(_) => panic!("{what}: accepted, expected an argument error"),
    }
}

#[test]
fn dense_output_refuses_vectors_of_another_kind_length_or_integrator() {
    for kernels in [Kernels::Sundials, Kernels::Rust] {
        let other_kind = if kernels == Kernels::Rust { Kernels::Sundials } else { Kernels::Rust };
        let (mut cv, mut dae) = (cvode(4, kernels), ida(4, kernels));
        let (foreign_kind, short, same_shape_elsewhere) =
            (cvode(4, other_kind).new_vector().unwrap(), cvode(2, kernels).new_vector().unwrap(), cvode(4, kernels));
        let elsewhere = same_shape_elsewhere.new_vector().unwrap();
        let foreign = format!("got a {} vector", if kernels == Kernels::Rust { "sundials" } else { "rust" });
        for (name, mut v, expected) in [
            ("another kind", foreign_kind.duplicate().unwrap(), foreign.as_str()),
            ("too short", short.duplicate().unwrap(), "of length 2 "),
            ("another integrator", elsewhere.duplicate().unwrap(), "from another integrator"),
        ] {
            assert_refused(cv.dky(0.0, 0, &mut v), &format!("CVODE dky, {name}"), expected);
            assert_refused(dae.dky(0.0, 0, &mut v), &format!("IDA dky, {name}"), expected);
            let mut own = cv.new_vector().unwrap();
            assert_refused(cv.weighted_local_errors(&mut v, &mut own), &format!("CVODE errors, {name}"), expected);
            assert_refused(cv.weighted_local_errors(&mut own, &mut v), &format!("CVODE weights, {name}"), expected);
            let mut own = dae.new_vector().unwrap();
            assert_refused(dae.weighted_local_errors(&mut v, &mut own), &format!("IDA errors, {name}"), expected);
            assert_refused(dae.weighted_local_errors(&mut own, &mut v), &format!("IDA weights, {name}"), expected);
        }
        // The integrator's own vectors work: y(t) at the end of the step is the state.
        let mut out = cv.new_vector().unwrap();
        let t = cv.statistics().unwrap().last_step;
        cv.dky(t, 0, &mut out).unwrap();
        for (a, b) in out.as_slice().iter().zip(cv.y()) {
            assert!((a - b).abs() <= 1e-14, "CVODE dky {a} y {b}");
        }
        // A derivative order that does not fit a C int is refused, not wrapped to 0.
        assert_refused(cv.dky(t, usize::MAX, &mut out), "CVODE k", "does not fit");
        let mut out = dae.new_vector().unwrap();
        let t = dae.statistics().unwrap().last_step;
        dae.dky(t, 0, &mut out).unwrap();
        for (a, b) in out.as_slice().iter().zip(dae.y()) {
            assert!((a - b).abs() <= 1e-14, "IDA dky {a} y {b}");
        }
    }
}

#[test]
fn empty_problems_are_refused() {
    for kernels in [Kernels::Sundials, Kernels::Rust] {
        let rhs = Box::new(|_t: f64, _y: &[f64], _dy: &mut [f64]| Ok(()));
        let jacobian = Box::new(|_t: f64, _y: &[f64], _jac: &mut dyn MatrixSink| Ok(()));
        assert_refused(
            Cvode::new(0, OdeClosures(rhs, jacobian), TRIDIAGONAL, &tolerances(), kernels),
            "CVODE",
            "at least one",
        );
        let residual = Box::new(|_t: f64, _y: &[f64], _yp: &[f64], _r: &mut [f64]| Ok(()));
        let jacobian = Box::new(|_t: f64, _cj: f64, _y: &[f64], _yp: &[f64], _jac: &mut dyn MatrixSink| Ok(()));
        assert_refused(
            Ida::new(&[], DaeClosures(residual, jacobian), TRIDIAGONAL, &tolerances(), kernels),
            "IDA",
            "at least one",
        );
    }
}

#[test]
fn states_of_the_wrong_length_are_refused() {
    let mut cv = cvode(3, Kernels::Rust);
    assert_refused(cv.reinit(0.0, &[1.0; 4]), "CVODE reinit", "4 values for a vector of length 3");
    let mut dae = ida(3, Kernels::Sundials);
    assert_refused(dae.reinit(0.0, &[1.0; 3], &[1.0; 2]), "IDA reinit", "2 values for a vector of length 3");
}

#[test]
fn a_vector_outlives_its_integrator() {
    let mut v = cvode(5, Kernels::Sundials).new_vector().unwrap();
    let w = ida(5, Kernels::Rust).new_vector().unwrap();
    // The integrators (and their last other references to the contexts) are gone.
    v.as_mut_slice().fill(2.0);
    assert_eq!(v.duplicate().unwrap().as_slice(), &[2.0; 5]);
    assert_eq!(w.as_slice().len(), 5);
}

#[test]
fn each_error_carries_only_its_own_message() {
    let mut cv = cvode(3, Kernels::Rust);
    let mut out = cv.new_vector().unwrap();
    let bad_t = cv.dky(-5.0, 0, &mut out).unwrap_err().to_string();
    assert!(bad_t.contains("CV_BAD_T") && bad_t.contains("Illegal value for t"), "{bad_t}");
    let t = cv.statistics().unwrap().last_step;
    let bad_k = cv.dky(t, 9, &mut out).unwrap_err().to_string();
    assert!(bad_k.contains("CV_BAD_K") && !bad_k.contains("Illegal value for t"), "{bad_k}");
}

#[test]
fn a_panicking_callback_stops_the_integrator_with_its_message() {
    let rhs = Box::new(|t: f64, _y: &[f64], _dy: &mut [f64]| if t > 0.0 { panic!("rhs at t = {t}") } else { Ok(()) });
    let jacobian = Box::new(|_t: f64, _y: &[f64], _jac: &mut dyn MatrixSink| Ok(()));
    let mut cv = Cvode::new(2, OdeClosures(rhs, jacobian), TRIDIAGONAL, &tolerances(), Kernels::Rust).unwrap();
    cv.reinit(0.0, &[1.0, 1.0]).unwrap();
    match cv.step(1.0) {
        Err(Error::Panic { callback: "right-hand side", message }) => assert!(message.starts_with("rhs at t = ")),
        other => panic!("{:?}", other.map(drop)),
    }
}

#[test]
fn the_version_is_read_once_and_the_same_on_every_thread() {
    let versions: Vec<String> = std::thread::scope(|s| {
        (0..8)
            .map(|_| s.spawn(|| sundials_version().0))
            .collect::<Vec<_>>()
            .into_iter()
            .map(|h| h.join().unwrap())
            .collect()
    });
    let (runtime, headers) = sundials_version();
    assert!(versions.iter().all(|v| *v == runtime), "{versions:?}");
    // Debian's library and headers come from one package.
    assert_eq!(runtime, headers);
}
