#!/usr/bin/env python3
"""How often `tendon fit`'s ci95 contains the true value, over synthetic data sets of many noise seeds.

The fit file's (one) experiment is run once by `tendon run` with its scene's own values of the
fitted parameters, taken as the truth (scenarios/fit/creep_scene.toml holds the values its data were
made from), at the data file's times; each seed adds independent Gaussian noise of the experiment's
sigma (Python's generator, not the one that made the shipped data) and is fitted from the fit file's
starts by `tendon fit`. Prints, per parameter, the fraction of converged fits whose ci95 contains the
truth with its binomial standard error sqrt(c (1 - c) / n), and the fits that did not converge.

Usage: bench/fit_coverage.py [TENDON] [FIT] [SEEDS]   (defaults target/release/tendon,
scenarios/fit/creep.toml, 100; JOBS=2 fits at a time; Python 3.11 standard library only)
"""

import csv
import json
import math
import os
import random
import shutil
import subprocess
import sys
import tempfile
import time
import tomllib
from concurrent.futures import ThreadPoolExecutor
from pathlib import Path

ROOT = Path(__file__).resolve().parent.parent
TENDON = Path(sys.argv[1] if len(sys.argv) > 1 else ROOT / "target/release/tendon").resolve()
FIT = Path(sys.argv[2] if len(sys.argv) > 2 else ROOT / "scenarios/fit/creep.toml").resolve()
SEEDS = int(sys.argv[3]) if len(sys.argv) > 3 else 100
JOBS = int(os.environ.get("JOBS", "2"))

fit = tomllib.loads(FIT.read_text())
if len(fit["experiments"]) != 1:
    sys.exit(f"{FIT}: [[experiments]]: this bench takes a fit of one experiment")
[experiment] = fit["experiments"]
if not isinstance(experiment.get("sigma"), (int, float)):
    sys.exit(f"{FIT}: [[experiments]] sigma: this bench needs one number")
observable = experiment["observable"]
if observable not in ("extension", "s_total", "inflow"):
    sys.exit(f"{FIT}: [[experiments]] observable: this bench takes a boundary observable")
scene_file = FIT.parent / experiment["scene"]
scene_text = scene_file.read_text()
scene = tomllib.loads(scene_text)
paths = list(fit["parameters"])
truth = {}
for path in paths:
    section, key = path.split(".")
    if key not in scene.get(section, {}):
        sys.exit(f"{scene_file}: [{section}] {key}: the bench takes the truth from the scene; write it there")
    truth[path] = float(scene[section][key])
with open(FIT.parent / experiment["data"]) as f:
    times = [float(r["t"]) for r in csv.DictReader(f)]

work = Path(tempfile.mkdtemp(prefix="fit_coverage_"))
try:
    # The noise-free model at the truth: the scene as written, its output at the data times.
    exact_scene = work / "exact.toml"
    lines = scene_text.replace("[output]", "[output]\ntimes = " + json.dumps(sorted(set(times))), 1)
    if "[output]" not in scene_text:
        lines += "\n[output]\nboundary = true\ntimes = " + json.dumps(sorted(set(times))) + "\n"
    exact_scene.write_text(lines)
    subprocess.run([TENDON, "run", exact_scene, "--out", work / "exact"], check=True, capture_output=True)
    model = scene["models"][0].lower()
    with open(work / "exact" / f"{model}_boundary.csv") as f:
        table = {float(r["t"]): float(r[observable]) for r in csv.DictReader(f)}
    exact = [table[t] for t in times]
    sigma = float(experiment["sigma"])

    def one(seed):
        """Fit the data of one seed; returns (status, {path: ci95 contains the truth}, seconds)."""
        d = work / f"seed{seed}"
        d.mkdir()
        shutil.copy(FIT, d / FIT.name)
        shutil.copy(scene_file, d / experiment["scene"])
        noise = random.Random(seed)
        rows = "".join(f"{t!r},{m + sigma * noise.gauss(0.0, 1.0)!r}\n" for t, m in zip(times, exact))
        (d / experiment["data"]).write_text(f"t,{observable}\n{rows}")
        start = time.perf_counter()
        subprocess.run([TENDON, "fit", d / FIT.name, "--out", d / "out"], capture_output=True)
        seconds = time.perf_counter() - start
        result = json.loads((d / "out" / "fit.json").read_text())
        inside = {p: result["parameters"][p]["ci95"][0] <= truth[p] <= result["parameters"][p]["ci95"][1]
                  for p in paths}
        shutil.rmtree(d)
        return result["status"], inside, seconds

    start = time.perf_counter()
    with ThreadPoolExecutor(JOBS) as pool:
        results = list(pool.map(one, range(1, SEEDS + 1)))
    wall = time.perf_counter() - start
finally:
    shutil.rmtree(work)

converged = [r for r in results if r[0] == "converged"]
n = len(converged)
print(f"command: {' '.join(sys.argv)}  (tendon {TENDON}, fit {FIT}, {SEEDS} seeds, JOBS={JOBS})")
print(f"converged {n} of {SEEDS}" + "".join(f"; seed {k + 1}: {r[0]}" for k, r in enumerate(results)
                                             if r[0] != "converged"))
print(f"{'parameter':<28}{'truth':>10}{'coverage':>10}{'std err':>10}")
for p in paths:
    c = sum(r[1][p] for r in converged) / n if n else math.nan
    print(f"{p:<28}{truth[p]:>10.4g}{c:>10.3f}{math.sqrt(c * (1 - c) / n) if n else math.nan:>10.3f}")
joint = sum(all(r[1].values()) for r in converged) / n if n else math.nan
print(f"{'all at once':<28}{'':>10}{joint:>10.3f}{math.sqrt(joint * (1 - joint) / n) if n else math.nan:>10.3f}")
seconds = sorted(r[2] for r in results)
print(f"fit seconds: median {seconds[len(seconds) // 2]:.3g}, max {seconds[-1]:.3g}; wall {wall:.3g}")
