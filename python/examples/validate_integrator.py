"""Validate one's own integrator on tendon's semi-discrete system: implicit Euler with Newton's
method on the banded Jacobian, against the tool's reference run at tight tolerances; its error at
the end of loading halves with the step (first order).

    python python/examples/validate_integrator.py
"""

import pathlib

import numpy as np
from scipy.linalg import solve_banded

import tendon

# The paper's load-unload (figure 6b) at 200 cells, the reference at tight tolerances.
PAPER = pathlib.Path(__file__).resolve().parents[2] / "scenarios" / "fig6b_load_unload_long.toml"
CHANGES = {
    "models": ["FIB"],
    "mesh.cells": 200,
    "solver.rtol": 1e-10,
    "solver.atol": 1e-13,
    "output.times": [1.0],
    "output.fields": ["phi"],
    "plot.figures": [],
}


def implicit_euler(system, y, t0, t1, steps):
    """y_{n+1} = y_n + h f(t_{n+1}, y_{n+1}), by Newton's method on (I - h J) with the banded
    Jacobian, each step halved until the residual falls (the stiff fibril law makes full steps
    overshoot from the unloaded state)."""
    h = (t1 - t0) / steps
    identity = np.zeros((3, system.n))
    identity[1] = 1.0
    for n in range(1, steps + 1):
        t = t0 + n * h
        residual = lambda z: z - y - h * system.rhs(t, z)
        z = y.copy()
        g = residual(z)
        for _ in range(100):
            dz = solve_banded(system.band, identity - h * system.jac_banded(t, z), -g)
            scale = 1.0
            while True:
                trial = z + scale * dz
                g_trial = residual(trial) if np.all(trial > -1.0) else None
                if g_trial is not None and np.max(np.abs(g_trial)) < np.max(np.abs(g)) or scale < 1e-8:
                    break
                scale /= 2
            z, g = trial, g_trial
            if np.max(np.abs(g)) < 1e-13:
                break
        else:
            raise RuntimeError(f"Newton did not converge at t = {t}")
        y = z
    return y


def main():
    scene = tendon.Scene.from_file(PAPER).replace(CHANGES)
    fields = tendon.run(scene)["FIB"].fields
    reference = fields[(fields["Z"] > 0) & (fields["Z"] < 1)]["phi"].to_numpy()
    system = scene.system("FIB").phase(0)
    errors = []
    for steps in (50, 100, 200, 400):
        y = implicit_euler(system, system.y0, 0.0, 1.0, steps)
        errors.append(np.max(np.abs(y - reference)))
        order = "" if len(errors) == 1 else f"   observed order {np.log2(errors[-2] / errors[-1]):.3f}"
        print(f"{steps:4d} steps: max error {errors[-1]:.3e}{order}")


if __name__ == "__main__":
    main()
