"""The per-call cost of system.rhs from Python at 400 cells against the Rust evaluation alone (the
same right-hand side evaluated in a loop in Rust, system.rust_rhs_seconds): the difference is what
the call from Python adds (argument conversion and the returned array, its one allocation).

    python python/bench_rhs.py
"""

import pathlib
import timeit

import numpy as np

import tendon

# The paper's load-unload (figure 6b) at its 400 cells.
PAPER = pathlib.Path(__file__).resolve().parents[1] / "scenarios" / "fig6b_load_unload_long.toml"


def main():
    system = tendon.Scene.from_file(PAPER).system("FIB").phase(0)
    rng = np.random.default_rng(1)
    y = 0.05 * rng.random(system.n)
    calls = 20000
    for _ in range(1000):
        system.rhs(0.5, y)
    per_call = min(timeit.repeat(lambda: system.rhs(0.5, y), number=calls, repeat=5)) / calls
    empty = min(timeit.repeat(lambda: np.empty(system.n), number=calls, repeat=5)) / calls
    rust = min(system.rust_rhs_seconds(0.5, y, calls) for _ in range(5))
    print(f"system.rhs at {system.n} cells: {per_call * 1e6:.2f} us per call from Python")
    print(f"the same evaluation in Rust alone: {rust * 1e6:.2f} us; overhead {(per_call - rust) * 1e6:.2f} us per call")
    print(f"allocating the returned array alone (np.empty): {empty * 1e6:.2f} us")


if __name__ == "__main__":
    main()
