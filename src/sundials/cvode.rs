//! CVODE's BDF method for stiff ODEs y' = f(t, y), owned by Rust with closures as the right-hand
//! side and Jacobian.

use std::ffi::{c_int, c_void};

use super::callback::{guard, CallbackResult};
use super::context::Context;
use super::error::{check, message_buffer, Error, MessageBuffer, Module};
use super::ffi;
use super::linear::{with_sink, DirectSolver, LinearSolverKind, MatrixSink};
use super::vector::{view, view_mut, NVector};
use super::{weight_errors, Kernels, LastStep, Statistics, Step, Tolerances};

/// f(t, y, out).
pub type Rhs = Box<dyn FnMut(f64, &[f64], &mut [f64]) -> CallbackResult>;
/// df/dy at (t, y), written into the sink.
pub type OdeJacobian = Box<dyn FnMut(f64, &[f64], &mut dyn MatrixSink) -> CallbackResult>;

struct Callbacks {
    n: usize,
    rhs: Rhs,
    jacobian: OdeJacobian,
    kind: LinearSolverKind,
    panicked: Option<(&'static str, String)>,
}

/// A CVODE integrator (BDF, Newton iteration with a direct linear solver). Field order as in
/// [`super::Ida`]: memory freed in `Drop`, the context last.
pub struct Cvode {
    mem: *mut c_void,
    linear: DirectSolver,
    y: NVector,
    callbacks: Box<Callbacks>,
    messages: MessageBuffer,
    _ctx: Context,
}

impl Cvode {
    /// Set up CVODE for `n` unknowns, at rest at t = 0 until [`Self::reinit`].
    pub fn new(
        n: usize,
        rhs: Rhs,
        jacobian: OdeJacobian,
        kind: LinearSolverKind,
        tolerances: &Tolerances,
        kernels: Kernels,
    ) -> Result<Self, Error> {
        let ctx = Context::new()?;
        let y = NVector::new(&ctx, &vec![0.0; n], kernels)?;
        let linear = DirectSolver::new(&ctx, &kind, &y, n, kernels)?;
        // SAFETY: CVodeCreate only allocates; NULL is checked.
        let mem = unsafe { sundials_sys::CVodeCreate(sundials_sys::CV_BDF as c_int, ctx.raw()) };
        if mem.is_null() {
            return Err(Error::Null { function: "CVodeCreate" });
        }
        let callbacks = Box::new(Callbacks { n, rhs, jacobian, kind, panicked: None });
        let mut cv = Self { mem, linear, y, callbacks, messages: message_buffer(), _ctx: ctx };
        // SAFETY: as in `Ida::new`: live memory and objects owned by `cv`; user_data points into a
        // Box with a stable address; the message buffer has the length the shim expects.
        unsafe {
            let mem = cv.mem;
            let flag = ffi::tendon_cvode_capture_errors(mem, cv.messages.as_mut_ptr());
            cv.call("CVodeSetErrHandlerFn", flag)?;
            cv.call("CVodeInit", sundials_sys::CVodeInit(mem, Some(rhs_trampoline), 0.0, cv.y.raw()))?;
            let user: *mut Callbacks = &mut *cv.callbacks;
            cv.call("CVodeSetUserData", sundials_sys::CVodeSetUserData(mem, user.cast()))?;
            cv.call("CVodeSStolerances", sundials_sys::CVodeSStolerances(mem, tolerances.rtol, tolerances.atol))?;
            let flag = sundials_sys::CVodeSetLinearSolver(mem, cv.linear.solver, cv.linear.matrix);
            cv.call("CVodeSetLinearSolver", flag)?;
            cv.call("CVodeSetJacFn", sundials_sys::CVodeSetJacFn(mem, Some(jacobian_trampoline)))?;
            cv.call("CVodeSetMaxNumSteps", sundials_sys::CVodeSetMaxNumSteps(mem, tolerances.max_steps as _))?;
            if let Some(k) = tolerances.jacobian_every {
                cv.call("CVodeSetLSetupFrequency", sundials_sys::CVodeSetLSetupFrequency(mem, k.into()))?;
                cv.call("CVodeSetJacEvalFrequency", sundials_sys::CVodeSetJacEvalFrequency(mem, k.into()))?;
            }
            if let Some(order) = tolerances.max_order {
                cv.call("CVodeSetMaxOrd", sundials_sys::CVodeSetMaxOrd(mem, order as c_int))?;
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

    fn call(&mut self, function: &'static str, flag: c_int) -> Result<c_int, Error> {
        check(Module::Cvode, function, flag, &mut self.callbacks.panicked, &self.messages)
    }

    /// Restart at t0 from y0 (after a load discontinuity); statistics restart too.
    pub fn reinit(&mut self, t0: f64, y0: &[f64]) -> Result<(), Error> {
        self.y.as_mut_slice().copy_from_slice(y0);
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
    pub fn dky(&mut self, t: f64, k: usize, out: &mut NVector) -> Result<(), Error> {
        // SAFETY: live memory; `out` is a live vector of the problem's size.
        let flag = unsafe { sundials_sys::CVodeGetDky(self.mem, t, k as c_int, out.raw()) };
        self.call("CVodeGetDky", flag).map(drop)
    }

    /// The last step's size and order, and its weighted local error estimate e_i w_i in `errors`
    /// (`weights` is scratch); both vectors of the problem's size.
    pub fn weighted_local_errors(&mut self, errors: &mut NVector, weights: &mut NVector) -> Result<LastStep, Error> {
        let (mut h, mut order) = (0.0, 0 as c_int);
        // SAFETY: live memory; the vectors are live and of the problem's size; the getters write one
        // value into each local.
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

impl Drop for Cvode {
    fn drop(&mut self) {
        // SAFETY: `mem` came from CVodeCreate and is freed once, before the objects it references.
        unsafe { sundials_sys::CVodeFree(&mut self.mem) }
    }
}

unsafe extern "C" fn rhs_trampoline(
    t: f64,
    y: sundials_sys::N_Vector,
    ydot: sundials_sys::N_Vector,
    user: *mut c_void,
) -> c_int {
    // SAFETY: user_data is the `Callbacks` box set in `Cvode::new`, alive while CVODE runs; CVODE
    // passes distinct live vectors of length n.
    let cb = &mut *(user as *mut Callbacks);
    let (y, ydot) = (view(y, cb.n), view_mut(ydot, cb.n));
    let rhs = &mut cb.rhs;
    let mut panicked = None;
    let flag = guard(&mut panicked, || rhs(t, y, ydot));
    if let Some(message) = panicked {
        cb.panicked = Some(("right-hand side", message));
    }
    flag
}

unsafe extern "C" fn jacobian_trampoline(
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
    let cb = &mut *(user as *mut Callbacks);
    let y = view(y, cb.n);
    let jacobian = &mut cb.jacobian;
    let mut panicked = None;
    let flag = with_sink(&cb.kind, jac, |sink| guard(&mut panicked, || jacobian(t, y, sink)));
    if let Some(message) = panicked {
        cb.panicked = Some(("jacobian", message));
    }
    flag
}
