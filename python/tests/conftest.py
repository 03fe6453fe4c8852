"""Shared fixtures: the repository's scenarios and the command line (TENDON_EXE, when the Rust
integration test runs this suite) to compare against."""

import os
import pathlib
import shutil

import pytest

ROOT = pathlib.Path(__file__).resolve().parents[2]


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
