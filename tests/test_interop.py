"""The FMUs and the .ssp in other FMI tools, against our master, on the paper scenario shortened to 2 s.

Every foreign host runs in a subprocess (hypersonic_cosim/interop/hosts.py), so that a crash is a failed test with its
reason, not a dead test run. libcosim, Ecos and fmu-manipulation-toolbox's container are Jacobi
masters (each FMU steps on the values of the previous communication point): against our master in
Jacobi mode the difference vanishes; against our default Gauss-Seidel order it is the one-step delay
of the command. docs/interoperability.md has the same comparison over the full 60 s.

The all-native loop (HypersonicLoopAllNative.ssp: C FMUs, no Python) runs in the same hosts with nothing set
(`env -i`), where every pythonfmu FMU crashes the non-Python hosts, and fmpy runs each of its FMUs alone.
"""
import csv
import os
import signal
import subprocess

import numpy as np
import pytest

from hypersonic_cosim.fmu_plant.configuration import PlantConfiguration
from hypersonic_cosim.interop import hosts
from hypersonic_cosim.master import simulate_ssp
from hypersonic_cosim.master.host_environment import host_environment

STOP = 2.0
NATIVE = "HypersonicPlantNative.fmu"
#: every FMU the build makes, pythonfmu and native (a test checks that none is missing)
FMUS = ["HypersonicPlant.fmu", "AdaptiveSlidingController.fmu", "ReferenceGenerator.fmu", "CoupledMasses.fmu",
        "MassesController.fmu", NATIVE, "AdaptiveSlidingControllerNative.fmu", "ReferenceGeneratorNative.fmu",
        "MassesControllerNative.fmu"]
#: the all-native loop's FMUs, as its SSD's components run them
ALL_NATIVE = ["ReferenceGeneratorNative.fmu", "AdaptiveSlidingControllerNative.fmu", NATIVE]
#: the all-native loop against the pythonfmu loop in our master (tests/test_native_system.py's bound)
LOOP_AGREEMENT = 1e-12
#: how far our Gauss-Seidel run's altitude must be from our Jacobi run's over the 2 s [ft] for a match with the
#: Jacobi run to say which ordering a host used: a hundred times the 5e-7 ft of Ecos' six decimals (measured:
#: 8.8e-5 ft)
ORDERING_SHOWS = 5e-5


def _run_both_orders(system):
    return {algorithm: simulate_ssp(system, stop_time=STOP, algorithm=algorithm)
            for algorithm in ("gauss-seidel", "jacobi")}


@pytest.fixture(scope="module")
def system(built_fmus):
    return next(iter(built_fmus.values())).with_name("HypersonicLoop.ssp")


@pytest.fixture(scope="module")
def ours(system):
    return _run_both_orders(system)


@pytest.fixture(scope="module")
def native_system(built_fmus):
    return built_fmus[NATIVE].with_name("HypersonicLoopAllNative.ssp")


@pytest.fixture(scope="module")
def native_ours(native_system):
    """Our master's all-native runs, the reference of every other host's run of the all-native loop."""
    return _run_both_orders(native_system)


def _needs(module):
    """Skip, with the reason, where an optional host (the ``interop`` extra) is not installed."""
    return pytest.importorskip(module, reason=f"{module} (the interop extra) is not installed")


def _check_jacobi_match(times, theirs, ours, relative=0.0):
    """Equal to our Jacobi run, to ``relative`` times each signal's largest magnitude (0: to the bit)."""
    jacobi = hosts.differences(times, theirs, ours["jacobi"])
    assert all(d <= relative * abs(ours["jacobi"][s]).max() for s, d in jacobi.items()), jacobi
    assert hosts.differences(times, theirs, ours["gauss-seidel"])["plant.h"] > ORDERING_SHOWS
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


def test_every_built_fmu_is_validated_and_checked(built_fmus):
    assert sorted(FMUS) == sorted(built_fmus)


@pytest.mark.parametrize("name", FMUS)
def test_fmutool_check(built_fmus, name):
    _needs("fmu_manipulation_toolbox")
    done = subprocess.run([str(hosts.BIN / "fmutool"), "-input", str(built_fmus[name]), "-check"],
                          capture_output=True, text=True, timeout=300)
    output = done.stdout + done.stderr
    assert done.returncode == 0, output
    assert "This FMU seems to be compliant with FMI-2.0." in output
    assert "No semantic error against the FMI-2 standard." in output
    assert not [line for line in output.splitlines() if line.startswith(("WARNING", "ERROR"))], output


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
    """The ``ecos`` CLI on the native plant alone (its start values as inputs: the trim) under `env -i`, where
    every pythonfmu FMU crashes it (tests above): it holds the trim, to the CSV's 6 decimals."""
    _needs("ecospy")
    point, _ = PlantConfiguration().start()
    names = ["V", "h", "alpha"]
    times, theirs = hosts.run_ecos_cli_fmu(built_fmus[NATIVE], STOP, tmp_path, names)
    expected = _python_plant(point.inputs, names)
    assert len(times) == round(STOP / hosts.SAMPLE)
    assert all(np.max(np.abs(theirs[n] - expected[n])) <= 5e-7 for n in names)


def _check_six_decimals(times, theirs, ours):
    """Equal to our Jacobi run to the 6 decimals of Ecos' CSV, for the four signals, every 0.1 s."""
    assert set(theirs) == set(hosts.SIGNALS)
    assert all(d <= 5e-7 for d in hosts.differences(times, theirs, ours["jacobi"]).values())
    assert hosts.differences(times, theirs, ours["gauss-seidel"])["plant.h"] > ORDERING_SHOWS
    assert len(times) == round(STOP / hosts.SAMPLE) and times[-1] == pytest.approx(STOP)


def test_our_master_runs_the_all_native_loop_as_the_pythonfmu_loop(native_ours, ours):
    for algorithm, native in native_ours.items():
        assert native.dtype.names == ours[algorithm].dtype.names and len(native) == round(STOP / 1e-3) + 1
        for name in native.dtype.names:
            reference = ours[algorithm][name]
            assert np.max(np.abs(native[name] - reference)) <= LOOP_AGREEMENT * np.max(np.abs(reference)), name


def test_libcosim_runs_the_all_native_ssp(native_system, native_ours):
    _needs("libcosimpy")
    # its nanosecond clock's step sizes, as for the pythonfmu loop
    _check_jacobi_match(*hosts.run_libcosim(native_system, STOP), native_ours, relative=1e-10)


def test_ecos_command_line_runs_the_all_native_ssp_with_nothing_set(native_system, native_ours, system, tmp_path):
    """`env -i`: no LD_PRELOAD, PYTHONHOME, PYTHONPATH, not even PATH or TMPDIR; the pythonfmu loop crashes there."""
    _needs("ecospy")
    assert hosts.NOTHING == {}
    (tmp_path / "python").mkdir()
    crashed = hosts.run_ecos(hosts.ecos_command(system, STOP), tmp_path / "python", hosts.NOTHING)
    assert crashed.returncode == -signal.SIGSEGV  # `undefined symbol: _Py_NoneStruct`, then exit 139 in a shell
    _check_six_decimals(*hosts.run_ecos_cli(native_system, STOP, tmp_path, hosts.NOTHING), native_ours)


def test_container_of_the_native_fmus_run_by_the_ecos_command_line_with_nothing_set(native_system, built_fmus,
                                                                                    native_ours, tmp_path):
    _needs("fmu_manipulation_toolbox")
    _needs("ecospy")
    fmus = [built_fmus[name] for name in ALL_NATIVE]
    _check_six_decimals(*hosts.run_container_ecos_cli(native_system, fmus, STOP, tmp_path), native_ours)
    # the same container in fmpy: our Jacobi run to the bit
    (tmp_path / "fmpy").mkdir()
    _check_jacobi_match(*hosts.run_container(native_system, fmus, STOP, tmp_path / "fmpy"), native_ours)


def _relative(theirs, ours):
    """{name: largest |difference| / largest |ours|} over the rows."""
    return {n: float(np.max(np.abs(theirs[n] - ours[n])) / max(np.max(np.abs(ours[n])), 1e-300)) for n in theirs}


def test_fmpy_simulates_the_native_reference_generator_alone_as_in_the_loop(native_system, native_ours, tmp_path):
    loop = native_ours["gauss-seidel"]
    alone = hosts.run_fmpy_alone(native_system, "reference", loop, STOP, tmp_path)
    assert len(alone) == 9 and all(len(v) == len(loop) for v in alone.values())
    assert all(d == 0.0 for d in _relative(alone, {n: loop[f"reference.{n}"] for n in alone}).values())


def test_fmpy_simulates_the_native_plant_alone_on_the_loops_commands(native_system, native_ours, tmp_path):
    """Its inputs the commands our master passed it (the controller's outputs of t_k): the loop's trajectory, to
    rounding level: fmpy steps by (k+1) h - k h, which differs from h = 1 ms in the last bit (as libcosim)."""
    loop = native_ours["gauss-seidel"]
    alone = hosts.run_fmpy_alone(native_system, "plant", loop, STOP, tmp_path)
    assert {"h", "V", "alpha", "delta_e_actual"} <= set(alone)
    assert max(_relative(alone, {n: loop[f"plant.{n}"] for n in alone}).values()) <= 1e-12
    assert np.ptp(loop["plant.h"]) > 0.1  # the commands moved it


def test_fmpy_simulates_the_native_controller_alone_as_its_pythonfmu_twin(native_system, native_ours, built_fmus,
                                                                         tmp_path):
    """Its inputs the loop's (the plant's and the reference's outputs of t_k). fmpy records the outputs after the
    step on the inputs it held, with the stepped weights and rate limiter, which no row of the loop holds but the
    first (the outputs of initialization): the rest against the pythonfmu controller (the Python oracle) in fmpy
    on the same inputs, to the bit."""
    loop = native_ours["gauss-seidel"]
    alone = hosts.run_fmpy_alone(native_system, "controller", loop, STOP, tmp_path)
    assert all(value[0] == loop[f"controller.{n}"][0] for n, value in alone.items())
    twin = hosts.run_fmpy_alone(native_system, "controller", loop, STOP, tmp_path,
                                fmu=built_fmus["AdaptiveSlidingController.fmu"])
    assert set(alone) == set(twin) and {"beta_c", "delta_e", "f_a_h", "mu_a"} <= set(alone)
    assert all(d == 0.0 for d in _relative(alone, twin).values())
