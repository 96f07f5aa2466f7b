"""``hypersonic-cosim plot RESULTS SIGNAL... [--out PNG]``: the command hands its arguments to
:func:`hypersonic_cosim.plotting.plot` (a colleague's module) and prints the PNG's path."""
import subprocess
import sys
import types
from pathlib import Path

import pytest

from hypersonic_cosim.cli import main

COMMAND = str(Path(sys.executable).with_name("hypersonic-cosim"))
BUILD = Path(__file__).resolve().parents[1] / "build"


@pytest.fixture(scope="module")
def results(tmp_path_factory):
    out = tmp_path_factory.mktemp("run")
    done = subprocess.run([COMMAND, "run", str(BUILD / "CoupledMasses.ssp"), "--stop-time", "0.5", "--out", str(out)],
                          capture_output=True, text=True, timeout=120)
    assert done.returncode == 0, done.stderr
    return out / "results.arrows"


def test_the_command_calls_plotting_plot_with_its_arguments(results, tmp_path, monkeypatch, capsys):
    """A stand-in module records the call: what the command passes, whatever the module draws."""
    calls = []
    stand_in = types.ModuleType("hypersonic_cosim.plotting")
    stand_in.plot = lambda path, signals, out=None: calls.append((path, signals, out)) or tmp_path / "drawn.png"
    monkeypatch.setitem(sys.modules, "hypersonic_cosim.plotting", stand_in)
    assert main(["plot", str(results), "plant.q1", "plant.q2", "--out", str(tmp_path / "q.png")]) == 0
    assert calls == [(results, ["plant.q1", "plant.q2"], tmp_path / "q.png")]
    assert capsys.readouterr().out == f"{tmp_path / 'drawn.png'}\n"
    assert main(["plot", str(results), "plant.q1"]) == 0 and calls[-1][2] is None  # --out: the module's default


def test_a_missing_results_file_or_signal_is_refused_in_one_line(tmp_path, monkeypatch, capsys):
    stand_in = types.ModuleType("hypersonic_cosim.plotting")

    def plot(path, signals, out=None):
        raise ValueError(f"no signal {signals[0]!r} in {path}")
    stand_in.plot = plot
    monkeypatch.setitem(sys.modules, "hypersonic_cosim.plotting", stand_in)
    assert main(["plot", str(tmp_path / "none.arrows"), "plant.q1"]) == 2
    assert capsys.readouterr().err == f"hypersonic-cosim: refused: {tmp_path / 'none.arrows'}: no such results file\n"
    (tmp_path / "r.arrows").write_bytes(b"")
    assert main(["plot", str(tmp_path / "r.arrows"), "plant.nope"]) == 2
    assert "no signal 'plant.nope'" in capsys.readouterr().err


def test_the_real_plot_writes_a_png(results, tmp_path):
    """Through the colleague's hypersonic_cosim.plotting (skipped until it exists)."""
    pytest.importorskip("hypersonic_cosim.plotting")
    out = tmp_path / "q.png"
    done = subprocess.run([COMMAND, "plot", str(results), "plant.q1", "controller.u1", "--out", str(out)],
                          capture_output=True, text=True, timeout=120)
    assert done.returncode == 0, done.stderr
    assert Path(done.stdout.strip()) == out and out.read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"
