"""The SSP master: the paper's result through the FMUs, equality with the direct loop, ordering, failures, CLI."""
import math
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest

from hypersonic_cosim.closed_loop.envelope import papers_law_overrides
from hypersonic_cosim.closed_loop.metrics import tracking
from hypersonic_cosim.master import CoSimulation, CoSimulationError, SystemDescriptionError, read_results, simulate_ssp
from hypersonic_cosim.master.ssd import read_system
from loop_cases import PAIRS

COMMAND = str(Path(sys.executable).with_name("hypersonic-cosim"))


@pytest.fixture(scope="module")
def system(built_fmus):
    return next(iter(built_fmus.values())).with_name("HypersonicLoop.ssp")


def test_paper_scenario_through_the_fmus_meets_the_spec(paper_run):
    data = paper_run
    assert len(data) == 60_001 and data["time"][-1] == 60.0 and data.dtype.names[0] == "time"
    f = tracking(data["time"], data["plant.V"], data["reference.V_d"], data["plant.h"], data["reference.h_d"],
                 data["plant.alpha"], data["plant.gamma"])
    print(f"through the FMUs: {f}")
    assert f["velocity_error"] < 1.0 and f["altitude_error"] < 1.0
    # every state inside the seed's workspace throughout
    assert f["max_dV"] < 100.0 and f["max_dh"] < 300.0 and f["max_alpha_deg"] < 10.0 and f["max_gamma_deg"] < 30.0


def test_cosimulation_equals_the_direct_loop(paper_run, direct_runs):
    """Same cores, same order, same step: the trajectories agree to the bit (tolerance: zero)."""
    data = paper_run
    direct = direct_runs["adaptive"]
    assert np.array_equal(data["time"], direct["time"])
    for column, name in PAIRS:
        assert np.array_equal(data[column], direct[name]), column


def test_the_papers_law_through_the_fmus_equals_the_direct_loop(system, direct_runs):
    """The default's options off (the paper's law) set as FMU parameters: the direct loop's run, to the bit."""
    data = simulate_ssp(system, parameters=papers_law_overrides())
    direct = direct_runs["papers_law"]
    for column, name in PAIRS + (("controller.limited", "limited"),):
        assert np.array_equal(data[column], direct[name]), column


def test_gauss_seidel_order_puts_the_controller_between_sources_and_plant(system):
    import tempfile
    import zipfile

    from fmpy import read_model_description

    from hypersonic_cosim.master.schedule import plan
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


def test_jacobi_delays_the_command_by_one_step(system):
    """In Jacobi order the plant receives u(t_{k-1}): the run differs, by little, from Gauss-Seidel."""
    gs = simulate_ssp(system, stop_time=2.0)
    jacobi = simulate_ssp(system, stop_time=2.0, algorithm="jacobi")
    difference = np.abs(gs["plant.h"] - jacobi["plant.h"]).max()
    assert 0.0 < difference < 1.0
    assert np.array_equal(gs["plant.h"][:2], jacobi["plant.h"][:2])  # both start from the same initialization


def test_fmu_failure_stops_the_run_with_the_reason_and_keeps_the_rows(system, tmp_path):
    out = tmp_path / "results.arrows"
    # a limit just above the trim's 1.79 deg: the first transient (2.50 deg at 1.5 s) breaks it
    limit = math.radians(2.2)
    with pytest.raises(CoSimulationError) as error:
        simulate_ssp(system, stop_time=10.0, parameters={"plant.alpha_limit": limit}, output_file=out)
    message = str(error.value)
    assert message.startswith("plant at t = ")
    assert "status 2 (discard)" in message and f"beyond the limit |alpha| <= {limit!r} rad" in message
    rows = read_results(out)
    assert len(rows) > 10 and rows["time"][-1] == pytest.approx(error.value.time)
    assert np.all(np.abs(rows["plant.alpha"]) <= limit)


def test_parameter_overrides_reach_the_fmus(system):
    data = simulate_ssp(system, stop_time=0.1, parameters={"reference.altitude_amplitude": 0.0, "plant.dh0": 5.0})
    assert np.all(data["reference.h_d"] == 110_000.0)
    assert data["plant.h"][0] == 110_005.0


def test_output_interval_and_selection_sample_the_same_run(system, paper_run):
    """Every 10th step and a pattern selection: the same numbers as the full record, fewer of them."""
    chosen = simulate_ssp(system, stop_time=2.0, output_interval=0.01, outputs=["plant.*", "controller.delta_e"])
    assert chosen.dtype.names == ("time", "plant.V", "plant.gamma", "plant.h", "plant.alpha", "plant.q",
                                  "plant.beta", "plant.beta_dot", "plant.V_dot", "plant.V_ddot", "plant.h_dot",
                                  "plant.h_ddot", "plant.h_dddot", "plant.Mach", "plant.qbar", "plant.lift",
                                  "plant.drag", "plant.thrust", "plant.delta_e_actual", "plant.beta_c_actual",
                                  "plant.V_measured", "plant.h_measured", "plant.h_dot_measured",
                                  "plant.V_dot_measured", "plant.h_ddot_measured", "controller.delta_e")
    assert len(chosen) == 201
    full = paper_run[:2001:10]
    for name in chosen.dtype.names:
        assert np.array_equal(chosen[name], full[name]), name
    with pytest.raises(SystemDescriptionError, match="'plant.nothing' matches no output"):
        simulate_ssp(system, stop_time=0.1, outputs=["plant.nothing"])
    with pytest.raises(SystemDescriptionError, match="output interval = 0.0015 s is not a whole number"):
        simulate_ssp(system, stop_time=0.1, output_interval=0.0015)


def test_stepping_form_is_the_same_loop(system, paper_run):
    """CoSimulation stepped by hand, with a read between steps, reproduces simulate_ssp to the bit."""
    with CoSimulation(system, stop_time=60.0) as sim:
        assert sim.time == 0.0 and sim.get("plant.h") == paper_run["plant.h"][0]
        for k in range(1, 501):
            sim.step()
            assert sim.time == paper_run["time"][k]
        assert sim.get("plant.h") == paper_run["plant.h"][500]
        assert sim.get("controller.delta_e") == paper_run["controller.delta_e"][500]
        assert sim.get("plant.V_trim") == pytest.approx(15_060.285, abs=1e-3)  # a calculated parameter
        sim.step(500)
        assert sim.time == 1.0 and sim.get("plant.V") == paper_run["plant.V"][1000]
        with pytest.raises(SystemDescriptionError, match="driven by"):
            sim.set("plant.delta_e", 0.0)
        with pytest.raises(SystemDescriptionError, match="pass the stop time"):
            sim.step(60_000)


def test_reset_runs_again_on_the_same_instances(system, paper_run):
    with CoSimulation(system, stop_time=1.0) as sim:
        sim.step(1000)
        first = sim.get("plant.h")
        sim.reset(parameters={"plant.dh0": 5.0})
        assert sim.time == 0.0 and sim.get("plant.h") == paper_run["plant.h"][0] + 5.0
        sim.reset()
        sim.step(1000)
        assert sim.get("plant.h") == first == paper_run["plant.h"][1000]


@pytest.mark.parametrize("suffix", [".arrows", ".csv"])
def test_result_files_read_back_exactly(system, tmp_path, suffix):
    out = tmp_path / f"results{suffix}"
    data = simulate_ssp(system, stop_time=2.5, output_file=out)  # 2,501 rows: blocks of 1,000 and a part
    assert len(data) == 2501
    back = read_results(out)
    assert back.dtype.names == data.dtype.names
    assert np.array_equal(back.view(np.float64), data.view(np.float64))
    if suffix == ".csv":  # the FMI cross-check layout: fmpy reads it as it is
        from fmpy.util import read_csv
        theirs = read_csv(out)
        assert np.array_equal(theirs["plant.h"], data["plant.h"])


def test_command_line_run_and_convert(system, tmp_path):
    done = subprocess.run([COMMAND, "run", str(system), "--stop-time", "0.5", "--out", str(tmp_path)],
                          capture_output=True, text=True, timeout=300)
    assert done.returncode == 0, done.stderr
    assert "501 rows x 50 signals" in done.stdout and (tmp_path / "results.arrows").exists()
    converted = subprocess.run([COMMAND, "convert", str(tmp_path / "results.arrows"), str(tmp_path / "r.csv")],
                               capture_output=True, text=True, timeout=300)
    assert converted.returncode == 0, converted.stderr
    assert np.array_equal(read_results(tmp_path / "r.csv").view(np.float64),
                          read_results(tmp_path / "results.arrows").view(np.float64))


def test_figure_from_a_results_file(system, tmp_path):
    simulate_ssp(system, stop_time=0.5, output_file=tmp_path / "results.arrows")
    plotted = subprocess.run([sys.executable, "-m", "hypersonic_cosim.closed_loop.figure",
                              str(tmp_path / "results.arrows")],
                             capture_output=True, text=True, timeout=300)
    assert plotted.returncode == 0, plotted.stderr
    assert (tmp_path / "figure1.png").stat().st_size > 10_000


def test_command_line_options(system, tmp_path):
    done = subprocess.run([COMMAND, "run", str(system), "--stop-time", "1", "--output-interval", "0.1", "--outputs",
                           "plant.h", "reference.h_d", "--format", "csv", "--out", str(tmp_path)],
                          capture_output=True, text=True, timeout=300)
    assert done.returncode == 0, done.stderr
    data = read_results(tmp_path / "results.csv")
    assert data.dtype.names == ("time", "reference.h_d", "plant.h") and len(data) == 11


def test_command_line_exit_codes(system, tmp_path):
    refused = subprocess.run([COMMAND, "run", str(tmp_path / "missing.ssp")], capture_output=True, text=True)
    assert refused.returncode == 2 and "refused:" in refused.stderr and "no such file" in refused.stderr
    failed = subprocess.run([COMMAND, "run", str(system), "--stop-time", "5", "--out", str(tmp_path),
                             "--set", "plant.alpha_limit=0.0384"], capture_output=True, text=True, timeout=300)
    assert failed.returncode == 1 and "run stopped: plant at t = " in failed.stderr
    assert "rows so far in" in failed.stderr
