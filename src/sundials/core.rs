//! What IDA and CVODE share, written once: the integrator memory, the state vector, the user data
//! and its flag checks, and every call whose C signature is the same in both (stop time, step bound,
//! constraints, dense output, local errors, counters), made through the method's own [`Api`] table.

use std::ffi::{c_int, c_long, c_void};

use super::callback::Shared;
use super::error::{to_c, Error, Module};
use super::vector::NVector;
use super::{weight_errors, LastStep, Statistics, Tolerances};
use sundials_sys::N_Vector;

type Named<F> = (&'static str, F);
type Getter<T> = unsafe extern "C" fn(*mut c_void, *mut T) -> c_int;
type VectorCall = unsafe extern "C" fn(*mut c_void, N_Vector) -> c_int;

/// A SUNDIALS function with its name, for the [`Api`] tables.
macro_rules! named {
    ($f:ident) => {
        (stringify!($f), sundials_sys::$f)
    };
}
pub(super) use named;

/// `Deref` from an integrator to its `core` field, so that the shared calls are one method each.
macro_rules! deref_to_core {
    ($integrator:ident, $equations:path) => {
        impl<E: $equations> std::ops::Deref for $integrator<E> {
            type Target = Core<Callbacks<E>>;
            fn deref(&self) -> &Self::Target {
                &self.core
            }
        }

        impl<E: $equations> std::ops::DerefMut for $integrator<E> {
            fn deref_mut(&mut self) -> &mut Self::Target {
                &mut self.core
            }
        }
    };
}
pub(super) use deref_to_core;

/// What the trampolines reach through `user_data`: the problem size, the equations and the linear
/// solver kind their Jacobian writes into (public only as a type parameter of [`Core`]).
pub struct Callbacks<E> {
    pub(super) n: usize,
    /// The number of event (root) functions, 0 for none.
    pub(super) roots: usize,
    pub(super) equations: E,
    pub(super) kind: super::LinearSolverKind,
}

/// One method's functions for the shared calls, with their names for error messages.
pub(super) struct Api {
    pub module: Module,
    pub ss_tolerances: Named<unsafe extern "C" fn(*mut c_void, f64, f64) -> c_int>,
    pub set_max_num_steps: Named<unsafe extern "C" fn(*mut c_void, c_long) -> c_int>,
    pub set_max_ord: Named<unsafe extern "C" fn(*mut c_void, c_int) -> c_int>,
    pub set_init_step: Named<unsafe extern "C" fn(*mut c_void, f64) -> c_int>,
    pub set_stop_time: Named<unsafe extern "C" fn(*mut c_void, f64) -> c_int>,
    pub set_max_step: Named<unsafe extern "C" fn(*mut c_void, f64) -> c_int>,
    pub set_constraints: Named<VectorCall>,
    pub get_dky: Named<unsafe extern "C" fn(*mut c_void, f64, c_int, N_Vector) -> c_int>,
    pub get_est_local_errors: Named<VectorCall>,
    pub get_err_weights: Named<VectorCall>,
    pub get_last_step: Named<Getter<f64>>,
    pub get_last_order: Named<Getter<c_int>>,
    pub get_root_info: Named<unsafe extern "C" fn(*mut c_void, *mut c_int) -> c_int>,
    /// Steps, residual or right-hand side evaluations, Jacobian evaluations, linear setups,
    /// nonlinear iterations, their convergence failures, error-test failures.
    pub counters: [Named<Getter<c_long>>; 7],
    pub free: unsafe extern "C" fn(*mut *mut c_void),
}

/// An integrator's memory with the state vector and user data it was made with; [`super::Ida`]
/// and [`super::Cvode`] dereference to it for the calls they share. Dropping it frees the memory
/// first (its owner's other fields, the linear solver and context, drop after it).
pub struct Core<C> {
    mem: *mut c_void,
    api: &'static Api,
    pub(super) y: NVector,
    pub(super) shared: Shared<C>,
    /// The sensitivities' vectors, once initialised (SUNDIALS frees its own copies with the memory).
    pub(super) sens: Option<super::sensitivity::SensArrays>,
}

impl<C> Core<C> {
    /// `mem` is live memory made by the method of `api`, not yet given the vector or user data.
    pub(super) fn new(mem: *mut c_void, api: &'static Api, y: NVector, shared: Shared<C>) -> Self {
        Self { mem, api, y, shared, sens: None }
    }

    pub(super) fn mem(&self) -> *mut c_void {
        self.mem
    }

    /// Check a flag, attaching SUNDIALS' message and any caught panic.
    pub(super) fn call(&mut self, function: &'static str, flag: c_int) -> Result<c_int, Error> {
        self.shared.check(self.api.module, function, flag)
    }

    /// The options both methods take: the tolerances, the step count limit, the order limit, the
    /// first step and the step bound.
    pub(super) fn set_common(&mut self, tolerances: &Tolerances) -> Result<(), Error> {
        let api = self.api;
        let max_steps = to_c(api.set_max_num_steps.0, "max_steps", tolerances.max_steps)?;
        let max_order =
            tolerances.max_order.map(|k| to_c::<c_int, _>(api.set_max_ord.0, "max_order", k)).transpose()?;
        let mem = self.mem;
        // SAFETY: live memory; every argument is a scalar.
        unsafe {
            self.call(api.ss_tolerances.0, (api.ss_tolerances.1)(mem, tolerances.rtol, tolerances.atol))?;
            self.call(api.set_max_num_steps.0, (api.set_max_num_steps.1)(mem, max_steps))?;
            if let Some(order) = max_order {
                self.call(api.set_max_ord.0, (api.set_max_ord.1)(mem, order))?;
            }
            if let Some(h) = tolerances.initial_step {
                self.call(api.set_init_step.0, (api.set_init_step.1)(mem, h))?;
            }
        }
        self.set_max_step(tolerances.max_step)
    }

    /// Never step past `t_stop`.
    pub fn set_stop_time(&mut self, t_stop: f64) -> Result<(), Error> {
        let (name, f) = self.api.set_stop_time;
        // SAFETY: live memory.
        let flag = unsafe { f(self.mem, t_stop) };
        self.call(name, flag).map(drop)
    }

    /// Bound every step by `h_max` (`None`: no bound). Persists across re-initialisations.
    pub fn set_max_step(&mut self, h_max: Option<f64>) -> Result<(), Error> {
        let (name, f) = self.api.set_max_step;
        // SAFETY: live memory; both methods read 0 as "no bound" and reject negative values with a flag.
        let flag = unsafe { f(self.mem, h_max.unwrap_or(0.0)) };
        self.call(name, flag).map(drop)
    }

    /// Keep every component >= 0: steps whose solution would go negative are rejected and retried
    /// smaller (SUNDIALS' inequality constraints).
    pub fn set_nonnegative(&mut self) -> Result<(), Error> {
        let mut ones = self.y.duplicate()?;
        ones.as_mut_slice().fill(1.0);
        let (name, f) = self.api.set_constraints;
        // SAFETY: live memory; SUNDIALS copies the constraint vector, so `ones` may drop afterwards.
        let flag = unsafe { f(self.mem, ones.raw()) };
        self.call(name, flag).map(drop)
    }

    /// The interpolated k-th derivative of y at t (within the last step), without stepping.
    /// `out` must be one of this integrator's vectors ([`Self::new_vector`]): any other is refused.
    pub fn dky(&mut self, t: f64, k: usize, out: &mut NVector) -> Result<(), Error> {
        let (name, f) = self.api.get_dky;
        self.y.check_like(name, out)?;
        let k = to_c(name, "k", k)?;
        // SAFETY: live memory; `out` was checked to be a live vector of y's kind, size and context.
        let flag = unsafe { f(self.mem, t, k, out.raw()) };
        self.call(name, flag).map(drop)
    }

    /// The last step's size and order, and its weighted local error estimate e_i w_i in `errors`
    /// (`weights` is scratch); both from [`Self::new_vector`], any other vectors are refused.
    pub fn weighted_local_errors(&mut self, errors: &mut NVector, weights: &mut NVector) -> Result<LastStep, Error> {
        let api = self.api;
        self.y.check_like(api.get_est_local_errors.0, errors)?;
        self.y.check_like(api.get_err_weights.0, weights)?;
        let (mut h, mut order) = (0.0, 0 as c_int);
        // SAFETY: live memory; the vectors were checked to be live, distinct (two `&mut`) and of y's
        // kind, size and context; the getters write one value into each local.
        unsafe {
            self.call(api.get_est_local_errors.0, (api.get_est_local_errors.1)(self.mem, errors.raw()))?;
            self.call(api.get_err_weights.0, (api.get_err_weights.1)(self.mem, weights.raw()))?;
            self.call(api.get_last_step.0, (api.get_last_step.1)(self.mem, &mut h))?;
            self.call(api.get_last_order.0, (api.get_last_order.1)(self.mem, &mut order))?;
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
        let api = self.api;
        let mut counts = [0 as c_long; 7];
        let (mut order, mut h) = (0 as c_int, 0.0);
        for (count, &(name, get)) in counts.iter_mut().zip(&api.counters) {
            // SAFETY: live memory; the getter writes one value into the given local.
            let flag = unsafe { get(self.mem, count) };
            self.call(name, flag)?;
        }
        // SAFETY: as above.
        unsafe {
            self.call(api.get_last_order.0, (api.get_last_order.1)(self.mem, &mut order))?;
            self.call(api.get_last_step.0, (api.get_last_step.1)(self.mem, &mut h))?;
        }
        let [steps, rhs_evals, jac_evals, lin_setups, nonlin_iters, nonlin_conv_fails, err_test_fails] =
            counts.map(|c| c as u64);
        Ok(Statistics {
            steps,
            rhs_evals,
            jac_evals,
            lin_setups,
            nonlin_iters,
            nonlin_conv_fails,
            err_test_fails,
            last_order: order as u32,
            last_step: h,
        })
    }
}

impl<E> Core<Callbacks<E>> {
    /// Which event functions had a root at the last step that ended at one: +1 rising, -1 falling,
    /// 0 none (IDAGetRootInfo / CVodeGetRootInfo).
    pub fn root_info(&mut self) -> Result<Vec<c_int>, Error> {
        let (name, f) = self.api.get_root_info;
        let mut found = vec![0 as c_int; self.shared.get_mut().callbacks.roots];
        // SAFETY: live memory; SUNDIALS writes nrtfn ints, the length `found` was made with (the
        // count given to the root-init call).
        let flag = unsafe { f(self.mem, found.as_mut_ptr()) };
        self.call(name, flag)?;
        Ok(found)
    }
}

impl<C> Drop for Core<C> {
    fn drop(&mut self) {
        // SAFETY: `mem` came from the method's create function and is freed once, here, before the
        // objects it references (the vectors, the user data, the owner's linear solver) drop.
        unsafe { (self.api.free)(&mut self.mem) }
    }
}
