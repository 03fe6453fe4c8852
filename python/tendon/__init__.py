"""tendon: the non-linear poroelastic tendon model (FIB and NH skeletons) from Python.

The same library as the ``tendon`` command line, in the scenario format's words::

    import tendon
    scene = tendon.Scene.from_file("scenarios/fig6b_load_unload_long.toml")
    results = tendon.run(scene)                      # the GIL is released while it solves
    probes = results["FIB"].probes                   # a pandas DataFrame (dict of arrays without pandas)
    results.write("out/fig6b")                       # the result set `tendon run` writes

Errors are ``InputError`` (a bad scenario, key or value), ``SolverError`` (a run that stopped
before its end; ``.results`` holds what it computed) and ``OutputError`` (results that could not be
written), with the command line's messages; Ctrl-C stops a run between two steps and raises
``KeyboardInterrupt`` with the partial results as ``.results``.

``scene.system("FIB")`` is the semi-discrete system the integrators solve (rhs, Jacobian, residual),
for one's own integrators.
"""

from __future__ import annotations

import csv
import json
import os
from . import _tendon
from ._tendon import InputError, OutputError, Scene, SolverError, System, TendonError

__all__ = [
    "Scene",
    "System",
    "Results",
    "ModelResults",
    "run",
    "laws",
    "sweep",
    "compare",
    "fit",
    "TendonError",
    "InputError",
    "SolverError",
    "OutputError",
]
__version__ = _tendon.__version__

TendonError.exit_status = None
InputError.exit_status = 2
SolverError.exit_status = 1
OutputError.exit_status = 3
# What a run computed before it stopped, on the exception (None until set).
SolverError.results = None

try:
    import pandas as _pandas
except ImportError:  # pandas is optional: tables are then dicts of numpy arrays
    _pandas = None


def _frame(columns: dict | None):
    """A table as a DataFrame when pandas imports, else as the dict of numpy arrays itself."""
    if columns is None or _pandas is None:
        return columns
    # The arrays are new and nothing else holds them: the frame takes them without a copy.
    return _pandas.DataFrame(columns, copy=False)


class ModelResults:
    """One model's results: its tables (``fields``, ``probes``, ``averages``, ``boundary``, ``steps``,
    ``sensitivities``, ``boundary_sensitivities``; None where the scene does not ask for them;
    ``dense``: the figure time courses by name) and how
    its run ended (``status``: "completed", "failed" or "interrupted"; ``t_reached``; ``message``,
    the command line's report of a failure)."""

    def __init__(self, raw: dict):
        self.name: str = raw["name"]
        self.status: str = raw["status"]
        self.t_reached: float = raw["t_reached"]
        self.message: str | None = raw["message"]
        self.fields = _frame(raw["fields"])
        self.probes = _frame(raw["probes"])
        self.averages = _frame(raw["averages"])
        self.boundary = _frame(raw["boundary"])
        self.steps = _frame(raw["steps"])
        self.sensitivities = _frame(raw["sensitivities"])
        self.boundary_sensitivities = _frame(raw["boundary_sensitivities"])
        self.dense = {kind: _frame(table) for kind, table in raw["dense"].items()}

    @property
    def completed(self) -> bool:
        return self.status == "completed"

    def __repr__(self) -> str:
        return f"ModelResults({self.name!r}, status={self.status!r}, t_reached={self.t_reached})"


class Results:
    """A scene's results: ``models`` (name -> ModelResults, in the scene's order; also
    ``results["FIB"]``), ``record`` (run.json's content as a dict), ``completed``, and
    ``write(dir)``, the result set ``tendon run`` writes."""

    def __init__(self, native: _tendon.RunResults):
        self._native = native
        self.models: dict[str, ModelResults] = {m["name"]: ModelResults(m) for m in native.models()}
        self._record = None

    @property
    def record(self) -> dict:
        """run.json's content."""
        if self._record is None:
            self._record = json.loads(self._native.record_json())
        return self._record

    @property
    def completed(self) -> bool:
        """Whether every model reached its end."""
        return self._native.completed()

    def write(self, dir: str | os.PathLike, force: bool = False) -> str:
        """Write the result set into ``dir`` as ``tendon run --out dir`` does (claimed, staged and
        swapped into place; ``force`` as ``--force``). Returns the folder it went to (an incomplete
        run beside a complete set of the same scene goes beside it). Raises OutputError."""
        return os.fspath(self._native.write(os.fspath(dir), force))

    def __getitem__(self, model: str) -> ModelResults:
        return self.models[model]

    def __iter__(self):
        return iter(self.models.values())

    def __repr__(self) -> str:
        return f"Results({list(self.models)}, completed={self.completed})"


def run(scene: Scene) -> Results:
    """Run every model of the scene (as ``tendon run``, without writing) and return the Results.

    The GIL is released during the solve, so threads can run scenes at once. A run that stops
    before its end raises SolverError with the command line's message and ``.results``; Ctrl-C
    stops it between two steps and raises KeyboardInterrupt with ``.results``."""
    native, raised = _tendon.run(scene)
    results = Results(native)
    if raised is not None:
        raised.results = results
        raise raised
    if not results.completed:
        failed = [m.message for m in results if m.message]
        error = SolverError("\n".join(failed) or "the run did not complete")
        error.results = results
        raise error
    return results


def laws(scene: Scene):
    """The ``[laws]`` tabulation of ``tendon laws`` (laws.csv's columns): a DataFrame, or a dict of
    arrays (``label`` and ``law`` as lists of str) without pandas."""
    labels, names, numbers = _tendon.laws(scene)
    table = {"label": labels, "law": names, **numbers}
    return _frame(table)


def _read_csv(path: str):
    if _pandas is not None:
        return _pandas.read_csv(path)
    with open(path, newline="") as f:
        rows = list(csv.reader(f))
    header, body = rows[0], rows[1:]
    return {name: [row[k] for row in body] for k, name in enumerate(header)}


def sweep(path: str | os.PathLike, jobs: int | None = None, out: str | os.PathLike | None = None,
          keep_all: bool = False) -> dict:
    """Run a sweep file as ``tendon sweep`` does, into ``out`` (default ``out/<stem>``; scenes
    already done there are reused). Returns {"table": sweep.csv (a DataFrame, or dict of str columns
    without pandas), "out": the folder, "ran", "reused", "failed", "missing"}. Ctrl-C stops it and
    raises KeyboardInterrupt (the scenes done keep their rows)."""
    path = os.fspath(path)
    if out is None:
        out = os.path.join("out", os.path.splitext(os.path.basename(path))[0])
    (table, ran, reused, failed, missing), raised = _tendon.sweep(path, os.fspath(out), jobs, keep_all)
    summary = {"out": os.fspath(out), "ran": ran, "reused": reused, "failed": failed, "missing": missing}
    if raised is not None:
        raised.summary = summary
        raise raised
    summary["table"] = _read_csv(os.fspath(table))
    return summary


def compare(reference: str | os.PathLike, other: str | os.PathLike, columns: list[str] | None = None,
            tol: float | None = None, allow_partial: bool = False) -> dict:
    """Compare two result tables (CSV files) as ``tendon compare`` does: {"passes", "max_abs",
    "failures" (one line each), "report" (the command line's text), "columns" (per column its
    max_abs, max_rel, rms, at_t, at_Z)}. Raises InputError for unreadable files or bad options."""
    return _tendon.compare(os.fspath(reference), os.fspath(other), columns, tol, allow_partial)


def fit(path: str | os.PathLike, jobs: int | None = None) -> dict:
    """Fit a fit file's parameters as ``tendon fit`` does, without writing: {"parameters" (dotted
    paths), "estimate", "std_error", "ci95", "chi2", "dof", "unidentifiable", "converged", "stop",
    "iterations", "runs"}."""
    found, raised = _tendon.fit(os.fspath(path), jobs)
    if raised is not None:
        raise raised
    return found
