//! CVODE's BDF method for stiff ODEs y' = f(t, y), owned by Rust; the equations are a value
//! implementing [`OdeEquations`] that the integrator owns (closures work too, [`OdeClosures`]).

use std::ffi::{c_int, c_void};
use std::rc::Rc;

use super::callback::{guard, CallbackResult, Shared, UserData};
use super::context::Context;
use super::error::{to_c, Error, Module};
use super::ffi;
use super::linear::{with_sink, DirectSolver, LinearSolverKind, MatrixSink};
use super::vector::{view, view_mut, NVector};
use super::{weight_errors, Kernels, LastStep, Statistics, Step, Tolerances};

/// An ODE y' = f(t, y) and its Jacobian, as CVODE needs them; owned by the [`Cvode`] that
/// integrates it and lent out between steps ([`Cvode::equations`]), as [`super::DaeEquations`].
pub trait OdeEquations {
    /// f(t, y) into `out`.
    fn rhs(&mut self, t: f64, y: &[f64], out: &mut [f64]) -> CallbackResult;
    /// df/dy at (t, y), written into the sink.
    fn jacobian(&mut self, t: f64, y: &[f64], sink: &mut dyn MatrixSink) -> CallbackResult;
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

struct Callbacks<E> {
    n: usize,
    equations: E,
    kind: LinearSolverKind,
}

/// A CVODE integrator (BDF, Newton iteration with a direct linear solver). Field order as in
/// [`super::Ida`]: memory freed in `Drop`, the context last.
pub struct Cvode<E: OdeEquations> {
    mem: *mut c_void,
    linear: DirectSolver,
    y: NVector,
    shared: Shared<Callbacks<E>>,
    _ctx: Rc<Context>,
}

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
        let max_steps = to_c("CVodeSetMaxNumSteps", "max_steps", tolerances.max_steps)?;
        let max_order = tolerances.max_order.map(|k| to_c::<c_int, _>("CVodeSetMaxOrd", "max_order", k)).transpose()?;
        let every = tolerances.cvode.jacobian_every;
        let every = every.map(|k| to_c::<std::ffi::c_long, _>("CVodeSetLSetupFrequency", "jacobian_every", k));
        let every = every.transpose()?;
        // SAFETY: CVodeCreate only allocates; NULL is checked.
        let mem = unsafe { sundials_sys::CVodeCreate(sundials_sys::CV_BDF as c_int, ctx.raw()) };
        if mem.is_null() {
            return Err(Error::Null { function: "CVodeCreate" });
        }
        let shared = Shared::new(Callbacks { n, equations, kind });
        let mut cv = Self { mem, linear, y, shared, _ctx: ctx };
        // SAFETY: as in `Ida::new`: live memory and objects owned by `cv`; user_data and the message
        // buffer (of the length the shim expects) are the `Shared` allocation, live as long as `cv`.
        unsafe {
            let mem = cv.mem;
            let flag = ffi::tendon_cvode_capture_errors(mem, cv.shared.messages_ptr());
            cv.call("CVodeSetErrHandlerFn", flag)?;
            cv.call("CVodeInit", sundials_sys::CVodeInit(mem, Some(rhs_trampoline::<E>), 0.0, cv.y.raw()))?;
            cv.call("CVodeSetUserData", sundials_sys::CVodeSetUserData(mem, cv.shared.as_ptr().cast()))?;
            cv.call("CVodeSStolerances", sundials_sys::CVodeSStolerances(mem, tolerances.rtol, tolerances.atol))?;
            let flag = sundials_sys::CVodeSetLinearSolver(mem, cv.linear.solver, cv.linear.matrix);
            cv.call("CVodeSetLinearSolver", flag)?;
            cv.call("CVodeSetJacFn", sundials_sys::CVodeSetJacFn(mem, Some(jacobian_trampoline::<E>)))?;
            cv.call("CVodeSetMaxNumSteps", sundials_sys::CVodeSetMaxNumSteps(mem, max_steps))?;
            if let Some(k) = every {
                cv.call("CVodeSetLSetupFrequency", sundials_sys::CVodeSetLSetupFrequency(mem, k))?;
                cv.call("CVodeSetJacEvalFrequency", sundials_sys::CVodeSetJacEvalFrequency(mem, k))?;
            }
            if let Some(order) = max_order {
                cv.call("CVodeSetMaxOrd", sundials_sys::CVodeSetMaxOrd(mem, order))?;
            }
            if let Some(h) = tolerances.initial_step {
                cv.call("CVodeSetInitStep", sundials_sys::CVodeSetInitStep(mem, h))?;
            }
            if let Some(h) = tolerances.max_step {
                cv.call("CVodeSetMaxStep", sundials_sys::CVodeSetMaxStep(mem, h))?;
            }
        }
        Ok(cv)
    }

    /// The equations, between steps (the next step sees what is changed here).
    pub fn equations(&mut self) -> &mut E {
        &mut self.shared.get_mut().callbacks.equations
    }

    fn call(&mut self, function: &'static str, flag: c_int) -> Result<c_int, Error> {
        self.shared.check(Module::Cvode, function, flag)
    }

    /// Restart at t0 from y0 (after a load discontinuity); statistics restart too.
    pub fn reinit(&mut self, t0: f64, y0: &[f64]) -> Result<(), Error> {
        self.y.set("CVodeReInit", y0)?;
        // SAFETY: live memory and a vector of the size CVODE was created with.
        let flag = unsafe { sundials_sys::CVodeReInit(self.mem, t0, self.y.raw()) };
        self.call("CVodeReInit", flag).map(drop)
    }

    /// Keep every component >= 0: steps whose solution would go negative are rejected and retried
    /// smaller (SUNDIALS' inequality constraints).
    pub fn set_nonnegative(&mut self) -> Result<(), Error> {
        let mut ones = self.y.duplicate()?;
        ones.as_mut_slice().fill(1.0);
        // SAFETY: live memory; SUNDIALS copies the constraint vector, so `ones` may drop afterwards.
        let flag = unsafe { sundials_sys::CVodeSetConstraints(self.mem, ones.raw()) };
        self.call("CVodeSetConstraints", flag).map(drop)
    }

    /// Never step past `t_stop`.
    pub fn set_stop_time(&mut self, t_stop: f64) -> Result<(), Error> {
        // SAFETY: live memory.
        let flag = unsafe { sundials_sys::CVodeSetStopTime(self.mem, t_stop) };
        self.call("CVodeSetStopTime", flag).map(drop)
    }

    /// Bound every step by `h_max` (`None`: no bound). Persists across re-initialisations.
    pub fn set_max_step(&mut self, h_max: Option<f64>) -> Result<(), Error> {
        // SAFETY: live memory; CVODE reads 0 as "no bound" and rejects negative values with a flag.
        let flag = unsafe { sundials_sys::CVodeSetMaxStep(self.mem, h_max.unwrap_or(0.0)) };
        self.call("CVodeSetMaxStep", flag).map(drop)
    }

    /// One internal step towards `t_out` (CV_ONE_STEP); the new state is in [`Self::y`].
    pub fn step(&mut self, t_out: f64) -> Result<Step, Error> {
        let mut t = 0.0;
        // SAFETY: live memory; the output vector is ours and of the right size.
        let flag =
            unsafe { sundials_sys::CVode(self.mem, t_out, self.y.raw(), &mut t, sundials_sys::CV_ONE_STEP as c_int) };
        let flag = self.call("CVode", flag)?;
        Ok(Step { t, reached_stop: flag == sundials_sys::CV_TSTOP_RETURN as c_int })
    }

    /// The interpolated k-th derivative of y at t (within the last step).
    /// `out` must be one of this integrator's vectors ([`Self::new_vector`]): any other is refused.
    pub fn dky(&mut self, t: f64, k: usize, out: &mut NVector) -> Result<(), Error> {
        self.y.check_like("CVodeGetDky", out)?;
        let k = to_c("CVodeGetDky", "k", k)?;
        // SAFETY: live memory; `out` was checked to be a live vector of y's kind, size and context.
        let flag = unsafe { sundials_sys::CVodeGetDky(self.mem, t, k, out.raw()) };
        self.call("CVodeGetDky", flag).map(drop)
    }

    /// The last step's size and order, and its weighted local error estimate e_i w_i in `errors`
    /// (`weights` is scratch); both from [`Self::new_vector`], any other vectors are refused.
    pub fn weighted_local_errors(&mut self, errors: &mut NVector, weights: &mut NVector) -> Result<LastStep, Error> {
        self.y.check_like("CVodeGetEstLocalErrors", errors)?;
        self.y.check_like("CVodeGetErrWeights", weights)?;
        let (mut h, mut order) = (0.0, 0 as c_int);
        // SAFETY: live memory; the vectors were checked to be live, distinct (two `&mut`) and of y's
        // kind, size and context; the getters write one value into each local.
        unsafe {
            self.call("CVodeGetEstLocalErrors", sundials_sys::CVodeGetEstLocalErrors(self.mem, errors.raw()))?;
            self.call("CVodeGetErrWeights", sundials_sys::CVodeGetErrWeights(self.mem, weights.raw()))?;
            self.call("CVodeGetLastStep", sundials_sys::CVodeGetLastStep(self.mem, &mut h))?;
            self.call("CVodeGetLastOrder", sundials_sys::CVodeGetLastOrder(self.mem, &mut order))?;
        }
        weight_errors(errors, weights);
        Ok(LastStep { h, order: order as u32 })
    }

    /// A vector of the problem's size in this solver's context (for dense output).
    pub fn new_vector(&self) -> Result<NVector, Error> {
        self.y.duplicate()
    }

    pub fn y(&self) -> &[f64] {
        self.y.as_slice()
    }

    /// Counters since creation or the last re-initialisation.
    pub fn statistics(&mut self) -> Result<Statistics, Error> {
        let (mut steps, mut rhs, mut jac, mut setups, mut iters, mut conv, mut err) = (0, 0, 0, 0, 0, 0, 0);
        let (mut order, mut h) = (0 as c_int, 0.0);
        // SAFETY: live memory; each getter writes one value into the given local.
        unsafe {
            let mem = self.mem;
            self.call("CVodeGetNumSteps", sundials_sys::CVodeGetNumSteps(mem, &mut steps))?;
            self.call("CVodeGetNumRhsEvals", sundials_sys::CVodeGetNumRhsEvals(mem, &mut rhs))?;
            self.call("CVodeGetNumJacEvals", sundials_sys::CVodeGetNumJacEvals(mem, &mut jac))?;
            self.call("CVodeGetNumLinSolvSetups", sundials_sys::CVodeGetNumLinSolvSetups(mem, &mut setups))?;
            self.call("CVodeGetNumNonlinSolvIters", sundials_sys::CVodeGetNumNonlinSolvIters(mem, &mut iters))?;
            let flag = sundials_sys::CVodeGetNumNonlinSolvConvFails(mem, &mut conv);
            self.call("CVodeGetNumNonlinSolvConvFails", flag)?;
            self.call("CVodeGetNumErrTestFails", sundials_sys::CVodeGetNumErrTestFails(mem, &mut err))?;
            self.call("CVodeGetLastOrder", sundials_sys::CVodeGetLastOrder(mem, &mut order))?;
            self.call("CVodeGetLastStep", sundials_sys::CVodeGetLastStep(mem, &mut h))?;
        }
        Ok(Statistics {
            steps: steps as u64,
            rhs_evals: rhs as u64,
            jac_evals: jac as u64,
            lin_setups: setups as u64,
            nonlin_iters: iters as u64,
            nonlin_conv_fails: conv as u64,
            err_test_fails: err as u64,
            last_order: order as u32,
            last_step: h,
        })
    }
}

impl<E: OdeEquations> Drop for Cvode<E> {
    fn drop(&mut self) {
        // SAFETY: `mem` came from CVodeCreate and is freed once, before the objects it references.
        unsafe { sundials_sys::CVodeFree(&mut self.mem) }
    }
}

unsafe extern "C" fn rhs_trampoline<E: OdeEquations>(
    t: f64,
    y: sundials_sys::N_Vector,
    ydot: sundials_sys::N_Vector,
    user: *mut c_void,
) -> c_int {
    // SAFETY: user_data is the `Shared` allocation set in `Cvode::new`, alive while CVODE runs and
    // not otherwise accessed during the call; CVODE passes distinct live vectors of length n.
    let data = &mut *(user as *mut UserData<Callbacks<E>>);
    let cb = &mut data.callbacks;
    let (y, ydot) = (view(y, cb.n), view_mut(ydot, cb.n));
    let equations = &mut cb.equations;
    let mut panicked = None;
    let flag = guard(&mut panicked, || equations.rhs(t, y, ydot));
    if let Some(message) = panicked {
        data.panicked = Some(("right-hand side", message));
    }
    flag
}

unsafe extern "C" fn jacobian_trampoline<E: OdeEquations>(
    t: f64,
    y: sundials_sys::N_Vector,
    _fy: sundials_sys::N_Vector,
    jac: sundials_sys::SUNMatrix,
    user: *mut c_void,
    _t1: sundials_sys::N_Vector,
    _t2: sundials_sys::N_Vector,
    _t3: sundials_sys::N_Vector,
) -> c_int {
    // SAFETY: as in `rhs_trampoline`; `jac` is the matrix we attached, of the kind recorded.
    let data = &mut *(user as *mut UserData<Callbacks<E>>);
    let cb = &mut data.callbacks;
    let y = view(y, cb.n);
    let equations = &mut cb.equations;
    let mut panicked = None;
    let flag = with_sink(&cb.kind, jac, |sink| guard(&mut panicked, || equations.jacobian(t, y, sink)));
    if let Some(message) = panicked {
        data.panicked = Some(("jacobian", message));
    }
    flag
}
