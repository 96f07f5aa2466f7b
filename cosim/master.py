"""Run a checked SSP system of FMI 2.0 co-simulation FMUs at a fixed step.

``run(system, out, ...)`` is a function of the system and its parameters with
no global state: every FMU is unpacked into the run's own temporary folder and
instantiated under its component's name, so runs can go to worker processes.

1. Read and check the system (:mod:`cosim.ssd`); unpack the FMUs and read their
   model descriptions; check connectors and parameter values against them
   (names, causality, type, unit). All of this before any FMU is loaded.
2. Initialization handshake: instantiate, setupExperiment, set parameters
   (bindings, then ``parameters`` overrides), enterInitializationMode, propagate
   outputs to inputs in dependency order (:mod:`cosim.schedule`),
   exitInitializationMode.
3. At each t_k = t_0 + k h: propagate, write the row, step every FMU over
   [t_k, t_k + h]. Values travel in batched get/set calls per FMU with
   preallocated buffers; no name is looked up in the loop.

An FMU that returns error, discard or fatal stops the run: the rows written so
far stay in the results file and :class:`CoSimulationError` carries the FMU's
logged reason.
"""
import tempfile
from ctypes import byref
from dataclasses import dataclass
from pathlib import Path

import numpy as np
from fmpy import calloc, extract, free, read_model_description
from fmpy.fmi1 import FMICallException
from fmpy.fmi2 import (FMU2Slave, fmi2CallbackAllocateMemoryTYPE, fmi2CallbackFreeMemoryTYPE,
                       fmi2CallbackFunctions, fmi2CallbackLoggerTYPE, fmi2Real, fmi2ValueReference)
from fmpy.logging import addLoggerProxy

from .errors import CoSimulationError, SystemDescriptionError
from .results import ResultWriter
from .schedule import plan
from .ssd import SystemDescription, read_system, with_units
from .units import BASE_UNITS, Unit, conversion

_STATUS = ("OK", "WARNING", "DISCARD", "ERROR", "FATAL", "PENDING")
_SETTERS = {"Real": "setReal", "Integer": "setInteger", "Boolean": "setBoolean", "String": "setString"}


@dataclass
class RunResult:
    path: Path          #: the results CSV
    rows: int           #: communication points written (steps + 1)
    columns: tuple      #: recorded variables, ``component.variable``
    step: float         #: communication step [s]


def _plain(path):
    """True where ``path`` becomes a file URI with no escape but %20 (what pythonfmu understands)."""
    return all(c == " " or (c.isascii() and c.isprintable() and c not in "%#?") for c in str(path))


class _Slave:
    """One FMU instance with its model description and its log."""

    def __init__(self, component, files, workdir):
        self.name = component.name
        archive = files.copy_to(component.source, Path(workdir) / f"{component.name}.fmu")
        self.model_description = read_model_description(str(archive))
        self.unzipdir = extract(str(archive), unzipdir=str(Path(workdir) / component.name))
        self.variables = {v.name: v for v in self.model_description.modelVariables}
        self.units = {u.name: u for u in self.model_description.unitDefinitions}
        self.messages = []
        self.fmu = None
        self.fatal = False

    def _log(self, environment, instance, status, category, message):
        self.messages.append((_STATUS[status], message.decode("utf-8", "replace")))

    def instantiate(self):
        if self.model_description.generationTool.startswith("PythonFMU") and not _plain(self.unzipdir):
            # pythonfmu 0.7.0 decodes only %20 in the resource URI; any other escape (non-ASCII,
            # '%', '#') makes it look in a folder that does not exist and crash the host process
            raise CoSimulationError(f"{self.name}: a pythonfmu FMU cannot run from {self.unzipdir!r} (only plain "
                                    f"ASCII paths work; set TMPDIR to such a folder)", component=self.name)
        if self.model_description.coSimulation is None:
            raise SystemDescriptionError(f"component {self.name!r}: the FMU has no co-simulation interface")
        callbacks = fmi2CallbackFunctions()
        callbacks.logger = fmi2CallbackLoggerTYPE(self._log)
        callbacks.allocateMemory = fmi2CallbackAllocateMemoryTYPE(calloc)
        callbacks.freeMemory = fmi2CallbackFreeMemoryTYPE(free)
        addLoggerProxy(byref(callbacks))
        self._callbacks = callbacks  # must outlive the instance
        self.fmu = FMU2Slave(guid=self.model_description.guid, unzipDirectory=self.unzipdir,
                             modelIdentifier=self.model_description.coSimulation.modelIdentifier,
                             instanceName=self.name)
        # loggingOn: pythonfmu FMUs pass their reasons to the log only with it
        try:
            self.fmu.instantiate(callbacks=callbacks, loggingOn=True)
        except Exception as error:  # fmpy raises a bare Exception when fmi2Instantiate returns NULL
            self.fmu = None
            raise CoSimulationError(f"{self.name}: {error}: {self.reasons()}", component=self.name) from None

    def reasons(self):
        logged = [f"[{status}] {text}" for status, text in self.messages if status != "OK"]
        return "; ".join(logged[-5:]) or "no message logged"

    def release(self):
        if self.fmu is None or self.fatal:
            return  # after fmi2Fatal no further call is allowed
        try:
            self.fmu.terminate()
        except FMICallException:
            pass  # an instance that failed may refuse to terminate; it is freed all the same
        self.fmu.freeInstance()

    def unit(self, name):
        u = self.units[name]
        b = u.baseUnit
        exponents = tuple(int(getattr(b, k, 0) or 0) for k in BASE_UNITS) if b is not None else (0,) * 8
        return Unit(name, exponents, float(b.factor) if b is not None else 1.0,
                    float(b.offset) if b is not None else 0.0)


def _check_connectors(system, slaves):
    """Check every connector against its FMU; return the connections with all units known."""
    for component in system.components.values():
        slave = slaves[component.name]
        for c in component.connectors.values():
            v = slave.variables.get(c.name)
            if v is None:
                raise SystemDescriptionError(f"{c.where}: the FMU {component.source} has no variable {c.name!r}")
            if v.causality != c.kind or v.type != c.type:
                raise SystemDescriptionError(f"{c.where}: declared {c.kind} {c.type}, the FMU has "
                                             f"{v.causality} {v.type}")
            if c.unit is not None and v.unit is not None and c.unit != v.unit:
                raise SystemDescriptionError(f"{c.where}: unit {c.unit!r}, the FMU's variable has {v.unit!r}")
    connections = []
    for connection in system.connections:
        if system.components[connection.start[0]].connectors[connection.start[1]].type != "Real":
            raise SystemDescriptionError(f"{connection.where}: only Real connections are supported")
        if connection.factor is None:  # SSP: a connector without a unit has its FMU variable's unit
            connection = with_units(connection, *(_unit(system, slaves, *end) for end in (connection.start,
                                                                                         connection.end)))
        connections.append(connection)
    return connections


def _unit(system, slaves, component, connector):
    name = system.components[component].connectors[connector].unit or slaves[component].variables[connector].unit
    if name is None:
        return Unit("", (0,) * len(BASE_UNITS))  # no unit on either side of the FMU: dimensionless
    return system.units[name] if name in system.units else slaves[component].unit(name)


def _checked_value(slave, name, kind, value, unit, where):
    """(setter, value reference, value) for a parameter value; refuses what the FMU cannot take."""
    v = slave.variables.get(name)
    if v is None or v.causality not in ("parameter", "input") or v.variability == "constant":
        raise SystemDescriptionError(f"{where}: the FMU of {slave.name!r} has no parameter or input {name!r}")
    if kind is None:  # an override: typed by the variable
        if v.type == "Integer" and not float(value).is_integer():
            raise SystemDescriptionError(f"{where}: {value!r} is not an Integer")
        value = {"Real": float, "Integer": int, "Boolean": bool, "String": str}[v.type](value)
    elif v.type != kind:
        raise SystemDescriptionError(f"{where}: a {kind} value for the {v.type} variable {name!r}")
    if unit is not None and v.unit is not None and unit.name != v.unit:
        convert = conversion(unit, slave.unit(v.unit))
        if convert is None:
            raise SystemDescriptionError(f"{where}: unit {unit.name!r} cannot convert to the variable's {v.unit!r}")
        value = convert[0] * value + convert[1]
    return _SETTERS[v.type], v.valueReference, value


def _parameter_values(system, slaves, overrides):
    """[(slave, setter, vr, value)]: bindings in SSD order, then ``overrides`` {"component.name": value}."""
    values = []
    for component in system.components.values():
        slave = slaves[component.name]
        for p in component.parameters:
            values.append((slave, *_checked_value(slave, p.name, p.type, p.value, p.unit, p.where)))
    for key, value in (overrides or {}).items():
        component, _, name = key.partition(".")
        if component not in slaves:
            raise SystemDescriptionError(f"parameter override {key!r}: no component {component!r}")
        values.append((slaves[component],
                       *_checked_value(slaves[component], name, None, value, None, f"parameter override {key!r}")))
    return values


class _Transfers:
    """The compiled propagation: ``values`` holds every output; gets fill it, sets read it."""

    def __init__(self, batches, slaves, connections):
        self.columns = []
        index = {}
        for batch in batches:
            if batch.kind == "get":
                for name in batch.variables:
                    index[(batch.component, name)] = len(self.columns)
                    self.columns.append(f"{batch.component}.{name}")
        self.values = np.zeros(len(self.columns))
        source = {c.end: c for c in connections}
        self.steps = []
        for batch in batches:
            slave = slaves[batch.component]
            n = len(batch.variables)
            vrs = (fmi2ValueReference * n)(*(slave.variables[v].valueReference for v in batch.variables))
            buffer = (fmi2Real * n)()
            view = np.ctypeslib.as_array(buffer)
            if batch.kind == "get":
                targets = np.array([index[(batch.component, v)] for v in batch.variables])
                self.steps.append(self._getter(slave, vrs, n, buffer, view, targets))
            else:
                feeds = [source[(batch.component, v)] for v in batch.variables]
                sources = np.array([index[c.start] for c in feeds])
                factor = np.array([c.factor for c in feeds])
                offset = np.array([c.offset for c in feeds])
                self.steps.append(self._setter(slave, vrs, n, buffer, view, sources, factor, offset))

    def _getter(self, slave, vrs, n, buffer, view, targets):
        values = self.values

        def get():
            slave.fmu.fmi2GetReal(slave.fmu.component, vrs, n, buffer)
            values[targets] = view
        return slave, get

    def _setter(self, slave, vrs, n, buffer, view, sources, factor, offset):
        values = self.values

        def set_():
            np.multiply(values[sources], factor, out=view)
            np.add(view, offset, out=view)
            slave.fmu.fmi2SetReal(slave.fmu.component, vrs, n, buffer)
        return slave, set_

    def propagate(self, time):
        for slave, transfer in self.steps:
            _call(slave, transfer, time)


def _call(slave, function, time, *args):
    try:
        return function(*args)
    except FMICallException as error:
        slave.fatal = error.status == 4
        raise CoSimulationError(f"{slave.name} at t = {time!r} s: {error}: {slave.reasons()}",
                                time, slave.name) from None


def run(system, out, stop_time=None, step=None, algorithm="gauss-seidel", parameters=None, progress=None):
    """Run ``system`` (a .ssp, an .ssd or its folder, or a SystemDescription); write ``out`` (CSV).

    ``stop_time`` and ``step`` [s] default to the SSD's DefaultExperiment and
    its osp:FixedStepAlgorithm baseStepSize; ``parameters`` overrides parameter
    values by ``"component.variable"``; ``progress(k, steps)`` is called as it goes.
    """
    if not isinstance(system, SystemDescription):
        system = read_system(system)
    stop = system.stop_time if stop_time is None else stop_time
    h = system.step_size if step is None else step
    if stop is None or h is None:
        raise SystemDescriptionError(f"{system.files.label}: no stop time or step size given, none in the SSD")
    if not (h > 0 and stop > system.start_time):
        raise SystemDescriptionError(f"step = {h!r} s must be > 0 and stop time {stop!r} s after the start")
    t0 = system.start_time
    steps = round((stop - t0) / h)
    if abs(steps * h - (stop - t0)) > 1e-9 * h * max(steps, 1):
        raise SystemDescriptionError(f"stop time {stop!r} s is not a whole number of {h!r} s steps after "
                                     f"{t0!r} s")
    with tempfile.TemporaryDirectory(prefix="cosim_") as workdir:
        slaves = {name: _Slave(c, system.files, workdir) for name, c in system.components.items()}
        connections = _check_connectors(system, slaves)
        parameter_values = _parameter_values(system, slaves, parameters)
        batches = plan(list(slaves), {n: s.model_description for n, s in slaves.items()}, connections, algorithm)
        try:
            for slave in slaves.values():
                slave.instantiate()
                _call(slave, slave.fmu.setupExperiment, t0, None, t0, stop)
            for slave, setter, vr, value in parameter_values:
                _call(slave, getattr(slave.fmu, setter), t0, [vr], [value])
            transfers = _Transfers(batches, slaves, connections)
            for slave in slaves.values():
                _call(slave, slave.fmu.enterInitializationMode, t0)
            transfers.propagate(t0)
            for slave in slaves.values():
                _call(slave, slave.fmu.exitInitializationMode, t0)
            with ResultWriter(out, transfers.columns) as writer:
                for k in range(steps + 1):
                    t = t0 + k * h  # time from the step count
                    transfers.propagate(t)
                    writer.write(t, transfers.values.tolist())
                    if progress is not None:
                        progress(k, steps)
                    if k == steps:
                        break
                    for slave in slaves.values():
                        _call(slave, slave.fmu.doStep, t, t, h)
        finally:
            for slave in slaves.values():
                slave.release()
    return RunResult(Path(out), steps + 1, tuple(transfers.columns), h)
