"""The step loops the FMUs ship compiled (hypersonic_cosim.builder.compiled): present, complete, the sources' bits."""
import json
import subprocess
import sys
import sysconfig
import textwrap
import zipfile

import numpy as np
import pytest

from hypersonic_cosim.builder.compiled import RUNTIME, CompileError, compiled_package
from hypersonic_cosim.master import read_results
from hypersonic_cosim.registry import PACKAGES, FmuPackage, package
from loop_cases import PAIRS

SUFFIX = sysconfig.get_config_var("EXT_SUFFIX")
#: the pythonfmu FMUs of the registry and the package each ships
SHIPPED = {**{f"{fmu.model_name}.fmu": record for record in PACKAGES for fmu in record.fmus},
           **{name: package("fmu_controller") for name in ("AdaptiveSlidingController.fmu", "MassesController.fmu")}}


def _fresh(code, *args):
    """Run ``code`` in a fresh interpreter (nothing of ours imported before the FMUs load); its last line, as JSON."""
    done = subprocess.run([sys.executable, "-c", textwrap.dedent(code), *map(str, args)], capture_output=True,
                          text=True, timeout=600)
    assert done.returncode == 0, done.stderr[-3000:]
    return json.loads(done.stdout.strip().splitlines()[-1])


def _source(record, module):
    """The source file of a step-loop module: the package's own, or the runtime's for its copy ``fmi``."""
    path = module.replace(".", "/") + ".py"
    return RUNTIME / path.removeprefix("fmi/") if path.startswith("fmi/") else record.folder() / path


def test_every_pythonfmu_fmu_of_the_build_is_in_the_registry(built_fmus):
    pythonfmu = {name for name in built_fmus if not name.endswith(".ssp") and "Native" not in name}
    assert pythonfmu == set(SHIPPED)


@pytest.mark.parametrize("fmu", sorted(SHIPPED))
def test_every_fmu_ships_its_step_loop_compiled_beside_the_unchanged_sources(built_fmus, fmu):
    record = SHIPPED[fmu]
    with zipfile.ZipFile(built_fmus[fmu]) as archive:
        names = set(archive.namelist())
        assert record.step_loop
        for module in record.step_loop:
            path = f"{record.name}/{module.replace('.', '/')}"
            assert f"resources/{path}{SUFFIX}" in names, path
            assert archive.read(f"resources/{path}.py") == _source(record, module).read_bytes(), path


@pytest.mark.parametrize("fmu", sorted(SHIPPED))
def test_every_pythonfmu_fmu_names_the_project_as_author_from_the_shared_slave(built_fmus, fmu):
    from fmpy import read_model_description
    assert read_model_description(str(built_fmus[fmu])).author == "hypersonic-cosim"


LOADED = """
import json, sys
from hypersonic_cosim.master import simulate_ssp
simulate_ssp(sys.argv[1], output_file=sys.argv[2], algorithm=sys.argv[3])
print(json.dumps({name: module.__file__ for name, module in sys.modules.items()
                  if name.split(".")[0] in ("fmu_plant", "fmu_controller", "fmu_reference")
                  and getattr(module, "__file__", None)}))
"""


@pytest.fixture(scope="module")
def fresh_paper_run(built_fmus, tmp_path_factory):
    """The paper scenario through the FMUs in a fresh process: (results, {module: file it was loaded from})."""
    output = tmp_path_factory.mktemp("compiled") / "results.arrows"
    files = _fresh(LOADED, built_fmus["HypersonicPlant.fmu"].with_name("HypersonicLoop.ssp"), output, "gauss-seidel")
    return read_results(output), files


def test_a_fresh_process_runs_the_compiled_step_loops(fresh_paper_run):
    _, files = fresh_paper_run
    for record in map(package, ("fmu_plant", "fmu_controller", "fmu_reference")):
        for module in record.step_loop:
            name = f"{record.name}.{module}"
            assert files[name].endswith(SUFFIX), (name, files[name])


def test_the_compiled_fmus_give_the_bits_of_the_source_direct_loop(fresh_paper_run, direct_runs):
    """Compiled in the FMUs, interpreted in the direct loop (spawned from the sources): tolerance zero."""
    data, _ = fresh_paper_run
    direct = direct_runs["adaptive"]
    assert len(data) == len(direct["time"]) == 60_001
    for column, name in PAIRS:
        assert np.array_equal(data[column], direct[name]), column


INTERPRETED_CALLS = """
import json, sys
from hypersonic_cosim.master import CoSimulation
with CoSimulation(sys.argv[1], stop_time=1.0) as sim:
    sim.step(20)  # past the first steps (operating point, first evaluation)
    called = set()
    def hook(frame, event, arg):
        if event == "call" and "/resources/" in frame.f_code.co_filename:
            called.add(frame.f_code.co_filename.split("/resources/")[1] + ":" + frame.f_code.co_name)
    sys.setprofile(hook)
    sim.step(50)
    sys.setprofile(None)
print(json.dumps(sorted(called)))
"""


@pytest.mark.parametrize("system", ["HypersonicLoop.ssp", "CoupledMasses.ssp"])
def test_a_step_runs_no_interpreted_function_of_the_fmus(built_fmus, system):
    """Every Python function a communication step calls in an FMU is compiled: the step loops are complete."""
    called = _fresh(INTERPRETED_CALLS, built_fmus["HypersonicPlant.fmu"].with_name(system))
    assert called == []


def test_the_compiled_package_is_kept_by_content_and_rebuilt_when_a_source_changes(tmp_path):
    root, cache = tmp_path / "src", tmp_path / "cache"
    toy = FmuPackage("toy", "a toy package", root=root)
    (root / "toy").mkdir(parents=True)
    (root / "toy" / "__init__.py").write_text("")
    (root / "toy" / "law.py").write_text("def gain(x):\n    return 3.0 * x + 1.0 / 3.0\n")
    first = compiled_package(toy, cache, ("law",))
    assert (first / f"law{SUFFIX}").exists() and (first / "law.py").exists()
    stamp = (first / f"law{SUFFIX}").stat().st_mtime_ns
    assert compiled_package(toy, cache, ("law",)) == first  # unchanged sources: nothing compiled
    assert (first / f"law{SUFFIX}").stat().st_mtime_ns == stamp
    value = _fresh("import json, sys; sys.path.insert(0, sys.argv[1]); import toy.law as m; "
                   "print(json.dumps([m.__file__, m.gain(0.1)]))", first.parent)
    assert value[0].endswith(SUFFIX) and value[1] == 3.0 * 0.1 + 1.0 / 3.0
    (root / "toy" / "law.py").write_text("def gain(x):\n    return 4.0 * x\n")
    second = compiled_package(toy, cache, ("law",))
    assert second != first and not first.exists()  # the earlier sources' build is gone
    assert [p.name for p in cache.iterdir()] == [second.parent.name]


def test_a_module_that_does_not_compile_fails_the_build_with_the_compilers_words(tmp_path):
    root = tmp_path / "src"
    toy = FmuPackage("toy", "a toy package", root=root)
    (root / "toy").mkdir(parents=True)
    (root / "toy" / "__init__.py").write_text("")
    (root / "toy" / "law.py").write_text("def gain(x):\n    return x +\n")
    with pytest.raises(CompileError, match=r"(?s)compiling toy's step loop failed.*no toy\.law.*law\.py"):
        compiled_package(toy, tmp_path / "cache", ("law",))
    assert not any((tmp_path / "cache").iterdir())  # nothing half-built is left to be taken for a build


CAMPAIGN_RUN = """
import json, sys
from hypersonic_cosim.campaign.dispersions import load_dispersions
from hypersonic_cosim.campaign.worker import Job, run
outcome = run(Job(sys.argv[1], 3, 1, load_dispersions(sys.argv[2]), 2.0, None, "gauss-seidel", 100,
                  "hypersonic_cosim.closed_loop.metrics:of_campaign_run"))
print(json.dumps([outcome.failure, sorted(outcome.metrics), sys.modules["fmu_controller.controller"].__file__,
                  sys.modules["fmu_plant.simulation"].__file__]))
"""


def test_a_campaign_worker_runs_the_compiled_step_loops_and_judges_the_run(built_fmus):
    """The FMUs run their own compiled modules; the metrics, the product's (other names: nothing shared)."""
    failure, metrics, controller, plant = _fresh(
        CAMPAIGN_RUN, built_fmus["HypersonicPlant.fmu"].with_name("HypersonicLoop.ssp"),
        package("fmu_plant").folder().parent / "ssp" / "HypersonicLoop" / "dispersions.toml")
    assert failure == "" and "lambda_min" in metrics and "b_respected" in metrics
    assert controller.endswith(SUFFIX) and plant.endswith(SUFFIX)


GENERATED_VALUES = """
import json, random, sys
sys.path.insert(0, sys.argv[1])
import fmu_plant._derivatives_generated as generated
from hypersonic_cosim.fmu_plant.configuration import PlantConfiguration
assert generated.__file__.endswith(sys.argv[2]), generated.__file__
_, plant = PlantConfiguration().start()
rng, p = random.Random(7), plant.params
states = [[v * (1 + rng.uniform(-0.05, 0.05)) for v in plant.state] for _ in range(2000)]

def values(name, x):
    function = generated.FUNCTIONS[name]
    return function(x, (0.2, 0.01), p) if name[1] == "jacobians" else function(x, p)

print(json.dumps([[repr(v) for v in values(name, x)] for x in states for name in generated.FUNCTIONS]))
"""


def test_the_typed_generated_derivatives_give_the_interpreters_bits_over_the_envelope():
    """The C doubles of _derivatives_generated.pxd against the interpreted source: 2,000 states within 5 % of the
    trim, every function of both coefficient sets, to the bit (gcc's pow(x, 2.0) -> x * x differed in 1 of 2,000)."""
    compiled = _fresh(GENERATED_VALUES, compiled_package("fmu_plant").parent, SUFFIX)
    interpreted = _fresh(GENERATED_VALUES, package("fmu_plant").folder().parent, ".py")
    assert len(compiled) == 2000 * 6 and compiled == interpreted
