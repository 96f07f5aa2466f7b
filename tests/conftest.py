"""Shared fixtures: the FMUs are built once per test session, by the project's own build step."""
import pytest

import build_fmus


@pytest.fixture(scope="session")
def built_fmus(tmp_path_factory):
    """{file name: path} of freshly built FMUs (so the build step itself is under test)."""
    out = tmp_path_factory.mktemp("build")
    build_fmus.main(["--out", str(out)])
    return {name: out / name for name, *_ in build_fmus.FMUS}


@pytest.fixture(scope="session")
def plant_fmu(built_fmus):
    return built_fmus["HypersonicPlant.fmu"]
