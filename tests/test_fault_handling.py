"""Faults during a run: names that are not paths, every FMU's reason, interrupts, repeated use.

These run the FMUs (freshly built by the session's build step), unlike
test_bad_input, whose cases are all refused before any FMU is loaded.
"""
import math
import os
import signal
import subprocess
import sys
import tempfile
import time
from pathlib import Path

import pytest

from hypersonic_cosim.master import simulate_ssp
from hypersonic_cosim.master.errors import CoSimulationError
from hypersonic_cosim.master.results import read_results
from hypersonic_cosim.master.ssd import NS
from ssp_support import edit_ssd, rebuilt_fmu

COMPONENTS = ("reference", "controller", "plant")


def renamed(folder, old, new):
    """Rename component ``old`` to ``new`` in the SSD, with every connection to it."""
    def change(root):
        root.find(f".//ssd:Component[@name='{old}']", NS).set("name", new)
        for connection in root.iterfind(".//ssd:Connection", NS):
            for side in ("startElement", "endElement"):
                if connection.get(side) == old:
                    connection.set(side, new)
    return edit_ssd(folder, change)


@pytest.mark.parametrize("name", ["../x", "../../" + "p" * 300, "plänt ünd späce", "C:\\plant", "%2e%2e/plant"])
def test_a_component_name_is_data_never_a_path(system_folder, tmp_path, monkeypatch, name):
    """The run works, and leaves nothing outside its own temporary folder, which it removes."""
    work = tmp_path / "tmp" / "deeper"
    work.mkdir(parents=True)
    monkeypatch.setattr(tempfile, "tempdir", str(work))
    renamed(system_folder, "plant", name)
    before = {p for p in tmp_path.rglob("*")}
    result = simulate_ssp(system_folder, stop_time=0.01, outputs=[f"{name}.h"])
    assert len(result) == 11 and result[f"{name}.h"][-1] == pytest.approx(110_000.0, abs=1.0)
    assert {p for p in tmp_path.rglob("*")} == before  # nothing written beside, above or inside: all removed


def _order(folder, order):
    """Put the SSD's components in ``order`` (the order the master instantiates them)."""
    def change(root):
        elements = root.find(".//ssd:Elements", NS)
        components = {c.get("name"): c for c in elements}
        for c in components.values():
            elements.remove(c)
        elements.extend(components[name] for name in order)
    return edit_ssd(folder, change)


#: the plant sent into the ground within a few steps: a discard with its reason, in any position
_DIVE = {"plant.dh0": -109_900.0, "plant.dgamma0": -math.radians(30.0), "plant.alpha_limit": math.pi / 2}


@pytest.mark.parametrize("position", range(3))
def test_the_failing_fmus_reason_reaches_the_message_whichever_fmu_was_loaded_last(system_folder, position):
    order = [c for c in COMPONENTS if c != "plant"]
    order.insert(position, "plant")
    _order(system_folder, order)
    with pytest.raises(CoSimulationError) as error:
        simulate_ssp(system_folder, stop_time=0.1, parameters=_DIVE)
    message = str(error.value)
    assert error.value.component == "plant"
    assert "fmi2DoStep failed with status 2 (discard)" in message
    assert "ft is below ground (h >= 0)" in message and "no message logged" not in message


def _hypersonic_cosim():
    return str(Path(sys.executable).with_name("hypersonic-cosim"))


def test_ctrl_c_ends_the_run_with_130_one_line_and_the_rows_so_far(system_folder, tmp_path):
    out = tmp_path / "out"
    process = subprocess.Popen([_hypersonic_cosim(), "run", system_folder, "--stop-time", "60", "--out", out],
                               stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True)
    results = out / "results.arrows"
    deadline = time.monotonic() + 120
    while (not results.exists() or results.stat().st_size < 100_000) and time.monotonic() < deadline:
        time.sleep(0.1)  # the first batches of rows are written
    process.send_signal(signal.SIGINT)
    stdout, stderr = process.communicate(timeout=120)
    assert process.returncode == 130, stderr
    assert stderr == f"hypersonic-cosim: interrupted (rows so far in {results})\n"
    rows = read_results(results)
    assert 1_000 <= len(rows) < 60_001
    assert (rows["time"][1:] - rows["time"][:-1] > 0).all()
    assert rows["time"][-1] == pytest.approx((len(rows) - 1) * 1e-3, abs=1e-9)  # whole steps, none torn


def test_repeated_runs_in_fresh_processes_never_end_abnormally(system_folder, built_fmus, tmp_path):
    """The master and fmpy's command line on each FMU, each in a fresh process, a few times over.

    pythonfmu's teardown once aborted a process at exit (glibc "corrupted double-linked list", -6) after
    its results were written; any exit code but 0 or a word of an abort on stderr fails.
    """
    fmpy = str(Path(sys.executable).with_name("fmpy"))
    commands = [[_hypersonic_cosim(), "run", system_folder, "--stop-time", "0.2", "--out", tmp_path / f"m{k}"]
                for k in range(6)]
    commands += [[fmpy, "simulate", fmu, "--stop-time", "0.05", "--output-file", tmp_path / f"{fmu.stem}{k}.csv"]
                 for fmu in built_fmus.values() for k in range(2)]
    for command in commands:
        result = subprocess.run([str(c) for c in command], capture_output=True, text=True, timeout=300)
        assert result.returncode == 0, (command, result.returncode, result.stderr)
        for word in ("corrupted", "double free", "Aborted", "Segmentation", "Traceback"):
            assert word not in result.stderr, (command, result.stderr)


def test_200_instance_cycles_of_each_fmu_grow_memory_by_under_10_mb(built_fmus):
    """Instantiate, set up, initialize, step, terminate, free, 200 times in one process, each FMU."""
    children = {name: subprocess.Popen([sys.executable, "fmu_cycles.py", str(path), "200"], stdout=subprocess.PIPE,
                                       stderr=subprocess.PIPE, text=True, cwd=Path(__file__).parent)
                for name, path in built_fmus.items()}
    for name, child in children.items():
        stdout, stderr = child.communicate(timeout=600)
        assert child.returncode == 0, (name, stderr)
        assert int(stdout) < 10 * 2**20, (name, int(stdout))


@pytest.mark.parametrize("name", ["plant", "../x", "plänt"])
def test_a_failed_run_says_why_in_one_line_naming_the_fmu_and_keeps_its_rows(system_folder, tmp_path, capsys, name):
    from hypersonic_cosim.cli import main
    renamed(system_folder, "plant", name)
    dive = [f"--set={name}.{key.split('.', 1)[1]}={value!r}" for key, value in _DIVE.items()]
    code = main(["run", str(system_folder), "--stop-time", "0.1", *dive, "--out", str(tmp_path / "out")])
    err = capsys.readouterr().err
    results = tmp_path / "out" / "results.arrows"
    assert code == 1, err
    assert err.count("\n") == 1 and err.startswith(f"hypersonic-cosim: run stopped: {name} at t = "), err
    assert "ft is below ground (h >= 0)" in err and err.endswith(f"(rows so far in {results})\n"), err
    assert len(read_results(results)) >= 1  # the start, and any steps before the refused one


@pytest.mark.parametrize("delays", [(0.15,), (0.4,), (0.8,), (1.5,), (3.0, 3.05)])
def test_ctrl_c_while_starting_up_or_twice_is_one_line_and_leaves_nothing(system_folder, tmp_path, delays):
    """Start-up imports C extensions (a KeyboardInterrupt inside one becomes an ImportError), then the
    FMUs load; a second Ctrl-C may come while the first is being handled. Whenever it comes: 130, one
    line, no traceback, the temporary folder removed."""
    work = tmp_path / "tmp"
    work.mkdir()
    process = subprocess.Popen([_hypersonic_cosim(), "run", system_folder, "--stop-time", "60", "--out",
                                tmp_path / "out"], stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True,
                               env={**os.environ, "TMPDIR": str(work)})
    started = time.monotonic()
    for delay in delays:
        time.sleep(max(0.0, started + delay - time.monotonic()))
        process.send_signal(signal.SIGINT)
    _, stderr = process.communicate(timeout=120)
    assert process.returncode == 130, stderr
    assert stderr.count("\n") == 1 and stderr.startswith("hypersonic-cosim: interrupted"), stderr
    assert not list(work.iterdir())


@pytest.mark.parametrize("override, reason", [
    ("reference.prefilter_bandwidth=0.0", "prefilter_bandwidth = 0.0 must be > 0"),
    ("plant.dalpha0=0.17", "initial state: alpha = "),
])
def test_a_value_an_fmu_refuses_at_initialization_is_a_refusal(system_folder, tmp_path, capsys, override, reason):
    from hypersonic_cosim.cli import main
    code = main(["run", str(system_folder), "--stop-time", "0.01", "--set", override, "--out", str(tmp_path / "out")])
    err = capsys.readouterr().err
    assert code == 2 and err.count("\n") == 1, err
    assert err.startswith("hypersonic-cosim: refused: ") and reason in err and err.endswith("(nothing ran)\n"), err
    assert not (tmp_path / "out" / "results.arrows").exists()


def test_the_stepping_form_refuses_to_set_a_driven_input_or_an_output(system_folder):
    from hypersonic_cosim.master import CoSimulation
    from hypersonic_cosim.master.errors import SystemDescriptionError
    with CoSimulation(system_folder, stop_time=0.01) as sim:
        with pytest.raises(SystemDescriptionError, match=r"plant.beta_c is driven by .*Connection controller.beta_c "
                                                         r"-> plant.beta_c; only unconnected inputs can be set"):
            sim.set("plant.beta_c", 0.5)
        with pytest.raises(SystemDescriptionError,
                           match=r"plant.V \(causality output, type Real\): only Real inputs can be set"):
            sim.set("plant.V", 1.0)


#: the reference FMU's pythonfmu script with a subclass (pythonfmu takes the deepest) whose values stop
#: being numbers after 1,500 steps: pythonfmu 0.7.0 then returns fmi2OK with Python's TypeError left set
BROKEN_REFERENCE = '''from fmu_reference.fmi.slave import hold_script_globals

hold_script_globals(globals())
from fmu_reference.adapter import ReferenceGenerator  # noqa: E402


class BrokenReference(ReferenceGenerator):
    reads = 0

    def get_real(self, vrs):
        values = super().get_real(vrs)
        self.reads += 1  # two propagations at initialization, then one a step
        return ["not a number"] * len(values) if self.reads > 1502 else values
'''


def test_an_fmu_that_leaves_a_python_exception_pending_stops_the_run_naming_it(system_folder, tmp_path):
    def broken(entries):
        # under a module name of its own: pythonfmu imports the script by name, and this process may already
        # hold the reference's own script under its name
        return {**entries, "resources/BrokenReference_fmu.py": BROKEN_REFERENCE.encode(),
                "resources/slavemodule.txt": b"BrokenReference_fmu"}
    fmu = system_folder / "resources" / "ReferenceGenerator.fmu"
    fmu.write_bytes(rebuilt_fmu(fmu, broken))
    out = tmp_path / "results.arrows"
    with pytest.raises(CoSimulationError) as error:
        simulate_ssp(system_folder, stop_time=3.0, output_file=out)
    assert str(error.value) == (f"reference at t = {1501 * 1e-3!r} s: fmi2GetReal returned status 0 (ok) with a Python "
                                "exception left pending: TypeError: must be real number, not str: no message "
                                "logged")
    assert isinstance(error.value.__cause__, TypeError)
    rows = read_results(out)  # the start and the 1,500 steps before, across a block boundary
    assert len(rows) == 1501 and rows["time"][-1] == 1500 * 1e-3
