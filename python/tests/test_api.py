"""The API in the scenario format's words, checked against the command line's own messages and
files, and against the scene's text itself."""

import csv
import json
import os
import subprocess
import threading
import time

import numpy as np
import pytest

import tendon

SCENE = """models = ["FIB"]
[load]
kind = "load-unload"
s_star = 0.069
t1 = 3.0
t2 = 6.0
[mesh]
cells = 50
[output]
times = [1.0, 3.0, 6.0]
probes = [0.0, 1.0]
probe_fields = ["phi", "R_c"]
averages = true
"""


def test_scene_constructors_agree_and_read_back_the_text(tmp_path):
    path = tmp_path / "s.toml"
    path.write_text(SCENE)
    from_file = tendon.Scene.from_file(path)
    from_text = tendon.Scene.from_toml(SCENE, "s.toml", "s")
    from_dict = tendon.Scene.from_dict({
        "models": ["FIB"],
        "load": {"kind": "load-unload", "s_star": 0.069, "t1": 3.0, "t2": 6.0},
        "mesh": {"cells": 50},
        "output": {"times": np.array([1.0, 3.0, 6.0]), "probes": [0.0, 1.0], "probe_fields": ["phi", "R_c"],
                   "averages": True},
    })
    for scene in (from_file, from_text, from_dict):
        assert scene.models == ["FIB"] and scene.cells == 50
        assert scene.get("load.s_star") == 0.069
    assert from_file.name == "s" and from_file.file == str(path)
    # The three make the same scene: the same resolved content, so the same scene hash.
    hashes = {tendon.run(s).record["scene_hash"] for s in (from_file, from_text, from_dict)}
    assert len(hashes) == 1


def test_replace_sets_keys_by_dotted_path_and_validates_them():
    scene = tendon.Scene.from_toml(SCENE)
    finer = scene.replace({"material.E_f": 2.5, "mesh.cells": 80})
    assert finer.cells == 80 and finer.get("material.E_f") == 2.5
    assert scene.cells == 50, "replace returns a new scene"
    with pytest.raises(tendon.InputError, match=r"\[material\] nu: 0.7 is not allowed: must be in \[0, 0.5\)"):
        scene.replace({"material.nu": 0.7})
    with pytest.raises(tendon.InputError, match="bogus"):
        scene.replace({"material.bogus": 1.0})
    with pytest.raises(tendon.InputError, match="type object"):
        scene.replace({"material.E_f": object()})


def test_errors_carry_the_command_lines_messages_and_classes(tmp_path, exe):
    bad = tmp_path / "bad.toml"
    bad.write_text(SCENE.replace("cells = 50", "cells = 1"))
    cli = subprocess.run([exe, "run", str(bad), "--out", str(tmp_path / "o")], capture_output=True, text=True)
    assert cli.returncode == tendon.InputError.exit_status == 2
    with pytest.raises(tendon.InputError) as e:
        tendon.Scene.from_file(bad)
    assert str(e.value) in cli.stderr
    missing = tmp_path / "missing.toml"
    with pytest.raises(tendon.InputError, match="cannot read"):
        tendon.Scene.from_file(missing)
    assert issubclass(tendon.SolverError, tendon.TendonError) and tendon.SolverError.exit_status == 1
    assert tendon.OutputError.exit_status == 3


def test_results_hold_the_tables_the_scene_asks_for_and_the_run_record():
    scene = tendon.Scene.from_toml(SCENE)
    results = tendon.run(scene)
    fib = results["FIB"]
    assert fib.status == "completed" and fib.t_reached == 6.0
    probes = fib.probes
    assert list(probes.columns) == ["t", "Z", "phi", "R_c"]
    assert sorted(set(probes["t"])) == [1.0, 3.0, 6.0]
    # At Z = 0 the boundary carries the load while loaded: all fibrils taut, then none after release.
    at0 = probes[probes["Z"] == 0.0]
    assert list(at0["R_c"]) == [1.0, 1.0, 0.0]
    assert fib.fields is None and fib.boundary is None
    averages = fib.averages
    # e_avg is the mean porosity; under tension it is positive and grows while loaded.
    assert averages["e_avg"].iloc[1] > averages["e_avg"].iloc[0] > 0
    record = results.record
    assert record["scenario"] == SCENE and record["status"] == "completed"
    assert record["models"][0]["files"] == ["fib_probes.csv", "fib_averages.csv"]


def test_write_gives_the_result_set_of_tendon_run(tmp_path, exe):
    path = tmp_path / "s.toml"
    path.write_text(SCENE)
    cli_dir, py_dir = tmp_path / "cli", tmp_path / "py"
    subprocess.run([exe, "run", str(path), "--out", str(cli_dir)], check=True, capture_output=True)
    written = tendon.run(tendon.Scene.from_file(path)).write(py_dir)
    assert written == str(py_dir)
    names = sorted(os.listdir(cli_dir))
    assert sorted(os.listdir(py_dir)) == names
    for name in names:
        if name.endswith(".csv"):
            assert (py_dir / name).read_bytes() == (cli_dir / name).read_bytes(), name
    cli_record, py_record = (json.loads((d / "run.json").read_text()) for d in (cli_dir, py_dir))
    assert py_record["scene_hash"] == cli_record["scene_hash"]
    # A different scene into the same folder is refused, as on the command line, keeping the set.
    other = tendon.Scene.from_toml(SCENE.replace("cells = 50", "cells = 60"), str(path), "s")
    with pytest.raises(tendon.OutputError):
        tendon.run(other).write(py_dir)
    assert (py_dir / "fib_probes.csv").read_bytes() == (cli_dir / "fib_probes.csv").read_bytes()


def test_a_failed_run_raises_solver_error_with_the_partial_results():
    scene = tendon.Scene.from_toml(SCENE.replace("[output]", "[solver]\nmax_steps = 20\n[output]"))
    with pytest.raises(tendon.SolverError, match="FIB") as e:
        tendon.run(scene)
    fib = e.value.results["FIB"]
    assert fib.status == "failed" and 0 < fib.t_reached < 6.0
    assert all(fib.probes["t"] <= fib.t_reached)
    assert e.value.results.record["status"] == "failed"


def test_laws_tabulate_the_stress_laws(scenarios):
    table = tendon.laws(tendon.Scene.from_file(scenarios / "fig2_stress_laws_nu03.toml"))
    assert {"label", "law", "phi", "stress", "dstress", "R_c"} <= set(table.columns)
    # ds'/dphi against a central difference of s' along each set's phi grid.
    for _, rows in table.groupby("label"):
        phi, s, ds = (rows[c].to_numpy() for c in ("phi", "stress", "dstress"))
        fd = (s[2:] - s[:-2]) / (phi[2:] - phi[:-2])
        smooth = np.abs(np.diff(ds))[1:] < 1e-3 * np.abs(ds[1:-1]).max()
        assert np.allclose(fd[smooth], ds[1:-1][smooth], rtol=1e-3, atol=1e-9)
    with pytest.raises(tendon.InputError, match=r"\[laws\]: missing"):
        tendon.laws(tendon.Scene.from_toml(SCENE))


def test_compare_reports_as_the_command_line(tmp_path):
    a, b = tmp_path / "a", tmp_path / "b"
    tendon.run(tendon.Scene.from_toml(SCENE)).write(a)
    tendon.run(tendon.Scene.from_toml(SCENE.replace("cells = 50", "cells = 100"))).write(b)
    same = tendon.compare(a / "fib_probes.csv", a / "fib_probes.csv", tol=0.0)
    assert same["passes"] and same["max_abs"] == 0.0
    c = tendon.compare(a / "fib_probes.csv", b / "fib_probes.csv", tol=1e-12)
    assert not c["passes"] and c["max_abs"] > 0 and "phi" in c["columns"]
    with pytest.raises(tendon.InputError):
        tendon.compare(a / "nothing.csv", b / "fib_probes.csv")
    with pytest.raises(tendon.InputError, match="tol"):
        tendon.compare(a / "fib_probes.csv", b / "fib_probes.csv", tol=-1.0)


def test_sweep_runs_every_scene_and_reuses_them(tmp_path):
    (tmp_path / "base.toml").write_text(SCENE)
    (tmp_path / "sweep.toml").write_text(
        'base = "base.toml"\n[vary]\n"material.E_f" = [2.0, 3.0]\n'
        '[metrics]\nR_c_end = { field = "R_c", Z = 1.0, t = 6.0 }\n')
    out = tmp_path / "out"
    first = tendon.sweep(tmp_path / "sweep.toml", jobs=2, out=out)
    assert (first["ran"], first["failed"]) == (2, 0) and len(first["table"]) == 2
    again = tendon.sweep(tmp_path / "sweep.toml", jobs=1, out=out)
    assert (again["ran"], again["reused"]) == (0, 2)
    with pytest.raises(tendon.InputError, match="jobs"):
        tendon.sweep(tmp_path / "sweep.toml", jobs=0, out=out)


def test_two_threads_run_two_scenes_at_once_with_the_gil_released():
    scenes = [tendon.Scene.from_toml(SCENE.replace("cells = 50", f"cells = {n}")) for n in (800, 900)]
    alone = [tendon.run(s)["FIB"].probes for s in scenes]
    got = [None, None]

    def work(k):
        got[k] = tendon.run(scenes[k])["FIB"].probes

    threads = [threading.Thread(target=work, args=(k,)) for k in (0, 1)]
    for t in threads:
        t.start()
    # While they solve, this thread keeps running Python: neither solve holds the GIL.
    spins = 0
    while any(t.is_alive() for t in threads):
        spins += 1
        time.sleep(0.001)
    for t in threads:
        t.join()
    assert spins > 20
    for a, b in zip(alone, got):
        assert a.equals(b), "a run on a thread gives the run's numbers"


# Sensitivities are taken with respect to keys the file writes.
SENSITIVITIES = SCENE.replace("[mesh]", "[material]\nE_f = 2.8\n[mesh]").replace(
    "averages = true", 'boundary = true\nsensitivities = ["material.E_f", "load.s_star"]')


def read_exactly(path) -> tuple[list[str], list[list[str]]]:
    """A CSV file's header and its columns' cells as written."""
    with open(path, newline="") as f:
        header, *body = list(csv.reader(f))
    return header, [[row[k] for row in body] for k in range(len(header))]


def test_sensitivity_tables_are_the_command_lines_files(tmp_path, exe):
    path = tmp_path / "s.toml"
    path.write_text(SENSITIVITIES)
    cli_dir = tmp_path / "cli"
    subprocess.run([exe, "run", str(path), "--out", str(cli_dir)], check=True, capture_output=True)
    results = tendon.run(tendon.Scene.from_file(path))
    fib = results["FIB"]
    for table, name in [(fib.sensitivities, "fib_sensitivities.csv"),
                        (fib.boundary_sensitivities, "fib_boundary_sensitivities.csv")]:
        header, cells = read_exactly(cli_dir / name)
        assert list(table.columns) == header
        for column, written in zip(header, cells):
            # Written at full precision: Python's float() reads back each value exactly.
            expected = written if column == "parameter" else [float(c) for c in written]
            assert table[column].tolist() == expected, (name, column)
        # A block per parameter, each row for row the plain table's times.
        assert list(dict.fromkeys(table["parameter"])) == ["material.E_f", "load.s_star"]
    plain = fib.probes
    block = fib.sensitivities[fib.sensitivities["parameter"] == "load.s_star"]
    assert block["t"].tolist() == plain["t"].tolist() and block["Z"].tolist() == plain["Z"].tolist()
    # d phi / d s_star against a central difference of two runs (the load in GPa, as the file sets it).
    step = 1e-4
    runs = [tendon.run(tendon.Scene.from_toml(SCENE.replace("s_star = 0.069", f"s_star = {0.069 + d!r}")))
            for d in (step, -step)]
    fd = (runs[0]["FIB"].probes["phi"].to_numpy() - runs[1]["FIB"].probes["phi"].to_numpy()) / (2 * step)
    assert np.allclose(block["dphi"].to_numpy(), fd, rtol=1e-3, atol=1e-3 * np.abs(fd).max())
    # write() gives the command line's files, the sensitivities among them, byte for byte.
    py_dir = tmp_path / "py"
    results.write(py_dir)
    assert sorted(os.listdir(py_dir)) == sorted(os.listdir(cli_dir))
    for name in ("fib_sensitivities.csv", "fib_boundary_sensitivities.csv", "fib_probes.csv"):
        assert (py_dir / name).read_bytes() == (cli_dir / name).read_bytes(), name


def test_without_pandas_tables_are_dicts_of_arrays(monkeypatch):
    monkeypatch.setattr(tendon, "_pandas", None)
    fib = tendon.run(tendon.Scene.from_toml(SENSITIVITIES))["FIB"]
    assert isinstance(fib.probes, dict) and list(fib.probes) == ["t", "Z", "phi", "R_c"]
    assert all(isinstance(v, np.ndarray) and v.dtype == np.float64 for v in fib.probes.values())
    sens = fib.boundary_sensitivities
    assert list(sens) == ["t", "parameter", "ds_total", "dextension", "dinflow"]
    assert sens["parameter"] == ["material.E_f"] * 3 + ["load.s_star"] * 3
    # Under stress control s_total is the load over E_f: d/d s_star = 1/E_f and d/d E_f =
    # -s_star/E_f^2 while loaded (t = 1), both 0 after the release (t = 6).
    t = np.array(sens["t"])
    ds = np.array(sens["ds_total"])
    by = np.array(sens["parameter"])
    e_f, s_star = 2.8, 0.069
    # (They come through phi_b's sensitivities, which the solve computes to its tolerances.)
    assert ds[(by == "load.s_star") & (t == 1.0)][0] == pytest.approx(1 / e_f, rel=1e-9)
    assert ds[(by == "material.E_f") & (t == 1.0)][0] == pytest.approx(-s_star / e_f**2, rel=1e-9)
    assert np.all(ds[t == 6.0] == 0.0)
