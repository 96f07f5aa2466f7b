"""Other FMI hosts run on our FMUs and .ssp, each in a subprocess (a crash is then an error, not a dead run).

Each ``run_*`` returns ``(times, {signal: values})`` sampled every 0.1 s from 0.1 s to ``stop`` for the
signals ``plant.h``, ``plant.V``, ``controller.beta_c``, ``controller.delta_e``. Used by the tests
(tests/test_interop.py, on 2 s) and by ``python -m hypersonic_cosim.interop.matrix`` (docs/interoperability.md,
on 60 s). A system of native FMUs (HypersonicLoopAllNative.ssp) needs nothing from its host: its runs under
``NOTHING`` (what `env -i` leaves) show it.
"""
import csv
import json
import os
import shutil
import subprocess
import sys
import zipfile
from pathlib import Path

import numpy as np

from hypersonic_cosim.master.host_environment import host_environment
from hypersonic_cosim.master.ssd import read_system

SIGNALS = ("plant.h", "plant.V", "controller.beta_c", "controller.delta_e")
BIN = Path(sys.executable).parent
SAMPLE = 0.1  # s between the samples compared


def python(code, *args, env=None, cwd=None, timeout=3600):
    """stdout of ``code`` run by this interpreter in a subprocess; raises with its stderr if it fails."""
    done = subprocess.run([sys.executable, "-c", code, *map(str, args)], capture_output=True, text=True,
                          env=env, cwd=cwd, timeout=timeout)
    if done.returncode != 0:
        raise RuntimeError(f"exit {done.returncode}: {done.stderr[-3000:]}")
    return done.stdout


def _json_line(output):
    """The JSON row a child printed (hosts print their own log lines around it)."""
    rows = json.loads(next(line for line in reversed(output.splitlines()) if line.startswith('{"time"')))
    return np.array(rows.pop("time")), {k: np.array(v) for k, v in rows.items()}


LIBCOSIM = r"""
import json, sys
from libcosimpy.CosimExecution import CosimExecution
from libcosimpy.CosimObserver import CosimObserver
from libcosimpy.CosimEnums import CosimExecutionState
from libcosimpy.CosimLogging import log_output_level, CosimLogLevel
from libcosimpy._internal import get_last_error_message
log_output_level(CosimLogLevel.WARNING)
try:
    execution = CosimExecution.from_ssp_file(sys.argv[1])
except AssertionError:  # libcosimpy asserts on the NULL execution; the reason is in the last error
    sys.exit("create: " + get_last_error_message())
index = {s.name.decode(): s.index for s in execution.slave_infos()}
vr = {(c, v.name.decode()): v.reference for c in index for v in execution.slave_variables(index[c])}
observer = CosimObserver.create_last_value()
execution.add_observer(observer)
names = sys.argv[3].split(",")
rows = {"time": []} | {n: [] for n in names}
for k in range(1, int(sys.argv[2]) + 1):
    ok = execution.simulate_until(k * 100_000_000)  # times are integer nanoseconds: every 0.1 s
    if not ok or execution.status().state == CosimExecutionState.ERROR.value:
        sys.exit("simulate: " + get_last_error_message())
    rows["time"].append(k * 0.1)
    for n in names:
        component, variable = n.split(".", 1)
        rows[n].append(observer.last_real_values(index[component], [vr[component, variable]])[0])
print(json.dumps(rows))
"""


def run_libcosim(system, stop):
    """libcosim (libcosimpy) on the .ssp as it is: its own SSP parser, parameter sets and step annotation."""
    return _json_line(python(LIBCOSIM, system, round(stop / SAMPLE), ",".join(SIGNALS)))


ECOSPY = r"""
import json, sys
from ecospy import EcosSimulation
simulation = EcosSimulation(ssp_path=sys.argv[1], step_size=1e-3)
assert simulation.init(parameter_set="PaperScenario")
# the plant's inputs are the commands Ecos applied (the controller's own outputs it re-evaluates later)
names = {"plant.h": "plant::h", "plant.V": "plant::V", "controller.beta_c": "plant::beta_c",
         "controller.delta_e": "plant::delta_e"}
rows = {"time": []} | {n: [] for n in names}
for k in range(1, int(sys.argv[2]) + 1):
    simulation.step(100)  # step, not step_until: Ecos sums its time step by step
    rows["time"].append(k * 0.1)
    for n, e in names.items():
        rows[n].append(simulation.get_real(e))
simulation.terminate()
simulation.free()
print(json.dumps(rows))
"""


def run_ecospy(system, stop, folder, environment=None):
    """Ecos in-process (ecospy), parameter set PaperScenario applied; ``folder`` is the working folder
    (proxyfmu writes its logs/ there) and the temporary folder (Ecos leaves its unpacked SSPs there)."""
    environment = {**(environment or os.environ), "TMPDIR": str(folder)}
    return _json_line(python(ECOSPY, system, round(stop / SAMPLE), env=environment, cwd=folder))


def proxied(system, destination):
    """A copy of the .ssp whose plant (HypersonicPlant.fmu or HypersonicPlantNative.fmu) runs out of process in
    Ecos' proxyfmu server."""
    with zipfile.ZipFile(system) as source, zipfile.ZipFile(destination, "w") as target:
        for entry in source.infolist():
            data = source.read(entry)
            if entry.filename == "SystemStructure.ssd":
                data = data.replace(b'source="resources/HypersonicPlant',
                                    b'source="proxyfmu://localhost?file=resources/HypersonicPlant')
            target.writestr(entry, data)
    return destination


def ecos_binaries():
    import ecospy
    binaries = Path(ecospy.__file__).parent / "binaries"
    for name in ("ecos", "proxyfmu"):
        if not os.access(binaries / name, os.X_OK):
            raise RuntimeError(f"{binaries / name} is not executable: run make setup")
    return binaries


#: the environment of `env -i`: not a variable set (a native FMU needs no LD_PRELOAD, PYTHONHOME, PATH, TMPDIR)
NOTHING = {}


def bare_environment(folder, **extra):
    """PATH, TMPDIR and HOME only, plus ``extra``: a non-Python host sees no virtual environment."""
    return {"PATH": "/usr/bin:/bin", "TMPDIR": str(folder), "HOME": str(folder), **extra}


def ecos_command(system, stop):
    return [str(ecos_binaries() / "ecos"), "simulate", "--path", str(system), "--stepSize", "0.001",
            "--stopTime", repr(stop + 5e-4), "--parameterSet", "PaperScenario", "--noParallel"]


#: the compared signals in Ecos' CSV: the commands are the plant's inputs, the commands it held (as with ecospy)
ECOS_COLUMNS = {"plant.h": "plant::h[REAL]", "plant.V": "plant::V[REAL]", "controller.beta_c": "plant::beta_c[REAL]",
                "controller.delta_e": "plant::delta_e[REAL]"}


def run_ecos_cli(system, stop, folder, environment=None):
    """The ``ecos`` command-line tool on the .ssp in ``folder``; it writes 6 decimals to <stem>.csv. ``environment``
    None: the bare one with the host environment (what pythonfmu FMUs need); :data:`NOTHING`: `env -i`'s, where Ecos
    unpacks the .ssp into /tmp (no TMPDIR) and leaves it there: removed after the run."""
    if environment is None:
        environment = bare_environment(folder, **host_environment())
    return _ecos_samples(ecos_command(system, stop), folder, system, environment, ECOS_COLUMNS)


LIBCOSIM_FMU = r"""
import json, sys
from libcosimpy.CosimExecution import CosimExecution
from libcosimpy.CosimObserver import CosimObserver
from libcosimpy.CosimSlave import CosimLocalSlave
from libcosimpy.CosimLogging import log_output_level, CosimLogLevel
log_output_level(CosimLogLevel.WARNING)
execution = CosimExecution.from_step_size(1_000_000)  # 1 ms in nanoseconds
index = execution.add_local_slave(CosimLocalSlave(fmu_path=sys.argv[1], instance_name="plant"))
vr = {v.name.decode(): v.reference for v in execution.slave_variables(index)}
for name, value in json.loads(sys.argv[3]).items():
    execution.real_initial_value(index, vr[name], value)
observer = CosimObserver.create_last_value()
execution.add_observer(observer)
names = sys.argv[4].split(",")
rows = {"time": []} | {n: [] for n in names}
for k in range(1, int(sys.argv[2]) + 1):
    assert execution.simulate_until(k * 100_000_000), "simulate failed"
    rows["time"].append(k * 0.1)
    for n in names:
        rows[n].append(observer.last_real_values(index, [vr[n]])[0])
print(json.dumps(rows))
"""


def run_libcosim_fmu(fmu, stop, inputs, names, folder):
    """libcosim on one FMU alone (1 ms steps, ``inputs`` {name: value} as initial values), in a process whose
    environment is what `env -i` leaves (no LD_PRELOAD, PYTHONHOME, PYTHONPATH): the values of ``names``."""
    return _json_line(python(LIBCOSIM_FMU, fmu, round(stop / SAMPLE), json.dumps(inputs), ",".join(names),
                             env=bare_environment(folder), cwd=folder))


def run_ecos_cli_fmu(fmu, stop, folder, names):
    """The ``ecos`` command line on one FMU alone (1 ms steps, start values as inputs) under `env -i`
    (:data:`NOTHING` set): the values of ``names`` (6 decimals) every 0.1 s."""
    command = [str(ecos_binaries() / "ecos"), "simulate", "--path", str(fmu), "--stepSize", "0.001",
               "--stopTime", repr(stop + 5e-4), "--noParallel"]
    return _ecos_samples(command, folder, fmu, NOTHING, {n: f"instance::{n}[REAL]" for n in names})


def run_ecos(command, folder, environment):
    """The finished ``ecos`` ``command`` run in ``folder`` with ``environment`` (its CompletedProcess)."""
    # without TMPDIR Ecos unpacks an .ssp into /tmp/ecos_ssp_<uuid> and leaves it: remove the ones of this run
    before = set() if "TMPDIR" in environment else set(Path("/tmp").glob("ecos_ssp_*"))
    try:
        return subprocess.run(command, capture_output=True, text=True, timeout=3600, cwd=folder, env=environment)
    finally:
        for left in set() if "TMPDIR" in environment else set(Path("/tmp").glob("ecos_ssp_*")) - before:
            shutil.rmtree(left, ignore_errors=True)


def _ecos_samples(command, folder, source, environment, columns):
    """Run the ``ecos`` ``command`` in ``folder``; (times, {name: values}) of its CSV's ``columns`` {name: column}
    every 0.1 s (Ecos writes <stem of source>.csv, 6 decimals)."""
    done = run_ecos(command, folder, environment)
    if done.returncode != 0:
        raise RuntimeError(f"ecos exit {done.returncode}: {done.stdout[-2000:]} {done.stderr[-2000:]}")
    with (Path(folder) / f"{Path(source).stem}.csv").open() as handle:
        rows = list(csv.DictReader(handle, skipinitialspace=True))
    times = np.array([float(r["time"]) for r in rows])
    keep = np.isclose(np.remainder(times + 1e-9, SAMPLE), 0.0, atol=1e-6) & (times > 0.05)
    return times[keep], {n: np.array([float(r[c]) for r in rows])[keep] for n, c in columns.items()}


def container_description(system):
    """fmucontainer's CSV: the three FMUs, the SSD's connections, the compared signals exposed."""
    description = read_system(system)
    fmu = {name: Path(c.source).name for name, c in description.components.items()}
    lines = ["rule;from_fmu;from_port;to_fmu;to_port"] + [f"FMU;{f};;;" for f in fmu.values()]
    lines += [f"LINK;{fmu[c.start[0]]};{c.start[1]};{fmu[c.end[0]]};{c.end[1]}" for c in description.connections]
    lines += [f"OUTPUT;{fmu[s.split('.')[0]]};{s.split('.')[1]};;{s}" for s in SIGNALS]
    return "\n".join(lines) + "\n"


def container(system, fmus, folder):
    """fmu-manipulation-toolbox's container FMU ``<folder>/loop.fmu`` of the closed loop ``system``, whose
    components run the FMUs ``fmus`` (the container has no parameter sets: the FMUs' start values apply)."""
    folder = Path(folder)
    for fmu in fmus:
        shutil.copy(fmu, folder / Path(fmu).name)
    (folder / "loop.csv").write_text(container_description(system))
    build = subprocess.run([str(BIN / "fmucontainer"), "-fmu-directory", str(folder), "-container",
                            "loop.csv:0.001", "-no-auto-input", "-no-auto-output", "-no-auto-link"],
                           capture_output=True, text=True, timeout=600, cwd=folder)
    if build.returncode != 0 or not (folder / "loop.fmu").exists():
        raise RuntimeError(f"fmucontainer: {build.stdout[-2000:]} {build.stderr[-2000:]}")
    return folder / "loop.fmu"


def run_container(system, fmus, stop, folder):
    """The container FMU of the closed loop (:func:`container`), simulated by fmpy."""
    return _json_line(python("""
import json, sys, fmpy
r = fmpy.simulate_fmu(sys.argv[1], stop_time=float(sys.argv[2]), output_interval=0.001)
rows = r[::100][1:]  # every 0.1 s from 0.1 s
print(json.dumps({n: rows[n].tolist() for n in r.dtype.names}))
""", container(system, fmus, folder), stop))


def run_container_ecos_cli(system, fmus, stop, folder):
    """The container FMU of the closed loop (:func:`container`) run by the ``ecos`` command line under `env -i`
    (:data:`NOTHING` set), in ``<folder>/ecos`` (its CSV, 6 decimals, would overwrite the container's loop.csv)."""
    fmu = container(system, fmus, folder)
    (Path(folder) / "ecos").mkdir()
    return run_ecos_cli_fmu(fmu, stop, Path(folder) / "ecos", SIGNALS)


FMPY_ALONE = r"""
import json, sys
import numpy as np
import fmpy
inputs = np.load(sys.argv[3]) if sys.argv[3] else None
result = fmpy.simulate_fmu(sys.argv[1], stop_time=float(sys.argv[2]), step_size=1e-3, output_interval=1e-3,
                           start_values=json.loads(sys.argv[4]), input=inputs, output=sys.argv[5].split(","))
np.save(sys.argv[6], result)
"""


def run_fmpy_alone(system, component, recorded, stop, folder, fmu=None):
    """``fmpy.simulate_fmu`` on the FMU of ``component`` of ``system`` (or on ``fmu``, its twin) alone, 1 ms steps,
    its parameter bindings as start values and, as its inputs, the values ``recorded`` (a results array of
    ``system``, every 1 ms) of the outputs connected to them: {output name: values every 1 ms} of its outputs that
    ``recorded`` holds.

    fmpy sets the inputs of t_k, steps to t_k+1 and records there, before it sets the next inputs: its row k+1
    is a plant's state at t_k+1 (the system's row k+1), but a controller's outputs on the inputs of t_k with the
    state after the step (its weights, its rate limiter's last command), which no row of a loop's results holds.
    """
    import numpy as np

    description = read_system(system)
    if fmu is None:
        fmu = Path(folder) / Path(description.components[component].source).name
        with zipfile.ZipFile(system) as archive:
            fmu.write_bytes(archive.read(description.components[component].source))
    feeds = {c.end[1]: ".".join(c.start) for c in description.connections if c.end[0] == component}
    inputs = ""  # no input table: fmpy's argument None
    if feeds:
        table = np.zeros(len(recorded), dtype=[("time", float)] + [(name, float) for name in feeds])
        table["time"] = recorded["time"]
        for name, source in feeds.items():
            table[name] = recorded[source]
        inputs = Path(folder) / f"{component}_inputs.npy"
        np.save(inputs, table)
    outputs = [n.split(".", 1)[1] for n in recorded.dtype.names if n.startswith(f"{component}.")]
    start = {p.name: p.value for p in description.components[component].parameters}
    result = Path(folder) / f"{component}_fmpy.npy"
    python(FMPY_ALONE, fmu, stop, inputs, json.dumps(start), ",".join(outputs), result)
    ran = np.load(result)
    return {name: ran[name] for name in outputs}


def at(series, times, step=1e-3):
    """Values of a results dict at ``times`` (rows k = t / step)."""
    rows = np.rint(np.asarray(times) / step).astype(int)
    return {name: series[name][rows] for name in SIGNALS}


def differences(times, theirs, ours):
    mine = at(ours, times)
    return {name: float(np.max(np.abs(theirs[name] - mine[name]))) for name in theirs}
