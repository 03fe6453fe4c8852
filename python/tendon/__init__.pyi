"""Type stubs of the tendon package (docs/python.md describes the API)."""

import os
from typing import Any, Iterator

import numpy as np
import numpy.typing as npt
import scipy.sparse

__version__: str

class TendonError(Exception):
    """A tendon command's failure; ``exit_status`` is the command line's."""
    exit_status: int | None

class InputError(TendonError):
    """Bad input: a scenario, a key, a value, a file to read (exit status 2)."""

class SolverError(TendonError):
    """A run that could not reach its end (exit status 1); ``results`` holds what it computed."""
    results: Results | None

class OutputError(TendonError):
    """Results that could not be written (exit status 3)."""

# A table: a pandas DataFrame when pandas imports, else {column: numpy array}.
Table = Any

class Scene:
    """A validated scenario; made only by the parser, changed only by ``replace``."""
    @staticmethod
    def from_file(path: str | os.PathLike) -> Scene: ...
    @staticmethod
    def from_toml(text: str, file: str = "<text>", name: str = "scene") -> Scene: ...
    @staticmethod
    def from_dict(d: dict[str, Any], name: str = "scene") -> Scene: ...
    def replace(self, values: dict[str, Any]) -> Scene:
        """This scene with keys set by dotted path ({"material.E_f": 2.5, "mesh.cells": 800})."""
    @property
    def name(self) -> str: ...
    @property
    def file(self) -> str: ...
    @property
    def source(self) -> str: ...
    @property
    def models(self) -> list[str]: ...
    @property
    def cells(self) -> int: ...
    def get(self, path: str) -> Any:
        """The value the scenario's text gives at a dotted key path (None: the default applies)."""
    def system(self, model: str) -> System:
        """The semi-discrete system of one model, as the integrators see it."""

class System:
    """The semi-discrete system: the ODE y' = rhs(t, y) in phi at the N cell centres (CVODE's form),
    and the DAE residual in (phi_b, phi) (IDA's form); the load phase chosen by t."""
    n: int
    model: str
    z: npt.NDArray[np.float64]
    y0: npt.NDArray[np.float64]
    dae_y0: npt.NDArray[np.float64]
    switch_times: list[float]
    band: tuple[int, int]
    algebraic: npt.NDArray[np.bool_]
    def phase(self, k: int) -> System:
        """The same system with every call in load phase k (between switch_times[k] and [k + 1])."""
    def load(self, t: float) -> float:
        """s*(t) over E_f (a stress phase), or the prescribed du/dt (a displacement phase)."""
    def phi_b(self, t: float, y: npt.ArrayLike) -> float: ...
    def rhs(self, t: float, y: npt.ArrayLike) -> npt.NDArray[np.float64]: ...
    def rust_rhs_seconds(self, t: float, y: npt.ArrayLike, calls: int) -> float: ...
    def jac(self, t: float, y: npt.ArrayLike) -> scipy.sparse.csc_matrix: ...
    def jac_banded(self, t: float, y: npt.ArrayLike) -> npt.NDArray[np.float64]: ...
    def residual(self, t: float, y: npt.ArrayLike, yp: npt.ArrayLike) -> npt.NDArray[np.float64]: ...
    def residual_jac(self, t: float, y: npt.ArrayLike, cj: float) -> scipy.sparse.csc_matrix: ...
    def observe(self, t: float, y: npt.ArrayLike) -> dict[str, dict[str, npt.NDArray[np.float64]] | None]: ...

class ModelResults:
    name: str
    status: str
    t_reached: float
    message: str | None
    fields: Table | None
    probes: Table | None
    averages: Table | None
    boundary: Table | None
    steps: Table | None
    # d<column>/d<parameter> of the probes and the boundary, a block per parameter (text column
    # "parameter": the dotted path), for `[output] sensitivities`.
    sensitivities: Table | None
    boundary_sensitivities: Table | None
    dense: dict[str, Table]
    @property
    def completed(self) -> bool: ...

class Results:
    models: dict[str, ModelResults]
    @property
    def record(self) -> dict[str, Any]: ...
    @property
    def completed(self) -> bool: ...
    def write(self, dir: str | os.PathLike, force: bool = False) -> str: ...
    def __getitem__(self, model: str) -> ModelResults: ...
    def __iter__(self) -> Iterator[ModelResults]: ...

def run(scene: Scene) -> Results: ...
def laws(scene: Scene) -> Table: ...
def sweep(path: str | os.PathLike, jobs: int | None = None, out: str | os.PathLike | None = None,
          keep_all: bool = False) -> dict[str, Any]: ...
def compare(reference: str | os.PathLike, other: str | os.PathLike, columns: list[str] | None = None,
            tol: float | None = None, allow_partial: bool = False) -> dict[str, Any]: ...
def fit(path: str | os.PathLike, jobs: int | None = None) -> dict[str, Any]: ...
