"""The controller FMU through fmpy: model description, closed loop against the core, fmpy CLI, state, bad input."""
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

from fmi_support import (
    CONTROLLER_INPUTS,
    CONTROLLER_OUTPUTS,
    CONTROLLER_TABLE,
    Slave,
    controller_fmu_inputs,
    controller_fmu_outputs,
    initialize_isolated,
    loop_inputs,
)
from hypersonic_cosim.closed_loop.direct import controller_inputs, start
from hypersonic_cosim.closed_loop.scenario import Scenario
from hypersonic_cosim.fmu_controller.controller import AdaptiveSlidingController

INPUT_NAMES = [v.name for v in CONTROLLER_INPUTS]
OUTPUT_NAMES = [v.name for v in CONTROLLER_OUTPUTS]
STEP = 1e-3


def _loop_parts(scenario):
    return scenario.plant.start()[1], scenario.reference.commands()


def test_fmpy_validate_reports_no_problems(built_fmus):
    assert validate_fmu(str(built_fmus["AdaptiveSlidingController.fmu"])) == []


def test_model_description_declares_units_and_feedthrough(built_fmus):
    md = read_model_description(str(built_fmus["AdaptiveSlidingController.fmu"]))
    assert md.coSimulation.needsExecutionTool is False
    assert md.coSimulation.canGetAndSetFMUstate and md.coSimulation.canSerializeFMUstate
    units = {u.name for u in md.unitDefinitions}
    assert all(v.description for v in md.modelVariables)
    assert all(v.unit in units for v in md.modelVariables if v.type == "Real")
    assert {v.name for v in md.modelVariables} == {v.name for v in CONTROLLER_TABLE}
    by_name = {u.variable.name: {d.name for d in u.dependencies} for u in md.outputs}
    # the commands depend on every input within a step; a tracking error only on its own pair
    assert by_name["beta_c"] == by_name["delta_e"] == set(INPUT_NAMES)
    assert by_name["e_V"] == {"V", "V_d"} and by_name["e_h"] == {"h", "h_d"}
    assert by_name["mu_a"] == {"V", "gamma", "h", "alpha", "q", "beta", "beta_dot"}
    assert {u.variable.name for u in md.initialUnknowns} == set(OUTPUT_NAMES)


def test_fmu_in_closed_loop_equals_core(built_fmus):
    """Plant core + controller FMU against plant core + controller core: identical to the bit over 3 s."""
    scenario = Scenario()
    plants, core = [], AdaptiveSlidingController(scenario.controller)
    with Slave(built_fmus["AdaptiveSlidingController.fmu"]) as fmu:
        plant_a, (velocity, altitude) = _loop_parts(scenario)
        plant_b, _ = _loop_parts(scenario)
        start(core, plant_b)
        fmu.set(loop_inputs(plant_a, 0.0, velocity, altitude))
        fmu.initialize()
        for k in range(3000):
            t = k * STEP
            fmu.set(loop_inputs(plant_a, t, velocity, altitude))
            ours = fmu.get(OUTPUT_NAMES)  # the outputs after setting inputs at t_k: u(t_k), no delay
            signals = core.evaluate(*controller_inputs(plant_b, t, velocity, altitude))
            assert ours == controller_fmu_outputs(signals), t
            plant_a.step(tuple(ours[:2]), STEP)
            plant_b.step(tuple(signals.u), STEP)
            fmu.fmu.doStep(t, STEP)
            core.advance(signals, STEP)
        plants = (plant_a.state, plant_b.state)
    assert plants[0] == plants[1]
    assert np.any(core.theta_f)  # the weights did adapt on the way


def _record_inputs(scenario, steps):
    """Controller inputs at t_k along the direct adaptive loop (the FMU's input CSV)."""
    plant, (velocity, altitude) = _loop_parts(scenario)
    core = AdaptiveSlidingController(scenario.controller)
    start(core, plant)
    rows = []
    for k in range(steps + 1):
        t = k * STEP
        grouped = controller_inputs(plant, t, velocity, altitude)
        rows.append([t, *controller_fmu_inputs(*grouped, plant.elevator)])
        signals = core.evaluate(*grouped)
        plant.step(tuple(signals.u), STEP)
        core.advance(signals, STEP)
    return rows


def test_fmpy_command_line_with_input_csv_equals_core(built_fmus, tmp_path):
    """The documented command: fmpy simulate ... --input-file ... --output-interval 0.001, in a subprocess.

    fmpy applies the inputs of t_k, steps by t_k+1 - t_k, and records at t_k+1 before
    applying the next inputs: its row k+1 is the command the step committed, the core's
    evaluation of inputs(t_k) with the weights before the step, which the FMU holds until
    its inputs change.
    """
    scenario, steps = Scenario(), 1500
    rows = _record_inputs(scenario, steps)
    inputs = tmp_path / "controller_inputs.csv"
    with inputs.open("w", newline="") as handle:
        writer = csv.writer(handle)
        writer.writerow(["time", *INPUT_NAMES])
        writer.writerows([[repr(float(v)) for v in row] for row in rows])
    out = tmp_path / "controller_outputs.csv"
    fmpy = Path(sys.executable).with_name("fmpy")
    command = [str(fmpy), "simulate", str(built_fmus["AdaptiveSlidingController.fmu"]), "--input-file", str(inputs),
               "--stop-time", repr(steps * STEP), "--output-interval", repr(STEP), "--output-file", str(out)]
    result = subprocess.run(command, capture_output=True, text=True, timeout=600)
    assert result.returncode == 0, result.stderr
    with out.open() as handle:
        recorded = list(csv.DictReader(handle))
    assert len(recorded) == steps + 1
    core = AdaptiveSlidingController(scenario.controller)

    def grouped(row):
        values = dict(zip(INPUT_NAMES, row[1:]))
        pick = lambda names: [values[n] for n in names]  # noqa: E731
        return ([pick(("V", "V_dot", "V_ddot")), pick(("h", "h_dot", "h_ddot", "h_dddot"))],
                [pick(("V_d", "V_d_dot", "V_d_ddot", "V_d_dddot")), pick(("h_d", "h_d_dot", "h_d_ddot",
                                                                          "h_d_dddot", "h_d_ddddot"))],
                pick(("V", "gamma", "h", "alpha", "q", "beta", "beta_dot")))

    # fmpy applies the first row before the first step
    core.start_at(grouped(rows[0])[2], (None, float(rows[0][1 + INPUT_NAMES.index("delta_e_actual")])))

    expected = [controller_fmu_outputs(core.evaluate(*grouped(rows[0])))]
    for k, row in enumerate(rows[:-1]):
        signals = core.evaluate(*grouped(row))
        core.advance(signals, (k + 1) * STEP - k * STEP)  # fmpy's step: the difference of its time grid
        expected.append(controller_fmu_outputs(signals))  # fmpy records before the next inputs: the held command
    got = np.array([[float(r[n]) for n in OUTPUT_NAMES] for r in recorded])
    np.testing.assert_array_equal(got, np.array(expected))


def test_fmu_state_restore_is_bit_identical(built_fmus):
    scenario = Scenario()
    plant, (velocity, altitude) = _loop_parts(scenario)
    first = loop_inputs(plant, 0.0, velocity, altitude)
    # no plant moves the elevator here: without its rate limit the commands stay unlimited and adaptation runs
    with Slave(built_fmus["AdaptiveSlidingController.fmu"], parameters={"delta_e_rate_limit": 0.0}) as fmu:
        fmu.set(first)
        fmu.initialize()
        fmu.fmu.doStep(0.0, STEP)  # the blend starts at these errors (its state, the filters' too, then saved)
        fmu.set({"V_d": first["V_d"] + 10.0})  # ||S|| outside the dead zone: the weights move
        for k in range(1, 50):
            fmu.fmu.doStep(k * STEP, STEP)
        saved = fmu.fmu.getFMUstate()
        serialized = fmu.fmu.serializeFMUstate(saved)
        at_save = fmu.get(INPUT_NAMES + OUTPUT_NAMES)

        def run_on():
            for k in range(50, 100):
                fmu.fmu.doStep(k * STEP, STEP)
            result = fmu.get(OUTPUT_NAMES)
            fmu.set({"h_d": 110_020.0, "V_d": 15_100.0, "beta": 0.3})  # disturb inputs: restore must undo it
            return result

        first = run_on()
        fmu.fmu.setFMUstate(saved)
        assert fmu.get(INPUT_NAMES + OUTPUT_NAMES) == at_save  # inputs, weights and outputs as saved
        second = run_on()
        fmu.fmu.setFMUstate(fmu.fmu.deSerializeFMUstate(serialized))
        assert fmu.get(INPUT_NAMES + OUTPUT_NAMES) == at_save
        third = run_on()
        fmu.fmu.freeFMUstate(saved)
    assert first == second == third
    assert first[OUTPUT_NAMES.index("f_a_V")] != 0.0  # the weights are part of the restored state


@pytest.mark.parametrize("name", ["h_dddot", "beta", "V_d_dddot"])
def test_non_finite_input_is_discarded_naming_the_input(built_fmus, name):
    with Slave(built_fmus["AdaptiveSlidingController.fmu"]) as fmu:
        fmu.initialize()
        before = fmu.get(OUTPUT_NAMES)
        fmu.set({name: math.nan})
        assert fmu.get(OUTPUT_NAMES) == before  # last valid outputs kept, never NaN
        with pytest.raises(FMICallException, match=r"status 2 \(discard\)"):
            fmu.fmu.doStep(0.0, STEP)
        assert "is not finite" in fmu.log_text() and "nan" in fmu.log_text()
        assert "step at t = 0.0 s refused: input" in fmu.log_text()


def test_invalid_design_constants_fail_initialization(built_fmus):
    result = initialize_isolated(built_fmus["AdaptiveSlidingController.fmu"], "b", 100.0)
    assert result.returncode == 0, result.stderr
    assert "REFUSED fmi2EnterInitializationMode failed with status 4 (fatal)" in result.stdout
    assert "[ERROR] invalid parameters: b = 100.0 must exceed 2 (delta_mu + eps_mu) + Delta = 125" in result.stdout
