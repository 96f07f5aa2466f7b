"""The native controller's core kept between calls (MODEL_CACHED of fmu_native/fmi2_model.h): wherever the layer
says the instance data changed under the cache, the outputs are those of an instance that never had a cache to
keep. A parameter set in initialization mode, after a read there made the core of the old value (the layer must
drop it: a stale core would compute with the old k_pd), and an fmi2Reset followed by other parameters (a
campaign's reuse of one instance), each against a fresh instance given the value before initialization. FMU
states are tests/test_controller_native_fmu.py's (a restore that kept the cached core would go on from the later
state there)."""
import pytest
from fmpy import read_model_description

from fmi_support import Slave

STEPS, DT = 20, 1e-3
#: inputs 50 ft/s below a velocity command, so that the sliding surface, and with it k_pd's term, is not 0
INPUTS = {"V_d": 15110.0}


def _outputs(md):
    return [v.name for v in md.modelVariables if v.causality == "output"]


def _run(fmu, names):
    rows = []
    for k in range(STEPS):
        rows.append(fmu.get(names))
        fmu.fmu.doStep(k * DT, DT)
    return rows


@pytest.fixture(scope="module")
def controller(built_fmus):
    path = built_fmus["AdaptiveSlidingControllerNative.fmu"]
    md = read_model_description(str(path))
    k_pd = next(float(v.start) for v in md.modelVariables if v.name == "k_pd")
    fresh = {}
    for value in (k_pd, 2 * k_pd):
        with Slave(path, parameters={"k_pd": value}) as fmu:
            fmu.set(INPUTS)
            fmu.initialize()
            fresh[value] = _run(fmu, _outputs(md))
    assert fresh[k_pd] != fresh[2 * k_pd]  # the parameter shows in the outputs: the tests below can fail
    return path, md, k_pd, fresh


def test_a_parameter_set_in_initialization_mode_remakes_the_core(controller):
    path, md, k_pd, fresh = controller
    with Slave(path) as fmu:
        fmu.set(INPUTS)
        fmu.fmu.enterInitializationMode()
        before = fmu.get(_outputs(md))  # the core of the start value, made and cached
        fmu.set({"k_pd": 2 * k_pd})
        fmu.fmu.exitInitializationMode()
        after = _run(fmu, _outputs(md))
    assert before == fresh[k_pd][0]
    assert after == fresh[2 * k_pd]


def test_a_reset_instance_with_other_parameters_equals_a_fresh_one(controller):
    path, md, k_pd, fresh = controller
    with Slave(path) as fmu:
        fmu.set(INPUTS)
        fmu.initialize()
        first = _run(fmu, _outputs(md))
        fmu.fmu.reset()
        fmu.fmu.setupExperiment(startTime=0.0)
        fmu.set({"k_pd": 2 * k_pd, **INPUTS})
        fmu.initialize()
        second = _run(fmu, _outputs(md))
    assert first == fresh[k_pd] and second == fresh[2 * k_pd]
