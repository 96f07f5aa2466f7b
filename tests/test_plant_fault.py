"""The elevator fault (fmu_plant.fault): the pitching moment it takes away against docs/plant-model.md's formula,
acting exactly from its time whatever the communication step (against a scipy solve with the event), the trim
the healthy elevator's, FMU states across it, the native plant equal to the pythonfmu one with it, bad values
refused at initialization."""
import math
import re

import numpy as np
import pytest
from fmpy import simulate_fmu
from fmpy.fmi1 import FMICallException
from scipy.integrate import solve_ivp

from fmi_support import Slave, initialize_isolated
from hypersonic_cosim.fmu_plant.configuration import PlantConfiguration
from hypersonic_cosim.fmu_plant.derivatives import outputs
from hypersonic_cosim.fmu_plant.dynamics import rates
from hypersonic_cosim.fmu_plant.errors import InvalidParameterError
from hypersonic_cosim.fmu_plant.fault import ElevatorFault
from hypersonic_cosim.fmu_plant.simulation import PlantSimulation
from hypersonic_cosim.fmu_plant.variables import OUTPUTS, configuration_from

OUTPUT_NAMES = [v.name for v in OUTPUTS]
FMUS = ["HypersonicPlant.fmu", "HypersonicPlantNative.fmu"]

#: the fault of the tests: effectiveness down 70 % from 10.5 ms, within a step of 1 ms, at the end of one of 3.5 ms
FAULT_TIME, FAULT_FACTOR = 0.0105, 0.3  # [s], [-]
FAULT = {"elevator_fault_time": FAULT_TIME, "elevator_fault_factor": FAULT_FACTOR}


def test_the_fault_takes_the_elevators_moment_of_docs_plant_model():
    """q' at the same state and input, before and after the fault: the difference is qbar S c (f - 1) c_e
    (delta_e - alpha) / I_yy with docs/plant-model.md's constants and atmosphere, written out here."""
    point, _ = PlantConfiguration().start()
    x, (beta_c, delta_e) = point.state, point.inputs
    fault = ElevatorFault(1.0, FAULT_FACTOR)
    h = 1e-6  # [s]: (q(h) - q(0)) / h = q' + h q'' / 2, q'' of order q' / (1 s) here
    slopes = []
    for time in (0.0, 1.0):  # the simulation's time before the fault, and at it
        sim = PlantSimulation(PlantConfiguration().vehicle, x, elevator=delta_e, fault=fault, time=time)
        sim.step((beta_c, delta_e), h)
        slopes.append((sim.state[4] - x[4]) / h)
    V, altitude, alpha = x[0], x[2], x[3]
    qbar = 0.5 * 0.00238 * math.exp(-altitude / 24_000.0) * V**2  # [lbf/ft^2]
    expected = qbar * 3603.0 * 80.0 * (FAULT_FACTOR - 1.0) * 0.0292 * (delta_e - alpha) / 7.0e6  # [rad/s^2]
    assert abs(slopes[0]) < 1e-8  # trimmed: no pitch acceleration before the fault
    assert slopes[1] - slopes[0] == pytest.approx(expected, rel=1e-5)
    assert abs(expected) > 0.05  # [rad/s^2]: the trim's elevator holds a moment the fault takes 70 % of


def test_the_trim_and_the_outputs_are_the_healthy_elevators():
    """The vehicle is trimmed before the fault (nominal c_e) even for a fault from the start; the outputs up to
    h''' do not depend on c_e (the moment enters V''' and h'''' first), so they are the same with the fault."""
    healthy, faulty = PlantConfiguration(), PlantConfiguration(fault=ElevatorFault(0.0, FAULT_FACTOR))
    (point, sim), (faulty_point, faulty_sim) = healthy.start(), faulty.start()
    assert faulty_point == point
    x = (*point.state[:3], point.state[3] + 0.01, 0.02, *point.state[5:])
    assert outputs(x, faulty_sim.faulty_params) == outputs(x, sim.params)
    assert faulty_sim.faulty_params.elevator_effectiveness == FAULT_FACTOR * 0.0292
    # from the start the faulty vehicle leaves its trim nose up: less of the trim elevator's nose-down moment
    faulty_sim.step(point.inputs, 1e-3)
    sim.step(point.inputs, 1e-3)
    assert faulty_sim.state[4] > 5e-5 and abs(sim.state[4]) < 1e-11


def test_a_factor_of_one_is_no_fault_to_the_bit():
    """A factor of 1 cuts no step: a run is the unfaulted run's, bit for bit, wherever its time is."""
    runs = []
    for fault in (ElevatorFault(), ElevatorFault(0.0105, 1.0)):
        point, sim = PlantConfiguration(fault=fault).start()
        for k in range(30):
            sim.step((point.inputs[0] + 0.01, point.inputs[1] + 1e-4 * math.sin(k)), 1e-3)
        runs.append(sim.state)
    assert runs[0] == runs[1]


def _core_run(step, stop):
    point, sim = configuration_from(FAULT).start()
    for _ in range(round(stop / step)):
        sim.step(point.inputs, step)
    return np.array(sim.state), sim.time


def _reference(stop):
    """DOP853 at rtol 1e-13, stopped at the fault and restarted with the faulty elevator (the event)."""
    point, sim = configuration_from(FAULT).start()
    before = solve_ivp(lambda t, x: rates(x, point.inputs, sim.params), (0.0, FAULT_TIME), point.state,
                       method="DOP853", rtol=1e-13, atol=1e-13)
    after = solve_ivp(lambda t, x: rates(x, point.inputs, sim.faulty_params), (FAULT_TIME, stop), before.y[:, -1],
                      method="DOP853", rtol=1e-13, atol=1e-13)
    healthy = solve_ivp(lambda t, x: rates(x, point.inputs, sim.params), (0.0, stop), point.state,
                        method="DOP853", rtol=1e-13, atol=1e-13)
    return after.y[:, -1], healthy.y[:, -1]


#: each state's error, in units of its magnitude, against the reference: measured 7.7e-14 (q, 1 ms), 2e-16 to
#: 7e-16 (V, h, alpha) and 1.0e-10 in gamma (3.7e-8 rad: rounding); the elevator is kept at trim, so its rate
#: limiter (per substep, the one thing that depends on the substeps) is not met
STEP_AGREEMENT = 1e-9


@pytest.mark.parametrize("step", [1e-3, 5e-4, 3.5e-3])
def test_the_fault_acts_from_its_time_whatever_the_communication_step(step):
    stop = 0.049  # [s]: 14 steps of 3.5 ms; the fault within a step of 1 ms and 0.5 ms, at the end of one of 3.5 ms
    reference, healthy = _reference(stop)
    x, time = _core_run(step, stop)
    assert time == pytest.approx(stop, rel=1e-14)
    magnitude = np.where(reference == 0.0, 1.0, np.abs(reference))  # beta_dot stays 0: its units
    error = np.abs(x - reference) / magnitude
    print(f"step {step} s: error per state / its magnitude {error}")
    assert np.all(error <= STEP_AGREEMENT), error
    # the fault moved the vehicle by far more than that: 3.4e-3 rad/s of pitch rate after 38.5 ms
    assert abs(reference[4] - healthy[4]) > 1e-3


@pytest.mark.parametrize("name", FMUS)
def test_fmu_state_across_the_fault_repeats_the_run_bit_for_bit(built_fmus, name):
    with Slave(built_fmus[name], parameters=FAULT) as fmu:
        fmu.initialize()
        inputs = dict(zip(["beta_c", "delta_e"], fmu.get(["beta_trim", "delta_e_trim"])))
        fmu.set(inputs)
        for k in range(5):
            fmu.fmu.doStep(k * 1e-3, 1e-3)
        saved = fmu.fmu.getFMUstate()
        serialized = fmu.fmu.serializeFMUstate(saved)

        def run_on():
            for k in range(5, 30):  # across the fault at 10.5 ms
                fmu.fmu.doStep(k * 1e-3, 1e-3)
            return fmu.get(OUTPUT_NAMES)

        first = run_on()
        fmu.fmu.setFMUstate(saved)
        second = run_on()
        fmu.fmu.setFMUstate(fmu.fmu.deSerializeFMUstate(serialized))
        third = run_on()
        fmu.fmu.freeFMUstate(saved)
    assert first == second == third
    assert first[OUTPUT_NAMES.index("q")] > 1e-3  # [rad/s], nose up: the fault acted after the restore too


@pytest.mark.parametrize("name", FMUS)
def test_the_fmu_counts_its_time_from_the_start_time(built_fmus, name):
    """From fmi2SetupExperiment's start time: a run from 100 s with the fault at 100.0105 s is the run from 0 with
    the fault at 10.5 ms, but for the times' rounding (1e-14 s at 100 s)."""
    runs = []
    for start in (0.0, 100.0):
        with Slave(built_fmus[name], parameters={**FAULT, "elevator_fault_time": start + FAULT_TIME}) as fmu:
            fmu.fmu.setupExperiment(startTime=start)
            fmu.initialize()
            fmu.set(dict(zip(["beta_c", "delta_e"], fmu.get(["beta_trim", "delta_e_trim"]))))
            for k in range(30):
                fmu.fmu.doStep(start + k * 1e-3, 1e-3)
            runs.append(np.array(fmu.get(OUTPUT_NAMES)))
    q = OUTPUT_NAMES.index("q")
    assert runs[0][q] > 1e-3  # [rad/s], nose up: the fault acted
    assert runs[1][q] == pytest.approx(runs[0][q], rel=1e-9)


#: the native plant's Co-Simulation against the pythonfmu plant's, per output in units of its largest magnitude
#: (as test_plant_native's CS_AGREEMENT): measured 3.2e-13 (V_dot, 1 ms steps) and 2.6e-13 (3.5 ms)
FAULT_AGREEMENT = 1e-12


@pytest.mark.parametrize("step", [1e-3, 3.5e-3])
def test_the_native_plant_is_the_pythonfmu_plant_with_the_fault(built_fmus, step):
    with Slave(built_fmus["HypersonicPlantNative.fmu"], parameters=FAULT) as native, \
            Slave(built_fmus["HypersonicPlant.fmu"], parameters=FAULT) as python:
        ours, theirs = [], []
        for fmu in (native, python):
            fmu.initialize()
            beta, delta_e = fmu.get(["beta_trim", "delta_e_trim"])
            for k in range(round(0.2 / step)):
                fmu.set({"beta_c": beta + 0.01, "delta_e": delta_e + 1e-4 * math.sin(2 * math.pi * k * step)})
                fmu.fmu.doStep(k * step, step)
                (ours if fmu is native else theirs).append(fmu.get(OUTPUT_NAMES))
    ours, theirs = np.array(ours), np.array(theirs)
    difference = np.max(np.abs(ours - theirs), axis=0) / np.max(np.abs(theirs), axis=0)
    print(f"largest difference per output / its largest magnitude: {dict(zip(OUTPUT_NAMES, difference))}")
    assert np.all(difference <= FAULT_AGREEMENT), difference
    assert theirs[-1, OUTPUT_NAMES.index("q")] > 0.01  # [rad/s], nose up: with the fault


BAD_VALUES = [
    ("elevator_fault_factor", 1.5, "elevator_fault_factor = 1.5 must be finite and in [0, 1]"),
    ("elevator_fault_factor", -0.1, "elevator_fault_factor = -0.1 must be finite and in [0, 1]"),
    ("elevator_fault_time", -1.0, "elevator_fault_time = -1.0 s must be finite and >= 0"),
]


@pytest.mark.parametrize("name, value, reason", [
    *BAD_VALUES, ("elevator_fault_factor", math.nan, "elevator_fault_factor = nan must be finite and in [0, 1]")])
def test_the_core_refuses_bad_fault_values(name, value, reason):
    with pytest.raises(InvalidParameterError, match=re.escape(reason)):
        configuration_from({name: value}).start()


@pytest.mark.parametrize("name, value, reason", [
    *BAD_VALUES, ("elevator_fault_time", math.nan, "elevator_fault_time = nan is not finite")])  # NaN: every FMU
def test_the_pythonfmu_plant_refuses_bad_fault_values_at_initialization(plant_fmu, name, value, reason):
    result = initialize_isolated(plant_fmu, name, value)
    assert result.returncode == 0, result.stderr
    assert "REFUSED fmi2EnterInitializationMode failed with status 4 (fatal)" in result.stdout
    assert f"[ERROR] invalid parameters: {reason}" in result.stdout


@pytest.mark.parametrize("name, value, reason", [
    *BAD_VALUES, ("elevator_fault_time", math.nan, "elevator_fault_time = nan s must be finite and >= 0")])
def test_the_native_plant_refuses_bad_fault_values_at_initialization(built_fmus, name, value, reason):
    with Slave(built_fmus["HypersonicPlantNative.fmu"], parameters={name: value}) as fmu:
        with pytest.raises(FMICallException, match="status 3"):
            fmu.fmu.enterInitializationMode()
    assert f"[ERROR] fmi2EnterInitializationMode: invalid parameters: {reason}" in fmu.log_text()


def test_the_native_model_exchange_refuses_a_fault(built_fmus):
    """Model Exchange would need a time event at the fault (the layer has none): refused, not integrated over."""
    messages = []
    with pytest.raises(Exception, match="status 3"):
        simulate_fmu(str(built_fmus["HypersonicPlantNative.fmu"]), fmi_type="ModelExchange", stop_time=0.1,
                     start_values=FAULT, logger=lambda *args: messages.append(args[-1].decode()))
    assert any("elevator_fault_factor = 0.3: the native plant's Model Exchange has no elevator fault" in m
               for m in messages), messages


def test_a_campaigns_gain_bound_is_the_faulty_vehicles_from_the_fault_on():
    """lambda_min((B + B^T)/2) along a run held at the trim: the nominal vehicle's before the fault, the faulty
    one's (c_e x 0.3) from its time on, so a faulted run's b_respected judges the elevator it flies with."""
    from hypersonic_cosim.closed_loop.metrics import STATES, gain_bound
    from hypersonic_cosim.fmu_plant.derivatives import input_output_form
    point, _ = PlantConfiguration().start()
    time = np.arange(0.0, 2.0, 0.01)
    column = {"time": time, **{name: np.full(time.size, x) for name, x in zip(STATES, point.state)}}

    def smallest(configuration):
        B = np.array(input_output_form(point.state, configuration.vehicle)[1])
        return np.linalg.eigvalsh((B + B.T) / 2)[0]

    healthy = PlantConfiguration()
    faulty = PlantConfiguration(fault=ElevatorFault(time=1.0, factor=0.3))
    weakened = PlantConfiguration(vehicle=faulty.fault.faulty(healthy.vehicle))
    assert gain_bound(column, healthy, every=1) == smallest(healthy)
    assert gain_bound(column, faulty, every=1) == smallest(weakened) < smallest(healthy) - 20.0  # 653 vs 679
    late = PlantConfiguration(fault=ElevatorFault(time=5.0, factor=0.3))  # after the run: never flown
    assert gain_bound(column, late, every=1) == smallest(healthy)
