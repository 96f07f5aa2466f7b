"""A campaign's metrics, units and spec come from the system's own resources/spec.toml (issue 25): a
CoupledMasses campaign states the coupled masses' spec, in metres, not the hypersonic one."""
import subprocess
import sys
import zipfile
from pathlib import Path

import numpy as np
import pyarrow.parquet as pq
import pytest

from hypersonic_cosim.campaign.spec import parse_spec
from hypersonic_cosim.campaign.worker import RECORDED, TRACED
from hypersonic_cosim.closed_loop import coupled_masses, metrics
from hypersonic_cosim.master import read_results
from hypersonic_cosim.master.errors import SystemDescriptionError

ROOT = Path(__file__).resolve().parents[1]
COMMAND = str(Path(sys.executable).with_name("hypersonic-cosim"))
#: the coupled masses' own dispersions file, as a user runs it
MASSES_DISPERSIONS = (ROOT / "ssp" / "CoupledMasses" / "dispersions.toml").read_text()


def _spec(system):
    path = ROOT / "ssp" / system / "resources" / "spec.toml"
    return parse_spec(path.read_text(), str(path))


def test_the_hypersonic_spec_is_the_one_its_metrics_apply():
    spec = _spec("HypersonicLoop")
    limited = {m.name: (m.limit, m.window, m.unit) for m in spec.limited}
    assert limited == {"velocity_error": (metrics.TOLERANCE, metrics.VELOCITY_FROM, "ft/s"),
                       "altitude_error": (metrics.TOLERANCE, metrics.ALTITUDE_FROM, "ft")}
    assert spec.function == "hypersonic_cosim.closed_loop.metrics:of_campaign_run"
    assert spec.recorded == RECORDED and spec.traces == TRACED  # the worker's defaults are this spec's
    assert spec.sentence() == "max abs(V - V_d) < 1 ft/s after 20 s, max abs(h - h_d) < 1 ft after 25 s"


def test_the_coupled_masses_spec_is_the_theorems_residual_set():
    spec = _spec("CoupledMasses")
    assert [m.limit for m in spec.limited] == pytest.approx(coupled_masses.residual_set(), rel=1e-12)
    assert {m.window for m in spec.limited} == {coupled_masses.SETTLED_FROM}
    assert {m.unit for m in spec.limited} == {"m"}


@pytest.mark.parametrize("change, message", [
    (lambda t: t.replace(':of_campaign_run"', '"'), "metrics must be a 'module:function'"),
    (lambda t: t.replace("window = 25.0\n", "", 1), "a limit needs its window"),
    (lambda t: t.replace('trace = "e_q1"', 'trace = "e_q9"'), "trace 'e_q9' is not among traces"),
    (lambda t: t.replace('e_q1 = ["controller.e_q1"]', 'e_q1 = ["controller.nope"]'), "traces.e_q1 must be"),
    (lambda t: t.replace('unit = "N"', 'units = "N"', 1), "unknown units"),
    (lambda t: t + "[[", "not valid TOML"),
])
def test_a_malformed_spec_is_refused_naming_it(change, message):
    text = (ROOT / "ssp" / "CoupledMasses" / "resources" / "spec.toml").read_text()
    with pytest.raises(SystemDescriptionError, match="^spec.toml: .*" + message.replace("(", r"\(")):
        parse_spec(change(text), "spec.toml")


@pytest.fixture(scope="module")
def masses_system(built_fmus):
    return next(iter(built_fmus.values())).with_name("CoupledMasses.ssp")


def test_the_built_systems_carry_their_spec(masses_system):
    for name in ("CoupledMasses", "HypersonicLoop"):
        with zipfile.ZipFile(masses_system.with_name(f"{name}.ssp")) as archive:
            packed = archive.read("resources/spec.toml").decode()
        assert packed == (ROOT / "ssp" / name / "resources" / "spec.toml").read_text()


@pytest.fixture(scope="module")
def masses_campaign(masses_system, tmp_path_factory):
    folder = tmp_path_factory.mktemp("masses")
    (folder / "dispersions.toml").write_text(MASSES_DISPERSIONS)
    done = subprocess.run([COMMAND, "montecarlo", str(masses_system), "--dispersions", str(folder / "dispersions.toml"),
                           "--runs", "2", "--seed", "3", "--workers", "1", "--out", str(folder / "campaign")],
                          capture_output=True, text=True, timeout=300)
    return folder / "campaign", done


def test_a_coupled_masses_campaign_prints_the_coupled_masses_spec(masses_campaign):
    out, done = masses_campaign
    assert done.returncode in (0, 1), done.stderr
    assert "passed (spec met: max abs(e_q1) < 0.025 m after 25 s, max abs(e_q2) < 0.025 m after 25 s)" in done.stdout
    assert "V - V_d" not in done.stdout and "[ft" not in done.stdout and "velocity_error" not in done.stdout
    assert "| q1_error [m] |" in done.stdout and "| max_u1 [N] |" in done.stdout
    assert "- q1_error: " in done.stdout  # the worst runs by the spec's own metrics
    assert (out / "figure.png").read_bytes()[:4] == b"\x89PNG"


def test_the_campaigns_metrics_are_those_of_the_run_alone(masses_system, masses_campaign, tmp_path):
    """Run 1 alone through ``run --from-campaign``; its errors after 25 s computed here from the results file."""
    out, _ = masses_campaign
    done = subprocess.run([COMMAND, "run", str(masses_system), "--from-campaign", str(out), "--run", "1",
                           "--out", str(tmp_path)], capture_output=True, text=True, timeout=120)
    assert done.returncode == 0, done.stderr
    alone = read_results(tmp_path / "results.arrows")
    late = alone["time"] >= 25.0
    rows = pq.read_table(out / "runs.parquet").to_pydict()
    for q in ("q1", "q2"):
        assert rows[f"{q}_error"][1] == float(np.abs(alone[f"controller.e_{q}"][late]).max())
    assert rows["passed"][1] == (rows["q1_error"][1] < 0.025 and rows["q2_error"][1] < 0.025)
    traces = pq.read_table(out / "traces.parquet")
    assert set(traces.column_names) == {"index", "time", "e_q1", "e_q2", "u1", "u2"}


def test_a_system_without_a_spec_is_refused_before_any_run(masses_system, tmp_path):
    bare = tmp_path / "Bare.ssp"
    with zipfile.ZipFile(masses_system) as source, zipfile.ZipFile(bare, "w") as target:
        for entry in source.namelist():
            if entry != "resources/spec.toml":
                target.writestr(entry, source.read(entry))
    (tmp_path / "d.toml").write_text(MASSES_DISPERSIONS)
    done = subprocess.run([COMMAND, "montecarlo", str(bare), "--dispersions", str(tmp_path / "d.toml"), "--runs", "2",
                           "--out", str(tmp_path / "c")], capture_output=True, text=True, timeout=120)
    assert done.returncode == 2
    lines = done.stderr.splitlines()
    assert len(lines) == 1 and lines[0].startswith("hypersonic-cosim: refused: ") and \
        "resources/spec.toml: no campaign spec in the system" in lines[0], lines
