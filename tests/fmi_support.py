"""Test helpers that drive an FMU through fmpy's FMI 2.0 API and collect its log."""
import shutil
import subprocess
import sys
from ctypes import byref
from pathlib import Path

from fmpy import calloc, extract, free, read_model_description
from fmpy.fmi2 import (
    FMU2Slave,
    fmi2CallbackAllocateMemoryTYPE,
    fmi2CallbackFreeMemoryTYPE,
    fmi2CallbackFunctions,
    fmi2CallbackLoggerTYPE,
)
from fmpy.logging import addLoggerProxy

from hypersonic_cosim.fmu_controller.description import winged_cone
from hypersonic_cosim.fmu_controller.fmi.table import rows
from hypersonic_cosim.fmu_controller.variables import controller_table

#: the winged-cone controller FMU's variable table
CONTROLLER_TABLE = controller_table(winged_cone()).table
CONTROLLER_INPUTS = rows(CONTROLLER_TABLE, "input")
CONTROLLER_OUTPUTS = rows(CONTROLLER_TABLE, "output")

STATUS_NAMES = ("OK", "WARNING", "DISCARD", "ERROR", "FATAL", "PENDING")


class Slave:
    """One instantiated FMU with its log: ``messages`` holds (status name, text)."""

    def __init__(self, fmu_path, instance_name="instance", parameters=None):
        self.model_description = read_model_description(str(fmu_path))
        self.vr = {v.name: v.valueReference for v in self.model_description.modelVariables}
        self.types = {v.name: v.type for v in self.model_description.modelVariables}
        self.messages = []
        # the callbacks must outlive the instance: keep them on self
        self._callbacks = fmi2CallbackFunctions()
        self._callbacks.logger = fmi2CallbackLoggerTYPE(self._log)
        self._callbacks.allocateMemory = fmi2CallbackAllocateMemoryTYPE(calloc)
        self._callbacks.freeMemory = fmi2CallbackFreeMemoryTYPE(free)
        addLoggerProxy(byref(self._callbacks))
        self.unzipdir = extract(str(fmu_path))
        self.fmu = FMU2Slave(guid=self.model_description.guid, unzipDirectory=self.unzipdir,
                             modelIdentifier=self.model_description.coSimulation.modelIdentifier,
                             instanceName=instance_name)
        self.fmu.instantiate(callbacks=self._callbacks, loggingOn=True)
        self.fmu.setupExperiment(startTime=0.0)
        self.set(parameters or {})

    def _log(self, component, instance_name, status, category, message):
        self.messages.append((STATUS_NAMES[status], message.decode("utf-8")))

    def set(self, values):
        for name, value in values.items():
            if self.types[name] == "Integer":
                self.fmu.setInteger([self.vr[name]], [int(value)])
            else:
                self.fmu.setReal([self.vr[name]], [float(value)])

    def get(self, names):
        return self.fmu.getReal([self.vr[n] for n in names])

    def initialize(self):
        self.fmu.enterInitializationMode()
        self.fmu.exitInitializationMode()
        self.initialized = True

    def log_text(self):
        return "\n".join(f"[{status}] {text}" for status, text in self.messages)

    def close(self):
        """Terminate where the FMU allows it, free the instance, remove the unpacked files."""
        if getattr(self, "initialized", False):  # FMI 2.0: terminate only after initialization
            try:
                self.fmu.terminate()
            except Exception:  # an instance that failed may refuse terminate
                pass
        self.fmu.freeInstance()
        shutil.rmtree(self.unzipdir, ignore_errors=True)

    def __enter__(self):
        return self

    def __exit__(self, *exc):
        self.close()


def controller_fmu_inputs(measured, commanded, x, elevator):
    """The controller FMU's inputs, in its table's order, from the core's grouped inputs and the elevator's
    present deflection [rad]."""
    values = dict(zip(("V_d", "V_d_dot", "V_d_ddot", "V_d_dddot"), commanded[0]))
    values.update(zip(("h_d", "h_d_dot", "h_d_ddot", "h_d_dddot", "h_d_ddddot"), commanded[1]))
    values.update(zip(("V", "V_dot", "V_ddot"), measured[0]))
    values.update(zip(("h", "h_dot", "h_ddot", "h_dddot"), measured[1]))
    values.update(zip(("gamma", "alpha", "q", "beta", "beta_dot"), (x[1], x[3], x[4], x[5], x[6])))
    values["delta_e_actual"] = elevator
    return [values[n] for n in [v.name for v in CONTROLLER_INPUTS]]


def loop_inputs(plant, t, velocity, altitude):
    """{input name: value} the controller FMU reads from ``plant`` and the commands at ``t``."""
    from hypersonic_cosim.closed_loop.direct import controller_inputs
    values = controller_fmu_inputs(*controller_inputs(plant, t, velocity, altitude), plant.elevator)
    return dict(zip([v.name for v in CONTROLLER_INPUTS], values))


def controller_fmu_outputs(s):
    return [*s.u, s.errors[0][0], s.errors[1][0], *s.S, s.S_norm, *s.v, *s.f_a, s.mu_a, s.mu_c, float(s.sign),
            s.rho, s.u_bar, float(s.limited)]


_INITIALIZE_CHILD = """
import os, sys
from fmi_support import Slave
fmu = Slave(sys.argv[1], parameters={sys.argv[2]: float(sys.argv[3])})
try:
    fmu.initialize()
except Exception as error:
    print("REFUSED", error)
print(fmu.log_text(), flush=True)
os._exit(0)  # after fmi2Fatal no FMI call is allowed, not even the interpreter's teardown of the instance
"""


def initialize_isolated(fmu_path, name, value):
    """Initialize ``fmu_path`` with parameter ``name`` = ``value`` in a fresh interpreter.

    pythonfmu reports a Python exception at initialization as fmi2Fatal; after that the instance must
    not be used, so the attempt runs in a subprocess that exits at once. Returns the CompletedProcess.
    """
    return subprocess.run([sys.executable, "-c", _INITIALIZE_CHILD, str(fmu_path), name, repr(float(value))],
                          capture_output=True, text=True, cwd=Path(__file__).parent, timeout=120)
