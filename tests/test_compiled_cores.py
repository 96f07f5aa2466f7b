"""The step loops the FMUs ship compiled (fmu_build.compiled): present, complete, and the sources' bits."""
import json
import subprocess
import sys
import sysconfig
import textwrap
import zipfile

import numpy as np
import pytest

from cosim import read_results
from fmu_build.compiled import ROOT, STEP_LOOP, CompileError, compiled_package
from loop_cases import PAIRS

SUFFIX = sysconfig.get_config_var("EXT_SUFFIX")
#: the pythonfmu FMUs and the package each ships
PACKAGES = {"HypersonicPlant.fmu": "fmu_plant", "ReferenceGenerator.fmu": "fmu_reference",
            "AdaptiveSlidingController.fmu": "fmu_controller", "MassesController.fmu": "fmu_controller",
            "CoupledMasses.fmu": "fmu_masses"}


def _fresh(code, *args):
    """Run ``code`` in a fresh interpreter (nothing of ours imported before the FMUs load); its last line, as JSON."""
    done = subprocess.run([sys.executable, "-c", textwrap.dedent(code), *map(str, args)], capture_output=True,
                          text=True, timeout=600)
    assert done.returncode == 0, done.stderr[-3000:]
    return json.loads(done.stdout.strip().splitlines()[-1])


@pytest.mark.parametrize("fmu", sorted(PACKAGES))
def test_every_fmu_ships_its_step_loop_compiled_beside_the_unchanged_sources(built_fmus, fmu):
    package = PACKAGES[fmu]
    with zipfile.ZipFile(built_fmus[fmu]) as archive:
        names = set(archive.namelist())
        for module in STEP_LOOP[package]:
            path = f"{package}/{module.replace('.', '/')}"
            assert f"resources/{path}{SUFFIX}" in names, path
            assert archive.read(f"resources/{path}.py") == (ROOT / f"{path}.py").read_bytes(), path


@pytest.mark.parametrize("fmu", sorted(PACKAGES))
def test_every_pythonfmu_fmu_names_the_project_as_author_from_the_shared_slave(built_fmus, fmu):
    from fmpy import read_model_description
    assert read_model_description(str(built_fmus[fmu])).author == "hypersonic-cosim"


LOADED = """
import json, sys
from cosim import simulate_ssp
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
    for package in ("fmu_plant", "fmu_controller", "fmu_reference"):
        for module in STEP_LOOP[package]:
            assert files[f"{package}.{module}"].endswith(SUFFIX), (module, files[f"{package}.{module}"])


def test_the_compiled_fmus_give_the_bits_of_the_source_direct_loop(fresh_paper_run, direct_runs):
    """Compiled in the FMUs, interpreted in the direct loop (spawned from the sources): tolerance zero."""
    data, _ = fresh_paper_run
    direct = direct_runs["adaptive"]
    assert len(data) == len(direct["time"]) == 60_001
    for column, name in PAIRS:
        assert np.array_equal(data[column], direct[name]), column


INTERPRETED_CALLS = """
import json, sys
from cosim import CoSimulation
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
    """Every Python function a communication step calls in an FMU is compiled: STEP_LOOP is complete."""
    called = _fresh(INTERPRETED_CALLS, built_fmus["HypersonicPlant.fmu"].with_name(system))
    assert called == []


def test_the_compiled_package_is_kept_by_content_and_rebuilt_when_a_source_changes(tmp_path):
    root, cache = tmp_path / "src", tmp_path / "cache"
    (root / "toy").mkdir(parents=True)
    (root / "toy" / "__init__.py").write_text("")
    (root / "toy" / "law.py").write_text("def gain(x):\n    return 3.0 * x + 1.0 / 3.0\n")
    first = compiled_package("toy", cache, root, ("law",))
    assert (first / f"law{SUFFIX}").exists() and (first / "law.py").exists()
    stamp = (first / f"law{SUFFIX}").stat().st_mtime_ns
    assert compiled_package("toy", cache, root, ("law",)) == first  # unchanged sources: nothing compiled
    assert (first / f"law{SUFFIX}").stat().st_mtime_ns == stamp
    value = _fresh("import json, sys; sys.path.insert(0, sys.argv[1]); import toy.law as m; "
                   "print(json.dumps([m.__file__, m.gain(0.1)]))", first.parent)
    assert value[0].endswith(SUFFIX) and value[1] == 3.0 * 0.1 + 1.0 / 3.0
    (root / "toy" / "law.py").write_text("def gain(x):\n    return 4.0 * x\n")
    second = compiled_package("toy", cache, root, ("law",))
    assert second != first and not first.exists()  # the earlier sources' build is gone
    assert [p.name for p in cache.iterdir()] == [second.parent.name]


def test_a_module_that_does_not_compile_fails_the_build_with_the_compilers_words(tmp_path):
    root = tmp_path / "src"
    (root / "toy").mkdir(parents=True)
    (root / "toy" / "__init__.py").write_text("")
    (root / "toy" / "law.py").write_text("def gain(x):\n    return x +\n")
    with pytest.raises(CompileError, match=r"(?s)compiling toy's step loop failed.*no toy\.law.*law\.py"):
        compiled_package("toy", tmp_path / "cache", root, ("law",))
    assert not any((tmp_path / "cache").iterdir())  # nothing half-built is left to be taken for a build


CAMPAIGN_RUN = """
import json, sys
from campaign.dispersions import load_dispersions
from campaign.worker import Job, run
outcome = run(Job(sys.argv[1], 3, 1, load_dispersions(sys.argv[2]), 2.0, None, "gauss-seidel", 100,
                  "closed_loop.metrics:of_campaign_run"))
print(json.dumps([outcome.failure, sorted(outcome.metrics), sys.modules["fmu_controller.controller"].__file__,
                  sys.modules["fmu_plant.simulation"].__file__]))
"""


def test_a_campaign_worker_runs_the_compiled_step_loops_and_judges_the_run(built_fmus):
    """The worker loads the FMUs before it imports the metrics, which then share the FMUs' modules."""
    failure, metrics, controller, plant = _fresh(
        CAMPAIGN_RUN, built_fmus["HypersonicPlant.fmu"].with_name("HypersonicLoop.ssp"),
        ROOT / "ssp" / "HypersonicLoop" / "dispersions.toml")
    assert failure == "" and "lambda_min" in metrics and "b_respected" in metrics
    assert controller.endswith(SUFFIX) and plant.endswith(SUFFIX)


GENERATED_VALUES = """
import json, random, sys
if sys.argv[1]:
    sys.path.insert(0, sys.argv[1])
import fmu_plant._derivatives_generated as generated
from fmu_plant.configuration import PlantConfiguration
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
    interpreted = _fresh(GENERATED_VALUES, "", ".py")
    assert len(compiled) == 2000 * 6 and compiled == interpreted
