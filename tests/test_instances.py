"""FMU instances never share state: two controller loops side by side in one process, and module names."""
import dataclasses
import zipfile

from fmi_support import CONTROLLER_INPUTS, Slave, loop_inputs
from hypersonic_cosim.closed_loop.direct import controller_inputs, start
from hypersonic_cosim.closed_loop.scenario import Scenario
from hypersonic_cosim.fmu_controller.controller import AdaptiveSlidingController

STEP = 1e-3
NAMES = [v.name for v in CONTROLLER_INPUTS]


def _loop(scenario):
    return scenario.plant.start()[1], scenario.reference.commands()


def test_two_controller_instances_in_one_process_do_not_interfere(built_fmus):
    """Two closed loops, each with its own controller FMU instance (different gains), stepped interleaved:
    each equals its own direct loop over the cores, to the bit."""
    nominal = Scenario()
    scenarios = (nominal, Scenario(controller=dataclasses.replace(nominal.controller, k_pd=2.0, k_f=(8.0, 3.0))))
    fmu_path = built_fmus["AdaptiveSlidingController.fmu"]
    with Slave(fmu_path, "loop_a") as a, Slave(fmu_path, "loop_b", parameters={"k_pd": 2.0, "k_f_V": 8.0,
                                                                                "k_f_h": 3.0}) as b:
        loops = [(a, *_loop(s)) for s in scenarios[:1]] + [(b, *_loop(s)) for s in scenarios[1:]]
        cores = [(AdaptiveSlidingController(s.controller), *_loop(s)) for s in scenarios]
        for core, core_plant, _ in cores:
            start(core, core_plant)
        for fmu, plant, (velocity, altitude) in loops:
            fmu.set(loop_inputs(plant, 0.0, velocity, altitude))
            fmu.initialize()
        for k in range(1500):
            t = k * STEP
            for (fmu, plant, (velocity, altitude)), (core, core_plant, (v2, a2)) in zip(loops, cores):
                fmu.set(loop_inputs(plant, t, velocity, altitude))
                u = fmu.get(["beta_c", "delta_e"])
                signals = core.evaluate(*controller_inputs(core_plant, t, v2, a2))
                assert u == list(signals.u)
                plant.step(tuple(u), STEP)
                core_plant.step(tuple(signals.u), STEP)
                fmu.fmu.doStep(t, STEP)
                core.advance(signals, STEP)
        states = [plant.state for _, plant, _ in loops]
    assert states[0] != states[1]  # the two loops really differ
    assert [c[1].state for c in cores] == states


def _top_level_modules(fmu):
    with zipfile.ZipFile(fmu) as archive:
        names = [n[len("resources/"):] for n in archive.namelist() if n.startswith("resources/")]
    return {n.split("/")[0].removesuffix(".py") for n in names if n.endswith(".py")}


def test_fmus_share_no_module_name_but_pythonfmus_own(built_fmus):
    """pythonfmu FMUs in one interpreter share sys.modules: only pythonfmu's runtime (same version in all) is
    common; each model's package (with its own copy of the FMI runtime as <package>.fmi) and adapter module
    are its own. The native FMUs carry no Python at all."""
    modules = {name: _top_level_modules(path) for name, path in built_fmus.items()}
    native = [name for name in modules if name.removesuffix(".fmu").endswith("Native")]
    assert "HypersonicPlantNative.fmu" in native and [modules.pop(name) for name in native] == [set()] * len(native)
    assert modules["HypersonicPlant.fmu"] == {"pythonfmu", "fmu_plant", "HypersonicPlant_fmu"}
    assert modules["AdaptiveSlidingController.fmu"] == {"pythonfmu", "fmu_controller", "AdaptiveSlidingController_fmu"}
    assert modules["ReferenceGenerator.fmu"] == {"pythonfmu", "fmu_reference", "ReferenceGenerator_fmu"}
    shared = set.intersection(*modules.values())
    assert shared == {"pythonfmu"}


def test_built_fmus_are_readable_by_everyone(built_fmus):
    """An FMU is a document to share: mode 0644, not the 0600 of a temporary file."""
    for path in built_fmus.values():
        assert path.stat().st_mode & 0o777 == 0o644, path.name
    assert (next(iter(built_fmus.values())).with_name("HypersonicLoop.ssp").stat().st_mode & 0o777) == 0o644


def test_the_build_refuses_a_core_parameter_without_an_fmu_parameter(tmp_path):
    """One table per FMU: a field of the core's parameter record that no row sets fails the build."""
    import pytest

    from hypersonic_cosim.builder.package import FmuBuildError, check_exposed
    from hypersonic_cosim.fmu_plant.configuration import PlantConfiguration
    from hypersonic_cosim.fmu_plant.variables import VARIABLES
    from hypersonic_cosim.fmu_runtime.table import unexposed
    table = tuple(v for v in VARIABLES if v.name != "engine_damping")
    with pytest.raises(FmuBuildError, match=r"the core's parameter\(s\) vehicle.engine_damping have no FMU parameter"):
        check_exposed("HypersonicPlant.fmu", unexposed(table, PlantConfiguration()))
    assert unexposed(VARIABLES, PlantConfiguration()) == []
