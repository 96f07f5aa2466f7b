"""The SSP master: the paper's result through the FMUs, equality with the direct loop, ordering, failures, CLI."""
import math
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest

from closed_loop.report import tracking
from cosim.errors import CoSimulationError
from cosim.master import run
from cosim.results import read_results
from cosim.ssd import read_system

PAIRS = (("plant.V", "V"), ("plant.gamma", "gamma"), ("plant.h", "h"), ("plant.alpha", "alpha"), ("plant.q", "q"),
         ("plant.beta", "beta"), ("plant.beta_dot", "beta_dot"), ("reference.V_d", "V_d"), ("reference.h_d", "h_d"),
         ("controller.beta_c", "beta_c"), ("controller.delta_e", "delta_e"), ("controller.mu_a", "mu_a"),
         ("controller.f_a_V", "f_a_V"), ("controller.f_a_h", "f_a_h"), ("controller.S_norm", "S_norm"))


@pytest.fixture(scope="module")
def system(built_fmus):
    return next(iter(built_fmus.values())).with_name("HypersonicLoop.ssp")


@pytest.fixture(scope="module")
def paper_run(system, tmp_path_factory):
    """The seed's 60 s scenario through the three FMUs, stop time and step from the SSD."""
    out = tmp_path_factory.mktemp("paper") / "results.csv"
    result = run(system, out)
    return result, read_results(out)


def test_paper_scenario_through_the_fmus_meets_the_spec(paper_run):
    result, data = paper_run
    assert result.rows == 60_001 and data["time"][-1] == 60.0
    f = tracking(data["time"], data["plant.V"], data["reference.V_d"], data["plant.h"], data["reference.h_d"],
                 data["plant.alpha"], data["plant.gamma"])
    print(f"through the FMUs: {f}")
    assert f["velocity_error"] < 1.0 and f["altitude_error"] < 1.0
    # every state inside the seed's workspace throughout
    assert f["max_dV"] < 100.0 and f["max_dh"] < 300.0 and f["max_alpha_deg"] < 10.0 and f["max_gamma_deg"] < 30.0


def test_cosimulation_equals_the_direct_loop(paper_run, direct_runs):
    """Same cores, same order, same step: the trajectories agree to the bit (tolerance: zero)."""
    _, data = paper_run
    direct = direct_runs["adaptive"]
    assert np.array_equal(data["time"], direct["time"])
    for column, name in PAIRS:
        assert np.array_equal(data[column], direct[name]), column


def test_gauss_seidel_order_puts_the_controller_between_sources_and_plant(system):
    from cosim.schedule import plan
    from fmpy import read_model_description
    import tempfile
    import zipfile
    description = read_system(system)
    with tempfile.TemporaryDirectory() as workdir, zipfile.ZipFile(system) as archive:
        models = {}
        for name, component in description.components.items():
            path = archive.extract(component.source, workdir)
            models[name] = read_model_description(path)
    batches = plan(list(description.components), models, description.connections)
    order = [(b.kind, b.component) for b in batches]
    assert order.index(("get", "plant")) < order.index(("set", "controller")) < order.index(
        ("get", "controller")) < order.index(("set", "plant"))
    assert order.index(("get", "reference")) < order.index(("set", "controller"))
    jacobi = [(b.kind, b.component) for b in plan(list(description.components), models, description.connections,
                                                  "jacobi")]
    assert [k for k, _ in jacobi] == ["get"] * 3 + ["set"] * 2


def test_jacobi_delays_the_command_by_one_step(system, tmp_path):
    """In Jacobi order the plant receives u(t_{k-1}): the run differs, by little, from Gauss-Seidel."""
    gs = read_results(run(system, tmp_path / "gs.csv", stop_time=2.0).path)
    jacobi = read_results(run(system, tmp_path / "jacobi.csv", stop_time=2.0, algorithm="jacobi").path)
    difference = np.abs(gs["plant.h"] - jacobi["plant.h"]).max()
    assert 0.0 < difference < 1.0
    assert np.array_equal(gs["plant.h"][:2], jacobi["plant.h"][:2])  # both start from the same initialization


def test_fmu_failure_stops_the_run_with_the_reason_and_keeps_the_rows(system, tmp_path):
    out = tmp_path / "results.csv"
    # a limit just above the trim's 1.79 deg: the first transient breaks it
    limit = math.radians(2.5)
    with pytest.raises(CoSimulationError) as error:
        run(system, out, stop_time=10.0, parameters={"plant.alpha_limit": limit})
    message = str(error.value)
    assert message.startswith("plant at t = ")
    assert "status 2 (discard)" in message and f"beyond the limit |alpha| <= {limit!r} rad" in message
    rows = read_results(out)
    assert len(rows["time"]) > 10 and rows["time"][-1] == pytest.approx(error.value.time)
    assert np.all(np.abs(rows["plant.alpha"]) <= limit)


def test_parameter_overrides_reach_the_fmus(system, tmp_path):
    data = read_results(run(system, tmp_path / "r.csv", stop_time=0.1,
                            parameters={"reference.altitude_amplitude": 0.0, "plant.dh0": 5.0}).path)
    assert np.all(data["reference.h_d"] == 110_000.0)
    assert data["plant.h"][0] == 110_005.0


def test_command_line_run_and_plot(system, tmp_path):
    command = Path(sys.executable).with_name("hypersonic-cosim")
    done = subprocess.run([str(command), "run", str(system), "--stop-time", "0.5", "--out", str(tmp_path)],
                          capture_output=True, text=True, timeout=300)
    assert done.returncode == 0, done.stderr
    assert "501 rows x 42 signals" in done.stdout
    plotted = subprocess.run([str(command), "plot", str(tmp_path / "results.csv")], capture_output=True, text=True,
                             timeout=300)
    assert plotted.returncode == 0, plotted.stderr
    assert (tmp_path / "figure1.png").stat().st_size > 10_000


def test_command_line_exit_codes(system, tmp_path):
    command = Path(sys.executable).with_name("hypersonic-cosim")
    refused = subprocess.run([str(command), "run", str(tmp_path / "missing.ssp")], capture_output=True, text=True)
    assert refused.returncode == 2 and "refused:" in refused.stderr and "no such file" in refused.stderr
    failed = subprocess.run([str(command), "run", str(system), "--stop-time", "5", "--out", str(tmp_path),
                             "--set", "plant.alpha_limit=0.0436"], capture_output=True, text=True, timeout=300)
    assert failed.returncode == 1 and "run stopped: plant at t = " in failed.stderr
    assert "rows so far in" in failed.stderr
