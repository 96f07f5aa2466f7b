"""The native plant FMU: generated C current, model description, agreement with the pythonfmu plant and with
DOP853 of the Python core (Model Exchange: CVode and explicit Euler), FMU state, refusals, the closed loop."""
import math
from ctypes import byref, c_double, c_size_t, c_void_p

import numpy as np
import pytest
from fmpy import read_model_description, simulate_fmu
from fmpy.fmi1 import FMICallException
from fmpy.fmi2 import (
    fmi2Boolean,
    fmi2Discard,
    fmi2DoStepStatus,
    fmi2False,
    fmi2LastSuccessfulTime,
    fmi2OK,
    fmi2Real,
    fmi2Status,
    fmi2Terminated,
    fmi2True,
)
from fmpy.model_description import read_build_description
from fmpy.validation import validate_fmu
from scipy.integrate import solve_ivp

from fmi_support import Slave
from hypersonic_cosim.builder import native_interface
from hypersonic_cosim.builder.native_interface import DERIVATIVES, NOMINALS
from hypersonic_cosim.closed_loop.metrics import meets_spec, of_cosimulation
from hypersonic_cosim.fmu_plant.dynamics import STATE_NAMES, rates
from hypersonic_cosim.fmu_plant.trim import trim
from hypersonic_cosim.fmu_plant.variables import OUTPUTS
from hypersonic_cosim.fmu_plant.vehicle import VehicleParameters
from hypersonic_cosim.master import simulate_ssp

OUTPUT_NAMES = [v.name for v in OUTPUTS]
#: the native plant's Co-Simulation against the pythonfmu plant, per output, in units of the output's largest
#: magnitude over the run: rounding level (the C evaluates sympy's form of the same rates, with other roundings,
#: and the unstable short period grows them; measured 3.0e-13 over 2 s)
CS_AGREEMENT = 1e-12


@pytest.fixture(scope="module")
def native_fmu(built_fmus):
    return built_fmus["HypersonicPlantNative.fmu"]


def test_generated_sources_are_current():
    """The committed C is what the derivation and the variable table give today."""
    pytest.importorskip("sympy", reason="the derive extra (sympy) is not installed")
    from hypersonic_cosim.builder import derive_c
    source, header = derive_c.generate()
    assert derive_c.GENERATED_C.read_text() == source, "run: python -m hypersonic_cosim.builder.derive_c"
    assert derive_c.GENERATED_H.read_text() == header, "run: python -m hypersonic_cosim.builder.derive_c"
    assert native_interface.GENERATED.read_text() == native_interface.generate(), \
        "run: python -m hypersonic_cosim.builder.native_interface"


def test_validates_and_has_the_pythonfmu_plants_variables(native_fmu, plant_fmu):
    assert validate_fmu(str(native_fmu)) == []
    md, theirs = read_model_description(str(native_fmu)), read_model_description(str(plant_fmu))
    assert md.modelExchange and md.coSimulation and md.numberOfEventIndicators == 0
    assert md.modelExchange.canGetAndSetFMUstate and md.coSimulation.canSerializeFMUstate
    ours = {v.name: v for v in md.modelVariables}
    attributes = ("valueReference", "causality", "variability", "type", "unit", "description", "min", "max",
                  "start", "initial")
    for v in theirs.modelVariables:
        assert [getattr(ours[v.name], a) for a in attributes] == [getattr(v, a) for a in attributes], v.name
    extra = [v for v in md.modelVariables if v.name not in {w.name for w in theirs.modelVariables}]
    assert [v.name for v in extra] == [d.name for d in DERIVATIVES] == [f"der({s})" for s in STATE_NAMES]
    assert [v.derivative.name for v in extra] == list(STATE_NAMES)
    assert [u.variable.name for u in md.derivatives] == [d.name for d in DERIVATIVES]
    assert [(u.variable.name, u.dependencies) for u in md.outputs] == [(u.variable.name, []) for u in theirs.outputs]
    # sources for other platforms: the build description (FMI 3.0 schema, as FMI 2.0.4 adopted it) validates
    configuration, = read_build_description(str(native_fmu), validate=True)
    assert configuration.sourceFileSets[0].sourceFiles == md.buildConfigurations[0].sourceFileSets[0].sourceFiles \
        == ["plant_equations_generated.c", "plant_sensors.c", "plant_model.c", "plant_fmi2.c"]


def _inputs(point, k):
    return {"beta_c": point.inputs[0] + 0.02, "delta_e": point.inputs[1] + 1e-4 * math.sin(2 * math.pi * k * 1e-3)}


def test_co_simulation_matches_the_pythonfmu_plant(native_fmu, plant_fmu):
    point = trim(VehicleParameters())
    with Slave(native_fmu) as native, Slave(plant_fmu) as python:
        native.initialize()
        python.initialize()
        trims = ["V_trim", "alpha_trim", "beta_trim", "delta_e_trim"]
        assert native.get(trims) == pytest.approx(python.get(trims), rel=1e-14, abs=0)
        ours, theirs = [native.get(OUTPUT_NAMES)], [python.get(OUTPUT_NAMES)]
        for k in range(2000):
            for fmu in (native, python):
                fmu.set(_inputs(point, k))
                fmu.fmu.doStep(k * 1e-3, 1e-3)
            ours.append(native.get(OUTPUT_NAMES))
            theirs.append(python.get(OUTPUT_NAMES))
    ours, theirs = np.array(ours), np.array(theirs)
    difference = np.max(np.abs(ours - theirs), axis=0) / np.max(np.abs(theirs), axis=0)
    print(f"largest difference per output / its largest magnitude: {dict(zip(OUTPUT_NAMES, difference))}")
    assert np.all(difference <= CS_AGREEMENT), difference
    assert abs(ours[-1, 0] - point.state[0]) > 0.1  # the inputs moved it


def test_parameters_reach_the_trim(native_fmu):
    """The trim for other parameters is computed in the FMU, by the same Newton iteration as the Python core."""
    vehicle = VehicleParameters(coefficient_set="mach15_fit", mass=9000.0, thrust_factor=1.1)
    point = trim(vehicle, mach=14.0, altitude=105_000.0)
    parameters = dict(coefficient_set=1, mass=9000.0, thrust_factor=1.1, trim_mach=14.0, trim_altitude=105_000.0,
                      dV0=10.0, dh0=-50.0)
    with Slave(native_fmu, parameters=parameters) as fmu:
        fmu.initialize()
        assert fmu.get(["V_trim", "alpha_trim", "beta_trim", "delta_e_trim"]) == pytest.approx(
            [point.state[0], point.state[3], *point.inputs], rel=1e-13, abs=0)
        assert fmu.get(["V", "h", "delta_e_actual"]) == pytest.approx(
            [point.state[0] + 10.0, point.state[2] - 50.0, point.inputs[1]], rel=1e-13, abs=0)


def test_a_damaged_serialized_state_is_refused_with_the_reason(native_fmu):
    """The state round trip itself is tested with the pythonfmu plant's (test_plant_fmu)."""
    with Slave(native_fmu) as fmu:
        fmu.initialize()
        saved = fmu.fmu.getFMUstate()
        serialized = fmu.fmu.serializeFMUstate(saved)
        fmu.fmu.freeFMUstate(saved)
        with pytest.raises(FMICallException, match="status 3"):
            fmu.fmu.deSerializeFMUstate(serialized[:-1])
    assert "these 5" in fmu.log_text() or "bytes are not a serialized state of this FMU" in fmu.log_text()


def _refused(call, status):
    with pytest.raises(FMICallException, match=f"status {status}"):
        call()


def test_calling_sequence_and_arguments_are_checked(native_fmu):
    with Slave(native_fmu) as fmu:
        _refused(lambda: fmu.fmu.doStep(0.0, 1e-3), 3)  # before initialization
        assert "fmi2DoStep: call out of sequence: not allowed in instantiated" in fmu.log_text()
        _refused(lambda: fmu.fmu.getReal([999]), 3)
        assert "fmi2GetReal: value reference 999 is not a Real variable of HypersonicPlantNative" in fmu.log_text()
        _refused(lambda: fmu.fmu.setReal([fmu.vr["V"]], [1.0]), 3)
        assert "fmi2SetReal: V is not a parameter or an input: it cannot be set" in fmu.log_text()
        fmu.initialize()
        _refused(lambda: fmu.set({"mass": 9000.0}), 3)
        assert "parameter mass is fixed: it can be set only before the end of initialization" in fmu.log_text()
        derivatives = (c_double * 7)()
        # a Model Exchange function on a Co-Simulation instance
        assert fmu.fmu.dll.fmi2GetDerivatives(c_void_p(fmu.fmu.component), derivatives, c_size_t(7)) == 3
        assert "fmi2GetDerivatives: only for a Model Exchange instance" in fmu.log_text()


@pytest.mark.parametrize("value", [math.nan, math.inf, -math.inf])
def test_non_finite_input_is_refused_and_the_input_kept(native_fmu, value):
    with Slave(native_fmu) as fmu:
        fmu.initialize()
        before = fmu.get(["beta_c"])
        _refused(lambda: fmu.set({"beta_c": value}), 3)
        assert fmu.get(["beta_c"]) == before
        assert f"fmi2SetReal: input beta_c = {value!r} refused: it is not finite" in fmu.log_text()
        fmu.fmu.doStep(0.0, 1e-3)  # the instance goes on with the last good input


def test_alpha_beyond_the_limit_is_discarded_with_the_python_plants_reason(native_fmu):
    with Slave(native_fmu, parameters={"alpha_limit": math.radians(3.0)}) as fmu:
        fmu.initialize()
        fmu.set({"delta_e": -0.0069 + 2e-5, "beta_c": 0.23})
        for k in range(20_000):
            before = fmu.get(OUTPUT_NAMES)
            try:
                fmu.fmu.doStep(k * 1e-3, 1e-3)
            except FMICallException as error:
                assert "status 2 (discard)" in str(error)
                break
        assert 1.0 < k * 1e-3 < 20.0 and fmu.get(OUTPUT_NAMES) == before
        assert (f"step at t = {k * 1e-3!r} s refused: alpha = " in fmu.log_text()
                and f"rad is beyond the limit |alpha| <= {math.radians(3.0)!r} rad" in fmu.log_text())
        _refused(lambda: fmu.fmu.doStep(k * 1e-3, 1e-3), 3)  # after a discard: step failed
        # what FMI 2.0 lets the host ask after a discard: the slave wants to end, its last good step ended at t_k
        assert _status(fmu, "fmi2GetBooleanStatus", fmi2Terminated, fmi2Boolean) == fmi2True
        last_good_end = (k - 1) * 1e-3 + 1e-3  # the end of the last step that succeeded, as doStep reckons it
        assert _status(fmu, "fmi2GetRealStatus", fmi2LastSuccessfulTime, fmi2Real) == last_good_end


def _status(fmu, function, kind, type_):
    """The value of an fmi2Get*Status call, which must return fmi2OK."""
    value = type_()
    assert getattr(fmu.fmu, function)(fmu.fmu.component, kind, byref(value)) == fmi2OK
    return value.value


def test_the_statuses_before_a_discard_and_those_a_synchronous_slave_has_not(native_fmu):
    with Slave(native_fmu) as fmu:
        fmu.initialize()
        fmu.fmu.doStep(0.0, 1e-3)
        assert _status(fmu, "fmi2GetBooleanStatus", fmi2Terminated, fmi2Boolean) == fmi2False
        assert _status(fmu, "fmi2GetRealStatus", fmi2LastSuccessfulTime, fmi2Real) == 1e-3
        _refused(lambda: fmu.fmu.fmi2GetStatus(fmu.fmu.component, fmi2DoStepStatus, byref(fmi2Status())),
                 fmi2Discard)
        assert "fmi2GetStatus: the FMU steps synchronously: no asynchronous status" in fmu.log_text()


@pytest.mark.parametrize("name, value, reason", [
    ("mass", 0.0, "mass = 0.0 must be finite and > 0"),
    ("engine_frequency", math.nan, "engine_frequency = nan must be finite and > 0"),
    ("coefficient_set", 7, "coefficient_set = 7 is not one of 0..1"),
    ("dV0", -20_000.0, "initial state: V = -4939.715 ft/s must be > 0"),
    ("max_substep", 0.0, "max_substep = 0.0 must be finite and > 0"),
])
def test_invalid_parameters_fail_initialization_with_reason(native_fmu, name, value, reason):
    with Slave(native_fmu, parameters={name: value}) as fmu:
        _refused(fmu.fmu.enterInitializationMode, 3)
        assert f"[ERROR] fmi2EnterInitializationMode: invalid parameters: {reason}" in fmu.log_text()


# -- Model Exchange: fmpy's CVode and explicit Euler against DOP853 of the Python core -------------------------

#: the scripted input: a throttle step at t = 0 and another at 5 s, a small elevator step (alpha 1.8 -> 5.7 deg)
SWITCH = 5.0


def _script(point):
    first = (point.inputs[0] + 0.05, point.inputs[1] + 2e-5)
    second = (point.inputs[0] + 0.02, point.inputs[1] + 2e-5)
    table = np.array([(0.0, *first), (SWITCH, *first), (SWITCH, *second), (10.0, *second)],
                     dtype=[("time", float), ("beta_c", float), ("delta_e", float)])
    return first, second, table


@pytest.fixture(scope="module")
def reference():
    """DOP853 at rtol 1e-13 (atol 1e-13 x nominal) of the Python core's rates under the script: x(t)."""
    vehicle = VehicleParameters()
    point = trim(vehicle)
    first, second, table = _script(point)
    scale = 1e-13 * np.array(NOMINALS)
    before = solve_ivp(lambda t, x: rates(x, first, vehicle), (0.0, SWITCH), point.state, method="DOP853",
                       rtol=1e-13, atol=scale, dense_output=True)
    after = solve_ivp(lambda t, x: rates(x, second, vehicle), (SWITCH, 10.0), before.y[:, -1], method="DOP853",
                      rtol=1e-13, atol=scale, dense_output=True)
    return lambda times: np.array([before.sol(t) if t <= SWITCH else after.sol(t) for t in times])


def _model_exchange(fmu, table, **options):
    result = simulate_fmu(str(fmu), fmi_type="ModelExchange", stop_time=10.0, input=table, output=list(STATE_NAMES),
                          **options)
    _, first = np.unique(result["time"], return_index=True)  # the input event's time is recorded twice
    result = result[first]
    return result["time"], np.column_stack([result[s] for s in STATE_NAMES])


#: CVode (BDF, rtol r, atol r x nominal) against DOP853: the global error of a local tolerance r over an unstable
#: 10 s excursion, per state in units of r x nominal; measured 6 (V) to 350 (alpha) at r = 1e-10
CVODE_RTOL, CVODE_AGREEMENT = 1e-10, 1000.0


def test_model_exchange_with_cvode_matches_dop853(native_fmu, reference):
    _, _, table = _script(trim(VehicleParameters()))
    times, ours = _model_exchange(native_fmu, table, solver="CVode", relative_tolerance=CVODE_RTOL,
                                  output_interval=0.1)
    error = np.max(np.abs(ours - reference(times)), axis=0) / (CVODE_RTOL * np.array(NOMINALS))
    print(f"CVode error per state / (rtol x nominal): {dict(zip(STATE_NAMES, error))}")
    assert np.all(error <= CVODE_AGREEMENT), error
    assert math.degrees(ours[:, 3].max()) > 5.0  # the trajectory really left trim


def _python_euler(point, first, second, step, steps):
    """Explicit Euler of the Python core on fmpy's grid (t_k = k h, the input switched from the step at 5 s)."""
    vehicle, x, out = VehicleParameters(), np.array(point.state), [np.array(point.state)]
    for k in range(steps):
        t = k * step
        inputs = second if t > SWITCH or math.isclose(t, SWITCH) else first
        x = x + ((k + 1) * step - t) * np.array(rates(tuple(x), inputs, vehicle))
        out.append(x)
    return np.array(out)


def test_model_exchange_with_a_fixed_step_solver(native_fmu, reference):
    """fmpy's fixed-step solver is explicit Euler: the FMU's run is the Python core's Euler to rounding level
    (measured 1.5e-13 of each state's largest magnitude), and its error against DOP853 is first order:
    halving the step halves it (measured ratio 2.00 for every state)."""
    point = trim(VehicleParameters())
    first, second, table = _script(point)
    errors = []
    for step in (1e-3, 5e-4):
        times, ours = _model_exchange(native_fmu, table, solver="Euler", step_size=step, output_interval=step)
        euler = _python_euler(point, first, second, step, round(10.0 / step))
        assert np.all(np.max(np.abs(ours - euler), axis=0) <= 1e-12 * np.max(np.abs(euler), axis=0))
        errors.append(np.max(np.abs(ours - reference(times)), axis=0))
    ratio = errors[0] / errors[1]
    print(f"Euler error at 1 ms / at 0.5 ms: {dict(zip(STATE_NAMES, ratio))}")
    assert np.all((1.9 < ratio) & (ratio < 2.1)), ratio


# -- the closed loop with the native plant ---------------------------------------------------------------------

#: the native-plant loop against the pythonfmu-plant loop over the 60 s paper scenario, per recorded signal in
#: units of its largest magnitude: rounding level (measured 3.0e-14, in delta_e)
LOOP_AGREEMENT = 1e-12


def test_closed_loop_with_the_native_plant_matches_and_meets_the_spec(built_fmus, paper_run):
    native = simulate_ssp(built_fmus["HypersonicPlantNative.fmu"].with_name("HypersonicLoopNative.ssp"))
    assert native.dtype.names == paper_run.dtype.names and len(native) == len(paper_run) == 60_001
    difference = {n: float(np.max(np.abs(native[n] - paper_run[n])) / max(np.max(np.abs(paper_run[n])), 1e-300))
                  for n in native.dtype.names if native[n].dtype.kind == "f" and np.any(paper_run[n])}
    print(f"largest relative differences: {sorted(difference.items(), key=lambda kv: -kv[1])[:5]}")
    assert max(difference.values()) <= LOOP_AGREEMENT
    figures = of_cosimulation(native)
    print(f"native plant loop: {figures}")
    assert meets_spec(figures)


def test_model_exchange_applies_the_input_limits_to_the_derivatives(native_fmu):
    """Model Exchange has no step to rate-limit in: the deflection limit and the throttle range act on the input as
    it is. Inputs beyond both give the derivatives of the clipped inputs (the Python core's rates there) and say
    so in delta_e_actual and beta_c_actual."""
    from fmpy import extract
    from fmpy.fmi2 import FMU2Model
    description = read_model_description(str(native_fmu))
    reference = {v.name: v.valueReference for v in description.modelVariables}
    model = FMU2Model(guid=description.guid, unzipDirectory=extract(str(native_fmu)), instanceName="plant",
                      modelIdentifier=description.modelExchange.modelIdentifier)
    model.instantiate()
    try:
        model.setupExperiment(startTime=0.0)
        model.enterInitializationMode()
        model.exitInitializationMode()
        model.newDiscreteStates()
        model.enterContinuousTimeMode()
        limit = model.getReal([reference["elevator_limit"]])[0]
        def derivatives(inputs):
            model.setReal([reference["beta_c"], reference["delta_e"]], list(inputs))
            values = (c_double * len(STATE_NAMES))()
            model.getDerivatives(values, len(values))
            return np.array(values), tuple(model.getReal([reference["beta_c_actual"], reference["delta_e_actual"]]))

        states = (c_double * len(STATE_NAMES))()
        model.getContinuousStates(states, len(states))
        for commanded, applied in (((1.7, 1.3 * limit), (1.0, limit)), ((-0.4, -2.0 * limit), (0.0, -limit))):
            ours, actual = derivatives(commanded)
            assert actual == applied
            assert np.array_equal(ours, derivatives(applied)[0])  # the same as the inputs at their limits
            expected = np.array(rates(tuple(states), applied, VehicleParameters()))
            assert np.all(np.abs(ours - expected) <= 1e-12 * (np.abs(expected) + NOMINALS)), (ours, expected)
            assert not np.array_equal(ours, derivatives((0.5 * applied[0] + 0.25, 0.5 * applied[1]))[0])
    finally:
        model.terminate()
        model.freeInstance()
