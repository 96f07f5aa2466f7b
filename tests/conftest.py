"""Shared fixtures: the FMUs are built once per test session, by the project's own build step."""
import shutil
from concurrent.futures import ProcessPoolExecutor
from multiprocessing import get_context

import fmpy.fmi2
import pytest

from hypersonic_cosim.builder.systems import build
from hypersonic_cosim.master import simulate_ssp
from loop_cases import CASES, run_case
from ssp_support import SYSTEM


@pytest.fixture
def no_fmu_loaded(monkeypatch):
    """Fail the test if any FMU binary is loaded: what a refusal before loading must leave untouched."""
    def refuse(*args, **kwargs):
        raise AssertionError("an FMU was loaded")
    monkeypatch.setattr(fmpy.fmi2.FMU2Slave, "__init__", refuse)


@pytest.fixture(scope="session")
def built_fmus(tmp_path_factory):
    """{file name: path} of freshly built FMUs (so the build step itself is under test)."""
    return build(tmp_path_factory.mktemp("build"), log=None)


@pytest.fixture(scope="session")
def plant_fmu(built_fmus):
    return built_fmus["HypersonicPlant.fmu"]


@pytest.fixture(scope="session")
def paper_run(built_fmus):
    """The seed's 60 s scenario through the three FMUs (HypersonicLoop.ssp), stop time and step from the SSD."""
    return simulate_ssp(built_fmus["HypersonicPlant.fmu"].with_name("HypersonicLoop.ssp"))


@pytest.fixture(scope="session")
def direct_runs():
    """The direct-loop runs of loop_cases, once per session, two at a time: {name: results}."""
    with ProcessPoolExecutor(2, mp_context=get_context("spawn")) as pool:
        return dict(zip(CASES, pool.map(run_case, CASES)))


@pytest.fixture
def system_folder(tmp_path, built_fmus):
    """An unpacked copy of the HypersonicLoop system with the built FMUs in resources/."""
    target = tmp_path / "HypersonicLoop"
    shutil.copytree(SYSTEM, target)
    for fmu in built_fmus.values():
        shutil.copy(fmu, target / "resources" / fmu.name)
    return target
