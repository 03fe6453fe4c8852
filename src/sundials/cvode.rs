//! CVODE's BDF method for stiff ODEs y' = f(t, y), owned by Rust; the equations are a value
//! implementing [`OdeEquations`] that the integrator owns (closures work too, [`OdeClosures`]).

use std::ffi::{c_int, c_void};
use std::rc::Rc;

use super::callback::{for_root_finder, guard, CallbackResult, Shared, UserData};
use super::context::Context;
use super::core::named;
use super::core::{deref_to_core, Api, Callbacks, Core};
use super::error::{to_c, Error, Module};
use super::ffi;
use super::linear::{with_sink, DirectSolver, LinearSolverKind, MatrixSink};
use super::sensitivity::{self, SensApi, SensArrays, SensitivityOptions, SensitivityStatistics};
use super::vector::{view, view_mut, NVector};
use super::{Kernels, Step, Tolerances};
use sundials_sys as sys;

/// An ODE y' = f(t, y) and its Jacobian, as CVODE needs them; owned by the [`Cvode`] that
/// integrates it and lent out between steps ([`Cvode::equations`]), as [`super::DaeEquations`].
pub trait OdeEquations {
    /// f(t, y) into `out`.
    fn rhs(&mut self, t: f64, y: &[f64], out: &mut [f64]) -> CallbackResult;
    /// df/dy at (t, y), written into the sink.
    fn jacobian(&mut self, t: f64, y: &[f64], sink: &mut dyn MatrixSink) -> CallbackResult;
    /// The number of event functions, as [`super::DaeEquations::root_count`].
    fn root_count(&self) -> usize {
        0
    }
    /// The event functions g(t, y) into `out`, as [`super::DaeEquations::roots`].
    fn roots(&mut self, _t: f64, _y: &[f64], _out: &mut [f64]) -> CallbackResult {
        Ok(())
    }
    /// The sensitivity right-hand side of parameter `i`, (df/dy) yS_i + df/dp_i at (t, y) into `out`,
    /// given f(t, y) in `ydot` (only for integrators with sensitivities, [`Cvode::init_sensitivities`]).
    fn sensitivity_rhs(
        &mut self,
        _t: f64,
        _y: &[f64],
        _ydot: &[f64],
        _i: usize,
        _ys: &[f64],
        _out: &mut [f64],
    ) -> CallbackResult {
        Err(super::CallbackError::Unrecoverable)
    }
}

/// A right-hand side and a Jacobian closure as [`OdeEquations`].
pub struct OdeClosures<F, J>(pub F, pub J);

impl<F, J> OdeEquations for OdeClosures<F, J>
where
    F: FnMut(f64, &[f64], &mut [f64]) -> CallbackResult,
    J: FnMut(f64, &[f64], &mut dyn MatrixSink) -> CallbackResult,
{
    fn rhs(&mut self, t: f64, y: &[f64], out: &mut [f64]) -> CallbackResult {
        (self.0)(t, y, out)
    }

    fn jacobian(&mut self, t: f64, y: &[f64], sink: &mut dyn MatrixSink) -> CallbackResult {
        (self.1)(t, y, sink)
    }
}

static API: Api = Api {
    module: Module::Cvode,
    ss_tolerances: named!(CVodeSStolerances),
    set_max_num_steps: named!(CVodeSetMaxNumSteps),
    set_max_ord: named!(CVodeSetMaxOrd),
    set_init_step: named!(CVodeSetInitStep),
    set_stop_time: named!(CVodeSetStopTime),
    set_max_step: named!(CVodeSetMaxStep),
    set_constraints: named!(CVodeSetConstraints),
    get_dky: named!(CVodeGetDky),
    get_est_local_errors: named!(CVodeGetEstLocalErrors),
    get_err_weights: named!(CVodeGetErrWeights),
    get_last_step: named!(CVodeGetLastStep),
    get_last_order: named!(CVodeGetLastOrder),
    get_root_info: named!(CVodeGetRootInfo),
    counters: [
        named!(CVodeGetNumSteps),
        named!(CVodeGetNumRhsEvals),
        named!(CVodeGetNumJacEvals),
        named!(CVodeGetNumLinSolvSetups),
        named!(CVodeGetNumNonlinSolvIters),
        named!(CVodeGetNumNonlinSolvConvFails),
        named!(CVodeGetNumErrTestFails),
    ],
    free: sys::CVodeFree,
};

static SENS_API: SensApi = SensApi {
    set_params: named!(CVodeSetSensParams),
    ee_tolerances: named!(CVodeSensEEtolerances),
    set_err_con: named!(CVodeSetSensErrCon),
    get: named!(CVodeGetSens),
    get_dky: named!(CVodeGetSensDky),
    counters: [
        named!(CVodeGetSensNumRhsEvals),
        named!(CVodeGetSensNumLinSolvSetups),
        named!(CVodeGetSensNumNonlinSolvIters),
        named!(CVodeGetSensNumNonlinSolvConvFails),
        named!(CVodeGetSensNumErrTestFails),
    ],
};

/// A CVODE integrator (BDF, Newton iteration with a direct linear solver); it dereferences to the
/// `Core` it shares with IDA. Field order as in [`super::Ida`]: the core frees the memory first,
/// the context drops last.
pub struct Cvode<E: OdeEquations> {
    core: Core<Callbacks<E>>,
    linear: DirectSolver,
    _ctx: Rc<Context>,
}

deref_to_core!(Cvode, OdeEquations);

impl<E: OdeEquations> Cvode<E> {
    /// Set up CVODE for `n` unknowns, at rest at t = 0 until [`Self::reinit`].
    pub fn new(
        n: usize,
        equations: E,
        kind: LinearSolverKind,
        tolerances: &Tolerances,
        kernels: Kernels,
    ) -> Result<Self, Error> {
        let ctx = Context::new()?;
        let y = NVector::new(&ctx, &vec![0.0; n], kernels)?;
        let linear = DirectSolver::new(&ctx, &kind, &y, n, kernels)?;
        let every = tolerances.cvode.jacobian_every;
        let every = every.map(|k| to_c::<std::ffi::c_long, _>("CVodeSetLSetupFrequency", "jacobian_every", k));
        let every = every.transpose()?;
        // SAFETY: CVodeCreate only allocates; NULL is checked.
        let mem = unsafe { sys::CVodeCreate(sys::CV_BDF as c_int, ctx.raw()) };
        if mem.is_null() {
            return Err(Error::Null { function: "CVodeCreate" });
        }
        let roots = equations.root_count();
        let roots_c = to_c::<c_int, _>("CVodeRootInit", "root_count", roots)?;
        let shared = Shared::new(Callbacks { n, roots, equations, kind });
        let mut cv = Self { core: Core::new(mem, &API, y, shared), linear, _ctx: ctx };
        // SAFETY: as in `Ida::new`: live memory and objects owned by `cv`; user_data and the message
        // buffer (of the length the shim expects) are the `Shared` allocation, live as long as `cv`.
        unsafe {
            let mem = cv.mem();
            let flag = ffi::tendon_cvode_capture_errors(mem, cv.core.shared.messages_ptr());
            cv.core.call("CVodeSetErrHandlerFn", flag)?;
            cv.core.call("CVodeInit", sys::CVodeInit(mem, Some(rhs_trampoline::<E>), 0.0, cv.core.y.raw()))?;
            cv.core.call("CVodeSetUserData", sys::CVodeSetUserData(mem, cv.core.shared.as_ptr().cast()))?;
            let flag = sys::CVodeSetLinearSolver(mem, cv.linear.solver, cv.linear.matrix);
            cv.core.call("CVodeSetLinearSolver", flag)?;
            cv.core.call("CVodeSetJacFn", sys::CVodeSetJacFn(mem, Some(jacobian_trampoline::<E>)))?;
            if roots > 0 {
                cv.core.call("CVodeRootInit", sys::CVodeRootInit(mem, roots_c, Some(root_trampoline::<E>)))?;
            }
            if let Some(k) = every {
                cv.core.call("CVodeSetLSetupFrequency", sys::CVodeSetLSetupFrequency(mem, k))?;
                cv.core.call("CVodeSetJacEvalFrequency", sys::CVodeSetJacEvalFrequency(mem, k))?;
            }
        }
        cv.core.set_common(tolerances)?;
        Ok(cv)
    }

    /// The equations, between steps (the next step sees what is changed here).
    pub fn equations(&mut self) -> &mut E {
        &mut self.core.shared.get_mut().callbacks.equations
    }

    /// Restart at t0 from y0 (after a load discontinuity); statistics restart too.
    pub fn reinit(&mut self, t0: f64, y0: &[f64]) -> Result<(), Error> {
        self.y.set("CVodeReInit", y0)?;
        // SAFETY: live memory and a vector of the size CVODE was created with.
        let flag = unsafe { sys::CVodeReInit(self.mem(), t0, self.y.raw()) };
        self.call("CVodeReInit", flag).map(drop)
    }

    /// Forward sensitivities of the state with respect to `ys0.len()` parameters, from `ys0` at the
    /// state's initial time, by the equations' [`OdeEquations::sensitivity_rhs`] and the staggered
    /// corrector; once, after [`Self::new`] (a restart re-initialises them,
    /// [`Self::reinit_sensitivities`]).
    pub fn init_sensitivities(&mut self, ys0: &[Vec<f64>], options: &SensitivityOptions) -> Result<(), Error> {
        let ns = sensitivity::count("CVodeSensInit1", options)?;
        let mut arrays = SensArrays::new(&self.core.y, options.scales.len(), "CVodeSensInit1", ys0, None)?;
        // SAFETY: live memory; the array holds `ns` live vectors of the state's kind and size, which
        // CVODES copies.
        let flag = unsafe {
            sys::CVodeSensInit1(self.mem(), ns, sys::CV_STAGGERED, Some(sensitivity_trampoline::<E>), arrays.raw().0)
        };
        self.call("CVodeSensInit1", flag)?;
        self.core.sens = Some(arrays);
        self.core.set_sensitivity_options(&SENS_API, options)
    }

    /// Restart the sensitivities from `ys0` at the time of the last [`Self::reinit`].
    pub fn reinit_sensitivities(&mut self, ys0: &[Vec<f64>]) -> Result<(), Error> {
        let (current, _) = self.core.restart_sensitivities("CVodeSensReInit", ys0, None)?;
        // SAFETY: live memory with sensitivities for as many parameters as the array holds vectors.
        let flag = unsafe { sys::CVodeSensReInit(self.mem(), sys::CV_STAGGERED, current) };
        self.call("CVodeSensReInit", flag).map(drop)
    }

    /// The sensitivities at the end of the last step.
    pub fn sensitivities(&mut self) -> Result<Vec<&[f64]>, Error> {
        self.core.step_sensitivities(&SENS_API)
    }

    /// The sensitivities interpolated at t within the last step.
    pub fn sensitivities_at(&mut self, t: f64) -> Result<Vec<&[f64]>, Error> {
        self.core.sensitivity_dky(&SENS_API, t)
    }

    /// Sensitivity counters since the last (re-)initialisation.
    pub fn sensitivity_statistics(&mut self) -> Result<SensitivityStatistics, Error> {
        self.core.sensitivity_counters(&SENS_API)
    }

    /// One internal step towards `t_out` (CV_ONE_STEP); the new state is in `y`.
    pub fn step(&mut self, t_out: f64) -> Result<Step, Error> {
        let mut t = 0.0;
        // SAFETY: live memory; the output vector is ours and of the right size.
        let flag = unsafe { sys::CVode(self.mem(), t_out, self.y.raw(), &mut t, sys::CV_ONE_STEP as c_int) };
        let flag = self.call("CVode", flag)?;
        Ok(Step { t, reached_stop: flag == sys::CV_TSTOP_RETURN as c_int, root: flag == sys::CV_ROOT_RETURN as c_int })
    }
}

unsafe extern "C" fn rhs_trampoline<E: OdeEquations>(
    t: f64,
    y: sys::N_Vector,
    ydot: sys::N_Vector,
    user: *mut c_void,
) -> c_int {
    // SAFETY: user_data is the `Shared` allocation set in `Cvode::new`, alive while CVODE runs and
    // not otherwise accessed during the call; CVODE passes distinct live vectors of length n.
    let data = &mut *(user as *mut UserData<Callbacks<E>>);
    let n = data.callbacks.n;
    let (y, ydot) = (view(y, n), view_mut(ydot, n));
    data.call("right-hand side", |cb, panicked| guard(panicked, || cb.equations.rhs(t, y, ydot)))
}

#[allow(clippy::too_many_arguments)]
unsafe extern "C" fn sensitivity_trampoline<E: OdeEquations>(
    _ns: c_int,
    t: f64,
    y: sys::N_Vector,
    ydot: sys::N_Vector,
    i: c_int,
    ys: sys::N_Vector,
    ysdot: sys::N_Vector,
    user: *mut c_void,
    _t1: sys::N_Vector,
    _t2: sys::N_Vector,
) -> c_int {
    // SAFETY: as in `rhs_trampoline`; CVODES passes distinct live vectors of length n (y, f(t, y),
    // yS_i and the output) and a parameter index below the count given to CVodeSensInit1.
    let data = &mut *(user as *mut UserData<Callbacks<E>>);
    let n = data.callbacks.n;
    let (y, ydot, ys, out) = (view(y, n), view(ydot, n), view(ys, n), view_mut(ysdot, n));
    data.call("sensitivity right-hand side", |cb, panicked| {
        guard(panicked, || cb.equations.sensitivity_rhs(t, y, ydot, i as usize, ys, out))
    })
}

unsafe extern "C" fn jacobian_trampoline<E: OdeEquations>(
    t: f64,
    y: sys::N_Vector,
    _fy: sys::N_Vector,
    jac: sys::SUNMatrix,
    user: *mut c_void,
    _t1: sys::N_Vector,
    _t2: sys::N_Vector,
    _t3: sys::N_Vector,
) -> c_int {
    // SAFETY: as in `rhs_trampoline`; `jac` is the matrix we attached, of the kind recorded.
    let data = &mut *(user as *mut UserData<Callbacks<E>>);
    let y = view(y, data.callbacks.n);
    data.call("jacobian", |cb, panicked| {
        let equations = &mut cb.equations;
        with_sink(&cb.kind, jac, |sink| guard(panicked, || equations.jacobian(t, y, sink)))
    })
}

unsafe extern "C" fn root_trampoline<E: OdeEquations>(
    t: f64,
    y: sys::N_Vector,
    gout: *mut f64,
    user: *mut c_void,
) -> c_int {
    // SAFETY: as in `rhs_trampoline`; `gout` is CVODE's array of the nrtfn = `roots` values given to
    // CVodeRootInit, distinct from `y` and untouched by CVODE during the call.
    let data = &mut *(user as *mut UserData<Callbacks<E>>);
    let (y, g) = (view(y, data.callbacks.n), std::slice::from_raw_parts_mut(gout, data.callbacks.roots));
    data.call("root function", |cb, panicked| {
        guard(panicked, || {
            cb.equations.roots(t, y, g)?;
            for_root_finder(g);
            Ok(())
        })
    })
}
