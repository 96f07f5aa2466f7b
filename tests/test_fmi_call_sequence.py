"""Every FMU a strict FMI 2.0 co-simulation state machine (FMI 2.0, section 4.2.4), within pythonfmu's reach.

pythonfmu 0.7.0 lets Python report only OK, fmi2Discard (``do_step`` returns
False) and fmi2Fatal (an exception). So a call out of sequence that cannot
itself fail (a set, fmi2Terminate) is refused: nothing changes, the reason is
logged at error level, and the next fmi2DoStep returns fmi2Discard quoting it.
A step out of sequence or with a bad step size is a discard at once. What
cannot run at all (non-finite parameters at initialization, a read of a value
reference that does not exist) is fmi2Fatal with the reason logged, tested in a
child process, since no FMI call is allowed after fmi2Fatal.
"""
import math
import subprocess
import sys
from pathlib import Path

import pytest
from fmpy.fmi1 import FMICallException

from fmi_support import Slave

FMUS = ("HypersonicPlant.fmu", "AdaptiveSlidingController.fmu", "ReferenceGenerator.fmu", "MassesController.fmu",
        "CoupledMasses.fmu")
DISCARD, FATAL = 2, 4


@pytest.fixture(params=FMUS)
def fmu_path(request, built_fmus):
    return built_fmus[request.param]


def _first(slave, causality, variability=None):
    return next(v for v in slave.model_description.modelVariables if v.causality == causality and v.type == "Real"
                and (variability is None or v.variability == variability))


def _step(slave, t=0.0, h=1e-3):
    slave.fmu.doStep(currentCommunicationPoint=t, communicationStepSize=h)


def _discarded(slave, *fragments, t=0.0, h=1e-3):
    with pytest.raises(FMICallException) as error:
        _step(slave, t, h)
    assert error.value.status == DISCARD
    for fragment in fragments:
        assert fragment in slave.log_text(), slave.log_text()


def test_a_step_in_initialization_mode_is_discarded(fmu_path):
    with Slave(fmu_path) as slave:
        slave.fmu.enterInitializationMode()
        _discarded(slave, "fmi2DoStep in initialization mode: not allowed by FMI 2.0")
        slave.fmu.exitInitializationMode()
        slave.initialized = True
        _discarded(slave, "refused: fmi2DoStep in initialization mode")  # the instance stays refused


def test_a_step_before_initialization_is_discarded(fmu_path):
    with Slave(fmu_path) as slave:
        _discarded(slave, "fmi2DoStep in instantiated: not allowed by FMI 2.0")


def test_a_fixed_parameter_set_after_initialization_changes_nothing_and_the_next_step_is_discarded(fmu_path):
    with Slave(fmu_path) as slave:
        parameter = _first(slave, "parameter", "fixed")
        slave.initialize()
        before = slave.fmu.getReal([parameter.valueReference])
        slave.fmu.setReal([parameter.valueReference], [before[0] + 1.0])  # OK: pythonfmu cannot fail it
        assert slave.fmu.getReal([parameter.valueReference]) == before
        _discarded(slave, f"fmi2SetReal of {parameter.name} in step complete: not allowed by FMI 2.0 (value not set)")


@pytest.mark.parametrize("h", [-1e-3, 0.0, math.nan, math.inf])
def test_a_step_size_not_finite_and_positive_is_discarded(fmu_path, h):
    with Slave(fmu_path) as slave:
        slave.initialize()
        _discarded(slave, f"the communication step {h!r} s must be finite and > 0", h=h)


def test_terminate_twice_and_a_step_after_terminate_are_refused(fmu_path):
    with Slave(fmu_path) as slave:
        slave.initialize()
        _step(slave)
        slave.fmu.terminate()
        slave.fmu.terminate()  # OK: pythonfmu cannot fail it; refused and logged
        assert "fmi2Terminate in terminated: not allowed by FMI 2.0" in slave.log_text()
        _discarded(slave, "fmi2DoStep in terminated: not allowed by FMI 2.0", t=1e-3)
        slave.initialized = False  # terminated already


def test_an_output_cannot_be_set(fmu_path):
    with Slave(fmu_path) as slave:
        output = _first(slave, "output")
        slave.initialize()
        slave.fmu.setReal([output.valueReference], [1.0])
        _discarded(slave, f"fmi2SetReal: {output.name!r} (causality output, variability continuous) cannot be set")


_CHILD = """
import math, os, sys
from fmi_support import Slave
fmu = Slave(sys.argv[1])
try:
    if sys.argv[2] == "parameter":
        name = sys.argv[3]
        fmu.fmu.setReal([fmu.vr[name]], [float(sys.argv[4])])
        fmu.initialize()
    else:
        fmu.initialize()
        fmu.fmu.getReal([10**6])
    print("ACCEPTED")
except Exception as error:
    print("REFUSED", getattr(error, "status", None))
print(fmu.log_text(), flush=True)
os._exit(0)  # after fmi2Fatal no FMI call is allowed, not even the interpreter's teardown of the instance
"""


def _isolated(fmu_path, *arguments):
    result = subprocess.run([sys.executable, "-c", _CHILD, str(fmu_path), *arguments], capture_output=True, text=True,
                            cwd=Path(__file__).parent, timeout=120)
    assert result.returncode == 0, result.stderr
    return result.stdout


@pytest.mark.parametrize("value, which", [(math.nan, 0), (math.inf, -1), (-math.inf, 1)])
def test_a_non_finite_parameter_is_refused_at_initialization(fmu_path, value, which):
    with Slave(fmu_path) as slave:
        name = [v.name for v in slave.model_description.modelVariables
                if v.causality == "parameter" and v.type == "Real"][which]
    out = _isolated(fmu_path, "parameter", name, repr(value))
    assert out.startswith(f"REFUSED {FATAL}"), out
    assert f"invalid parameters: {name} = {value!r} is not finite" in out


def test_a_read_of_a_value_reference_that_does_not_exist_is_fatal_with_the_reason(fmu_path):
    out = _isolated(fmu_path, "read")
    assert out.startswith(f"REFUSED {FATAL}"), out
    assert "fmi2GetReal: value reference 1000000 does not exist" in out


@pytest.mark.parametrize("name", [f for f in FMUS if f != "ReferenceGenerator.fmu"])  # the reference has no input
@pytest.mark.parametrize("value", [math.nan, math.inf])
def test_a_non_finite_input_is_discarded_naming_it_whatever_the_core_uses(built_fmus, name, value):
    with Slave(built_fmus[name]) as slave:
        inputs = [v for v in slave.model_description.modelVariables if v.causality == "input" and v.type == "Real"]
        slave.initialize()
        for variable in (inputs[0], inputs[-1]):  # the last: an actuator's position the controller reads once
            start = float(variable.start)
            slave.fmu.setReal([variable.valueReference], [value])
            _discarded(slave, f"step at t = 0.0 s refused: input {variable.name} = {value!r} is not finite")
            slave.fmu.setReal([variable.valueReference], [start])
            slave.fmu.reset()
            slave.initialize()


@pytest.mark.parametrize("h", [1e-13, 5e-324])
def test_a_tiny_valid_step_is_taken(fmu_path, h):
    with Slave(fmu_path) as slave:
        slave.initialize()
        _step(slave, h=h)
        _step(slave, t=h)
        assert "refused" not in slave.log_text()
