"""The semi-discrete system against the tool's own runs: integrated by scipy phase by phase it
reproduces tendon.run; its Jacobian is the derivative of its right-hand side; the DAE residual
vanishes on the ODE's solution; and Ctrl-C stops a run between steps."""

import os
import signal
import threading
import time

import numpy as np
import pytest
import scipy.sparse
from scipy.integrate import solve_ivp

import tendon
from conftest import paper_scene

# The paper's load-unload (figure 6b) at 200 cells, both integrations at rtol 1e-10.
AT_200 = {
    "mesh.cells": 200,
    "solver.rtol": 1e-10,
    "solver.atol": 1e-13,
    "output.times": [3.0, 3.01, 21.0],
    "output.fields": ["phi"],
    "output.probes": [1.0],
    "output.probe_fields": ["phi", "R_c"],
    "output.averages": False,
}

# Both solutions carry their integrator's error (about rtol times the solution's scale, accumulated
# over a few hundred steps); phi is about 0.06.
TOL = 1e-9


@pytest.fixture(scope="module")
def paper():
    scene = paper_scene(AT_200)
    fields = tendon.run(scene)["FIB"].fields
    cells = fields[(fields["Z"] > 0.0) & (fields["Z"] < 1.0)]
    at = {t: cells[cells["t"] == t]["phi"].to_numpy() for t in (3.0, 3.01, 21.0)}
    return scene, scene.system("FIB"), at


def test_bdf_phase_by_phase_reproduces_the_run(paper):
    _, system, at = paper
    times = system.switch_times
    assert times == [0.0, 3.0, 21.0]
    y = system.y0
    for k, (a, b) in enumerate(zip(times, times[1:])):
        phase = system.phase(k)
        sol = solve_ivp(phase.rhs, (a, b), y, method="BDF", jac=phase.jac, rtol=1e-10, atol=1e-13)
        assert sol.success, sol.message
        y = sol.y[:, -1]
        assert np.max(np.abs(y - at[b])) < TOL, (b, np.max(np.abs(y - at[b])))


def test_an_explicit_rk45_over_a_short_window_agrees(paper):
    _, system, at = paper
    sol = solve_ivp(system.phase(1).rhs, (3.0, 3.01), at[3.0], method="RK45", rtol=1e-10, atol=1e-13)
    assert sol.success, sol.message
    assert np.max(np.abs(sol.y[:, -1] - at[3.01])) < TOL


def test_the_load_phase_is_chosen_by_t(paper):
    _, system, at = paper
    y = at[3.0]
    # Before the switch the load holds, from t = 3 on it is released: phase 1's equations.
    assert system.load(2.999) == pytest.approx(0.069 / 2.8)
    assert system.load(3.0) == 0.0 == system.phase(1).load(2.0)
    assert np.array_equal(system.rhs(3.0, y), system.phase(1).rhs(3.0, y))
    assert not np.array_equal(system.rhs(3.0, y), system.phase(0).rhs(3.0, y))
    with pytest.raises(IndexError):
        system.phase(2)


def test_the_jacobian_is_the_derivative_of_the_rhs(paper):
    _, system, at = paper
    y, t = at[3.01], 3.01
    jac = system.jac(t, y)
    assert scipy.sparse.issparse(jac) and jac.shape == (200, 200)
    dense = jac.toarray()
    assert np.count_nonzero(np.triu(dense, 2)) == np.count_nonzero(np.tril(dense, -2)) == 0
    for j in (0, 1, 57, 199):
        e = np.zeros_like(y)
        step = 1e-6 * max(abs(y[j]), 1e-3)
        e[j] = step
        fd = (system.rhs(t, y + e) - system.rhs(t, y - e)) / (2 * step)
        assert np.allclose(dense[:, j], fd, rtol=1e-5, atol=1e-6 * np.abs(fd).max()), j
    # The banded form holds the same entries: ab[1 + i - j, j] = J[i, j].
    ab = system.jac_banded(t, y)
    assert system.band == (1, 1)
    for i, j in [(0, 0), (1, 0), (0, 1), (100, 101), (101, 100), (199, 199)]:
        assert ab[1 + i - j, j] == dense[i, j]


def test_the_dae_residual_vanishes_on_the_ode_solution(paper):
    _, system, at = paper
    y, t = at[3.01], 3.01
    phi_b = system.phi_b(t, y)
    state = np.concatenate([[phi_b], y])
    rate = np.concatenate([[0.0], system.rhs(t, y)])
    assert system.algebraic.tolist() == [True] + [False] * 200
    assert np.max(np.abs(system.residual(t, state, rate))) < 1e-12 * np.abs(rate).max()
    # And its Jacobian is dF/dy + cj dF/dy'.
    cj = 7.0
    jac = system.residual_jac(t, state, cj).toarray()
    e = np.zeros_like(state)
    e[5] = 1e-7
    fd = (system.residual(t, state + e, rate + cj * e) - system.residual(t, state - e, rate - cj * e)) / 2e-7
    assert np.allclose(jac[:, 5], fd, rtol=1e-5, atol=1e-6 * np.abs(fd).max())
    assert system.dae_y0[0] == system.phi_b(0.0, system.y0)


def test_observe_samples_a_state_as_the_run_does(paper):
    scene, system, at = paper
    probes = tendon.run(scene)["FIB"].probes
    seen = system.observe(21.0, at[21.0])["probes"]
    run_at = probes[probes["t"] == 21.0]
    assert seen["Z"].tolist() == [1.0]
    assert seen["phi"][0] == pytest.approx(run_at["phi"].iloc[0], abs=1e-15)
    assert seen["R_c"][0] == pytest.approx(run_at["R_c"].iloc[0], abs=1e-15)
    cells = system.observe(21.0, at[21.0])["cells"]
    # U(Z) = -integral from Z to 1 of phi: U(0) is minus the cells' midpoint sum.
    assert cells["U"][0] == pytest.approx(-at[21.0].sum() / 200, rel=1e-12)


def test_a_system_needs_a_load_and_a_model_of_the_registry():
    scene = paper_scene(AT_200)
    with pytest.raises(tendon.InputError, match="is not allowed"):
        scene.system("nonsense")
    with pytest.raises(ValueError, match="200"):
        scene.system("FIB").rhs(0.0, np.zeros(3))


def test_ctrl_c_stops_a_run_between_steps_and_keeps_its_results():
    scene = paper_scene({**AT_200, "mesh.cells": 3000, "output.fields": []})
    timer = threading.Timer(0.5, os.kill, (os.getpid(), signal.SIGINT))
    started = time.monotonic()
    timer.start()
    with pytest.raises(KeyboardInterrupt) as e:
        tendon.run(scene)
    stopped = time.monotonic() - started
    timer.join()
    fib = e.value.results["FIB"]
    assert fib.status == "interrupted" and 0.0 < fib.t_reached < 21.0
    assert all(fib.probes["t"] <= fib.t_reached)
    assert e.value.results.record["status"] == "interrupted"
    assert stopped < 10.0, stopped
