"""Shared fixtures: the repository's scenarios, the paper's scene, and the command line (TENDON_EXE,
when the Rust integration test runs this suite) to compare against."""

import os
import pathlib
import shutil

import pytest

import tendon

ROOT = pathlib.Path(__file__).resolve().parents[2]
# The paper's load-unload, figure 6(b) (python/examples and python/bench_rhs.py read it too).
PAPER = ROOT / "scenarios" / "fig6b_load_unload_long.toml"


def paper_scene(changes: dict) -> tendon.Scene:
    """The paper's load-unload, FIB alone and without figures, with `changes` by dotted path."""
    return tendon.Scene.from_file(PAPER).replace({"models": ["FIB"], "plot.figures": [], **changes})


@pytest.fixture
def scenarios() -> pathlib.Path:
    return ROOT / "scenarios"


@pytest.fixture
def exe() -> str:
    """The tendon executable whose messages and files the package must match."""
    path = os.environ.get("TENDON_EXE") or shutil.which("tendon")
    if not path:
        pytest.skip("no tendon executable (set TENDON_EXE)")
    return path
