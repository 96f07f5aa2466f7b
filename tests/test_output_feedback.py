"""Output feedback (docs/derivation.md section 12): only V and h measured, their derivatives estimated.

The closed loop in the direct loop and through the FMUs, the derivative inputs
ignored, and the sensor noise of the plant. Figures pinned to what was measured
(README, "Output feedback").
"""

import numpy as np
import pytest

from fmi_support import CONTROLLER_INPUTS, Slave, controller_fmu_inputs
from hypersonic_cosim.closed_loop.direct import controller_inputs, start
from hypersonic_cosim.closed_loop.metrics import CHATTER_LIMIT, of_direct, time_on_limits
from hypersonic_cosim.closed_loop.report import (
    NAVIGATION_MEASUREMENT,
    OUTPUT_FEEDBACK,
    SENSOR_NOISE,
    controller_overrides,
    sensor_overrides,
    with_controller,
)
from hypersonic_cosim.fmu_controller.controller import AdaptiveSlidingController
from hypersonic_cosim.master import simulate_ssp

PIN = 0.05
#: name: (velocity error [ft/s], altitude error [ft], chatter [deg], time limited [s])
MEASURED = {
    "output_feedback": (0.02744, 0.008404, 0.02916, 0.004),
    # the boundary layer kept below the differentiators' bandwidth: white noise on h, 1 ms samples
    "output_feedback_1e-8_ft": (0.09226, 0.02802, 0.03494, 0.003),
    "output_feedback_1e-5_ft": (0.5354, 0.2225, 0.02430, 0.011),
    "output_feedback_paper_law": (0.966, 0.1257, 0.04293, 0.196),
    "noisy": (0.03389, 0.01284, 0.0008998, 0.004),
    # the report's row (make demo): noise and bias on V, h, h_dot, V_dot, h_ddot (fmu_plant.sensors)
    "navigation_grade": (0.05248, 0.04691, 0.02117, 0.004),
    # the same suite, V'' and h''' estimated from V_dot and h_ddot (measurement = 2, Phi 30, k_I 2, layer_gain 12,000,
    # the in-layer feedback of section 18)
    "navigation_measured": (0.1817, 0.1985, 0.03471, 0.059),
}


@pytest.mark.parametrize("name", list(MEASURED))
def test_figures_are_pinned(direct_runs, name):
    f = of_direct(direct_runs[name])
    velocity, altitude, chatter, limited = MEASURED[name]
    print(f"{name}: {f}")
    assert (f["velocity_error"], f["altitude_error"]) == pytest.approx((velocity, altitude), rel=PIN)
    assert f["chatter_deg"] == pytest.approx(chatter, rel=PIN)
    assert f["time_limited_s"] == pytest.approx(limited, rel=PIN, abs=2e-3)


def test_output_feedback_meets_the_spec_without_chatter(direct_runs):
    for name in ("output_feedback", "output_feedback_paper_law", "output_feedback_1e-8_ft", "output_feedback_1e-5_ft"):
        f = of_direct(direct_runs[name])
        assert f["velocity_error"] < 1.0 and f["altitude_error"] < 1.0 and f["chatter_deg"] < CHATTER_LIMIT


def test_with_sensor_noise_output_feedback_leaves_the_models_validity(direct_runs):
    """0.05 ft/s and 0.1 ft per 1 ms sample: differentiating h four times amplifies it past what the loop
    holds (README): the layer the estimates' bandwidth allows is too wide to hold alpha, and the plant refuses
    the step where it passes 10 deg (at 1.019 s with the layer as designed)."""
    result = direct_runs["noisy_output_feedback"]
    assert result["failure"].startswith("at t = 5.264 s: alpha = ")
    assert abs(result["time"][-1] - 5.263) < 1e-9


def test_the_instability_a_fixed_layer_meets_at_1e_8_ft_of_noise(direct_runs):
    """The mode's instability (docs/derivation.md, section 12): with Phi as designed, 1e-8 ft of noise on h
    slows the homogeneous differentiators below the inner loop's gain; the elevator rides its rate limit most of
    the time and the plant refuses the step at 8.1 s. With the layer kept below their bandwidth the same noise
    tracks within the spec (test_figures_are_pinned)."""
    result = direct_runs["output_feedback_fixed_layer_1e-8_ft"]
    assert result["failure"].startswith("at t = 8.101 s: alpha = ")
    shares = time_on_limits(result["time"], result["beta_c"], result["delta_e"])
    assert shares["elevator_rate_limited_late_pct"] > 50.0  # 52.4 %
    assert time_on_limits(*(direct_runs["output_feedback_1e-8_ft"][k] for k in ("time", "beta_c", "delta_e")))[
        "elevator_rate_limited_late_pct"] == 0.0


def test_with_sensor_noise_supplied_derivatives_track_and_the_filters_keep_the_elevator_still(direct_runs):
    """0.05 ft/s and 0.1 ft per 1 ms sample: through the complementary filters (section 12) the elevator moves by
    0.0013 deg a step after 20 s; unfiltered (the paper's law) it rode its 100 deg/s rate limit every step."""
    f = of_direct(direct_runs["noisy"])
    assert f["velocity_error"] < 1.0 and f["altitude_error"] < 1.0
    assert f["chatter_deg"] < 0.05 * CHATTER_LIMIT


@pytest.mark.parametrize("fmu_name", ["AdaptiveSlidingController.fmu", "AdaptiveSlidingControllerNative.fmu"])
@pytest.mark.parametrize("mode, ignored", [
    (OUTPUT_FEEDBACK, {"V_dot", "V_ddot", "h_dot", "h_ddot", "h_dddot"}),  # measurement = 1: every derivative
    (NAVIGATION_MEASUREMENT, {"V_ddot", "h_dddot"})])  # measurement = 2: the highest, estimated from the one below
def test_the_derivative_inputs_are_ignored_in_output_feedback(built_fmus, fmu_name, mode, ignored):
    """Any finite value in the derivative inputs a measurement mode estimates changes nothing; the outputs are
    the Python core's, through either controller FMU."""
    scenario = with_controller(mode)
    _, plant = scenario.plant.start()
    core = AdaptiveSlidingController(scenario.controller)
    start(core, plant)
    velocity, altitude = scenario.reference.commands()
    derivative_inputs = ignored
    names = [v.name for v in CONTROLLER_INPUTS]
    settings = {name.split(".", 1)[1]: value for name, value in controller_overrides(mode).items()}
    with Slave(built_fmus[fmu_name], parameters=settings) as fmu:
        for k in range(300):
            grouped = controller_inputs(plant, k * 1e-3, velocity, altitude)
            inputs = dict(zip(names, controller_fmu_inputs(*grouped, plant.elevator)))
            fmu.set({n: (1e300 if n in derivative_inputs else v) for n, v in inputs.items()})  # any finite value
            if k == 0:
                fmu.initialize()
            signals = core.evaluate(*grouped)
            assert fmu.get(["beta_c", "delta_e", "S_V", "S_h"]) == [*signals.u, *signals.S], k
            fmu.fmu.doStep(k * 1e-3, 1e-3)
            core.advance(signals, 1e-3)
            plant.step(signals.u, 1e-3)
    assert not [m for m in fmu.messages if m[0] in ("ERROR", "WARNING")]


def test_output_feedback_through_the_fmus_equals_the_direct_loop(built_fmus, direct_runs):
    system = next(iter(built_fmus.values())).with_name("HypersonicLoop.ssp")
    data = simulate_ssp(system, parameters=controller_overrides(OUTPUT_FEEDBACK))
    direct = direct_runs["output_feedback"]
    for column, name in (("plant.V", "V"), ("plant.h", "h"), ("controller.delta_e", "delta_e"),
                         ("controller.beta_c", "beta_c")):
        assert np.array_equal(data[column], direct[name]), column


def test_sensor_noise_through_the_fmus_equals_the_direct_loop(built_fmus, direct_runs):
    """The same seeded noise in the plant FMU and in the core: the same run, to the bit (first 2 s)."""
    system = next(iter(built_fmus.values())).with_name("HypersonicLoop.ssp")
    data = simulate_ssp(system, stop_time=2.0, parameters=sensor_overrides())
    direct = direct_runs["noisy"]
    for column, name in (("plant.V", "V"), ("plant.h", "h"), ("controller.delta_e", "delta_e")):
        assert np.array_equal(data[column], direct[name][:len(data)]), column
    noise = data["plant.h_measured"] - data["plant.h"]
    assert noise.std() == pytest.approx(SENSOR_NOISE.noise[1], rel=0.05)
