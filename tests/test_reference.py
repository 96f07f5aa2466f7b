"""Reference commands: exact derivatives against scipy's prefilter response, and the FMU against the core."""
import math

import numpy as np
import pytest
from fmpy.validation import validate_fmu
from scipy import signal

from fmi_support import Slave
from hypersonic_cosim.fmu_reference.commands import PrefilteredStep, ReferenceParameters, SinusoidCommand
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


@pytest.mark.parametrize("parameters", [{}, {"altitude_step": 2_000.0, "altitude_step_time": -20.0}],
                         ids=["paper", "climbing"])
def test_reference_fmu_state_restore_then_step(built_fmus, parameters):
    """Restore, then redo the step: how hosts use canGetAndSetFMUstate (outputs and time come back); the climbing
    generator's state is saved 20 s into its climb (a step time before the start), at 1,120 ft of 2,000."""
    with Slave(built_fmus["ReferenceGenerator.fmu"], parameters=parameters) as fmu:
        fmu.initialize()
        for k in range(10):
            fmu.fmu.doStep(k * 1e-3, 1e-3)
        saved = fmu.fmu.getFMUstate()
        at_save = fmu.get(NAMES)
        fmu.fmu.doStep(10e-3, 1e-3)
        first = fmu.get(NAMES)
        assert (first[NAMES.index("h_d")] > 110_500.0) == bool(parameters)
        fmu.fmu.setFMUstate(saved)
        assert fmu.get(NAMES) == at_save
        fmu.fmu.doStep(10e-3, 1e-3)
        assert fmu.get(NAMES) == first
        fmu.fmu.setFMUstate(fmu.fmu.deSerializeFMUstate(fmu.fmu.serializeFMUstate(saved)))
        fmu.fmu.doStep(10e-3, 1e-3)
        assert fmu.get(NAMES) == first
        fmu.fmu.freeFMUstate(saved)


#: a 2,000 ft climb at 1.5 s on the paper's sinusoid, through the default altitude prefilter (0.25 rad/s, order 5)
CLIMB = {"altitude_step": 2_000.0, "altitude_step_time": 1.5}


def _altitude(**parameters):
    return ReferenceParameters(**parameters).commands()[1]


@pytest.mark.parametrize("order", [4, 5, 7])
def test_altitude_step_is_scipys_step_response_and_its_numerical_derivatives(order):
    """h_d - (h_0 + A sin(omega t)) against scipy.signal's step response of w^n / (s + w)^n (1e-9 of the step), and
    h_d' ... h_d'''' against its numerical derivatives (np.gradient, 50 ms apart, from 2 s after the step: the
    gradient is not one across the step, where h_d^(n) jumps) to 1 s before the end: within 1e-3 of each
    derivative's largest magnitude."""
    step, t_step, w = -2_000.0, 1.5, 0.25
    altitude = _altitude(altitude_step=step, altitude_step_time=t_step, altitude_prefilter_order=order)
    sine = SinusoidCommand(110_000.0, 100.0, 0.1 * math.pi, order=4)
    # time since the step [s]: 50 ms apart, a 4th difference of scipy's rounding is 1e-7 ft/s4
    tau = np.arange(0.0, 80.0, 5e-2)
    ours = np.array([altitude.derivatives(t_step + t) for t in tau]) - np.array(
        [sine.derivatives(t_step + t) for t in tau])
    _, response = signal.step(([w**order], np.poly([-w] * order)), T=tau)
    np.testing.assert_allclose(ours[:, 0], step * response, rtol=0.0, atol=1e-9 * abs(step))
    expected, after = step * response, (tau >= 2.0) & (tau <= tau[-1] - 1.0)  # np.gradient is one-sided at the ends
    for k in range(1, 5):
        expected = np.gradient(expected, tau)
        scale = np.max(np.abs(ours[:, k]))
        np.testing.assert_allclose(ours[after, k], expected[after], rtol=0.0, atol=1e-3 * scale)


@pytest.mark.parametrize("order", [4, 5, 7])
def test_altitude_command_derivatives_are_derivatives_of_each_other(order):
    """Central differences of h_d ... h_d''' (1e-4 s apart) are h_d' ... h_d'''' before, at and after the step."""
    altitude = _altitude(**CLIMB, altitude_prefilter_order=order)
    h = 1e-4
    for t in (0.7, 1.6, 3.0, 9.0, 30.0):
        ahead, behind, now = (np.array(altitude.derivatives(t + d)) for d in (h, -h, 0.0))
        scale = np.abs(now[1:]) + np.array([1e2, 1e1, 1.0, 1.0])  # ft/s ... ft/s4: the climb's magnitudes
        np.testing.assert_array_less(np.abs((ahead - behind)[:-1] / (2 * h) - now[1:]), 1e-6 * scale)


def test_altitude_step_starts_at_the_sinusoid_and_ends_at_h_0_plus_the_step():
    """Before and at the step time h_d is the sinusoid's to the bit; 200 s after (50 time constants) h_d is
    h_0 + step + the sinusoid, every derivative the sinusoid's, within 1e-9 ft (and per second)."""
    altitude, sine = _altitude(**CLIMB), SinusoidCommand(110_000.0, 100.0, 0.1 * math.pi, order=4)
    for t in (0.0, 1.0, 1.5):
        assert altitude.derivatives(t) == sine.derivatives(t)
    late = 1.5 + 200.0
    np.testing.assert_allclose(np.array(altitude.derivatives(late)) - sine.derivatives(late),
                               [2_000.0, 0.0, 0.0, 0.0, 0.0], rtol=0.0, atol=1e-9)


def test_a_descent_is_the_mirror_of_the_climb():
    climb, descent = _altitude(**CLIMB, altitude_amplitude=0.0), _altitude(
        altitude_step=-2_000.0, altitude_step_time=1.5, altitude_amplitude=0.0)
    for t in (1.0, 2.0, 10.0, 40.0):
        up, down = climb.derivatives(t), descent.derivatives(t)
        assert [d - 110_000.0 for d in down[:1]] + list(down[1:]) == [-(u - 110_000.0) for u in up[:1]] + [
            -u for u in up[1:]]


def test_altitude_prefilter_order_5_keeps_h_d_ddddot_continuous_order_4_jumps():
    """h_d'''' just after the step: 0 for n = 5 (continuous, ~ A w^5 tau), A w^4 for n = 4 (the jump, bounded)."""
    w, step = 0.25, 2_000.0
    after = 1.5 + 1e-9  # [s]
    assert abs(_altitude(**CLIMB, altitude_amplitude=0.0).derivatives(after)[4]) < 1e-6  # ft/s4, of a 7.8 jump
    assert _altitude(**CLIMB, altitude_amplitude=0.0, altitude_prefilter_order=4).derivatives(after)[4] == \
        pytest.approx(step * w**4, rel=1e-8)


def test_the_default_climb_asks_what_the_reference_docs_say():
    """docs/fmus/reference.md: 2,000 ft through 0.25 rad/s, order 5: at most 97.7 ft/s (0.37 deg of flight path at
    15,060 ft/s), 11.3 ft/s2 (0.35 g), 2.41 ft/s3, 1.03 ft/s4; 99 % of the climb 46.4 s after the step."""
    altitude = _altitude(altitude_step=2_000.0, altitude_amplitude=0.0)
    t = np.arange(0.0, 120.0, 1e-3)
    values = np.array([altitude.derivatives(x) for x in t])
    np.testing.assert_allclose(np.max(np.abs(values[:, 1:]), axis=0), [97.68, 11.28, 2.411, 1.035], rtol=1e-3)
    assert math.degrees(math.asin(97.7 / 15_060.285)) == pytest.approx(0.37, abs=5e-3)
    assert t[np.argmax(values[:, 0] - 110_000.0 >= 0.99 * 2_000.0)] == pytest.approx(46.4, abs=0.05)


def test_with_the_default_parameters_the_altitude_command_is_the_sinusoid_to_the_bit():
    """No altitude step by default: h_d ... h_d'''' are the paper's sinusoid's over its 60 s at 1 ms."""
    altitude, sine = _altitude(), SinusoidCommand(110_000.0, 100.0, 0.1 * math.pi, order=4)
    for t in np.arange(60_001) * 1e-3:
        assert altitude.derivatives(t) == sine.derivatives(t)


@pytest.mark.parametrize("parameters, reason", [
    ({"altitude_step": math.nan}, "altitude_step = nan is not finite"),
    ({"altitude_step_time": math.inf}, "altitude_step_time = inf is not finite"),
    ({"altitude_prefilter_bandwidth": math.nan}, "altitude_prefilter_bandwidth = nan is not finite"),
    ({"altitude_prefilter_bandwidth": 0.0}, "altitude_prefilter_bandwidth = 0.0 must be > 0"),
    ({"altitude_prefilter_bandwidth": -0.25}, "altitude_prefilter_bandwidth = -0.25 must be > 0"),
    ({"altitude_prefilter_order": 3}, r"altitude_prefilter_order = 3 must be >= 4 \(the command's derivatives up to "
                                      r"order 4\)"),
    ({"prefilter_order": 2}, r"prefilter_order = 2 must be >= 3 \(the command's derivatives up to order 3\)"),
])
def test_invalid_altitude_step_parameters_are_refused(parameters, reason):
    with pytest.raises(ValueError, match=f"^{reason}$"):
        ReferenceParameters(**parameters).commands()


@pytest.mark.parametrize("parameters", [{}, CLIMB], ids=["paper", "climb"])
def test_reference_fmu_altitude_is_the_cores_with_and_without_a_climb(built_fmus, parameters):
    """Every output of the pythonfmu FMU at every 10 ms step to 60 s equals ReferenceParameters(...).commands()."""
    velocity, altitude = ReferenceParameters(**parameters).commands()
    with Slave(built_fmus["ReferenceGenerator.fmu"], parameters=parameters) as fmu:
        fmu.initialize()
        for k in range(6_000):
            fmu.fmu.doStep(k * 1e-2, 1e-2)
            t = (k + 1) * 1e-2
            assert fmu.get(NAMES) == [*velocity.derivatives(t), *altitude.derivatives(t)]
        assert fmu.get(["h_d"])[0] > 110_000.0 + (1_900.0 if parameters else -100.0)
