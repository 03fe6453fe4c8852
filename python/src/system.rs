//! The semi-discrete system of a scene's model, as the integrators see it: the grid the driver builds
//! for the scene (`tendon::drive::finite_volume`), the load phase chosen by t.

use crate::{guard, input, SolverError};
use numpy::{AllowTypeChange, PyArray1, PyArray2, PyArrayLike1, PyArrayMethods};
use pyo3::prelude::*;
use pyo3::types::PyDict;
use std::borrow::Cow;
use tendon::discretisation::{FiniteVolume, MuscleEnd};
use tendon::drive::{finite_volume, Sampler};
use tendon::scene::{LoadPiece, Model, Output, Phase, Quantity, Scene};
use tendon::sundials::MatrixSink;

type Vector<'py> = PyArrayLike1<'py, f64, AllowTypeChange>;

/// The semi-discrete system of one model of a scene.
///
/// The ODE (CVODE's form): y = phi at the N cell centres, the muscle-end value eliminated. The DAE
/// (IDA's form): y = (phi_b, phi_0, ..., phi_{N-1}), the first unknown algebraic. Each call takes
/// the load phase holding at t (at a switch time the phase that starts there), or the phase of
/// `system.phase(k)`.
#[pyclass(module = "tendon._tendon")]
pub struct System {
    fv: FiniteVolume,
    phases: Vec<Phase>,
    /// Every call uses this phase (`phase(k)`), or the one holding at t.
    fixed: Option<usize>,
    model: Model,
    /// The scene's probes, with the observed quantities.
    output: Output,
    scene: Scene,
}

/// Triplets (row, column, value) of a Jacobian.
#[derive(Default)]
struct Triplets {
    rows: Vec<i64>,
    cols: Vec<i64>,
    values: Vec<f64>,
}

impl MatrixSink for Triplets {
    fn set(&mut self, row: usize, col: usize, value: f64) {
        self.rows.push(row as i64);
        self.cols.push(col as i64);
        self.values.push(value);
    }
}

/// A tridiagonal matrix in LAPACK's band storage, ab[1 + i - j, j] = a[i, j] (scipy's solve_banded).
struct Banded<'a> {
    ab: &'a mut [f64],
    n: usize,
}

impl MatrixSink for Banded<'_> {
    fn set(&mut self, row: usize, col: usize, value: f64) {
        self.ab[(1 + row - col) * self.n + col] = value;
    }
}

/// The array's values as a slice, copied only when they are not contiguous.
fn values<'a>(y: &'a Vector<'_>) -> Cow<'a, [f64]> {
    match y.as_slice() {
        Ok(s) => Cow::Borrowed(s),
        Err(_) => Cow::Owned(y.as_array().to_vec()),
    }
}

fn check_len(what: &str, len: usize, expected: usize) -> PyResult<()> {
    if len == expected {
        Ok(())
    } else {
        Err(pyo3::exceptions::PyValueError::new_err(format!("{what} has {len} values, the system {expected}")))
    }
}

impl System {
    pub fn new(scene: &Scene, name: &str) -> PyResult<Self> {
        let model = scene
            .models()
            .iter()
            .copied()
            .find(|m| m.name().eq_ignore_ascii_case(name))
            .or_else(|| Model::parse(name))
            .ok_or_else(|| input(format!("system: {name:?} is not allowed: choose one of {}", Model::choices())))?;
        let load = scene
            .load()
            .ok_or_else(|| input(format!("{}: [load]: missing: a system needs a load history", scene.file())))?;
        let phases = load.phases().to_vec();
        if phases.iter().any(|p| matches!(p.piece, LoadPiece::RampFromCurrent { .. })) {
            return Err(input(format!(
                "{}: [load]: a ramp from the extension reached depends on the run: not available as a system",
                scene.file()
            )));
        }
        let fv = finite_volume(scene, model);
        if fv.history().is_some() {
            return Err(input(format!(
                "{}: [material.breaking]: progressive breaking switches modes at events between steps: not \
                 available as a system",
                scene.file()
            )));
        }
        let output = scene.output().observing(&[
            Quantity::Phi,
            Quantity::Stress,
            Quantity::RC,
            Quantity::U,
            Quantity::P,
            Quantity::Q,
        ]);
        Ok(Self { fv, phases, fixed: None, model, output, scene: scene.clone() })
    }

    fn phase_at(&self, t: f64) -> Phase {
        let k = self.fixed.unwrap_or_else(|| self.phases.iter().rposition(|p| p.t_start <= t).unwrap_or(0));
        self.phases[k]
    }

    /// phi_b for the right-hand side: the inverted law under an applied stress (cached by the grid);
    /// unused (NaN) under a prescribed inflow, as in CVODE's form.
    fn rhs_boundary(&mut self, end: MuscleEnd) -> PyResult<f64> {
        match end {
            MuscleEnd::Stress(_) => self.boundary(end, 0.0),
            MuscleEnd::Inflow(_) => Ok(f64::NAN),
        }
    }

    fn boundary(&mut self, end: MuscleEnd, phi_0: f64) -> PyResult<f64> {
        self.fv.boundary_value(end, phi_0).map(|b| b.0).map_err(|e| SolverError::new_err(e.to_string()))
    }

    /// What each call of the ODE's form starts from: y's values (checked against N), the muscle end
    /// at t and the phi_b the right-hand side takes.
    fn ode_at<'a>(&mut self, t: f64, y: &'a Vector<'_>) -> PyResult<(Cow<'a, [f64]>, MuscleEnd, f64)> {
        let y = values(y);
        check_len("y", y.len(), self.fv.cells())?;
        let end = self.phase_at(t).muscle_end(t);
        let phi_b = self.rhs_boundary(end)?;
        Ok((y, end, phi_b))
    }

    /// df/dy at (t, y) into a matrix sink (both Jacobian forms assemble through it).
    fn rhs_jacobian_into(&mut self, t: f64, y: &Vector<'_>, sink: &mut impl MatrixSink) -> PyResult<()> {
        let (y, end, phi_b) = self.ode_at(t, y)?;
        self.fv.rhs_jacobian(phi_b, end, &y, sink);
        Ok(())
    }
}

#[pymethods]
impl System {
    /// The number of cells N.
    #[getter]
    fn n(&self) -> usize {
        self.fv.cells()
    }

    /// The model's name.
    #[getter]
    fn model(&self) -> &'static str {
        self.model.name()
    }

    /// The cell centres Z_i = (i + 1/2)/N.
    #[getter]
    fn z<'py>(&self, py: Python<'py>) -> Bound<'py, PyArray1<f64>> {
        PyArray1::from_iter(py, (0..self.fv.cells()).map(|i| self.fv.centre(i)))
    }

    /// The initial state of the ODE: the interior at rest, phi = 0.
    #[getter]
    fn y0<'py>(&self, py: Python<'py>) -> Bound<'py, PyArray1<f64>> {
        PyArray1::zeros(py, self.fv.cells(), false)
    }

    /// The initial state of the DAE: (phi_b at the first phase's start, zeros).
    #[getter]
    fn dae_y0<'py>(&mut self, py: Python<'py>) -> PyResult<Bound<'py, PyArray1<f64>>> {
        let t0 = self.phases[0].t_start;
        let phi_b = self.boundary(self.phases[0].muscle_end(t0), 0.0)?;
        let mut y = vec![0.0; self.fv.cells() + 1];
        y[0] = phi_b;
        Ok(PyArray1::from_vec(py, y))
    }

    /// The load's switch times: each phase's start, and the last phase's end.
    #[getter]
    fn switch_times(&self) -> Vec<f64> {
        let mut times: Vec<f64> = self.phases.iter().map(|p| p.t_start).collect();
        times.extend(self.phases.last().map(|p| p.t_end));
        times
    }

    /// The Jacobian's (lower, upper) bandwidths: both forms are tridiagonal.
    #[getter]
    fn band(&self) -> (usize, usize) {
        (1, 1)
    }

    /// Which unknowns of the DAE are algebraic: phi_b, the first.
    #[getter]
    fn algebraic<'py>(&self, py: Python<'py>) -> Bound<'py, PyArray1<bool>> {
        PyArray1::from_iter(py, (0..=self.fv.cells()).map(|i| i == 0))
    }

    /// The same system with every call in load phase k (0-based; see switch_times).
    fn phase(&self, k: usize) -> PyResult<System> {
        if k >= self.phases.len() {
            return Err(pyo3::exceptions::PyIndexError::new_err(format!(
                "phase {k}: the load has {} phases (0 to {})",
                self.phases.len(),
                self.phases.len() - 1
            )));
        }
        Ok(System {
            fv: self.fv.clone(),
            phases: self.phases.clone(),
            fixed: Some(k),
            model: self.model,
            output: self.output.clone(),
            scene: self.scene.clone(),
        })
    }

    /// The applied stress s*(t) (a stress phase), or the prescribed inflow du/dt (a displacement one).
    fn load(&self, t: f64) -> f64 {
        match self.phase_at(t).muscle_end(t) {
            MuscleEnd::Stress(s) | MuscleEnd::Inflow(s) => s,
        }
    }

    /// The muscle-end value phi_b = B(t, phi_0) the condition gives for the ODE state y.
    fn phi_b(&mut self, t: f64, y: Vector<'_>) -> PyResult<f64> {
        guard(|| {
            let end = self.phase_at(t).muscle_end(t);
            let y = values(&y);
            check_len("y", y.len(), self.fv.cells())?;
            self.boundary(end, y[0])
        })
    }

    /// Seconds per evaluation of rhs(t, y) in Rust alone, over `calls` evaluations into one buffer:
    /// the cost system.rhs adds to it from Python is the difference (python/bench_rhs.py).
    fn rust_rhs_seconds(&mut self, t: f64, y: Vector<'_>, calls: usize) -> PyResult<f64> {
        guard(|| {
            let (y, end, phi_b) = self.ode_at(t, &y)?;
            let mut dphi = vec![0.0; y.len()];
            let started = std::time::Instant::now();
            for _ in 0..calls.max(1) {
                self.fv.rhs(phi_b, end, std::hint::black_box(&y), &mut dphi);
                std::hint::black_box(&dphi);
            }
            Ok(started.elapsed().as_secs_f64() / calls.max(1) as f64)
        })
    }

    /// d phi/dt = f(t, y) of the ODE, the muscle end eliminated (CVODE's right-hand side).
    fn rhs<'py>(&mut self, py: Python<'py>, t: f64, y: Vector<'py>) -> PyResult<Bound<'py, PyArray1<f64>>> {
        guard(|| {
            let (y, end, phi_b) = self.ode_at(t, &y)?;
            let out = PyArray1::<f64>::zeros(py, y.len(), false);
            {
                let mut rw = out.readwrite();
                let dphi = rw.as_slice_mut().expect("a new array is contiguous");
                self.fv.rhs(phi_b, end, &y, dphi);
            }
            Ok(out)
        })
    }

    /// df/dy as a scipy.sparse CSC matrix (tridiagonal, N x N), the Jacobian CVODE is given.
    fn jac<'py>(&mut self, py: Python<'py>, t: f64, y: Vector<'py>) -> PyResult<Bound<'py, PyAny>> {
        guard(|| {
            let mut triplets = Triplets::default();
            self.rhs_jacobian_into(t, &y, &mut triplets)?;
            sparse(py, triplets, self.fv.cells())
        })
    }

    /// df/dy in LAPACK's band storage, shape (3, N): ab[1 + i - j, j] = J[i, j] (band = (1, 1)).
    fn jac_banded<'py>(&mut self, py: Python<'py>, t: f64, y: Vector<'py>) -> PyResult<Bound<'py, PyArray2<f64>>> {
        guard(|| {
            let n = self.fv.cells();
            let out = PyArray2::<f64>::zeros(py, [3, n], false);
            {
                let mut rw = out.readwrite();
                let ab = rw.as_slice_mut().expect("a new array is contiguous");
                self.rhs_jacobian_into(t, &y, &mut Banded { ab, n })?;
            }
            Ok(out)
        })
    }

    /// The DAE residual F(t, y, y') for y = (phi_b, phi_0, ...): F_0 = phi_b - B(t, phi_0) (the
    /// algebraic row), F_{1+i} = phi_i' - f_i (IDA's residual).
    fn residual<'py>(
        &mut self,
        py: Python<'py>,
        t: f64,
        y: Vector<'py>,
        yp: Vector<'py>,
    ) -> PyResult<Bound<'py, PyArray1<f64>>> {
        guard(|| {
            let n = self.fv.cells() + 1;
            let (y, yp) = (values(&y), values(&yp));
            check_len("y", y.len(), n)?;
            check_len("yp", yp.len(), n)?;
            let end = self.phase_at(t).muscle_end(t);
            let out = PyArray1::<f64>::zeros(py, n, false);
            {
                let mut rw = out.readwrite();
                let r = rw.as_slice_mut().expect("a new array is contiguous");
                self.fv.residual(end, &y, &yp, r);
            }
            Ok(out)
        })
    }

    /// dF/dy + cj dF/dy' of the DAE residual as a scipy.sparse CSC matrix, (N + 1) x (N + 1).
    fn residual_jac<'py>(&mut self, py: Python<'py>, t: f64, y: Vector<'py>, cj: f64) -> PyResult<Bound<'py, PyAny>> {
        guard(|| {
            let n = self.fv.cells() + 1;
            let y = values(&y);
            check_len("y", y.len(), n)?;
            let end = self.phase_at(t).muscle_end(t);
            let mut triplets = Triplets::default();
            self.fv.residual_jacobian(end, cj, &y, &mut triplets);
            sparse(py, triplets, n)
        })
    }

    /// The outputs of the ODE state y at t as a run samples them: {"cells": ..., "probes": ...},
    /// each {column: array} with t, Z, phi, stress, R_c (laws with fibrils), U, P, Q; "cells" at
    /// Z = 0 (the muscle end), the N centres and Z = 1 (the wall), "probes" at the scene's probes.
    fn observe<'py>(&mut self, py: Python<'py>, t: f64, y: Vector<'py>) -> PyResult<Bound<'py, PyDict>> {
        guard(|| {
            let y = values(&y);
            check_len("y", y.len(), self.fv.cells())?;
            let end = self.phase_at(t).muscle_end(t);
            let phi_b = self.boundary(end, y[0])?;
            let (scene, model) = (&self.scene, self.model);
            let local = |z| (scene.law_at(model, z), scene.parameters_at(z));
            let mut sampler = Sampler::new(self.fv.clone(), &self.output, local);
            sampler.record(t, end, phi_b, &y);
            let d = PyDict::new(py);
            let (cells, probes) = sampler.take_fields_and_probes();
            for (key, table) in [("cells", cells), ("probes", probes)] {
                d.set_item(key, table.map(|t| crate::convert::table_dict(py, t)).transpose()?)?;
            }
            Ok(d)
        })
    }

    fn __repr__(&self) -> String {
        format!("System({}, cells={}, phases={})", self.model.name(), self.fv.cells(), self.phases.len())
    }
}

/// scipy.sparse.csc_matrix of the triplets, n x n.
fn sparse<'py>(py: Python<'py>, t: Triplets, n: usize) -> PyResult<Bound<'py, PyAny>> {
    let coo = py.import("scipy.sparse")?.getattr("coo_matrix")?;
    let data = (PyArray1::from_vec(py, t.values), (PyArray1::from_vec(py, t.rows), PyArray1::from_vec(py, t.cols)));
    let kwargs = PyDict::new(py);
    kwargs.set_item("shape", (n, n))?;
    coo.call((data,), Some(&kwargs))?.call_method0("tocsc")
}
