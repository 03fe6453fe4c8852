//! IDA, the variable-order BDF solver for DAEs F(t, y, y') = 0, owned by Rust; the equations are a
//! value implementing [`DaeEquations`] that the integrator owns (closures work too, [`DaeClosures`]).

use std::ffi::{c_int, c_void};
use std::rc::Rc;

use super::callback::{guard, CallbackResult, Shared, UserData};
use super::context::Context;
use super::error::{to_c, Error, Module};
use super::ffi;
use super::linear::{with_sink, DirectSolver, LinearSolverKind, MatrixSink};
use super::vector::{view, view_mut, NVector};
use super::{weight_errors, Kernels, LastStep, Statistics, Step, Tolerances};

/// A DAE F(t, y, y') = 0 and its Jacobian, as IDA needs them. Owned by the [`Ida`] that integrates
/// it, which lends it out between steps ([`Ida::equations`]) so that a driver can change what the
/// equations depend on (a load phase, say) without sharing it with them.
pub trait DaeEquations {
    /// F(t, y, y') into `out`.
    fn residual(&mut self, t: f64, y: &[f64], yp: &[f64], out: &mut [f64]) -> CallbackResult;
    /// dF/dy + c_j dF/dy' at (t, c_j, y, y'), written into the sink (the pattern of the solver kind).
    fn jacobian(&mut self, t: f64, cj: f64, y: &[f64], yp: &[f64], sink: &mut dyn MatrixSink) -> CallbackResult;
}

/// A residual and a Jacobian closure as [`DaeEquations`].
pub struct DaeClosures<R, J>(pub R, pub J);

impl<R, J> DaeEquations for DaeClosures<R, J>
where
    R: FnMut(f64, &[f64], &[f64], &mut [f64]) -> CallbackResult,
    J: FnMut(f64, f64, &[f64], &[f64], &mut dyn MatrixSink) -> CallbackResult,
{
    fn residual(&mut self, t: f64, y: &[f64], yp: &[f64], out: &mut [f64]) -> CallbackResult {
        (self.0)(t, y, yp, out)
    }

    fn jacobian(&mut self, t: f64, cj: f64, y: &[f64], yp: &[f64], sink: &mut dyn MatrixSink) -> CallbackResult {
        (self.1)(t, cj, y, yp, sink)
    }
}

/// What the trampolines reach through `user_data`.
struct Callbacks<E> {
    n: usize,
    equations: E,
    kind: LinearSolverKind,
}

/// An IDA integrator. Field order matters: the memory is freed in `Drop`, then the solver, the
/// vectors, the user data and last the context they were all made in.
pub struct Ida<E: DaeEquations> {
    mem: *mut c_void,
    linear: DirectSolver,
    y: NVector,
    yp: NVector,
    _id: NVector,
    shared: Shared<Callbacks<E>>,
    _ctx: Rc<Context>,
}

impl<E: DaeEquations> Ida<E> {
    /// Set up IDA for `differential.len()` unknowns (`differential[i]` is false for algebraic
    /// components), at rest at t = 0 until [`Self::reinit`] gives the real initial state.
    pub fn new(
        differential: &[bool],
        equations: E,
        kind: LinearSolverKind,
        tolerances: &Tolerances,
        kernels: Kernels,
    ) -> Result<Self, Error> {
        let n = differential.len();
        let ctx = Context::new()?;
        let zeros = vec![0.0; n];
        let y = NVector::new(&ctx, &zeros, kernels)?;
        let yp = NVector::new(&ctx, &zeros, kernels)?;
        let id_values: Vec<f64> = differential.iter().map(|&d| if d { 1.0 } else { 0.0 }).collect();
        let id = NVector::new(&ctx, &id_values, kernels)?;
        let linear = DirectSolver::new(&ctx, &kind, &y, n, kernels)?;
        let max_steps = to_c("IDASetMaxNumSteps", "max_steps", tolerances.max_steps)?;
        let max_order = tolerances.max_order.map(|k| to_c::<c_int, _>("IDASetMaxOrd", "max_order", k)).transpose()?;
        // SAFETY: IDACreate only allocates; NULL is checked.
        let mem = unsafe { sundials_sys::IDACreate(ctx.raw()) };
        if mem.is_null() {
            return Err(Error::Null { function: "IDACreate" });
        }
        let shared = Shared::new(Callbacks { n, equations, kind });
        let mut ida = Self { mem, linear, y, yp, _id: id, shared, _ctx: ctx };
        // SAFETY: every call gets the live IDA memory and objects owned by `ida`, which outlive it
        // (`Drop` frees the memory first); user_data and the message buffer (TENDON_MESSAGE_LEN
        // bytes, as the shim expects) are the `Shared` allocation, live for the life of `ida`.
        unsafe {
            let mem = ida.mem;
            let flag = ffi::tendon_ida_capture_errors(mem, ida.shared.messages_ptr());
            ida.call("IDASetErrHandlerFn", flag)?;
            ida.call(
                "IDAInit",
                sundials_sys::IDAInit(mem, Some(residual_trampoline::<E>), 0.0, ida.y.raw(), ida.yp.raw()),
            )?;
            ida.call("IDASetUserData", sundials_sys::IDASetUserData(mem, ida.shared.as_ptr().cast()))?;
            ida.call("IDASStolerances", sundials_sys::IDASStolerances(mem, tolerances.rtol, tolerances.atol))?;
            ida.call("IDASetId", sundials_sys::IDASetId(mem, ida._id.raw()))?;
            ida.call(
                "IDASetLinearSolver",
                sundials_sys::IDASetLinearSolver(mem, ida.linear.solver, ida.linear.matrix),
            )?;
            ida.call("IDASetJacFn", sundials_sys::IDASetJacFn(mem, Some(jacobian_trampoline::<E>)))?;
            ida.call("IDASetMaxNumSteps", sundials_sys::IDASetMaxNumSteps(mem, max_steps))?;
            if let Some(dcj) = tolerances.ida.delta_cj {
                ida.call("IDASetDeltaCjLSetup", sundials_sys::IDASetDeltaCjLSetup(mem, dcj))?;
            }
            if let Some(order) = max_order {
                ida.call("IDASetMaxOrd", sundials_sys::IDASetMaxOrd(mem, order))?;
            }
            if let Some(h) = tolerances.initial_step {
                ida.call("IDASetInitStep", sundials_sys::IDASetInitStep(mem, h))?;
            }
            if let Some(h) = tolerances.max_step {
                ida.call("IDASetMaxStep", sundials_sys::IDASetMaxStep(mem, h))?;
            }
        }
        Ok(ida)
    }

    /// The equations, between steps (the next step sees what is changed here).
    pub fn equations(&mut self) -> &mut E {
        &mut self.shared.get_mut().callbacks.equations
    }

    /// Check a flag, attaching SUNDIALS' message and any caught panic.
    fn call(&mut self, function: &'static str, flag: c_int) -> Result<c_int, Error> {
        self.shared.check(Module::Ida, function, flag)
    }

    /// Restart at t0 from (y0, y0'), e.g. after a discontinuity of the load; statistics restart too.
    pub fn reinit(&mut self, t0: f64, y0: &[f64], yp0: &[f64]) -> Result<(), Error> {
        self.y.set("IDAReInit", y0)?;
        self.yp.set("IDAReInit", yp0)?;
        // SAFETY: live memory and vectors of the size IDA was created with.
        let flag = unsafe { sundials_sys::IDAReInit(self.mem, t0, self.y.raw(), self.yp.raw()) };
        self.call("IDAReInit", flag).map(drop)
    }

    /// Make (y, y') consistent: solve for the algebraic components and y' of the differential ones
    /// (IDA_YA_YDP_INIT), looking ahead to `t_out1` for the step scale.
    pub fn calc_ic(&mut self, t_out1: f64) -> Result<(), Error> {
        // SAFETY: live memory; IDAGetConsistentIC writes into our owned vectors of the right size.
        unsafe {
            let flag = sundials_sys::IDACalcIC(self.mem, sundials_sys::IDA_YA_YDP_INIT as c_int, t_out1);
            self.call("IDACalcIC", flag)?;
            let flag = sundials_sys::IDAGetConsistentIC(self.mem, self.y.raw(), self.yp.raw());
            self.call("IDAGetConsistentIC", flag).map(drop)
        }
    }

    /// Keep every component >= 0: steps whose solution would go negative are rejected and retried
    /// smaller (SUNDIALS' inequality constraints).
    pub fn set_nonnegative(&mut self) -> Result<(), Error> {
        let mut ones = self.y.duplicate()?;
        ones.as_mut_slice().fill(1.0);
        // SAFETY: live memory; SUNDIALS copies the constraint vector, so `ones` may drop afterwards.
        let flag = unsafe { sundials_sys::IDASetConstraints(self.mem, ones.raw()) };
        self.call("IDASetConstraints", flag).map(drop)
    }

    /// Leave the algebraic components out of the local error test (IDASetSuppressAlg).
    pub fn set_suppress_alg(&mut self) -> Result<(), Error> {
        // SAFETY: live memory.
        let flag = unsafe { sundials_sys::IDASetSuppressAlg(self.mem, 1) };
        self.call("IDASetSuppressAlg", flag).map(drop)
    }

    /// Never step past `t_stop`.
    pub fn set_stop_time(&mut self, t_stop: f64) -> Result<(), Error> {
        // SAFETY: live memory.
        let flag = unsafe { sundials_sys::IDASetStopTime(self.mem, t_stop) };
        self.call("IDASetStopTime", flag).map(drop)
    }

    /// Bound every step by `h_max` (`None`: no bound). Persists across re-initialisations.
    pub fn set_max_step(&mut self, h_max: Option<f64>) -> Result<(), Error> {
        // SAFETY: live memory; IDA reads 0 as "no bound" and rejects negative values with a flag.
        let flag = unsafe { sundials_sys::IDASetMaxStep(self.mem, h_max.unwrap_or(0.0)) };
        self.call("IDASetMaxStep", flag).map(drop)
    }

    /// Take one internal step towards `t_out` (IDA_ONE_STEP); the new state is in [`Self::y`].
    pub fn step(&mut self, t_out: f64) -> Result<Step, Error> {
        let mut t = 0.0;
        // SAFETY: live memory; output vectors are ours and of the right size.
        let flag = unsafe {
            sundials_sys::IDASolve(
                self.mem,
                t_out,
                &mut t,
                self.y.raw(),
                self.yp.raw(),
                sundials_sys::IDA_ONE_STEP as c_int,
            )
        };
        let flag = self.call("IDASolve", flag)?;
        Ok(Step { t, reached_stop: flag == sundials_sys::IDA_TSTOP_RETURN as c_int })
    }

    /// The interpolated k-th derivative of y at t (within the last step), without stepping.
    /// `out` must be one of this integrator's vectors ([`Self::new_vector`]): any other is refused.
    pub fn dky(&mut self, t: f64, k: usize, out: &mut NVector) -> Result<(), Error> {
        self.y.check_like("IDAGetDky", out)?;
        let k = to_c("IDAGetDky", "k", k)?;
        // SAFETY: live memory; `out` was checked to be a live vector of y's kind, size and context.
        let flag = unsafe { sundials_sys::IDAGetDky(self.mem, t, k, out.raw()) };
        self.call("IDAGetDky", flag).map(drop)
    }

    /// The last step's size and order, and its weighted local error estimate e_i w_i in `errors`
    /// (`weights` is scratch); both from [`Self::new_vector`], any other vectors are refused.
    pub fn weighted_local_errors(&mut self, errors: &mut NVector, weights: &mut NVector) -> Result<LastStep, Error> {
        self.y.check_like("IDAGetEstLocalErrors", errors)?;
        self.y.check_like("IDAGetErrWeights", weights)?;
        let (mut h, mut order) = (0.0, 0 as c_int);
        // SAFETY: live memory; the vectors were checked to be live, distinct (two `&mut`) and of y's
        // kind, size and context; the getters write one value into each local.
        unsafe {
            self.call("IDAGetEstLocalErrors", sundials_sys::IDAGetEstLocalErrors(self.mem, errors.raw()))?;
            self.call("IDAGetErrWeights", sundials_sys::IDAGetErrWeights(self.mem, weights.raw()))?;
            self.call("IDAGetLastStep", sundials_sys::IDAGetLastStep(self.mem, &mut h))?;
            self.call("IDAGetLastOrder", sundials_sys::IDAGetLastOrder(self.mem, &mut order))?;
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

    pub fn yp(&self) -> &[f64] {
        self.yp.as_slice()
    }

    /// Counters since creation or the last re-initialisation.
    pub fn statistics(&mut self) -> Result<Statistics, Error> {
        let mut s = Statistics::default();
        let (mut steps, mut res, mut jac, mut setups, mut iters, mut conv, mut err) = (0, 0, 0, 0, 0, 0, 0);
        let (mut order, mut h) = (0 as c_int, 0.0);
        // SAFETY: live memory; each getter writes one value into the given local.
        unsafe {
            self.call("IDAGetNumSteps", sundials_sys::IDAGetNumSteps(self.mem, &mut steps))?;
            self.call("IDAGetNumResEvals", sundials_sys::IDAGetNumResEvals(self.mem, &mut res))?;
            self.call("IDAGetNumJacEvals", sundials_sys::IDAGetNumJacEvals(self.mem, &mut jac))?;
            self.call("IDAGetNumLinSolvSetups", sundials_sys::IDAGetNumLinSolvSetups(self.mem, &mut setups))?;
            self.call("IDAGetNumNonlinSolvIters", sundials_sys::IDAGetNumNonlinSolvIters(self.mem, &mut iters))?;
            self.call("IDAGetNumNonlinSolvConvFails", sundials_sys::IDAGetNumNonlinSolvConvFails(self.mem, &mut conv))?;
            self.call("IDAGetNumErrTestFails", sundials_sys::IDAGetNumErrTestFails(self.mem, &mut err))?;
            self.call("IDAGetLastOrder", sundials_sys::IDAGetLastOrder(self.mem, &mut order))?;
            self.call("IDAGetLastStep", sundials_sys::IDAGetLastStep(self.mem, &mut h))?;
        }
        s.steps = steps as u64;
        s.rhs_evals = res as u64;
        s.jac_evals = jac as u64;
        s.lin_setups = setups as u64;
        s.nonlin_iters = iters as u64;
        s.nonlin_conv_fails = conv as u64;
        s.err_test_fails = err as u64;
        s.last_order = order as u32;
        s.last_step = h;
        Ok(s)
    }
}

impl<E: DaeEquations> Drop for Ida<E> {
    fn drop(&mut self) {
        // SAFETY: `mem` came from IDACreate and is freed once, before the objects it references.
        unsafe { sundials_sys::IDAFree(&mut self.mem) }
    }
}

unsafe extern "C" fn residual_trampoline<E: DaeEquations>(
    t: f64,
    yy: sundials_sys::N_Vector,
    yp: sundials_sys::N_Vector,
    rr: sundials_sys::N_Vector,
    user: *mut c_void,
) -> c_int {
    // SAFETY: user_data is the `Shared` allocation set in `Ida::new`, alive while IDA runs and not
    // otherwise accessed during the call; IDA passes distinct live vectors of length n and does not
    // touch them during the call.
    let data = &mut *(user as *mut UserData<Callbacks<E>>);
    let cb = &mut data.callbacks;
    let (y, yp, r) = (view(yy, cb.n), view(yp, cb.n), view_mut(rr, cb.n));
    let equations = &mut cb.equations;
    let mut panicked = None;
    let flag = guard(&mut panicked, || equations.residual(t, y, yp, r));
    if let Some(message) = panicked {
        data.panicked = Some(("residual", message));
    }
    flag
}

#[allow(clippy::too_many_arguments)]
unsafe extern "C" fn jacobian_trampoline<E: DaeEquations>(
    t: f64,
    cj: f64,
    yy: sundials_sys::N_Vector,
    yp: sundials_sys::N_Vector,
    _rr: sundials_sys::N_Vector,
    jac: sundials_sys::SUNMatrix,
    user: *mut c_void,
    _t1: sundials_sys::N_Vector,
    _t2: sundials_sys::N_Vector,
    _t3: sundials_sys::N_Vector,
) -> c_int {
    // SAFETY: as in `residual_trampoline`; `jac` is the matrix we attached, of the kind recorded.
    let data = &mut *(user as *mut UserData<Callbacks<E>>);
    let cb = &mut data.callbacks;
    let (y, yp) = (view(yy, cb.n), view(yp, cb.n));
    let equations = &mut cb.equations;
    let mut panicked = None;
    let flag = with_sink(&cb.kind, jac, |sink| guard(&mut panicked, || equations.jacobian(t, cj, y, yp, sink)));
    if let Some(message) = panicked {
        data.panicked = Some(("jacobian", message));
    }
    flag
}
