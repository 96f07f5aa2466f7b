"""The plant's sensor suite (fmu_plant.sensors): its generator against splitmix64's published values and the
normal law, each channel's noise, bias, lag and sampling against their definitions, in both plant FMUs
(the same draws bit for bit), saved and restored with the FMU state."""
import math

import numpy as np
import pytest
from fmpy.fmi1 import FMICallException

from fmi_support import Slave
from hypersonic_cosim.fmu_plant.configuration import PlantConfiguration
from hypersonic_cosim.fmu_plant.errors import InvalidParameterError
from hypersonic_cosim.fmu_plant.sensors import (
    CHANNELS,
    NAVIGATION_GRADE,
    STANDARD_GRAVITY,
    Sensors,
    SensorSuite,
    _mix,
    standard_normal,
    stream_start,
)

MEASURED = [f"{c}_measured" for c in CHANNELS]


def _sensors(**per_channel):
    """Sensors with {field: {channel: value}} set, the rest 0."""
    fields = {field: tuple(values.get(c, 0.0) for c in CHANNELS) for field, values in per_channel.items()
              if field != "seed"}
    return Sensors(**fields, seed=per_channel.get("seed", 0))


def test_the_generator_is_splitmix64():
    """splitmix64 from a state of 0 gives 0xE220A8397B1DCDAF, 0x6E789E6AA1B965F4, 0x06C45D188009454F (the
    reference implementation's first outputs, Vigna's splitmix64.c)."""
    gamma = 0x9E3779B97F4A7C15
    outputs = [_mix((k * gamma) & (2**64 - 1)) for k in (1, 2, 3)]
    assert outputs == [0xE220A8397B1DCDAF, 0x6E789E6AA1B965F4, 0x06C45D188009454F]


def test_the_draws_are_standard_normal_and_white():
    from scipy import stats
    counter, draws = stream_start(5, 0), []
    for _ in range(100_000):
        z, counter = standard_normal(counter)
        draws.append(z)
    draws = np.array(draws)
    assert abs(draws.mean()) < 4 / math.sqrt(draws.size) and draws.std() == pytest.approx(1.0, abs=0.01)
    assert stats.kstest(draws, "norm").pvalue > 0.01
    assert abs(np.corrcoef(draws[:-1], draws[1:])[0, 1]) < 0.01
    # the channels' streams of one seed and one channel's of two seeds are uncorrelated
    first = [standard_normal(stream_start(5, k))[0] for k in range(len(CHANNELS))]
    assert len(set(first)) == len(CHANNELS) and standard_normal(stream_start(6, 0))[0] != draws[0]


def _readings(sensors, steps=10_000, dt=1e-3):
    """(true values, readings) of each channel at every point of a run held at the trim."""
    point, plant = PlantConfiguration(sensors=sensors).start()
    _, truth_plant = PlantConfiguration().start()
    readings, truths = [plant.measured()], [truth_plant.measured()]
    inputs = point.inputs
    for _ in range(steps):
        plant.step(inputs, dt)
        truth_plant.step(inputs, dt)
        readings.append(plant.measured())
        truths.append(truth_plant.measured())
    return np.array(truths), np.array(readings)


def test_each_channel_adds_its_noise_and_bias_and_nothing_else():
    noise = dict(zip(CHANNELS, (0.5, 2.0, 0.2, 0.03, 0.05)))
    bias = dict(zip(CHANNELS, (0.1, -1.0, 0.02, 0.003, -0.004)))
    truths, readings = _readings(_sensors(noise=noise, bias=bias, seed=3))
    errors = readings - truths
    for k, channel in enumerate(CHANNELS):
        assert errors[:, k].mean() == pytest.approx(bias[channel], abs=4 * noise[channel] / math.sqrt(len(errors)))
        assert errors[:, k].std() == pytest.approx(noise[channel], rel=0.02), channel
    # one channel's noise does not move another's: V's draws with h's noise off are the same
    _, alone = _readings(_sensors(noise={"V": 0.5}, bias={"V": 0.1}, seed=3), steps=100)
    np.testing.assert_array_equal(alone[:, 0], readings[:101, 0])
    np.testing.assert_array_equal(alone[:, 1:], truths[:101, 1:])
    _, again = _readings(_sensors(noise=noise, bias=bias, seed=3), steps=100)
    np.testing.assert_array_equal(again, readings[:101])
    _, other = _readings(_sensors(noise=noise, bias=bias, seed=4), steps=100)
    assert not np.any(other[1:] == readings[1:101])


def _lag_error(tau, dt, stop=10.0):
    """The largest error of the lag, fed x = sin(t) from 0, against tau y' = x - y from y(0) = 0 solved exactly:
    y = (sin t - tau cos t + tau exp(-t / tau)) / (1 + tau^2)."""
    suite = SensorSuite(_sensors(lag={"V": tau}), 0.0, (0.0,) * 5)
    worst = 0.0
    for k in range(1, round(stop / dt) + 1):
        t = k * dt
        truth = (math.sin(t),) + (0.0,) * 4
        suite.advance(t, dt, truth)
        exact = (math.sin(t) - tau * math.cos(t) + tau * math.exp(-t / tau)) / (1 + tau**2)
        worst = max(worst, abs(suite.read(truth)[0] - exact))
    return worst


def test_the_lag_is_the_first_order_filter_of_the_signal():
    """x is taken linear between points: second order in the step (measured 8.0e-6 at 10 ms, 8.0e-8 at 1 ms)
    and exact to rounding on a ramp, y = x - tau (1 - exp(-t / tau)) (x = 2 t)."""
    coarse, fine = _lag_error(0.3, 0.01), _lag_error(0.3, 0.001)
    assert fine == pytest.approx(8.0e-8, rel=0.1) and coarse / fine == pytest.approx(100.0, rel=0.05)
    suite = SensorSuite(_sensors(lag={"V": 0.3}), 0.0, (0.0,) * 5)
    for k in range(1, 101):
        suite.advance(k * 0.01, 0.01, (2.0 * k * 0.01,) + (0.0,) * 4)
    assert suite.read((0.0,) * 5)[0] == pytest.approx(2.0 - 0.6 * (1 - math.exp(-1.0 / 0.3)), rel=1e-13)


@pytest.mark.parametrize("period, dt, expected", [(0.01, 1e-3, 101), (0.01, 3e-3, 101), (0.01, 0.025, 41),
                                                  (0.0, 2e-3, 501)])
def test_a_channel_samples_at_its_period_and_holds_in_between(period, dt, expected):
    """Over 1 s: a sample at the first point at or after each t0 + n T (n = 0 ... 100: 101 instants), at
    every point when the step is longer than T (40 steps of 25 ms and the start) or T = 0."""
    suite = SensorSuite(_sensors(sample_period={"h": period}), 0.0, (0.0,) * 5)
    held, changes, t, k = 0.0, 1, 0.0, 0
    while t < 1.0 - 1e-12:
        k += 1
        t = k * dt
        truth = (0.0, t, 0.0, 0.0, 0.0)
        suite.advance(t, dt, truth)
        value = suite.read(truth)[1]
        if value != held:
            changes += 1
            assert period == 0.0 or t - value < dt + 1e-12  # the sample is the point's value
        held = value
    assert changes == expected


@pytest.mark.parametrize("field, channel, value, reason", [
    ("noise", "V", -1.0, "V_noise = -1.0 must be finite and >= 0"),
    ("noise", "h", math.inf, "h_noise = inf must be finite and >= 0"),
    ("bias", "V_dot", math.nan, "V_dot_bias = nan must be finite"),
    ("lag", "h_dot", -0.1, "h_dot_lag = -0.1 must be finite and >= 0"),
    ("sample_period", "h_ddot", -1e-3, "h_ddot_sample_period = -0.001 must be finite and >= 0"),
])
def test_invalid_sensors_are_refused_in_both_plants(built_fmus, field, channel, value, reason):
    with pytest.raises(InvalidParameterError) as error:
        PlantConfiguration(sensors=_sensors(**{field: {channel: value}})).start()
    assert str(error.value) == reason
    with Slave(built_fmus["HypersonicPlantNative.fmu"], parameters={f"{channel}_{field}": value}) as fmu:
        with pytest.raises(FMICallException, match="status 3"):
            fmu.fmu.enterInitializationMode()
        assert f"invalid parameters: {reason}" in fmu.log_text()
    with pytest.raises(InvalidParameterError, match=r"noise seed = -1 must be"):
        PlantConfiguration(sensors=Sensors(seed=-1)).start()


NAVIGATION = {**{f"{c}_{field}": getattr(NAVIGATION_GRADE, field)[k] for k, c in enumerate(CHANNELS)
                 for field in ("noise", "bias")},
              "V_lag": 0.02, "h_dot_lag": 0.01, "h_sample_period": 0.01, "V_dot_sample_period": 0.0025,
              "noise_seed": 11}


def _run(fmu, steps, start=0):
    rows = []
    beta, delta_e = fmu.get(["beta_trim", "delta_e_trim"])
    for k in range(start, start + steps):
        fmu.set({"beta_c": beta + 0.02, "delta_e": delta_e + 1e-4 * math.sin(0.01 * k)})
        fmu.fmu.doStep(k * 1e-3, 1e-3)
        rows.append(fmu.get(MEASURED))
    return np.array(rows)


def test_both_plant_fmus_read_the_same_and_restore_their_sensors_with_the_state(built_fmus):
    """The same draws, lags and samples in HypersonicPlant.fmu and HypersonicPlantNative.fmu: V and h bit for bit
    (their true values are the states), h_dot and the accelerations to the rounding their true values differ
    by (3e-15); a state saved and restored repeats the same readings."""
    runs = {}
    for name in ("HypersonicPlant.fmu", "HypersonicPlantNative.fmu"):
        with Slave(built_fmus[name], parameters=NAVIGATION) as fmu:
            fmu.initialize()
            first = _run(fmu, 300)
            state = fmu.fmu.getFMUstate()
            later = _run(fmu, 300, 300)
            fmu.fmu.setFMUstate(state)
            np.testing.assert_array_equal(_run(fmu, 300, 300), later)
            fmu.fmu.freeFMUstate(state)
            runs[name] = np.vstack([first, later])
    python, native = runs["HypersonicPlant.fmu"], runs["HypersonicPlantNative.fmu"]
    np.testing.assert_array_equal(native[:, :2], python[:, :2])
    np.testing.assert_allclose(native[:, 2:], python[:, 2:], rtol=0, atol=1e-13)
    assert np.std(np.diff(python[:, 3])) > 0.01  # the accelerations' noise is there


def test_navigation_grade_levels():
    """The levels docs/field-cases.md states: 1e-3 g and 1e-4 g with g = 9.80665 m/s2."""
    assert STANDARD_GRAVITY == pytest.approx(32.17404856, rel=1e-9)
    assert NAVIGATION_GRADE.noise == pytest.approx((0.5, 2.0, 0.2, 0.03217404856, 0.03217404856))
    assert NAVIGATION_GRADE.bias == pytest.approx((0.0, 0.0, 0.0, 0.003217404856, 0.003217404856))


def test_model_exchange_refuses_a_sensor(built_fmus):
    """The channels lag, sample and draw at communication points, which Model Exchange has none of: refused."""
    from fmpy import simulate_fmu
    messages = []
    with pytest.raises(FMICallException, match="status 3"):
        simulate_fmu(str(built_fmus["HypersonicPlantNative.fmu"]), fmi_type="ModelExchange", stop_time=0.1,
                     start_values={"h_noise": 1.0}, logger=lambda *args: messages.append(args[-1].decode()))
    assert any("the native plant's Model Exchange has no sensor suite" in m for m in messages), messages
