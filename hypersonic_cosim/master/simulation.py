"""Run an SSP system of FMI 2.0 co-simulation FMUs at a fixed communication step.

Two forms over one loop:

* :class:`CoSimulation`, the object: built from a system it reads, checks,
  unpacks, instantiates and initializes the FMUs; then :meth:`~CoSimulation.step`,
  :meth:`~CoSimulation.get` and :meth:`~CoSimulation.set` between steps,
  :meth:`~CoSimulation.reset` for another run on the same instances, and
  :meth:`~CoSimulation.close` (or a ``with`` block).
* :func:`simulate_ssp`, the function in fmpy's style: the whole run, returning
  a structured numpy array with a ``time`` field, optionally streaming the rows
  to a file as they are made.

Sequence (FMI 2.0 co-simulation):

1. Read and check the system (:mod:`hypersonic_cosim.master.ssd`); unpack the FMUs into the
   run's own temporary folder and check connectors and parameter values
   against their model descriptions (:mod:`hypersonic_cosim.master.checks`). All of this before
   any FMU is instantiated; a fault is a :class:`SystemDescriptionError`.
2. Instantiate (logging on), setupExperiment, set parameters (bindings, then
   overrides), enterInitializationMode, propagate outputs to inputs in the
   schedule's order (:mod:`hypersonic_cosim.master.schedule`), exitInitializationMode, propagate.
3. A step from t_k: every FMU's doStep over [t_k, t_k + h], then propagate at
   t_k+1 = t_0 + (k + 1) h (time from the step count, never a running sum).
   The steps run in C (:mod:`hypersonic_cosim.master.stepping`), a block of rows at a time:
   the recorders get each block as it is made.

No global state: a run is a function of the system, its parameters and the
options, so runs can go to worker processes. An FMU that returns discard,
error or fatal raises :class:`CoSimulationError` quoting the FMU's logged
reason; rows already recorded are kept.
"""
import math
import os
import shutil
import tempfile
from pathlib import Path
from typing import NamedTuple

import numpy as np

from . import formats
from .checks import check_connectors, driven_inputs, parameter_values, split_name, typed_value
from .errors import CoSimulationError, SystemDescriptionError, one_line
from .fmu import FmuInstance
from .results import BLOCK_ROWS, MemoryRecorder, describe, open_writer, select_signals
from .schedule import ALGORITHMS, plan
from .ssd import SystemDescription, read_system
from .transfers import Transfers, signal_names


def _time(value, what):
    """``value`` [s] as a finite float, or a refusal naming ``what``."""
    try:
        number = float(value)
    except (TypeError, ValueError, OverflowError):
        raise SystemDescriptionError(f"{what} = {value!r} is not a number") from None
    if not math.isfinite(number):
        raise SystemDescriptionError(f"{what} = {value!r} s is not finite")
    return number


def _whole_steps(span, step, what):
    """The number of steps ``step`` in ``span``; refused unless it is whole and at least 1."""
    if not math.isfinite(span / step):
        raise SystemDescriptionError(f"{what} = {span!r} s holds no countable number of {step!r} s steps")
    count = round(span / step)
    if count < 1 or abs(count * step - span) > 1e-9 * step * count:
        raise SystemDescriptionError(f"{what} = {span!r} s is not a whole number (>= 1) of {step!r} s steps")
    return count


def unpacked(system, workdir):
    """{name: FmuInstance} of the system's components, copied and unpacked into ``workdir``, none instantiated.

    File names come from the component's index: a component's name is data, never a path.
    """
    instances = {}
    for index, (name, component) in enumerate(system.components.items()):
        archive = system.files.copy_to(component.source, workdir / f"{index}.fmu")
        instances[name] = FmuInstance(name, archive, workdir / str(index), component.source)
    return instances


class CoSimulation:
    """An initialized SSP system, stepped at a fixed communication step.

    Parameters
    ----------
    system : path or SystemDescription
        A .ssp archive, an .ssd file, or a folder holding SystemStructure.ssd.
    step_size : float, optional
        Communication step h [s]; default: the SSD's osp:FixedStepAlgorithm baseStepSize.
    start_time, stop_time : float, optional
        [s]; default: the SSD's DefaultExperiment (start 0). ``stop_time`` is passed
        to the FMUs' setupExperiment and bounds :meth:`step`; None leaves it open.
    parameters : dict, optional
        ``{"component.variable": value}`` overriding parameter (or input start) values,
        in the variable's unit; checked like the SSD's bindings.
    algorithm : str
        "gauss-seidel" (default: every input set from outputs current at t_k) or
        "jacobi" (every output read first: one step of delay through feedthrough).
    initialize : bool
        True (default): instantiate and initialize the FMUs now. False: stop once
        everything is read, unpacked and checked (:attr:`signals` known, no FMU
        loaded), for checks of one's own before :meth:`initialize`.

    Example
    -------
    >>> with CoSimulation("build/HypersonicLoop.ssp") as sim:        # doctest: +SKIP
    ...     while sim.time < 5.0:
    ...         sim.step()
    ...     sim.get("plant.h")
    """

    def __init__(self, system, step_size=None, start_time=None, stop_time=None, parameters=None,
                 algorithm="gauss-seidel", initialize=True):
        if algorithm not in ALGORITHMS:
            raise SystemDescriptionError(f"algorithm {algorithm!r} is not one of {', '.join(ALGORITHMS)}")
        self.system = system if isinstance(system, SystemDescription) else read_system(system)
        self.algorithm = algorithm
        self._set_times(step_size, start_time, stop_time)
        self._workdir = Path(tempfile.mkdtemp(prefix="cosim_"))
        self.instances = {}
        self._state = "loaded"  #: loaded (no FMU instantiated), ready, failed or closed: see _require
        self._failure = ""      #: the failure's message, in the failed state
        try:
            self._load(parameters)
            if initialize:
                self.initialize()
        except BaseException:
            self.close()
            raise

    # -- set-up -------------------------------------------------------------
    def _set_times(self, step_size, start_time, stop_time):
        system = self.system
        h = system.step_size if step_size is None else step_size
        if h is None:
            raise SystemDescriptionError(f"{system.files.label}: no step size given and no osp:FixedStepAlgorithm "
                                         f"baseStepSize in the SSD")
        self.step_size = _time(h, "step size")
        if not self.step_size > 0:
            raise SystemDescriptionError(f"step size = {self.step_size!r} s must be > 0")
        self.start_time = _time(system.start_time if start_time is None else start_time, "start time")
        stop = system.stop_time if stop_time is None else stop_time
        self.stop_time = None if stop is None else _time(stop, "stop time")
        self.steps = None   #: whole steps from start to stop, when a stop time is set
        for t in (self.start_time, self.stop_time):
            if t is not None and t + self.step_size == t:  # the time grid t0 + k h would stand still
                raise SystemDescriptionError(f"step size = {self.step_size!r} s is below the resolution of a double "
                                             f"at t = {t!r} s")
        if self.stop_time is not None:
            self.steps = _whole_steps(self.stop_time - self.start_time, self.step_size,
                                      f"stop time - start time ({self.stop_time!r} - {self.start_time!r})")

    def _load(self, overrides):
        system = self.system
        self.instances = unpacked(system, self._workdir)
        self.connections = check_connectors(system, self.instances)
        self._parameter_values = parameter_values(system, self.instances, overrides)
        batches = plan(list(self.instances), {n: i.model_description for n, i in self.instances.items()},
                       self.connections, self.algorithm,
                       {name for name, component in system.components.items() if component.outputs_independent})
        self._batches = batches
        self.signals = signal_names(batches)  #: ``component.variable`` of every output the loop reads
        self._driven = driven_inputs(self.connections)

    def _require(self, what, *states):
        """Refuse ``what`` unless the object is in one of ``states``: a closed object's instances are freed, and
        the compiled loop would step freed memory (a segmentation fault), a failed one's FMUs are in an error
        state."""
        if self._state in states:
            return
        reason = {"closed": "this CoSimulation is closed (close() or the end of its with block)",
                  "loaded": "this CoSimulation is not initialized: call initialize() first",
                  "failed": f"this CoSimulation failed ({self._failure}): reset() or close() it",
                  "ready": "this CoSimulation is already initialized: reset() it for another run"}[self._state]
        raise CoSimulationError(f"{what}: {reason}")

    def initialize(self):
        """Instantiate (where not yet), set up, set the parameters and initialize every FMU at the start time."""
        self._require("initialize()", "loaded")
        try:
            self._initialize()
        except BaseException as error:
            self._fail(error)
            raise
        self._state = "ready"

    def _fail(self, error):
        self._state, self._failure = "failed", one_line(error) or type(error).__name__

    def _initialize(self):
        t0 = self.start_time
        for instance in self.instances.values():  # every library loaded before any instance is made
            instance.load()
        for instance in self.instances.values():
            if instance.fmu is None:
                instance.instantiate()
            instance.call(t0, instance.fmu.setupExperiment, None, t0, self.stop_time)
        for instance, setter, vr, value in self._parameter_values:
            instance.call(t0, getattr(instance.fmu, setter), [vr], [value])
        self._transfers = Transfers(self._batches, self.instances, self.connections)
        for instance in self.instances.values():
            instance.call(t0, instance.fmu.enterInitializationMode)
        self._transfers.propagate(t0)
        for instance in self.instances.values():
            instance.call(t0, instance.fmu.exitInitializationMode)
            instance.initialized = True
        self._k = 0
        self.time = t0
        self._transfers.propagate(t0)

    # -- stepping -----------------------------------------------------------
    def step(self, count=1):
        """Advance ``count`` communication steps; afterwards every input is set at the new time."""
        self._require("step()", "ready")
        self.advance(count)
        return self.time

    def advance(self, count, recorders=(), every=1, selection=None, progress=None):
        """The loop: ``count`` steps, recording after every ``every``-th and after the last.

        ``recorders`` take ``record(times, rows)``: blocks of up to :data:`BLOCK_ROWS` rows, ``times`` [s]
        and ``rows`` the values of ``selection`` (indices into :attr:`signals`; None: all), arrays that are
        reused for the next block. A block is handed over as soon as it is made, and before a failure is
        raised. ``progress(k, count)`` is called about 200 times. The state before the first step is not
        recorded here.
        """
        self._require("advance()", "ready")
        if self.steps is not None and self._k + count > self.steps:
            raise SystemDescriptionError(f"{count} more steps of {self.step_size!r} s from t = {self.time!r} s pass "
                                         f"the stop time {self.stop_time!r} s")
        loop = self._transfers.loop
        report = max(1, count // 200)
        chunk = min(count, BLOCK_ROWS * every)  # steps per return to Python
        if progress is not None:
            chunk = min(chunk, report)  # progress reported, and Ctrl-C taken, between chunks
        times = np.empty(chunk // every + 1)
        rows = np.empty((len(times), loop.size))
        done = 0
        while done < count:
            made, recorded, failure = loop.advance(self._k, done, min(chunk, count - done), count, self.start_time,
                                                   self.step_size, every, times, rows)
            self._k += made
            done += made
            self.time = self.start_time + self._k * self.step_size
            if recorded:
                block = rows[:recorded] if selection is None else rows[:recorded, selection]
                for recorder in recorders:
                    recorder.record(times[:recorded], block)
            if failure is not None:
                try:
                    self._transfers.fail(*failure)
                except CoSimulationError as error:
                    self._fail(error)
                    raise
            if progress is not None and (done % report == 0 or done == count):
                progress(done, count)
        return self.time

    def record(self, recorders, selection=None):
        """Record the current point (for the start of a run)."""
        self._require("record()", "ready", "failed")
        values = self._transfers.values
        row = values if selection is None else values[selection]
        for recorder in recorders:
            recorder.record(np.array([self.time]), row.reshape(1, -1))

    # -- values -------------------------------------------------------------
    def get(self, name):
        """The current value of ``component.variable`` (any Real variable; outputs from the last propagation)."""
        self._require("get()", "ready", "failed")
        index = self._transfers.index.get(name)
        if index is not None:
            return float(self._transfers.values[index])
        instance, variable = self._variable(name)
        return instance.call(self.time, instance.fmu.getReal, [variable.valueReference])[0]

    def set(self, name, value):
        """Set the Real input ``component.variable`` (not driven by a connection) and propagate again."""
        self._require("set()", "ready")
        instance, variable = self._variable(name)
        driver = self._driven.get((instance.name, variable.name))
        if driver is not None:
            raise SystemDescriptionError(f"{name} is driven by {driver.where.split(': ', 1)[-1]}; "
                                         f"only unconnected inputs can be set")
        if variable.causality != "input" or variable.type != "Real":
            raise SystemDescriptionError(f"{name} (causality {variable.causality}, type {variable.type}): only Real "
                                         f"inputs can be set between steps")
        value = typed_value(value, "Real", name)
        instance.call(self.time, instance.fmu.setReal, [variable.valueReference], [value])
        self._transfers.propagate(self.time)

    def _variable(self, name):
        component, variable = split_name(name, self.instances, repr(name))
        instance = self.instances[component]
        if variable not in instance.variables:
            raise SystemDescriptionError(f"{name!r} is not a variable of the system (component.variable)")
        return instance, instance.variables[variable]

    # -- repeated runs, end ---------------------------------------------------
    def reset(self, parameters=None):
        """Back to the start time on the same instances (fmi2Reset), with new ``parameters`` overrides."""
        self._require("reset()", "ready", "failed", "loaded")
        self._parameter_values = parameter_values(self.system, self.instances, parameters)
        for instance in self.instances.values():
            if instance.fmu is not None:  # instantiated (not so before a first initialize())
                instance.reset()
        self._state = "loaded"
        self.initialize()

    def close(self):
        """Terminate and free every instance, remove the work folder. Idempotent."""
        self._state = "closed"
        for instance in self.instances.values():
            instance.release()
        shutil.rmtree(self._workdir, ignore_errors=True)

    def __enter__(self):
        return self

    def __exit__(self, *exc):
        self.close()


def check_parameters(system, parameter_sets):
    """Check each ``{"component.variable": value}`` of ``parameter_sets`` against the system's FMUs as a run
    would (name, type, unit, range, causality), unpacking them but instantiating none; raises
    :class:`SystemDescriptionError` naming the first value refused."""
    description = system if isinstance(system, SystemDescription) else read_system(system)
    workdir = Path(tempfile.mkdtemp(prefix="cosim_check_"))
    try:
        instances = unpacked(description, workdir)
        for overrides in parameter_sets:
            parameter_values(description, instances, overrides)
    finally:
        shutil.rmtree(workdir, ignore_errors=True)


class Written(NamedTuple):
    """What :func:`simulate_ssp` wrote when it kept nothing in memory."""

    path: Path
    rows: int
    signals: tuple
    start_time: float
    stop_time: float


def _record_every(output_interval, step_size):
    if output_interval is None:
        return 1
    interval = _time(output_interval, "output interval")
    if not interval > 0:
        raise SystemDescriptionError(f"output interval = {interval!r} s must be > 0")
    return _whole_steps(interval, step_size, "output interval")


def _size(count):
    return f"{count / 1e9:.3g} GB" if count >= 1e9 else f"{count / 1e6:.3g} MB"


def _check_room(rows, columns, output_file, output_format, in_memory):
    """Refuse, before any FMU loads, a run whose results cannot fit: in memory (the array is made whole) or
    on the results file's disk (at the format's largest bytes a value), naming the sizes and what to change."""
    advice = "record fewer signals (outputs), a longer output interval or a shorter run"
    if in_memory:
        needed, available = rows * columns * 8, os.sysconf("SC_PAGE_SIZE") * os.sysconf("SC_PHYS_PAGES")
        if needed > available:
            raise SystemDescriptionError(f"the results would take {_size(needed)} of memory ({rows} rows x "
                                         f"{columns} values), more than this machine's {_size(available)}: {advice}")
    if output_file is not None:
        try:
            record = formats.of_path(output_file) if output_format is None else formats.named(output_format)
        except ValueError as error:
            raise SystemDescriptionError(f"output file {str(output_file)!r}: {error}") from None
        needed = rows * columns * record.value_bytes
        free = shutil.disk_usage(Path(output_file).resolve().parent).free
        if needed > free:
            raise SystemDescriptionError(f"the results would take up to {_size(needed)} ({rows} rows x {columns} "
                                         f"values), and {Path(output_file).parent} has {_size(free)} free: {advice}")


def simulate_ssp(system, start_time=None, stop_time=None, step_size=None, output_interval=None, outputs=None,
                 parameters=None, algorithm="gauss-seidel", output_file=None, output_format=None, progress=None,
                 in_memory=True):
    """Simulate an SSP system; returns the structured array of the recorded outputs (``time`` first).

    Parameters
    ----------
    system : path or SystemDescription
        A .ssp archive, an .ssd file, or a folder holding SystemStructure.ssd.
    start_time, stop_time, step_size : float, optional
        [s]; default: the SSD's DefaultExperiment and osp:FixedStepAlgorithm baseStepSize.
    output_interval : float, optional
        [s], a whole multiple of the step; default: every step. The last point is always recorded.
    outputs : list of str, optional
        Names or fnmatch patterns (``"plant.*"``) of the outputs to record; default: all.
    parameters : dict, optional
        ``{"component.variable": value}`` overrides, in the variable's unit.
    algorithm : str
        "gauss-seidel" (default) or "jacobi".
    output_file : path, optional
        Also stream the rows to this file as they are made (.arrows, .csv or .units.csv, or
        ``output_format``), with each signal's unit and description where the format holds them.
    progress : callable, optional
        ``progress(k, steps)``, called about 200 times.
    in_memory : bool
        Keep the rows in memory and return them (rows x (1 + outputs) float64 values);
        False streams to ``output_file`` only, in flat memory, and returns a :class:`Written`.
    """
    if output_file is None and not in_memory:
        raise SystemDescriptionError("in_memory=False needs an output_file")
    with CoSimulation(system, step_size, start_time, stop_time, parameters, algorithm, initialize=False) as sim:
        if sim.steps is None:
            raise SystemDescriptionError(f"{sim.system.files.label}: no stop time given and none in the SSD")
        every = _record_every(output_interval, sim.step_size)
        selection = select_signals(sim.signals, outputs)
        names = [sim.signals[i] for i in selection]
        if len(selection) == len(sim.signals):
            selection = None  # all of them, in order: no gather per row
        rows = 2 + sim.steps // every
        _check_room(rows, len(names) + 1, output_file, output_format, in_memory)
        sim.initialize()  # every option checked: only now is any FMU loaded
        memory = MemoryRecorder(names, rows) if in_memory else None
        recorders = [memory] if in_memory else []
        try:
            if output_file is not None:
                signals = {name: describe(sim._variable(name)[1]) for name in names}  # units from the FMUs
                recorders.append(open_writer(output_file, names, output_format, signals=signals))
            sim.record(recorders, selection)
            sim.advance(sim.steps, recorders, every, selection, progress)
        finally:
            for recorder in recorders:
                recorder.close()
        if in_memory:
            return memory.result()
        return Written(Path(output_file), recorders[0].rows, tuple(names), sim.start_time, sim.stop_time)
