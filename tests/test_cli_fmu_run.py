"""``hypersonic-cosim run X.fmu``: one FMU alone, with fmpy's CSV inputs, its signals by bare names; the exit
codes and one-line messages of a system's run."""
import signal
import subprocess
import sys
import time
from pathlib import Path

import numpy as np
import pytest

from hypersonic_cosim.master import read_results

BUILD = Path(__file__).resolve().parents[1] / "build"
MASSES, PLANT = BUILD / "CoupledMasses.fmu", BUILD / "HypersonicPlant.fmu"
COMMAND = str(Path(sys.executable).with_name("hypersonic-cosim"))


def _run(*args, timeout=120):
    return subprocess.run([COMMAND, "run", *map(str, args)], capture_output=True, text=True, timeout=timeout)


def _one_line(done, code, start, *parts):
    assert done.returncode == code, done.stderr
    lines = done.stderr.splitlines()
    assert len(lines) == 1 and lines[0].startswith(f"hypersonic-cosim: {start}") and \
        all(p in lines[0] for p in parts), lines


@pytest.fixture(scope="module")
def forces(tmp_path_factory):
    """fmpy's input layout: time, then the inputs; a force on mass 1 from t = 1 s."""
    path = tmp_path_factory.mktemp("inputs") / "forces.csv"
    path.write_text("time,u1,u2\n0,0,0\n1,0,0\n1,2,0\n3,2,0\n")
    return path


def test_an_fmu_runs_alone_as_fmpy_simulate_runs_it(forces, tmp_path):
    """The rows are fmpy.simulate_fmu's (same inputs, step, start values), bare names, time first."""
    from fmpy import simulate_fmu
    from fmpy.util import read_csv
    done = _run(MASSES, "--input-file", forces, "--stop-time", 3, "--step", 0.01, "--set", "m1=2.5",
                "--out", tmp_path)
    assert done.returncode == 0, done.stderr
    assert done.stdout.startswith(f"301 rows x 4 signals -> {tmp_path / 'results.arrows'} (3 s simulated in ")
    ours = read_results(tmp_path / "results.arrows")
    reference = simulate_fmu(str(MASSES), stop_time=3.0, output_interval=0.01, input=read_csv(forces),
                             start_values={"m1": 2.5})
    assert ours.dtype.names == ("time", "q1", "q1_dot", "q2", "q2_dot") == reference.dtype.names
    for name in ours.dtype.names:
        np.testing.assert_array_equal(ours[name], reference[name], err_msg=name)


def test_the_input_file_reaches_the_fmu(forces, tmp_path):
    """The force acts from 1 s on: the same motion before it; just after, q1 gains (M^-1 f)_1 t^2 / 2 with the
    FMU's mass matrix M = [[m1, m12], [m12, m2]] = [[2, 0.4], [0.4, 1]] kg and f = (2, 0) N."""
    assert _run(MASSES, "--input-file", forces, "--stop-time", 3, "--step", 0.01, "--out", tmp_path / "f",
                "--format", "csv").returncode == 0
    assert _run(MASSES, "--stop-time", 3, "--step", 0.01, "--out", tmp_path / "free", "--format", "csv"
                ).returncode == 0
    forced, free = read_results(tmp_path / "f" / "results.csv"), read_results(tmp_path / "free" / "results.csv")
    before = forced["time"] <= 1.0
    np.testing.assert_allclose(forced["q1"][before], free["q1"][before], rtol=0, atol=1e-12)
    gain = np.linalg.solve([[2.0, 0.4], [0.4, 1.0]], [2.0, 0.0])[0]  # [m/s2]
    at = np.flatnonzero(np.isclose(forced["time"], 1.1))[0]
    assert forced["q1"][at] - free["q1"][at] == pytest.approx(gain * 0.1 ** 2 / 2, rel=0.05)


def test_output_interval_and_outputs_select_rows_and_signals(tmp_path):
    done = _run(MASSES, "--stop-time", 1, "--step", 0.01, "--output-interval", 0.25, "--outputs", "q?",
                "--out", tmp_path)
    assert done.returncode == 0, done.stderr
    rows = read_results(tmp_path / "results.arrows")
    assert rows.dtype.names == ("time", "q1", "q2")
    np.testing.assert_allclose(rows["time"], [0, 0.25, 0.5, 0.75, 1.0], atol=1e-12)


@pytest.mark.parametrize("args, parts", [
    (("--set", "nonexistent=1"), ("--set nonexistent: model CoupledMasses has no variable 'nonexistent'",)),
    (("--output-interval", "0.015"), ("not a whole multiple of the step",)),
    (("--outputs", "nothing*"), ("--outputs 'nothing*': no variable",)),
    (("--from-campaign", "x", "--run", "1"), ("not a single FMU",)),
    (("--set", "m1=-1"), ("m1 = -1.0 must be > 0", "(nothing ran)")),  # refused by the FMU at initialization
])
def test_bad_options_are_refused_in_one_line(tmp_path, args, parts):
    done = _run(MASSES, "--stop-time", 1, "--step", 0.01, "--out", tmp_path, *args)
    _one_line(done, 2, "refused: ", *parts)
    assert not (tmp_path / "results.arrows").exists()


def test_an_input_file_naming_no_input_is_refused(tmp_path):
    bad = tmp_path / "bad.csv"
    bad.write_text("time,q1\n0,1\n1,1\n")
    _one_line(_run(MASSES, "--input-file", bad, "--stop-time", 1, "--out", tmp_path), 2, "refused: ",
              "'q1' is not an input of model CoupledMasses")
    _one_line(_run(MASSES, "--input-file", tmp_path / "missing.csv", "--out", tmp_path), 2, "refused: ",
              "--input-file")
    _one_line(_run(BUILD / "missing.fmu", "--out", tmp_path), 2, "refused: ", "no such file")


def test_a_step_the_fmu_refuses_in_flight_fails_the_run_keeping_the_rows(tmp_path):
    """A full-down elevator takes alpha past a 0.05 rad limit within a second: exit 1, the rows so far kept."""
    elevator = tmp_path / "elevator.csv"
    elevator.write_text("time,delta_e\n0,-0.3\n10,-0.3\n")
    done = _run(PLANT, "--input-file", elevator, "--stop-time", 10, "--step", 0.001, "--set", "alpha_limit=0.05",
                "--out", tmp_path)
    _one_line(done, 1, "run stopped: HypersonicPlant at t = ", "is beyond the limit |alpha| <= 0.05 rad",
              f"(rows so far in {tmp_path / 'results.arrows'})")
    rows = read_results(tmp_path / "results.arrows")
    assert 0 < rows["time"][-1] < 10 and np.abs(rows["alpha"]).max() <= 0.0503


def test_ctrl_c_interrupts_an_fmu_run_between_steps(tmp_path):
    process = subprocess.Popen([COMMAND, "run", str(PLANT), "--stop-time", "2000", "--step", "0.001",
                                "--out", str(tmp_path)], stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True)
    time.sleep(3)
    process.send_signal(signal.SIGINT)
    _, stderr = process.communicate(timeout=60)
    assert process.returncode == 130, stderr
    assert stderr == f"hypersonic-cosim: interrupted (rows so far in {tmp_path / 'results.arrows'})\n"
    assert read_results(tmp_path / "results.arrows")["time"][-1] > 0
