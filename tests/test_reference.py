"""Reference commands: exact derivatives against scipy's prefilter response, and the FMU against the core."""
import math

import numpy as np
import pytest
from fmpy.validation import validate_fmu
from scipy import signal

from fmi_support import Slave
from hypersonic_cosim.fmu_reference.commands import PrefilteredStep, SinusoidCommand
from hypersonic_cosim.fmu_reference.variables import OUTPUTS

NAMES = [v.name for v in OUTPUTS]


@pytest.mark.parametrize("order", [3, 4, 6])
def test_prefiltered_step_matches_scipy_step_response(order):
    """y and each derivative against scipy.signal's response of s^j w^n / (s + w)^n to the step."""
    w, amplitude, t_step = 1.3, 50.0, 0.7
    command = PrefilteredStep(10.0, amplitude, t_step, w, order, order=order)
    tau = np.linspace(0.0, 12.0, 601)  # time since the step
    ours = np.array([command.derivatives(t_step + t) for t in tau])
    denominator = np.poly([-w] * order)
    for j in range(order):  # y^(j) = L^-1[s^j w^n/(s+w)^n * A/s]: step response of s^j w^n/(s+w)^n
        numerator = np.zeros(j + 1)
        numerator[0] = w**order
        _, response = signal.step((numerator, denominator), T=tau)
        expected = (10.0 if j == 0 else 0.0) + amplitude * response
        np.testing.assert_allclose(ours[:, j], expected, rtol=1e-9, atol=1e-9 * amplitude * w**j)
    assert command.derivatives(t_step - 0.1) == (10.0,) + (0.0,) * order


def test_prefiltered_step_derivatives_are_derivatives_of_each_other():
    command = PrefilteredStep(0.0, 50.0, 0.0, 1.0, 4, order=4)
    h = 1e-5
    for t in (0.3, 2.0, 7.5):
        ahead, behind, now = (np.array(command.derivatives(t + d)) for d in (h, -h, 0.0))
        np.testing.assert_allclose((ahead - behind)[:-1] / (2 * h), now[1:], rtol=1e-7, atol=1e-9)


def test_sinusoid_is_the_seeds_altitude_command():
    command = SinusoidCommand(110_000.0, 100.0, 0.1 * math.pi, order=4)
    w = 0.1 * math.pi
    t = 3.3
    expected = (110_000.0 + 100 * math.sin(w * t), 100 * w * math.cos(w * t), -100 * w**2 * math.sin(w * t),
                -100 * w**3 * math.cos(w * t), 100 * w**4 * math.sin(w * t))
    assert command.derivatives(t) == pytest.approx(expected, rel=1e-14, abs=1e-12)


def test_order_beyond_the_filter_is_refused():
    with pytest.raises(ValueError, match="order = 5 must be between 1 and the filter order 4"):
        PrefilteredStep(0.0, 1.0, 0.0, 1.0, 4, order=5)


def test_reference_fmu_validates(built_fmus):
    assert validate_fmu(str(built_fmus["ReferenceGenerator.fmu"])) == []


def test_reference_fmu_equals_the_core_on_and_off_the_grid(built_fmus):
    velocity = PrefilteredStep(15_060.285, 50.0, 0.0, 1.0, 4, order=3)
    altitude = SinusoidCommand(110_000.0, 100.0, 0.1 * math.pi, order=4)
    with Slave(built_fmus["ReferenceGenerator.fmu"]) as fmu:
        fmu.initialize()
        assert fmu.get(NAMES) == [*velocity.derivatives(0.0), *altitude.derivatives(0.0)]
        for k in range(1000):  # on the 1 ms grid: time from the step count
            fmu.fmu.doStep(k * 1e-3, 1e-3)
        assert fmu.get(NAMES) == [*velocity.derivatives(1000 * 1e-3), *altitude.derivatives(1000 * 1e-3)]
        fmu.fmu.doStep(1.0, 0.25)  # off the grid: the master's own times
        assert fmu.get(NAMES) == [*velocity.derivatives(1.25), *altitude.derivatives(1.25)]


def test_reference_fmu_state_restore_then_step(built_fmus):
    """Restore, then redo the step: how hosts use canGetAndSetFMUstate (outputs and time come back)."""
    with Slave(built_fmus["ReferenceGenerator.fmu"]) as fmu:
        fmu.initialize()
        for k in range(10):
            fmu.fmu.doStep(k * 1e-3, 1e-3)
        saved = fmu.fmu.getFMUstate()
        at_save = fmu.get(NAMES)
        fmu.fmu.doStep(10e-3, 1e-3)
        first = fmu.get(NAMES)
        fmu.fmu.setFMUstate(saved)
        assert fmu.get(NAMES) == at_save
        fmu.fmu.doStep(10e-3, 1e-3)
        assert fmu.get(NAMES) == first
        fmu.fmu.setFMUstate(fmu.fmu.deSerializeFMUstate(fmu.fmu.serializeFMUstate(saved)))
        fmu.fmu.doStep(10e-3, 1e-3)
        assert fmu.get(NAMES) == first
        fmu.fmu.freeFMUstate(saved)
