"""The pythonfmu slave every project FMU is: variables from its table, fast transfers, FMI 2.0's call sequence.

A subclass sets ``TABLE`` (its variable table) and implements the hooks
``initialize`` (build the model core from ``self.parameters``), ``refresh``
(bring ``self.outputs`` up to date), ``step`` (advance the core), and
``core_state``/``set_core_state``. Everything FMI lives here:

* **Registration.** Every row of the table becomes a pythonfmu variable
  with its causality, variability and description; value references are the
  rows' positions. Parameters live in ``self.parameters`` (by name), inputs
  in ``self.inputs`` and outputs in ``self.outputs`` (lists in table order,
  never rebound, so compiled transfers keep pointing at them).
* **Transfers.** ``get_real``/``set_real`` compile each distinct list of
  value references once into a function over those lists; a transfer then
  costs one dictionary lookup and a list comprehension, not pythonfmu's
  per-variable type checks and getter calls.
* **Calling sequence** (FMI 2.0, section 4.2.4). pythonfmu 0.7.0 can report
  only three statuses from Python: OK, fmi2Discard (``do_step`` returns
  False) and fmi2Fatal (any exception, after which the instance must not be
  used, not even freed). So a call the standard forbids in the current state
  (a fixed parameter set after initialization, an output set, doStep before
  initialization, ...) is refused: nothing changes, the reason is logged at
  error level and written to standard error, and the next ``fmi2DoStep``
  returns fmi2Discard quoting it. Raised (fmi2Fatal), with the reason
  logged: invalid parameters at initialization (non-finite ones in every FMU),
  since the FMU cannot run with them, and a read of a value reference that
  does not exist, which has no value to return.
"""
import _ctypes
import atexit
import ctypes
import logging
import math
import os
import sys
import threading
from pathlib import Path

from pythonfmu import Fmi2Causality, Fmi2Slave, Fmi2Variability, Integer, Real
from pythonfmu.enums import Fmi2Status

from .table import rows

#: every FMU's refusals and warnings, beside the FMI logger (one name for every FMU: a channel, not a module)
REASONS = logging.getLogger("hypersonic_cosim.fmu")
INSTANTIATED, INITIALIZATION, STEP_COMPLETE, STEP_FAILED, TERMINATED = (
    "instantiated", "initialization mode", "step complete", "step failed", "terminated")
_KINDS = {"Real": Real, "Integer": Integer}
_CAUSALITY = {c: getattr(Fmi2Causality, c) for c in ("parameter", "calculatedParameter", "input", "output")}
_VARIABILITY = {v: getattr(Fmi2Variability, v) for v in ("fixed", "tunable", "discrete", "continuous")}
#: states in which FMI 2.0 co-simulation allows setting a variable, by causality and variability
_SETTABLE = {("parameter", "fixed"): (INSTANTIATED, INITIALIZATION),
             ("parameter", "tunable"): (INSTANTIATED, INITIALIZATION, STEP_COMPLETE),
             ("input", "continuous"): (INSTANTIATED, INITIALIZATION, STEP_COMPLETE),
             ("input", "discrete"): (INSTANTIATED, INITIALIZATION, STEP_COMPLETE)}


def hold_script_globals(namespace):
    """Give the FMU's pythonfmu script one more reference to its globals; call once at its top level.

    pythonfmu 0.7.0's ``findClass`` (run by every fmi2Instantiate) executes the
    script's source again in the module's globals and then ``Py_DECREF``s that
    dictionary, which it only borrowed: one reference lost per instance. A script
    whose functions hold its globals survives that for a while; a script that
    defines nothing (an exported controller's two lines) has its globals freed
    under it at the second instance, and the host crashes. The call below runs
    once per execution of the script's top level, so it gives back exactly what
    each ``findClass`` takes (and one harmless extra at the first import).
    """
    ctypes.pythonapi.Py_IncRef(ctypes.py_object(namespace))


#: the libraries whose pythonfmu exit fault this process guards against: {path: finalizePythonInterpreter's address}
_LIBRARIES = {}


def _finalize_at_exit():
    """pythonfmu 0.7.0's exit fault, guarded in any Python host (fmpy, its CLI, a container FMU run by fmpy).

    A pythonfmu library still mapped at exit runs a destructor that resets the static
    ``shared_ptr<PyState>`` the C++ exit handlers already destroyed: a read, and sometimes a
    second free, of freed memory (valgrind; "corrupted double-linked list", exit -6, after a run
    had written its results). Python's atexit runs before the C exit handlers, so calling the
    library's own ``finalizePythonInterpreter`` here leaves nothing for that destructor to free.
    Only in a Python host: where pythonfmu started Python itself (a C++ host), the interpreter's
    main thread is pythonfmu's worker, not the process's, and its exit path is pythonfmu's own.
    """
    if threading.main_thread().native_id != os.getpid():
        return
    for path, address in _LIBRARIES.items():
        try:
            handle = _ctypes.dlopen(path, os.RTLD_NOLOAD | os.RTLD_LAZY)  # only if still mapped: never reload
        except OSError:
            continue
        ctypes.CFUNCTYPE(None)(address)()
        _ctypes.dlclose(handle)


def _guard_library(resources, model_identifier):
    """Remember this FMU's own library for :func:`_finalize_at_exit`, without holding it loaded."""
    if not (sys.platform.startswith("linux") and resources):
        return
    path = str(Path(resources).parent / "binaries" / "linux64" / f"{model_identifier}.so")
    if path in _LIBRARIES:
        return
    try:
        handle = _ctypes.dlopen(path, os.RTLD_NOLOAD | os.RTLD_LAZY)
    except OSError:
        return  # not loaded from there (the build step instantiates the class without its library)
    try:
        _LIBRARIES[path] = _ctypes.dlsym(handle, "finalizePythonInterpreter")
    finally:
        _ctypes.dlclose(handle)
    if len(_LIBRARIES) == 1:
        atexit.register(_finalize_at_exit)


class TableSlave(Fmi2Slave):
    """An Fmi2Slave whose variables, start values and transfers come from ``TABLE``."""

    TABLE = ()
    author = "hypersonic-cosim"  #: every project FMU's modelDescription author (pythonfmu reads the class attribute)

    def __init__(self, **kwargs):
        super().__init__(**kwargs)
        _guard_library(self.resources, type(self).__name__)
        table = self.TABLE
        self.mode = INSTANTIATED
        self.refusal = None          # why the next doStep is refused
        self.parameters = {v.name: v.start for v in rows(table, "parameter")}
        self.inputs = [v.start for v in rows(table, "input")]
        self.outputs = [0.0] * len(rows(table, "output"))
        self._slots = []             # by value reference: (row, where, key)
        positions = {c: 0 for c in _CAUSALITY}
        for v in table:
            if v.causality in ("input", "output"):
                key = positions[v.causality]
                positions[v.causality] += 1
            else:
                key = v.name
            vr = len(self._slots)  # value references are table positions, as pythonfmu assigns them
            self._slots.append((v, v.causality, key))
            self.register_variable(_KINDS[v.type](
                v.name, causality=_CAUSALITY[v.causality], variability=_VARIABILITY[v.fmi_variability],
                description=v.description, getter=lambda vr=vr: self._value(vr)))
        self._real_reads = {}
        self._real_writes = {}

    # -- hooks ----------------------------------------------------------------
    def initialize(self):
        """Build the model core from ``self.parameters``; raise with the reason if they are invalid."""

    def refresh(self):
        """Bring ``self.outputs`` up to date with the inputs and the core's state."""

    def step(self, current_time, step_size):
        """Advance the core over the step; return False (after ``self.report``) to refuse it."""
        return True

    def inputs_changed(self):
        """Called after inputs were set."""

    def parameters_changed(self):
        """Called after parameters were set (before initialization)."""

    def calculated(self, name):
        """The value of the calculated parameter ``name``."""
        raise KeyError(name)

    def core_state(self):
        """The core's internal state as fresh JSON-ready data."""
        return None

    def set_core_state(self, state):
        """Restore what :meth:`core_state` returned."""

    # -- reporting --------------------------------------------------------------
    def report(self, message):
        """Log ``message`` at error level to the FMI logger and to Python's logger :data:`REASONS`.

        pythonfmu passes log messages to the host only while debug logging is on;
        :data:`REASONS`, unconfigured, writes to standard error (Python's last-resort
        handler), where a user sees them whatever the host's settings; a host that
        receives them through FMI (our master) silences it. FMI 2.0 loggers take
        printf formats, so '%' is escaped.
        """
        self.log(message.replace("%", "%%"), Fmi2Status.error)
        REASONS.error("%s: %s", self.instance_name, message)

    def warn(self, message):
        """Log ``message`` at warning level (and to :data:`REASONS`): the call goes on."""
        self.log(message.replace("%", "%%"), Fmi2Status.warning)
        REASONS.warning("%s: warning: %s", self.instance_name, message)

    def refuse(self, message):
        """Refuse a call that pythonfmu cannot fail: log why; the next doStep returns fmi2Discard."""
        self.report(message)
        if self.refusal is None:
            self.refusal = message

    # -- values -----------------------------------------------------------------
    def _value(self, vr):
        row, where, key = self._slots[vr]
        if where == "parameter":
            return self.parameters[key]
        if where == "calculatedParameter":
            return self.calculated(key)
        if where == "input":
            return self.inputs[key]
        self.refresh()
        return self.outputs[key]

    def _slot(self, vr, kind, call):
        if not (isinstance(vr, int) and 0 <= vr < len(self._slots)):
            return None, f"{call}: value reference {vr!r} does not exist"
        row = self._slots[vr][0]
        if row.type != kind:
            return None, f"{call}: value reference {vr} is {row.name!r}, a {row.type}, not a {kind}"
        return self._slots[vr], None

    def _compile_read(self, vrs, kind, call):
        slots = []
        for vr in vrs:
            slot, problem = self._slot(vr, kind, call)
            if problem is not None:
                return lambda: self._failed_read(problem, len(vrs))
            slots.append(slot)
        if all(where == "output" for _, where, _ in slots):
            outputs, positions, refresh = self.outputs, tuple(key for _, _, key in slots), self.refresh
            start, stop = positions[0], positions[0] + len(positions)
            if positions == tuple(range(start, stop)):  # a block of outputs in table order: one slice
                def read():
                    refresh()
                    return outputs[start:stop]
            else:
                def read():
                    refresh()
                    return [outputs[i] for i in positions]
            return read
        numbers = tuple(vrs)
        cast = float if kind == "Real" else int
        return lambda: [cast(self._value(vr)) for vr in numbers]

    def _failed_read(self, problem, count):
        # no value to return: a NaN with status OK would be a silent NaN, so this raises (fmi2Fatal)
        self.report(problem)
        raise ValueError(problem)

    def _compile_write(self, vrs, kind, call):
        slots = []
        for vr in vrs:
            slot, problem = self._slot(vr, kind, call)
            if problem is not None:
                return lambda values: self.refuse(problem)
            row, where, _ = slot
            if (row.causality, row.fmi_variability) not in _SETTABLE:
                return lambda values, row=row: self.refuse(f"{call}: {row.name!r} (causality {row.causality}, "
                                                           f"variability {row.fmi_variability}) cannot be set")
            slots.append(slot)
        allowed = set.intersection(*(set(_SETTABLE[(r.causality, r.fmi_variability)]) for r, _, _ in slots))
        names = ", ".join(r.name for r, _, _ in slots[:3]) + (", ..." if len(slots) > 3 else "")
        positions = tuple(key for _, where, key in slots if where == "input")
        parameters = tuple(key for _, where, key in slots if where == "parameter")
        inputs = self.inputs

        block = positions and positions == tuple(range(positions[0], positions[0] + len(positions)))
        start, stop = (positions[0], positions[0] + len(positions)) if block else (0, 0)

        def write(values):
            if self.mode not in allowed:
                self.refuse(f"{call} of {names} in {self.mode}: not allowed by FMI 2.0 (value not set)")
                return
            if len(positions) == len(values):
                if block:  # a block of inputs in table order: one slice
                    inputs[start:stop] = values
                else:
                    for i, value in zip(positions, values):
                        inputs[i] = value
                self.inputs_changed()
                return
            for (_, where, key), value in zip(slots, values):
                if where == "input":
                    inputs[key] = value
                else:
                    self.parameters[key] = value
            if parameters:
                self.parameters_changed()
            if positions:
                self.inputs_changed()
        return write

    def get_real(self, vrs):
        key = tuple(vrs)  # one compiled function per distinct list of value references
        read = self._real_reads.get(key)
        if read is None:
            read = self._real_reads[key] = self._compile_read(key, "Real", "fmi2GetReal")
        return read()

    def set_real(self, vrs, values):
        key = tuple(vrs)
        write = self._real_writes.get(key)
        if write is None:
            write = self._real_writes[key] = self._compile_write(key, "Real", "fmi2SetReal")
        write(values)

    def get_integer(self, vrs):
        return self._compile_read(tuple(vrs), "Integer", "fmi2GetInteger")()

    def set_integer(self, vrs, values):
        self._compile_write(tuple(vrs), "Integer", "fmi2SetInteger")(values)

    def get_boolean(self, vrs):
        self.refuse("fmi2GetBoolean: this FMU has no Boolean variables")
        return [False] * len(vrs)

    def get_string(self, vrs):
        self.refuse("fmi2GetString: this FMU has no String variables")
        return [""] * len(vrs)

    def set_boolean(self, vrs, values):
        self.refuse("fmi2SetBoolean: this FMU has no Boolean variables")

    def set_string(self, vrs, values):
        self.refuse("fmi2SetString: this FMU has no String variables")

    # -- the calling sequence ------------------------------------------------------
    def _in(self, call, *modes):
        if self.mode in modes:
            return True
        self.refuse(f"{call} in {self.mode}: not allowed by FMI 2.0 (allowed in {' or '.join(modes)})")
        return False

    def setup_experiment(self, start_time, stop_time, tolerance):
        if self._in("fmi2SetupExperiment", INSTANTIATED):
            if not math.isfinite(start_time):
                self.refuse(f"fmi2SetupExperiment: start time {start_time!r} s is not finite")
            else:
                self.start_time = start_time

    def enter_initialization_mode(self):
        if self._in("fmi2EnterInitializationMode", INSTANTIATED):
            self.mode = INITIALIZATION
            self._check_finite_parameters()
            self.initialize()

    def exit_initialization_mode(self):
        if self._in("fmi2ExitInitializationMode", INITIALIZATION):
            self._check_finite_parameters()
            self.initialize()  # parameters may have changed in initialization mode
            self.refresh()
            self.mode = STEP_COMPLETE

    def _check_finite_parameters(self):
        """Every FMU, whatever its core checks: a NaN or infinite parameter cannot initialize (fmi2Fatal)."""
        for name, value in self.parameters.items():
            if isinstance(value, float) and not math.isfinite(value):
                self.report(f"invalid parameters: {name} = {value!r} is not finite")
                raise ValueError(f"{name} = {value!r} is not finite")

    def do_step(self, current_time, step_size):
        if (self.mode != STEP_COMPLETE or self.refusal is not None or not 0.0 < step_size < math.inf
                or not math.isfinite(current_time)):
            return self._refused_step(current_time, step_size)
        if not math.isfinite(sum(self.inputs)) and self._non_finite_input(current_time):
            return False  # one test per step in the usual case (a finite sum overflowing only costs the look)
        if not self.step(current_time, step_size):
            self.mode = STEP_FAILED
            return False
        return True

    def _non_finite_input(self, current_time):
        """Every FMU, whatever its core uses: a NaN or infinite input refuses the step (True, reason logged)."""
        for row, value in zip(rows(self.TABLE, "input"), self.inputs):
            if not math.isfinite(value):
                self.report(f"step at t = {current_time!r} s refused: input {row.name} = {value!r} is not finite")
                self.mode = STEP_FAILED
                return True
        return False

    def _refused_step(self, current_time, step_size):
        """Why this doStep cannot be taken, logged; fmi2Discard."""
        if not self._in("fmi2DoStep", STEP_COMPLETE):
            return False
        if self.refusal is not None:
            self.report(f"step at t = {current_time!r} s refused: {self.refusal}")
        else:
            self.report(f"step at t = {current_time!r} s refused: the communication step {step_size!r} s "
                        f"must be finite and > 0")
        self.mode = STEP_FAILED
        return False

    def terminate(self):
        if self._in("fmi2Terminate", STEP_COMPLETE, STEP_FAILED):
            self.mode = TERMINATED

    # -- FMU state ------------------------------------------------------------------
    def _get_fmu_state(self):
        # the whole internal state as fresh JSON-ready objects (the host keeps the reference)
        return {"mode": self.mode, "refusal": self.refusal, "parameters": dict(self.parameters),
                "inputs": list(self.inputs), "core": self.core_state()}

    def _set_fmu_state(self, state):
        self.parameters.clear()
        self.parameters.update(state["parameters"])
        self.inputs[:] = state["inputs"]
        self.mode, self.refusal = state["mode"], state["refusal"]
        self.set_core_state(state["core"])
