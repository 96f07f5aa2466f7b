"""The plant FMU through fmpy: model description, equality with the core, FMU state, bad input."""
import csv
import math
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest
from fmpy import read_model_description
from fmpy.fmi1 import FMICallException
from fmpy.validation import validate_fmu

from fmi_support import Slave, initialize_isolated
from hypersonic_cosim.fmu_plant.configuration import PlantConfiguration
from hypersonic_cosim.fmu_plant.simulation import PlantSimulation
from hypersonic_cosim.fmu_plant.trim import trim
from hypersonic_cosim.fmu_plant.variables import OUTPUTS, VARIABLES
from hypersonic_cosim.fmu_plant.vehicle import VehicleParameters

OUTPUT_NAMES = [v.name for v in OUTPUTS]
HERE = Path(__file__).resolve().parent


def test_fmpy_validate_reports_no_problems(plant_fmu):
    assert validate_fmu(str(plant_fmu)) == []


def test_model_description_is_complete(plant_fmu):
    md = read_model_description(str(plant_fmu))
    assert md.coSimulation.needsExecutionTool is False
    assert md.coSimulation.canGetAndSetFMUstate and md.coSimulation.canSerializeFMUstate
    units = {u.name for u in md.unitDefinitions}
    for v in md.modelVariables:
        assert v.description, v.name
        if v.type == "Real":
            assert v.unit in units, v.name
    table = {v.name: v for v in VARIABLES}
    assert {v.name for v in md.modelVariables} == set(table)
    # rad carries degrees as display unit, so no separate "alpha in degrees" output is needed
    rad = next(u for u in md.unitDefinitions if u.name == "rad")
    assert [d.name for d in rad.displayUnits] == ["deg"]
    # the plant's outputs do not depend on its inputs within a step: empty lists, not "unknown"
    assert len(md.outputs) == len(OUTPUTS)
    assert all(u.dependencies == [] for u in md.outputs)
    initial = {u.variable.name for u in md.initialUnknowns}
    assert initial == {v.name for v in VARIABLES if v.causality in ("output", "calculatedParameter")}
    mass = next(v for v in md.modelVariables if v.name == "mass")
    assert (mass.unit, mass.min, float(mass.start)) == ("slug", "0.0", 9375.0)


def _core_outputs(plant):
    return [*plant.state, *plant.output_derivatives(), *plant.flight_condition(), plant.elevator, plant.throttle,
            *plant.measured()]


def _elevator_doublet(k):
    return 1e-4 * math.sin(2 * math.pi * k * 1e-3)


def test_fmu_and_core_give_identical_trajectories(plant_fmu):
    point, core = PlantConfiguration().start()
    with Slave(plant_fmu) as fmu:
        fmu.initialize()
        first = fmu.get(OUTPUT_NAMES)
        np.testing.assert_allclose(first, _core_outputs(core), rtol=1e-12, atol=0)
        for k in range(2000):
            inputs = (point.inputs[0] + 0.02, point.inputs[1] + _elevator_doublet(k))
            fmu.set(dict(zip(("beta_c", "delta_e"), inputs)))
            fmu.fmu.doStep(currentCommunicationPoint=k * 1e-3, communicationStepSize=1e-3)
            core.step(inputs, 1e-3)
            if k % 100 == 99:
                np.testing.assert_allclose(fmu.get(OUTPUT_NAMES), _core_outputs(core), rtol=1e-12, atol=0)
        assert abs(fmu.get(["V"])[0] - point.state[0]) > 0.1  # the inputs moved it


def test_parameters_reach_the_core(plant_fmu):
    """Initial offsets, coefficient set and trim condition set before initialization are applied."""
    vehicle = VehicleParameters(coefficient_set="mach15_fit", mass=9000.0)
    point = trim(vehicle, mach=14.0, altitude=105_000.0)
    start = np.add(point.state, [10.0, 0.0, -50.0, 0.001, 0.0, 0.0, 0.0])
    core = PlantSimulation(vehicle, start, elevator=point.inputs[1])
    parameters = dict(coefficient_set=1, mass=9000.0, trim_mach=14.0, trim_altitude=105_000.0,
                      dV0=10.0, dh0=-50.0, dalpha0=0.001)
    with Slave(plant_fmu, parameters=parameters) as fmu:
        fmu.initialize()
        assert fmu.get(["V_trim", "alpha_trim", "beta_trim", "delta_e_trim"]) == pytest.approx(
            [point.state[0], point.state[3], *point.inputs], rel=1e-12)
        np.testing.assert_allclose(fmu.get(OUTPUT_NAMES), _core_outputs(core), rtol=1e-12)


@pytest.mark.parametrize("name", ["HypersonicPlant.fmu", "HypersonicPlantNative.fmu"])
def test_fmu_state_restore_is_bit_identical(built_fmus, name):
    with Slave(built_fmus[name]) as fmu:
        fmu.initialize()
        fmu.set({"delta_e": -0.0068, "beta_c": 0.2})
        for k in range(100):
            fmu.fmu.doStep(k * 1e-3, 1e-3)
        saved = fmu.fmu.getFMUstate()
        serialized = fmu.fmu.serializeFMUstate(saved)

        def run_on():
            fmu.set({"delta_e": -0.0070, "beta_c": 0.3})
            for k in range(100, 150):
                fmu.fmu.doStep(k * 1e-3, 1e-3)
            return fmu.get(OUTPUT_NAMES + ["delta_e", "beta_c"])

        first = run_on()
        fmu.set({"delta_e": 0.01, "beta_c": 0.0})  # disturb the inputs: restore must cover them too
        fmu.fmu.setFMUstate(saved)
        assert fmu.get(["delta_e", "beta_c"]) == [-0.0068, 0.2]
        second = run_on()
        fmu.fmu.setFMUstate(fmu.fmu.deSerializeFMUstate(serialized))
        third = run_on()
        fmu.fmu.freeFMUstate(saved)
    assert first == second == third


def _step_until_refused(fmu, steps, step_size=1e-3):
    """Step until the FMU refuses; returns (the time it refused at, outputs before the refusal)."""
    for k in range(steps):
        before = fmu.get(OUTPUT_NAMES)
        try:
            fmu.fmu.doStep(k * step_size, step_size)
        except FMICallException as error:
            assert "status 2 (discard)" in str(error)
            return k * step_size, before
    raise AssertionError("the FMU never refused a step")


@pytest.mark.parametrize("value", [math.nan, math.inf, -math.inf])
def test_non_finite_input_is_discarded_with_reason(plant_fmu, value):
    with Slave(plant_fmu) as fmu:
        fmu.initialize()
        fmu.fmu.doStep(0.0, 1e-3)
        fmu.set({"beta_c": value})
        at, before = _step_until_refused(fmu, 1)
        assert fmu.get(OUTPUT_NAMES) == before  # nothing lost, nothing NaN
        assert f"input beta_c = {value!r} is not finite" in fmu.log_text()
        assert ("ERROR", f"step at t = 0.0 s refused: input beta_c = {value!r} is not finite") in fmu.messages


def test_alpha_beyond_limit_is_discarded_with_reason(plant_fmu):
    with Slave(plant_fmu, parameters={"alpha_limit": math.radians(3.0)}) as fmu:
        fmu.initialize()
        fmu.set({"delta_e": -0.0069 + 2e-5, "beta_c": 0.23})
        at, before = _step_until_refused(fmu, 20_000)
        assert 1.0 < at < 20.0
        assert fmu.get(OUTPUT_NAMES) == before
        assert abs(before[3]) <= math.radians(3.0)
        assert f"rad is beyond the limit |alpha| <= {math.radians(3.0)!r} rad" in fmu.log_text()


def test_descent_below_ground_is_discarded_with_reason(plant_fmu):
    parameters = {"dh0": -109_900.0, "dgamma0": -math.radians(30), "alpha_limit": math.pi / 2}
    with Slave(plant_fmu, parameters=parameters) as fmu:
        fmu.initialize()
        _step_until_refused(fmu, 1, step_size=0.1)
        assert "ft is below ground (h >= 0)" in fmu.log_text()


@pytest.mark.parametrize("name, value, reason", [
    ("mass", 0.0, "mass = 0.0 must be finite and > 0"),
    ("engine_frequency", -1.0, "engine_frequency = -1.0 must be finite and > 0"),  # NaN: every FMU, at init
    ("engine_damping", math.nan, "engine_damping = nan is not finite"),
    ("coefficient_set", 7, "coefficient_set = 7 is not one of 0..1"),
    ("dV0", -20_000.0, "initial state: V = -4939.715 ft/s must be > 0"),
    ("max_substep", 0.0, "max_substep = 0.0 must be finite and > 0"),
])
def test_invalid_parameters_fail_initialization_with_reason(plant_fmu, name, value, reason):
    result = initialize_isolated(plant_fmu, name, value)
    assert result.returncode == 0, result.stderr
    assert "REFUSED fmi2EnterInitializationMode failed with status 4 (fatal)" in result.stdout
    assert f"[ERROR] invalid parameters: {reason}" in result.stdout
    assert reason in result.stderr  # also on standard error, whatever the host's logging


def test_fmpy_command_line_holds_trim(plant_fmu, tmp_path):
    """The documented command, in a subprocess: the FMU's bundled copy of the core runs."""
    out = tmp_path / "plant.csv"
    fmpy = Path(sys.executable).with_name("fmpy")
    result = subprocess.run([str(fmpy), "simulate", str(plant_fmu), "--stop-time", "10", "--output-file", str(out)],
                            capture_output=True, text=True, timeout=300)
    assert result.returncode == 0, result.stderr
    with out.open() as handle:
        rows = list(csv.DictReader(handle))
    assert float(rows[-1]["time"]) == pytest.approx(10.0)
    point = trim(VehicleParameters())
    for row in (rows[0], rows[-1]):
        assert float(row["V"]) == pytest.approx(point.state[0], abs=1e-9)
        assert float(row["h"]) == pytest.approx(110_000.0, abs=1e-9)
        assert float(row["alpha"]) == pytest.approx(point.state[3], abs=1e-12)


def test_two_instances_do_not_interfere(plant_fmu):
    """Two instances in one process, stepped interleaved, each equal to its own core."""
    vehicles = (VehicleParameters(), VehicleParameters(coefficient_set="mach15_fit"))
    cores = [PlantSimulation(v, trim(v).state) for v in vehicles]
    with Slave(plant_fmu, "a") as a, Slave(plant_fmu, "b", parameters={"coefficient_set": 1}) as b:
        a.initialize()
        b.initialize()
        for k in range(300):
            for fmu, core, throttle in ((a, cores[0], 0.3), (b, cores[1], 0.1)):
                fmu.set({"beta_c": throttle})
                fmu.fmu.doStep(k * 1e-3, 1e-3)
                core.step((throttle, fmu.get(["delta_e"])[0]), 1e-3)
        for fmu, core in ((a, cores[0]), (b, cores[1])):
            np.testing.assert_allclose(fmu.get(OUTPUT_NAMES), _core_outputs(core), rtol=1e-12, atol=0)
