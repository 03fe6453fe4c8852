//! Forward sensitivities on CVODES and IDAS: the vector arrays SUNDIALS reads and writes, the calls
//! whose C signature both share (parameter scales, tolerances, error control, the values at a step
//! and between steps, counters) and the arrays' restart, and the staggered corrector both use.

use std::ffi::{c_int, c_long, c_void};

use super::core::Core;
use super::error::{to_c, Error};
use super::vector::NVector;
use sundials_sys::N_Vector;

type Named<F> = (&'static str, F);
type Getter = unsafe extern "C" fn(*mut c_void, *mut c_long) -> c_int;

/// What a sensitivity run asks of the integrator beyond the state's own options.
#[derive(Debug, Clone, PartialEq)]
pub struct SensitivityOptions {
    /// The parameters' scales (pbar): the sensitivity of parameter i is weighted as the state is,
    /// over pbar_i (CVodeSensEEtolerances / IDASensEEtolerances).
    pub scales: Vec<f64>,
    /// Whether the sensitivities take part in the local error test.
    pub error_control: bool,
}

/// Sensitivity counters, as SUNDIALS reports them.
#[derive(Debug, Clone, Default, PartialEq, serde::Serialize)]
pub struct SensitivityStatistics {
    /// Evaluations of the sensitivity right-hand side (residual), one per parameter each.
    pub rhs_evals: u64,
    /// Linear solver setups for the sensitivities' corrector.
    pub lin_setups: u64,
    /// Nonlinear iterations of the sensitivities' corrector.
    pub nonlin_iters: u64,
    /// Their convergence failures.
    pub nonlin_conv_fails: u64,
    /// Local error test failures caused by the sensitivities.
    pub err_test_fails: u64,
}

impl SensitivityStatistics {
    /// Sum the counters of consecutive phases.
    pub fn accumulate(&mut self, other: &SensitivityStatistics) {
        self.rhs_evals += other.rhs_evals;
        self.lin_setups += other.lin_setups;
        self.nonlin_iters += other.nonlin_iters;
        self.nonlin_conv_fails += other.nonlin_conv_fails;
        self.err_test_fails += other.err_test_fails;
    }
}

/// One method's sensitivity functions with the same C signature in both.
pub(super) struct SensApi {
    pub set_params: Named<unsafe extern "C" fn(*mut c_void, *mut f64, *mut f64, *mut c_int) -> c_int>,
    pub ee_tolerances: Named<unsafe extern "C" fn(*mut c_void) -> c_int>,
    pub set_err_con: Named<unsafe extern "C" fn(*mut c_void, c_int) -> c_int>,
    pub get: Named<unsafe extern "C" fn(*mut c_void, *mut f64, *mut N_Vector) -> c_int>,
    pub get_dky: Named<unsafe extern "C" fn(*mut c_void, f64, c_int, *mut N_Vector) -> c_int>,
    /// Right-hand side (residual) evaluations, linear setups, nonlinear iterations, their
    /// convergence failures, error-test failures.
    pub counters: [Named<Getter>; 5],
}

/// Ns vectors of the integrator's kind with the pointer array SUNDIALS takes and fills.
pub(super) struct VectorArray {
    vectors: Vec<NVector>,
    raw: Vec<N_Vector>,
}

impl VectorArray {
    pub(super) fn new(like: &NVector, count: usize) -> Result<Self, Error> {
        let vectors = (0..count).map(|_| like.duplicate()).collect::<Result<Vec<_>, _>>()?;
        let raw = vectors.iter().map(NVector::raw).collect();
        Ok(Self { vectors, raw })
    }

    /// Copy `values` in (one slice per vector), refusing a count or length that is not the array's.
    pub(super) fn set(&mut self, function: &'static str, values: &[Vec<f64>]) -> Result<(), Error> {
        if values.len() != self.vectors.len() {
            let message = format!("{} sensitivities for {} parameters", values.len(), self.vectors.len());
            return Err(Error::Argument { function, message });
        }
        self.vectors.iter_mut().zip(values).try_for_each(|(v, x)| v.set(function, x))
    }

    /// The array for SUNDIALS, which reads or writes the vectors' data through it.
    pub(super) fn raw(&mut self) -> *mut N_Vector {
        self.raw.as_mut_ptr()
    }

    /// Each vector's data.
    pub(super) fn slices(&self) -> Vec<&[f64]> {
        self.vectors.iter().map(NVector::as_slice).collect()
    }
}

/// The arrays a sensitivity integrator keeps: the current sensitivities, their rates (IDAS only),
/// and a scratch for dense output.
pub(super) struct SensArrays {
    pub current: VectorArray,
    pub rates: Option<VectorArray>,
    pub dense: VectorArray,
}

impl SensArrays {
    /// Arrays of vectors like `like` for `count` parameters, holding `ys0` (and `yps0`, IDAS's rates);
    /// a count or length that is not theirs is refused, naming `function`.
    pub(super) fn new(
        like: &NVector,
        count: usize,
        function: &'static str,
        ys0: &[Vec<f64>],
        yps0: Option<&[Vec<f64>]>,
    ) -> Result<Self, Error> {
        let holding = |values: &[Vec<f64>]| {
            let mut array = VectorArray::new(like, count)?;
            array.set(function, values)?;
            Ok::<_, Error>(array)
        };
        let rates = yps0.map(holding).transpose()?;
        Ok(Self { current: holding(ys0)?, rates, dense: VectorArray::new(like, count)? })
    }

    /// The arrays as SUNDIALS takes them: the sensitivities and the rates (null without).
    pub(super) fn raw(&mut self) -> (*mut N_Vector, *mut N_Vector) {
        (self.current.raw(), self.rates.as_mut().map_or(std::ptr::null_mut(), VectorArray::raw))
    }
}

impl<C> Core<C> {
    /// The options both methods take once sensitivities are initialised: the scales, the tolerances
    /// derived from the state's (EE), error control.
    pub(super) fn set_sensitivity_options(&mut self, api: &SensApi, options: &SensitivityOptions) -> Result<(), Error> {
        let mut scales = options.scales.clone();
        let mem = self.mem();
        // SAFETY: live memory with sensitivities initialised for `scales.len()` parameters (the
        // callers check the count); SUNDIALS copies pbar, and p and plist are NULL (our own
        // sensitivity right-hand side reads no parameter array).
        unsafe {
            let flag = (api.set_params.1)(mem, std::ptr::null_mut(), scales.as_mut_ptr(), std::ptr::null_mut());
            self.call(api.set_params.0, flag)?;
            self.call(api.ee_tolerances.0, (api.ee_tolerances.1)(mem))?;
            self.call(api.set_err_con.0, (api.set_err_con.1)(mem, c_int::from(options.error_control)))?;
        }
        Ok(())
    }

    /// Copy `ys0` (and `yps0`, on IDAS) into the arrays of initialised sensitivities for a restart by
    /// `function`; returns the arrays as SUNDIALS takes them ([`SensArrays::raw`]).
    pub(super) fn restart_sensitivities(
        &mut self,
        function: &'static str,
        ys0: &[Vec<f64>],
        yps0: Option<&[Vec<f64>]>,
    ) -> Result<(*mut N_Vector, *mut N_Vector), Error> {
        let Some(arrays) = self.sens.as_mut() else { return Err(not_initialised(function)) };
        arrays.current.set(function, ys0)?;
        match (yps0, arrays.rates.as_mut()) {
            (Some(values), Some(rates)) => rates.set(function, values)?,
            (None, None) => {}
            _ => return Err(not_initialised(function)),
        }
        Ok(arrays.raw())
    }

    /// The sensitivities at the end of the last step.
    pub(super) fn step_sensitivities(&mut self, api: &SensApi) -> Result<Vec<&[f64]>, Error> {
        let (name, f) = api.get;
        let mem = self.mem();
        let Some(arrays) = self.sens.as_mut() else { return Err(not_initialised(name)) };
        let mut t = 0.0;
        // SAFETY: live memory with sensitivities for as many parameters as the array holds live
        // vectors of the state's kind and size, which SUNDIALS writes.
        let flag = unsafe { f(mem, &mut t, arrays.current.raw()) };
        self.call(name, flag)?;
        Ok(self.sens.as_ref().expect("checked above").current.slices())
    }

    /// The sensitivities interpolated at t (within the last step).
    pub(super) fn sensitivity_dky(&mut self, api: &SensApi, t: f64) -> Result<Vec<&[f64]>, Error> {
        let (name, f) = api.get_dky;
        let mem = self.mem();
        let Some(arrays) = self.sens.as_mut() else { return Err(not_initialised(name)) };
        // SAFETY: live memory with sensitivities for as many parameters as the scratch array holds
        // live vectors of the state's kind and size, which SUNDIALS writes.
        let flag = unsafe { f(mem, t, 0, arrays.dense.raw()) };
        self.call(name, flag)?;
        Ok(self.sens.as_ref().expect("checked above").dense.slices())
    }

    /// Sensitivity counters since creation or the last re-initialisation.
    pub(super) fn sensitivity_counters(&mut self, api: &SensApi) -> Result<SensitivityStatistics, Error> {
        let mut counts = [0 as c_long; 5];
        for (count, &(name, get)) in counts.iter_mut().zip(&api.counters) {
            // SAFETY: live memory; the getter writes one value into the given local.
            let flag = unsafe { get(self.mem(), count) };
            self.call(name, flag)?;
        }
        let [rhs_evals, lin_setups, nonlin_iters, nonlin_conv_fails, err_test_fails] = counts.map(|c| c as u64);
        Ok(SensitivityStatistics { rhs_evals, lin_setups, nonlin_iters, nonlin_conv_fails, err_test_fails })
    }
}

/// A sensitivity call on an integrator without sensitivities.
pub(super) fn not_initialised(function: &'static str) -> Error {
    Error::Argument { function, message: "sensitivities were not initialised".into() }
}

/// The parameter count as SUNDIALS takes it, refusing none.
pub(super) fn count(function: &'static str, options: &SensitivityOptions) -> Result<c_int, Error> {
    if options.scales.is_empty() {
        return Err(Error::Argument { function, message: "no parameters".into() });
    }
    to_c(function, "the parameter count", options.scales.len())
}

#[cfg(test)]
mod tests {
    //! y' = -p y, y(0) = 1 (as an ODE on CVODES and a DAE with an algebraic copy x = y on IDAS):
    //! dy/dp = -t e^{-p t}, dx/dp the same.
    use super::super::*;
    use super::SensitivityOptions;

    const P: f64 = 0.7;

    fn options() -> SensitivityOptions {
        SensitivityOptions { scales: vec![P], error_control: true }
    }

    fn exact(t: f64) -> f64 {
        -t * (-P * t).exp()
    }

    struct Decay;

    impl OdeEquations for Decay {
        fn rhs(&mut self, _t: f64, y: &[f64], out: &mut [f64]) -> CallbackResult {
            out[0] = -P * y[0];
            Ok(())
        }
        fn jacobian(&mut self, _t: f64, _y: &[f64], sink: &mut dyn MatrixSink) -> CallbackResult {
            sink.set(0, 0, -P);
            Ok(())
        }
        fn sensitivity_rhs(
            &mut self,
            _t: f64,
            y: &[f64],
            _ydot: &[f64],
            i: usize,
            ys: &[f64],
            out: &mut [f64],
        ) -> CallbackResult {
            assert_eq!(i, 0);
            out[0] = -P * ys[0] - y[0];
            Ok(())
        }
    }

    #[test]
    fn cvodes_sensitivities_follow_the_closed_form_and_carry_over_a_restart() {
        let kind = LinearSolverKind::Band { upper: 0, lower: 0 };
        let mut cv = Cvode::new(1, Decay, kind, &test_tolerances(), Kernels::Rust).unwrap();
        cv.reinit(0.0, &[1.0]).unwrap();
        cv.init_sensitivities(&[vec![0.0]], &options()).unwrap();
        cv.set_stop_time(1.0).unwrap();
        while !cv.step(1.0).unwrap().reached_stop {}
        let s = cv.sensitivities().unwrap()[0][0];
        assert!((s - exact(1.0)).abs() < 1e-8, "{s} vs {}", exact(1.0));
        // Dense output within the last step.
        let t = 1.0 - 0.5 * cv.statistics().unwrap().last_step;
        let within = cv.sensitivities_at(t).unwrap()[0][0];
        assert!((within - exact(t)).abs() < 1e-7, "{within} vs {}", exact(t));
        // A restart from the state and sensitivities reached continues the same solution.
        let y = cv.y().to_vec();
        cv.reinit(1.0, &y).unwrap();
        cv.reinit_sensitivities(&[vec![s]]).unwrap();
        cv.set_stop_time(2.0).unwrap();
        while !cv.step(2.0).unwrap().reached_stop {}
        let s2 = cv.sensitivities().unwrap()[0][0];
        assert!((s2 - exact(2.0)).abs() < 1e-8, "{s2} vs {}", exact(2.0));
        let stats = cv.sensitivity_statistics().unwrap();
        assert!(stats.rhs_evals > 0, "{stats:?}");
    }

    /// r_0 = x - y (algebraic), r_1 = y' + p y.
    struct DecayDae;

    impl DaeEquations for DecayDae {
        fn residual(&mut self, _t: f64, y: &[f64], yp: &[f64], out: &mut [f64]) -> CallbackResult {
            out[0] = y[0] - y[1];
            out[1] = yp[1] + P * y[1];
            Ok(())
        }
        fn jacobian(&mut self, _t: f64, cj: f64, _y: &[f64], _yp: &[f64], sink: &mut dyn MatrixSink) -> CallbackResult {
            sink.set(0, 0, 1.0);
            sink.set(0, 1, -1.0);
            sink.set(1, 1, cj + P);
            Ok(())
        }
        #[allow(clippy::too_many_arguments)]
        fn sensitivity_residual(
            &mut self,
            _t: f64,
            y: &[f64],
            _yp: &[f64],
            _i: usize,
            ys: &[f64],
            yps: &[f64],
            out: &mut [f64],
        ) -> CallbackResult {
            out[0] = ys[0] - ys[1];
            out[1] = yps[1] + P * ys[1] + y[1];
            Ok(())
        }
    }

    #[test]
    fn idas_sensitivities_are_made_consistent_and_follow_the_closed_form() {
        let kind = LinearSolverKind::Band { upper: 1, lower: 1 };
        let mut ida = Ida::new(&[false, true], DecayDae, kind, &test_tolerances(), Kernels::Rust).unwrap();
        // Inconsistent guesses for the algebraic parts: IDACalcIC corrects x, x_s and y's'.
        ida.reinit(0.0, &[0.5, 1.0], &[0.0, -P]).unwrap();
        ida.init_sensitivities(&[vec![3.0, 0.0]], &[vec![0.0, 0.0]], &options()).unwrap();
        ida.set_stop_time(1.0).unwrap();
        ida.calc_ic(1.0).unwrap();
        let (ys, yps) = ida.consistent_sensitivities().unwrap();
        assert!(ys[0][0].abs() < 1e-12 && (yps[0][1] + 1.0).abs() < 1e-10, "{ys:?} {yps:?}");
        while !ida.step(1.0).unwrap().reached_stop {}
        let s = ida.sensitivities().unwrap();
        for (k, v) in s[0].iter().enumerate() {
            assert!((v - exact(1.0)).abs() < 1e-7, "{k}: {v} vs {}", exact(1.0));
        }
        let t = 1.0 - 0.5 * ida.statistics().unwrap().last_step;
        let within = ida.sensitivities_at(t).unwrap()[0][1];
        assert!((within - exact(t)).abs() < 1e-6, "{within} vs {}", exact(t));
    }
}
