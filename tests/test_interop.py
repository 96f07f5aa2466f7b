"""The FMUs and the .ssp in other FMI tools, against our master, on the paper scenario shortened to 2 s.

Every foreign host runs in a subprocess (hypersonic_cosim/interop/hosts.py), so that a crash is a failed test with its
reason, not a dead test run. libcosim, Ecos and fmu-manipulation-toolbox's container are Jacobi
masters (each FMU steps on the values of the previous communication point): against our master in
Jacobi mode the difference vanishes; against our default Gauss-Seidel order it is the one-step delay
of the command. docs/interoperability.md has the same comparison over the full 60 s.
"""
import csv
import os
import subprocess

import numpy as np
import pytest

from hypersonic_cosim.fmu_plant.configuration import PlantConfiguration
from hypersonic_cosim.interop import hosts
from hypersonic_cosim.master import simulate_ssp
from hypersonic_cosim.master.host_environment import host_environment

STOP = 2.0
NATIVE = "HypersonicPlantNative.fmu"
FMUS = ["HypersonicPlant.fmu", "AdaptiveSlidingController.fmu", "ReferenceGenerator.fmu", NATIVE]


@pytest.fixture(scope="module")
def system(built_fmus):
    return next(iter(built_fmus.values())).with_name("HypersonicLoop.ssp")


@pytest.fixture(scope="module")
def ours(system):
    return {algorithm: simulate_ssp(system, stop_time=STOP, algorithm=algorithm)
            for algorithm in ("gauss-seidel", "jacobi")}


def _needs(module):
    """Skip, with the reason, where an optional host (the ``interop`` extra) is not installed."""
    return pytest.importorskip(module, reason=f"{module} (the interop extra) is not installed")


def _check_jacobi_match(times, theirs, ours, relative=0.0):
    """Equal to our Jacobi run, to ``relative`` times each signal's largest magnitude (0: to the bit)."""
    jacobi = hosts.differences(times, theirs, ours["jacobi"])
    assert all(d <= relative * abs(ours["jacobi"][s]).max() for s, d in jacobi.items()), jacobi
    assert hosts.differences(times, theirs, ours["gauss-seidel"])["plant.h"] > 1e-4  # the ordering shows
    assert len(times) == round(STOP / hosts.SAMPLE) and times[-1] == pytest.approx(STOP)


@pytest.mark.parametrize("name", FMUS)
def test_fmpy_command_line_info_validate_simulate(built_fmus, tmp_path, name):
    fmu, fmpy = str(built_fmus[name]), str(hosts.BIN / "fmpy")
    info = subprocess.run([fmpy, "info", fmu], capture_output=True, text=True, timeout=120)
    assert info.returncode == 0 and "Co-Simulation" in info.stdout
    validate = subprocess.run([fmpy, "validate", fmu], capture_output=True, text=True, timeout=120)
    assert validate.returncode == 0 and "No problems found." in validate.stdout
    out = tmp_path / "out.csv"
    simulate = subprocess.run([fmpy, "simulate", fmu, "--stop-time", "0.5", "--output-interval", "0.001",
                               "--output-file", str(out)], capture_output=True, text=True, timeout=300)
    assert simulate.returncode == 0, simulate.stderr
    with out.open() as handle:
        rows = list(csv.reader(handle))
    assert len(rows) == 502 and all(v not in ("nan", "inf") for v in rows[-1])


@pytest.mark.parametrize("name", FMUS)
def test_fmutool_check(built_fmus, name):
    _needs("fmu_manipulation_toolbox")
    done = subprocess.run([str(hosts.BIN / "fmutool"), "-input", str(built_fmus[name]), "-check"],
                          capture_output=True, text=True, timeout=300)
    output = done.stdout + done.stderr
    assert done.returncode == 0, output
    assert "This FMU seems to be compliant with FMI-2.0." in output
    assert "No semantic error against the FMI-2 standard." in output


def test_container_fmu_of_the_closed_loop_simulated_by_fmpy(system, built_fmus, ours, tmp_path):
    _needs("fmu_manipulation_toolbox")
    _check_jacobi_match(*hosts.run_container(system, built_fmus.values(), STOP, tmp_path), ours)


def test_libcosim_runs_the_ssp_unchanged(system, ours):
    _needs("libcosimpy")
    # libcosim hands the FMUs step sizes from its integer-nanosecond clock (t_k+1 - t_k in seconds), which
    # differ from 0.001 in the last bit: the controller's weights then differ at rounding level
    _check_jacobi_match(*hosts.run_libcosim(system, STOP), ours, relative=1e-10)


def test_ecospy_in_process_with_the_parameter_set(system, ours, tmp_path):
    _needs("ecospy")
    # the controller columns are the commands the plant holds over [t_k, t_k+1] (its inputs)
    _check_jacobi_match(*hosts.run_ecospy(system, STOP, tmp_path), ours)


def test_ecos_command_line_needs_the_host_environment(system, ours, tmp_path):
    _needs("ecospy")
    bare = subprocess.run(hosts.ecos_command(system, STOP), capture_output=True, text=True, timeout=600,
                          cwd=tmp_path, env=hosts.bare_environment(tmp_path))
    assert bare.returncode != 0  # pythonfmu's library cannot load without libpython: a crash
    times, theirs = hosts.run_ecos_cli(system, STOP, tmp_path)
    assert len(times) == round(STOP / hosts.SAMPLE)
    # the CLI writes 6 decimals
    assert all(d <= 5e-7 for d in hosts.differences(times, theirs, ours["jacobi"]).values())


def test_proxyfmu_runs_the_plant_out_of_process(system, ours, tmp_path):
    """The plant in Ecos' proxyfmu server process: a non-Python host, so it needs the host environment."""
    _needs("ecospy")
    hosts.ecos_binaries()
    environment = {**os.environ, **host_environment()}
    times, theirs = hosts.run_ecospy(hosts.proxied(system, tmp_path / "proxied.ssp"), STOP, tmp_path, environment)
    _check_jacobi_match(times, theirs, ours)


def test_host_environment_command(tmp_path):
    done = subprocess.run([str(hosts.BIN / "hypersonic-cosim"), "host-env"], capture_output=True, text=True)
    assert done.returncode == 0
    lines = dict(line.removeprefix("export ").split("=", 1) for line in done.stdout.splitlines())
    assert set(lines) == {"LD_PRELOAD", "PYTHONHOME", "PYTHONPATH"}
    assert lines["LD_PRELOAD"].rsplit("/", 1)[1].startswith("libpython3") and os.path.exists(lines["LD_PRELOAD"])


def _python_plant(inputs, names):
    """The Python core stepped at 1 ms with ``inputs`` (beta_c, delta_e) held, sampled like the hosts."""
    _, core = PlantConfiguration().start()
    index = [("V", "gamma", "h", "alpha").index(n) for n in names]
    samples = {n: [] for n in names}
    for k in range(1, round(STOP / 1e-3) + 1):
        core.step(inputs, 1e-3)
        if k % 100 == 0:
            for n, i in zip(names, index):
                samples[n].append(core.state[i])
    return {n: np.array(v) for n, v in samples.items()}


def test_libcosim_runs_the_native_plant_with_no_python_environment(built_fmus, tmp_path):
    """The native plant alone, a throttle step as its input, in a process that has no LD_PRELOAD, PYTHONHOME
    or PYTHONPATH: the Python core's trajectory to rounding level (libcosim's steps come from its nanosecond
    clock, and the C rounds differently: 1e-12 of each signal's largest magnitude)."""
    _needs("libcosimpy")
    assert not {"LD_PRELOAD", "PYTHONHOME", "PYTHONPATH"} & set(hosts.bare_environment(tmp_path))
    point, _ = PlantConfiguration().start()
    inputs = (point.inputs[0] + 0.02, point.inputs[1])
    names = ["V", "h", "alpha"]
    times, theirs = hosts.run_libcosim_fmu(built_fmus[NATIVE], STOP, {"beta_c": inputs[0]}, names, tmp_path)
    expected = _python_plant(inputs, names)
    assert len(times) == round(STOP / hosts.SAMPLE)
    for n in names:
        assert np.max(np.abs(theirs[n] - expected[n])) <= 1e-12 * np.max(np.abs(expected[n])), n
    assert theirs["h"][-1] - point.state[2] > 0.01  # the step moved it


def test_ecos_command_line_runs_the_native_plant_with_no_python_environment(built_fmus, tmp_path):
    """The ``ecos`` CLI on the native plant alone (its start values as inputs: the trim) with the bare
    environment, where every pythonfmu FMU crashes it (test above): it holds the trim, to the CSV's 6 decimals."""
    _needs("ecospy")
    point, _ = PlantConfiguration().start()
    names = ["V", "h", "alpha"]
    times, theirs = hosts.run_ecos_cli_fmu(built_fmus[NATIVE], STOP, tmp_path, names)
    expected = _python_plant(point.inputs, names)
    assert len(times) == round(STOP / hosts.SAMPLE)
    assert all(np.max(np.abs(theirs[n] - expected[n])) <= 5e-7 for n in names)
