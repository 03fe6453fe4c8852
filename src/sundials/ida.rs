//! IDA, the variable-order BDF solver for DAEs F(t, y, y') = 0, owned by Rust; the equations are a
//! value implementing [`DaeEquations`] that the integrator owns (closures work too, [`DaeClosures`]).

use std::ffi::{c_int, c_void};
use std::rc::Rc;

use super::callback::{for_root_finder, guard, CallbackResult, Shared, UserData};
use super::context::Context;
use super::core::named;
use super::core::{deref_to_core, Api, Callbacks, Core};
use super::error::{to_c, Error, Module};
use super::ffi;
use super::linear::{with_sink, DirectSolver, LinearSolverKind, MatrixSink};
use super::sensitivity::{self, not_initialised, SensApi, SensArrays, SensitivityOptions, SensitivityStatistics};
use super::vector::{view, view_mut, NVector};
use super::{Kernels, Step, Tolerances};
use sundials_sys as sys;

/// A DAE F(t, y, y') = 0 and its Jacobian, as IDA needs them. Owned by the [`Ida`] that integrates
/// it, which lends it out between steps ([`Ida::equations`]) so that a driver can change what the
/// equations depend on (a load phase, say) without sharing it with them.
pub trait DaeEquations {
    /// F(t, y, y') into `out`.
    fn residual(&mut self, t: f64, y: &[f64], yp: &[f64], out: &mut [f64]) -> CallbackResult;
    /// dF/dy + c_j dF/dy' at (t, c_j, y, y'), written into the sink (the pattern of the solver kind).
    fn jacobian(&mut self, t: f64, cj: f64, y: &[f64], yp: &[f64], sink: &mut dyn MatrixSink) -> CallbackResult;
    /// The number of event functions [`Self::roots`] evaluates, fixed when the integrator is made;
    /// 0 (the default) makes no root-finding at all.
    fn root_count(&self) -> usize {
        0
    }
    /// The event functions g(t, y, y') into `out` (`root_count` of them): a step ends where one
    /// changes sign, located within SUNDIALS' root tolerance.
    fn roots(&mut self, _t: f64, _y: &[f64], _yp: &[f64], _out: &mut [f64]) -> CallbackResult {
        Ok(())
    }
    /// The sensitivity residual of parameter `i`, (dF/dy) yS_i + (dF/dy') y'S_i + dF/dp_i at
    /// (t, y, y'), into `out` (only for integrators with sensitivities, [`Ida::init_sensitivities`]).
    #[allow(clippy::too_many_arguments)]
    fn sensitivity_residual(
        &mut self,
        _t: f64,
        _y: &[f64],
        _yp: &[f64],
        _i: usize,
        _ys: &[f64],
        _yps: &[f64],
        _out: &mut [f64],
    ) -> CallbackResult {
        Err(super::CallbackError::Unrecoverable)
    }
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

static API: Api = Api {
    module: Module::Ida,
    ss_tolerances: named!(IDASStolerances),
    set_max_num_steps: named!(IDASetMaxNumSteps),
    set_max_ord: named!(IDASetMaxOrd),
    set_init_step: named!(IDASetInitStep),
    set_stop_time: named!(IDASetStopTime),
    set_max_step: named!(IDASetMaxStep),
    set_constraints: named!(IDASetConstraints),
    get_dky: named!(IDAGetDky),
    get_est_local_errors: named!(IDAGetEstLocalErrors),
    get_err_weights: named!(IDAGetErrWeights),
    get_last_step: named!(IDAGetLastStep),
    get_last_order: named!(IDAGetLastOrder),
    get_root_info: named!(IDAGetRootInfo),
    counters: [
        named!(IDAGetNumSteps),
        named!(IDAGetNumResEvals),
        named!(IDAGetNumJacEvals),
        named!(IDAGetNumLinSolvSetups),
        named!(IDAGetNumNonlinSolvIters),
        named!(IDAGetNumNonlinSolvConvFails),
        named!(IDAGetNumErrTestFails),
    ],
    free: sys::IDAFree,
};

/// Sensitivities and their derivatives, one slice per parameter each.
pub type Consistent<'a> = (Vec<&'a [f64]>, Vec<&'a [f64]>);

static SENS_API: SensApi = SensApi {
    set_params: named!(IDASetSensParams),
    ee_tolerances: named!(IDASensEEtolerances),
    set_err_con: named!(IDASetSensErrCon),
    get: named!(IDAGetSens),
    get_dky: named!(IDAGetSensDky),
    counters: [
        named!(IDAGetSensNumResEvals),
        named!(IDAGetSensNumLinSolvSetups),
        named!(IDAGetSensNumNonlinSolvIters),
        named!(IDAGetSensNumNonlinSolvConvFails),
        named!(IDAGetSensNumErrTestFails),
    ],
};

/// An IDA integrator; it dereferences to the `Core` it shares with CVODE (dense output, local
/// errors, counters, step bounds). Field order matters: the core frees the memory first, then its
/// state vector and user data; then the solver, the other vectors and last the context.
pub struct Ida<E: DaeEquations> {
    core: Core<Callbacks<E>>,
    linear: DirectSolver,
    yp: NVector,
    _id: NVector,
    _ctx: Rc<Context>,
}

deref_to_core!(Ida, DaeEquations);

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
        // SAFETY: IDACreate only allocates; NULL is checked.
        let mem = unsafe { sys::IDACreate(ctx.raw()) };
        if mem.is_null() {
            return Err(Error::Null { function: "IDACreate" });
        }
        let roots = equations.root_count();
        let roots_c = to_c::<c_int, _>("IDARootInit", "root_count", roots)?;
        let shared = Shared::new(Callbacks { n, roots, equations, kind });
        let mut ida = Self { core: Core::new(mem, &API, y, shared), linear, yp, _id: id, _ctx: ctx };
        // SAFETY: every call gets the live IDA memory and objects owned by `ida`, which outlive it
        // (`Drop` frees the memory first); user_data and the message buffer (TENDON_MESSAGE_LEN
        // bytes, as the shim expects) are the `Shared` allocation, live for the life of `ida`.
        unsafe {
            let mem = ida.mem();
            let flag = ffi::tendon_ida_capture_errors(mem, ida.core.shared.messages_ptr());
            ida.core.call("IDASetErrHandlerFn", flag)?;
            ida.core.call(
                "IDAInit",
                sys::IDAInit(mem, Some(residual_trampoline::<E>), 0.0, ida.core.y.raw(), ida.yp.raw()),
            )?;
            ida.core.call("IDASetUserData", sys::IDASetUserData(mem, ida.core.shared.as_ptr().cast()))?;
            ida.core.call("IDASetId", sys::IDASetId(mem, ida._id.raw()))?;
            ida.core.call("IDASetLinearSolver", sys::IDASetLinearSolver(mem, ida.linear.solver, ida.linear.matrix))?;
            ida.core.call("IDASetJacFn", sys::IDASetJacFn(mem, Some(jacobian_trampoline::<E>)))?;
            if roots > 0 {
                ida.core.call("IDARootInit", sys::IDARootInit(mem, roots_c, Some(root_trampoline::<E>)))?;
            }
            if let Some(dcj) = tolerances.ida.delta_cj {
                ida.core.call("IDASetDeltaCjLSetup", sys::IDASetDeltaCjLSetup(mem, dcj))?;
            }
        }
        ida.core.set_common(tolerances)?;
        Ok(ida)
    }

    /// The equations, between steps (the next step sees what is changed here).
    pub fn equations(&mut self) -> &mut E {
        &mut self.core.shared.get_mut().callbacks.equations
    }

    /// Restart at t0 from (y0, y0'), e.g. after a discontinuity of the load; statistics restart too.
    pub fn reinit(&mut self, t0: f64, y0: &[f64], yp0: &[f64]) -> Result<(), Error> {
        self.y.set("IDAReInit", y0)?;
        self.yp.set("IDAReInit", yp0)?;
        // SAFETY: live memory and vectors of the size IDA was created with.
        let flag = unsafe { sys::IDAReInit(self.mem(), t0, self.y.raw(), self.yp.raw()) };
        self.call("IDAReInit", flag).map(drop)
    }

    /// Make (y, y') consistent: solve for the algebraic components and y' of the differential ones
    /// (IDA_YA_YDP_INIT), looking ahead to `t_out1` for the step scale.
    pub fn calc_ic(&mut self, t_out1: f64) -> Result<(), Error> {
        // SAFETY: live memory; IDAGetConsistentIC writes into our owned vectors of the right size.
        unsafe {
            let flag = sys::IDACalcIC(self.mem(), sys::IDA_YA_YDP_INIT as c_int, t_out1);
            self.call("IDACalcIC", flag)?;
            let flag = sys::IDAGetConsistentIC(self.mem(), self.y.raw(), self.yp.raw());
            self.call("IDAGetConsistentIC", flag).map(drop)
        }
    }

    /// Leave the algebraic components out of the local error test (IDASetSuppressAlg).
    pub fn set_suppress_alg(&mut self) -> Result<(), Error> {
        // SAFETY: live memory.
        let flag = unsafe { sys::IDASetSuppressAlg(self.mem(), 1) };
        self.call("IDASetSuppressAlg", flag).map(drop)
    }

    /// Forward sensitivities with respect to `ys0.len()` parameters, from (`ys0`, `yps0`) at the
    /// state's initial time, by the equations' [`DaeEquations::sensitivity_residual`] and the
    /// staggered corrector; once, after [`Self::new`] ([`Self::reinit_sensitivities`] restarts them).
    /// [`Self::calc_ic`] then also makes the sensitivities consistent.
    pub fn init_sensitivities(
        &mut self,
        ys0: &[Vec<f64>],
        yps0: &[Vec<f64>],
        options: &SensitivityOptions,
    ) -> Result<(), Error> {
        let ns = sensitivity::count("IDASensInit", options)?;
        let mut arrays = SensArrays::new(&self.core.y, options.scales.len(), "IDASensInit", ys0, Some(yps0))?;
        let (current, rates) = arrays.raw();
        // SAFETY: live memory; both arrays hold `ns` live vectors of the state's kind and size, which
        // IDAS copies.
        let flag = unsafe {
            sys::IDASensInit(self.mem(), ns, sys::IDA_STAGGERED, Some(sensitivity_trampoline::<E>), current, rates)
        };
        self.call("IDASensInit", flag)?;
        self.core.sens = Some(arrays);
        self.core.set_sensitivity_options(&SENS_API, options)
    }

    /// Restart the sensitivities from (`ys0`, `yps0`) at the time of the last [`Self::reinit`].
    pub fn reinit_sensitivities(&mut self, ys0: &[Vec<f64>], yps0: &[Vec<f64>]) -> Result<(), Error> {
        let (current, rates) = self.core.restart_sensitivities("IDASensReInit", ys0, Some(yps0))?;
        // SAFETY: live memory with sensitivities for as many parameters as both arrays hold vectors.
        let flag = unsafe { sys::IDASensReInit(self.mem(), sys::IDA_STAGGERED, current, rates) };
        self.call("IDASensReInit", flag).map(drop)
    }

    /// The sensitivities and their derivatives [`Self::calc_ic`] made consistent.
    pub fn consistent_sensitivities(&mut self) -> Result<Consistent<'_>, Error> {
        let mem = self.mem();
        let Some(arrays) = self.core.sens.as_mut() else { return Err(not_initialised("IDAGetSensConsistentIC")) };
        let (current, rates) = arrays.raw();
        // SAFETY: live memory; IDAS writes the arrays' live vectors (both present once IDASensInit
        // succeeded), one per parameter.
        let flag = unsafe { sys::IDAGetSensConsistentIC(mem, current, rates) };
        self.core.call("IDAGetSensConsistentIC", flag)?;
        let arrays = self.core.sens.as_ref().expect("checked above");
        Ok((arrays.current.slices(), arrays.rates.as_ref().expect("IDAS keeps rates").slices()))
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

    /// Take one internal step towards `t_out` (IDA_ONE_STEP); the new state is in `y`.
    pub fn step(&mut self, t_out: f64) -> Result<Step, Error> {
        let mut t = 0.0;
        // SAFETY: live memory; output vectors are ours and of the right size.
        let flag = unsafe {
            sys::IDASolve(self.mem(), t_out, &mut t, self.y.raw(), self.yp.raw(), sys::IDA_ONE_STEP as c_int)
        };
        let flag = self.call("IDASolve", flag)?;
        Ok(Step {
            t,
            reached_stop: flag == sys::IDA_TSTOP_RETURN as c_int,
            root: flag == sys::IDA_ROOT_RETURN as c_int,
        })
    }

    /// y' at the last step.
    pub fn yp(&self) -> &[f64] {
        self.yp.as_slice()
    }
}

unsafe extern "C" fn residual_trampoline<E: DaeEquations>(
    t: f64,
    yy: sys::N_Vector,
    yp: sys::N_Vector,
    rr: sys::N_Vector,
    user: *mut c_void,
) -> c_int {
    // SAFETY: user_data is the `Shared` allocation set in `Ida::new`, alive while IDA runs and not
    // otherwise accessed during the call; IDA passes distinct live vectors of length n and does not
    // touch them during the call.
    let data = &mut *(user as *mut UserData<Callbacks<E>>);
    let n = data.callbacks.n;
    let (y, yp, r) = (view(yy, n), view(yp, n), view_mut(rr, n));
    data.call("residual", |cb, panicked| guard(panicked, || cb.equations.residual(t, y, yp, r)))
}

#[allow(clippy::too_many_arguments)]
unsafe extern "C" fn sensitivity_trampoline<E: DaeEquations>(
    ns: c_int,
    t: f64,
    yy: sys::N_Vector,
    yp: sys::N_Vector,
    _rr: sys::N_Vector,
    yys: *mut sys::N_Vector,
    yps: *mut sys::N_Vector,
    rrs: *mut sys::N_Vector,
    user: *mut c_void,
    _t1: sys::N_Vector,
    _t2: sys::N_Vector,
    _t3: sys::N_Vector,
) -> c_int {
    // SAFETY: as in `residual_trampoline`; IDAS passes three arrays of `ns` (the count given to
    // IDASensInit) distinct live vectors of length n, the residuals' untouched by anything else
    // during the call.
    let data = &mut *(user as *mut UserData<Callbacks<E>>);
    let n = data.callbacks.n;
    let (y, yp) = (view(yy, n), view(yp, n));
    let count = usize::try_from(ns).unwrap_or(0);
    let (yys, yps, rrs) = (
        std::slice::from_raw_parts(yys, count),
        std::slice::from_raw_parts(yps, count),
        std::slice::from_raw_parts(rrs, count),
    );
    data.call("sensitivity residual", |cb, panicked| {
        guard(panicked, || {
            for i in 0..count {
                let (ys, ysp, out) = (view(yys[i], n), view(yps[i], n), view_mut(rrs[i], n));
                cb.equations.sensitivity_residual(t, y, yp, i, ys, ysp, out)?;
            }
            Ok(())
        })
    })
}

#[allow(clippy::too_many_arguments)]
unsafe extern "C" fn jacobian_trampoline<E: DaeEquations>(
    t: f64,
    cj: f64,
    yy: sys::N_Vector,
    yp: sys::N_Vector,
    _rr: sys::N_Vector,
    jac: sys::SUNMatrix,
    user: *mut c_void,
    _t1: sys::N_Vector,
    _t2: sys::N_Vector,
    _t3: sys::N_Vector,
) -> c_int {
    // SAFETY: as in `residual_trampoline`; `jac` is the matrix we attached, of the kind recorded.
    let data = &mut *(user as *mut UserData<Callbacks<E>>);
    let n = data.callbacks.n;
    let (y, yp) = (view(yy, n), view(yp, n));
    data.call("jacobian", |cb, panicked| {
        let equations = &mut cb.equations;
        with_sink(&cb.kind, jac, |sink| guard(panicked, || equations.jacobian(t, cj, y, yp, sink)))
    })
}

unsafe extern "C" fn root_trampoline<E: DaeEquations>(
    t: f64,
    yy: sys::N_Vector,
    yp: sys::N_Vector,
    gout: *mut f64,
    user: *mut c_void,
) -> c_int {
    // SAFETY: as in `residual_trampoline`; `gout` is IDA's array of the nrtfn = `roots` values given
    // to IDARootInit, distinct from the vectors and untouched by IDA during the call.
    let data = &mut *(user as *mut UserData<Callbacks<E>>);
    let n = data.callbacks.n;
    let (y, yp, g) = (view(yy, n), view(yp, n), std::slice::from_raw_parts_mut(gout, data.callbacks.roots));
    data.call("root function", |cb, panicked| {
        guard(panicked, || {
            cb.equations.roots(t, y, yp, g)?;
            for_root_finder(g);
            Ok(())
        })
    })
}
