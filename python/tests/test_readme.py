"""The README's Python example, run as a reader would run it: in a folder of its own holding the
scenario it names, matplotlib drawing off screen; its figure is made and the R_c it draws at the end
of unloading is the README's stated R_c(Z = 1, t = 21) = 0.2546."""

import re
import shutil

import pytest

from conftest import ROOT


def readme_example() -> str:
    text = (ROOT / "README.md").read_text()
    section = text.split("\n## From Python\n", 1)[1].split("\n## ", 1)[0]
    blocks = re.findall(r"```python\n(.*?)```", section, re.S)
    assert len(blocks) == 1, "the README's Python section has one Python example"
    return blocks[0]


def test_the_readme_example_runs_and_draws_r_c_at_the_tip(tmp_path, monkeypatch):
    matplotlib = pytest.importorskip("matplotlib")
    matplotlib.use("Agg")
    (tmp_path / "scenarios").mkdir()
    shutil.copy(ROOT / "scenarios" / "fig6b_load_unload_long.toml", tmp_path / "scenarios")
    monkeypatch.chdir(tmp_path)
    names: dict = {}
    exec(compile(readme_example(), "README.md", "exec"), names)
    figure = tmp_path / "rc_tip.png"
    assert figure.read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"
    (line,) = names["plt"].gca().get_lines()
    t, r_c = line.get_xdata(), line.get_ydata()
    assert list(t) == [0.0, 0.5, 1.0, 2.0, 3.0, 4.0, 6.0, 9.0, 12.0, 15.0, 18.0, 21.0]
    # The README's figure, given to four places.
    assert abs(r_c[-1] - 0.2546) < 0.5e-4, r_c[-1]
    names["plt"].close("all")
