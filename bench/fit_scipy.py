#!/usr/bin/env python3
"""The creep fit of scenarios/fit/creep.toml by SciPy's least_squares, for comparison with `tendon fit`.

SciPy's trust-region reflective method with the fit file's bounds, parameters and start, in the same
internal variables (ln p for a log parameter, p / |initial| for a linear one, so x_scale is 1), its
Jacobian by central differences (step 1e-2 = rtol^(1/3), as tendon's differences) of whole
`tendon run`s of the scene with the parameters written in, the model read from the boundary CSV.
Then the same fit by `tendon fit`; prints both optima, chi2, runs, wall times and their ratio.

Usage: bench/fit_scipy.py [TENDON] [FIT]   (defaults target/debug/tendon, scenarios/fit/creep.toml;
needs numpy and scipy, e.g. in a venv)
"""

import csv
import json
import math
import subprocess
import sys
import tempfile
import time
import tomllib
from pathlib import Path

import numpy as np
from scipy.optimize import least_squares

ROOT = Path(__file__).resolve().parent.parent
TENDON = Path(sys.argv[1] if len(sys.argv) > 1 else ROOT / "target/debug/tendon").resolve()
FIT = Path(sys.argv[2] if len(sys.argv) > 2 else ROOT / "scenarios/fit/creep.toml").resolve()


def toml_value(v):
    if isinstance(v, bool):
        return "true" if v else "false"
    if isinstance(v, (int, float)):
        return repr(v)
    if isinstance(v, str):
        return json.dumps(v)
    if isinstance(v, list):
        return "[" + ", ".join(toml_value(x) for x in v) + "]"
    if isinstance(v, dict):
        return "{ " + ", ".join(f"{k} = {toml_value(x)}" for k, x in v.items()) + " }"
    raise TypeError(v)


def dump(table):
    """A scene as TOML: top-level keys, then one [section] per table (nested tables inline)."""
    lines = [f"{k} = {toml_value(v)}" for k, v in table.items() if not isinstance(v, dict)]
    for name, section in table.items():
        if isinstance(section, dict):
            lines.append(f"[{name}]")
            lines += [f"{k} = {toml_value(v)}" for k, v in section.items()]
    return "\n".join(lines) + "\n"


fit = tomllib.loads(FIT.read_text())
[experiment] = fit["experiments"]
scene = tomllib.loads((FIT.parent / experiment["scene"]).read_text())
model = scene["models"][0].lower()
with open(FIT.parent / experiment["data"]) as f:
    rows = list(csv.DictReader(f))
t = [float(r["t"]) for r in rows]
data = np.array([float(r[experiment["observable"]]) for r in rows])
sigma = experiment["sigma"]
paths = list(fit["parameters"])
specs = [fit["parameters"][p] for p in paths]


def typical(s):
    return abs(s["initial"]) if s["initial"] != 0 else s["bounds"][1] - s["bounds"][0]


def internal(s, p):
    return math.log(p) if s.get("scale") == "log" else p / typical(s)


def value(s, u):
    return float(math.exp(u) if s.get("scale") == "log" else u * typical(s))


work = Path(tempfile.mkdtemp(prefix="fit_scipy_"))
runs = 0


def residuals(u):
    global runs
    runs += 1
    s = json.loads(json.dumps(scene))
    for path, spec, x in zip(paths, specs, u):
        section, key = path.split(".")
        s.setdefault(section, {})[key] = value(spec, x)
    s["output"] = {"boundary": True, "times": sorted(set(t))}
    (work / "scene.toml").write_text(dump(s))
    subprocess.run([TENDON, "run", work / "scene.toml", "--out", work / "out", "--force"], check=True,
                   capture_output=True)
    with open(work / "out" / f"{model}_boundary.csv") as f:
        table = {float(r["t"]): float(r[experiment["observable"]]) for r in csv.DictReader(f)}
    return (np.array([table[x] for x in t]) - data) / sigma


u0 = [internal(s, s["initial"]) for s in specs]
lo = [internal(s, s["bounds"][0]) for s in specs]
hi = [internal(s, s["bounds"][1]) for s in specs]
start = time.perf_counter()
result = least_squares(residuals, u0, bounds=(lo, hi), x_scale=1.0, jac="3-point", diff_step=1e-2,
                       ftol=1e-6, xtol=1e-6, gtol=1e-6)
scipy_seconds = time.perf_counter() - start

start = time.perf_counter()
subprocess.run([TENDON, "fit", FIT, "--out", work / "fit", "--force"], check=True, capture_output=True)
tendon_seconds = time.perf_counter() - start
tendon = json.loads((work / "fit" / "fit.json").read_text())

print(f"command: {' '.join(sys.argv)}  (tendon {TENDON}, fit {FIT})")
print(f"{'parameter':<28}{'scipy':>14}{'tendon':>14}")
for path, spec, x in zip(paths, specs, result.x):
    print(f"{path:<28}{value(spec, x):>14.6g}{tendon['parameters'][path]['estimate']:>14.6g}")
print(f"{'chi2':<28}{2 * result.cost:>14.6g}{tendon['chi2']:>14.6g}")
print(f"{'runs':<28}{runs:>14}{tendon['runs']:>14}")
print(f"{'wall seconds':<28}{scipy_seconds:>14.3g}{tendon_seconds:>14.3g}")
print(f"scipy status {result.status} ({result.message}); tendon {tendon['status']}")
print(f"time ratio scipy / tendon: {scipy_seconds / tendon_seconds:.3g}")
subprocess.run(["rm", "-rf", work], check=True)
