"""Monte Carlo campaigns (campaign/): dispersions, reproducible runs, faults, resume, the verdict.

Small campaigns of a short scenario (2 s) on the embedded Dask cluster.
"""
import json
import signal
import subprocess
import sys
import time
import tomllib
from pathlib import Path

import numpy as np
import pyarrow.parquet as pq
import pytest

from hypersonic_cosim.campaign.dispersions import draw, load_dispersions, parse_dispersions, run_generator
from hypersonic_cosim.campaign.engine import run_campaign
from hypersonic_cosim.campaign.summary import clopper_pearson_lower, verdict
from hypersonic_cosim.campaign.worker import RECORDED, TRACED, Job, run
from hypersonic_cosim.closed_loop.metrics import of_campaign_run
from hypersonic_cosim.master import read_results, simulate_ssp

COMMAND = str(Path(sys.executable).with_name("hypersonic-cosim"))
DEFAULT = Path(__file__).resolve().parents[1] / "ssp" / "HypersonicLoop" / "dispersions.toml"
SMALL = """
[[dispersion]]
variable = "plant.mass"
distribution = "uniform"
low = 9000.0
high = 9700.0
source = "test"

[[dispersion]]
variable = "plant.dalpha0"
distribution = "choice"
values = [0.0, 0.0, 0.2]

[[dispersion]]
variable = "plant.alpha_limit"
distribution = "choice"
values = [0.17453292519943295, 0.04]
"""


@pytest.fixture(scope="module")
def system(built_fmus):
    return next(iter(built_fmus.values())).with_name("HypersonicLoop.ssp")


def _write(tmp_path, text, name="dispersions.toml"):
    path = tmp_path / name
    path.write_text(text)
    return path


# -- the dispersions file ----------------------------------------------------------
def test_the_default_dispersions_name_every_uncertainty_with_its_source(system):
    dispersions = load_dispersions(DEFAULT)
    names = {d.variable for d in dispersions}
    assert names == {f"plant.{n}" for n in ("mass", "pitch_inertia", "reference_area", "mean_chord",
                                             "elevator_effectiveness", "engine_frequency", "engine_damping",
                                             "density_factor", "lift_factor", "drag_factor", "moment_factor",
                                             "thrust_factor", "coefficient_set", "dV0", "dh0", "dalpha0",
                                             "V_noise", "h_noise", "noise_seed", "V_dot_bias", "h_ddot_bias",
                                             "elevator_fault_time", "elevator_fault_factor")}
    assert all(d.source for d in dispersions)
    from hypersonic_cosim.campaign.engine import check_dispersions
    check_dispersions(system, dispersions)  # every reachable value is one the FMUs take


def test_draws_are_the_seed_sequences_children_and_respect_the_distributions():
    dispersions = parse_dispersions({"dispersion": [
        {"variable": "a.x", "distribution": "normal", "mean": 1.0, "std": 0.5, "truncate": 2.0},
        {"variable": "a.y", "distribution": "uniform", "low": -1.0, "high": 3.0},
        {"variable": "a.z", "distribution": "choice", "values": [1, 2, 3], "weights": [0, 1, 1]},
        {"variable": "a.n", "distribution": "integers", "low": 5, "high": 8}]})
    children = np.random.SeedSequence(7).spawn(50)
    for i in (0, 17, 49):  # run i alone draws what the i-th child of SeedSequence(7) draws
        assert run_generator(7, i).random() == np.random.default_rng(children[i]).random()
    values = np.array([list(draw(dispersions, 7, i).values()) for i in range(2000)])
    assert np.all(np.abs(values[:, 0] - 1.0) <= 1.0) and values[:, 0].std() == pytest.approx(0.44, rel=0.05)
    assert values[:, 1].min() >= -1.0 and values[:, 1].max() <= 3.0
    assert set(values[:, 2]) == {2.0, 3.0}  # weight 0: never drawn
    counts = np.unique(values[:, 3], return_counts=True)  # each of low ... high, alike (500 expected)
    assert list(counts[0]) == [5, 6, 7, 8] and all(abs(c - 500) < 80 for c in counts[1])
    assert isinstance(draw(dispersions, 7, 0)["a.n"], int)
    assert draw(dispersions, 7, 3) == draw(dispersions, 7, 3)


@pytest.mark.parametrize("text, message", [
    ('[[dispersion]]\nvariable = "plant.nonexistent"\ndistribution = "uniform"\nlow = 0.0\nhigh = 1.0\n',
     "parameter override 'plant.nonexistent'"),
    ('[[dispersion]]\nvariable = "plant.mass"\ndistribution = "lognormal"\nmean = 1.0\n',
     "dispersion 1 (plant.mass): distribution = 'lognormal' is not one of uniform, normal, choice, integers"),
    ('[[dispersion]]\nvariable = "plant.noise_seed"\ndistribution = "integers"\nlow = 0\nhigh = 1.5\n',
     "dispersion 1 (plant.noise_seed): high = 1.5 must be a whole number"),
    ('[[dispersion]]\nvariable = "plant.mass"\ndistribution = "uniform"\nlow = 2.0\nhigh = 1.0\n',
     "dispersion 1 (plant.mass): low = 2.0 must be below high = 1.0"),
    ('[[dispersion]]\nvariable = "plant.mass"\ndistribution = "uniform"\nlow = -5.0\nhigh = 1.0\n',
     "plant.mass"),  # below the FMU's min = 0
])
def test_a_bad_dispersions_file_is_refused_before_any_run(system, tmp_path, text, message):
    out = tmp_path / "campaign"
    done = subprocess.run([COMMAND, "montecarlo", str(system), "--dispersions", str(_write(tmp_path, text)),
                           "--runs", "2", "--out", str(out)], capture_output=True, text=True, timeout=120)
    assert done.returncode == 2, done.stderr
    lines = done.stderr.strip().splitlines()
    assert len(lines) == 1 and lines[0].startswith("hypersonic-cosim: refused: ") and message in lines[0], lines
    assert not (out / "parts").exists() or not list((out / "parts").iterdir())


# -- one run -------------------------------------------------------------------
def _job(system, index, dispersions, stop_time=2.0, metrics="hypersonic_cosim.closed_loop.metrics:of_campaign_run"):
    return Job(str(system), index, 5, dispersions, stop_time, None, "gauss-seidel", 10, metrics)


def test_a_reset_instance_gives_the_fresh_instances_bits(system):
    dispersions = load_dispersions(DEFAULT)
    fresh = run(_job(system, 4, dispersions))
    run(_job(system, 9, dispersions))  # another vehicle on the same instances
    again = run(_job(system, 4, dispersions))
    assert again.setup_seconds < fresh.setup_seconds  # reused: reset, not unpacked
    assert again.metrics == fresh.metrics
    for name in fresh.trace:
        assert np.array_equal(again.trace[name], fresh.trace[name]), name


def test_a_run_alone_reproduces_its_campaign_run_bit_for_bit(system):
    dispersions = load_dispersions(DEFAULT)
    outcome = run(_job(system, 6, dispersions))
    alone = simulate_ssp(system, stop_time=2.0, parameters=draw(dispersions, 5, 6), outputs=list(RECORDED))
    assert of_campaign_run(alone, outcome.drawn) == outcome.metrics
    for name, (signal_, minus) in TRACED.items():
        values = alone[signal_] - (alone[minus] if minus else 0.0)
        assert np.array_equal(values[::10].astype(np.float32), outcome.trace[name]), name


# -- campaigns ---------------------------------------------------------------------
@pytest.fixture(scope="module")
def small_campaign(system, tmp_path_factory):
    """6 runs of 2 s on 2 workers, seed 7: three of them fail (see below)."""
    out = tmp_path_factory.mktemp("campaign") / "small"
    dispersions = parse_dispersions(tomllib.loads(SMALL))
    result, table = run_campaign(system, dispersions, SMALL, 6, 7, out, workers=2, stop_time=2.0, flush_every=2)
    return out, result, table, dispersions


def test_a_campaign_stores_every_run_and_its_verdict(small_campaign):
    out, result, table, _ = small_campaign
    rows = table.to_pydict()
    assert rows["index"] == list(range(6)) and (out / "summary.md").exists() and (out / "traces.parquet").exists()
    assert result["runs"] == 6 and result["passed"] == 0  # 2 s: too short for the spec's windows
    traces = pq.read_table(out / "traces.parquet")
    assert set(traces.column_names) == {"index", "time", "e_V", "e_h", "delta_e", "beta_c"}


def test_failing_runs_are_recorded_with_their_reason(small_campaign):
    """Seed 7: runs 2 (alpha + 0.2 rad at the start: refused at initialization, fatal under pythonfmu: the worker
    loads the FMUs anew), 4 and 5 (alpha limit 0.04 rad: a step refused in flight) fail, with the FMU's reason."""
    _, result, table, dispersions = small_campaign
    rows = table.to_pydict()
    failures = dict(zip(rows["index"], rows["failure"]))
    assert failures[2].startswith("initialization: plant at t = 0.0 s: ") and \
        "invalid parameters: initial state: alpha = 0.231" in failures[2]
    for index in (4, 5):
        assert draw(dispersions, 7, index)["plant.alpha_limit"] == 0.04
        assert failures[index].startswith("plant at t = ") and "is beyond the limit |alpha| <= 0.04 rad" in \
            failures[index], failures[index]
    assert [failures[i] for i in (0, 1, 3)] == ["", "", ""]
    assert sorted(i for i, _ in result["failed"]) == [2, 4, 5]
    assert [rows["passed"][i] for i in (2, 4, 5)] == [False] * 3


def test_an_interrupted_campaign_resumes_where_it_stopped(system, tmp_path):
    out = tmp_path / "resumed"
    path = _write(tmp_path, SMALL)
    command = [COMMAND, "montecarlo", str(system), "--dispersions", str(path), "--runs", "12", "--seed", "4",
               "--out", str(out), "--stop-time", "2", "--workers", "1", "--batch", "1", "--no-figure"]
    process = subprocess.Popen(command, stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True)
    deadline = time.monotonic() + 120
    while len(list((out / "parts").glob("runs-*.parquet"))) < 3 and time.monotonic() < deadline:
        time.sleep(0.2)
    process.send_signal(signal.SIGINT)
    _, stderr = process.communicate(timeout=120)
    assert process.returncode == 130, stderr
    assert "interrupted: the finished runs are in" in stderr
    kept = {i for f in (out / "parts").glob("runs-*.parquet") for i in pq.read_table(f).column("index").to_pylist()}
    assert 3 <= len(kept) < 12
    seconds = {i: s for f in (out / "parts").glob("runs-*.parquet")
               for i, s in zip(*pq.read_table(f, columns=["index", "seconds"]).to_pydict().values())}
    done = subprocess.run(command, capture_output=True, text=True, timeout=300)
    assert done.returncode in (0, 1), done.stderr
    rows = pq.read_table(out / "runs.parquet").to_pydict()
    assert rows["index"] == list(range(12))
    for i, s in zip(rows["index"], rows["seconds"]):  # the kept runs were not run again
        if i in kept:
            assert s == seconds[i]


def test_a_resume_with_other_settings_is_refused(system, tmp_path):
    path = _write(tmp_path, SMALL)
    out = tmp_path / "c"
    (out).mkdir()
    (out / "campaign.json").write_text(json.dumps({"runs": 3}))
    done = subprocess.run([COMMAND, "montecarlo", str(system), "--dispersions", str(path), "--runs", "2",
                           "--out", str(out)], capture_output=True, text=True, timeout=120)
    assert done.returncode == 2 and "holds a campaign with other settings" in done.stderr


def test_a_worker_that_dies_is_replaced_and_its_run_recorded_as_crashed(system, tmp_path):
    text = ('[[dispersion]]\nvariable = "plant.dV0"\ndistribution = "choice"\nvalues = [0.0, 1.0]\n')
    dispersions = parse_dispersions(tomllib.loads(text))
    dying = {i for i in range(5) if draw(dispersions, 2, i)["plant.dV0"] == 1.0}
    assert dying and len(dying) < 5
    result, table = run_campaign(system, dispersions, text, 5, 2, tmp_path / "crash", workers=2, stop_time=1.0,
                                 metrics="campaign_hooks:die_when_dV0_is_one")
    rows = table.to_pydict()
    assert rows["index"] == list(range(5))
    for i, crashed, failure in zip(rows["index"], rows["crashed"], rows["failure"]):
        assert crashed == (i in dying) and (failure.startswith("crashed: ") if crashed else failure == "")
    assert {i for i, _ in result["crashed"]} == dying


def test_the_command_line_reproduces_one_run(system, small_campaign, tmp_path):
    out, _, table, _ = small_campaign
    done = subprocess.run([COMMAND, "run", str(system), "--from-campaign", str(out), "--run", "1",
                           "--out", str(tmp_path)], capture_output=True, text=True, timeout=120)
    assert done.returncode == 0, done.stderr
    alone = read_results(tmp_path / "results.arrows")
    rows = table.to_pydict()
    drawn = {k.removeprefix("drawn."): v[1] for k, v in rows.items() if k.startswith("drawn.")}
    figures = of_campaign_run(alone, drawn)
    assert figures["max_alpha_deg"] == rows["max_alpha_deg"][1] and figures["lambda_min"] == rows["lambda_min"][1]
    bad = subprocess.run([COMMAND, "run", str(system), "--from-campaign", str(out), "--run", "6",
                          "--out", str(tmp_path)], capture_output=True, text=True, timeout=60)
    assert bad.returncode == 2 and "--run 6: the campaign has runs 0 to 5" in bad.stderr


def test_clopper_pearson_lower_bound():
    """The bound's definition, P(X >= k | p) = 0.05 for X ~ B(n, p), solved directly; all of n passing gives
    0.05^(1/n) in closed form."""
    from scipy.optimize import brentq
    from scipy.stats import binom
    assert clopper_pearson_lower(1000, 1000) == pytest.approx(0.05 ** (1 / 1000), rel=1e-12)
    for k, n in ((990, 1000), (37, 40), (1, 5)):
        p = brentq(lambda q, k=k, n=n: binom.sf(k - 1, n, q) - 0.05, 1e-9, 1 - 1e-12, xtol=1e-14)
        assert clopper_pearson_lower(k, n) == pytest.approx(p, rel=1e-9)
    assert clopper_pearson_lower(0, 10) == 0.0


def test_verdict_counts_and_percentiles():
    import pyarrow as pa
    table = pa.table({"index": [0, 1, 2, 3], "passed": [True, True, False, False],
                      "failure": ["", "", "plant at t = 1 s: refused", "crashed: died"],
                      "crashed": [False, False, False, True], "velocity_error": [0.1, 0.3, None, None]})
    result = verdict(table)
    assert (result["runs"], result["passed"], result["rate"]) == (4, 2, 0.5)
    assert result["failed"] == [(2, "plant at t = 1 s: refused")] and result["crashed"] == [(3, "crashed: died")]
    assert result["percentiles"]["velocity_error"][-1] == 0.3 and result["worst"]["velocity_error"][0] == (1, 0.3)


@pytest.mark.parametrize("index, metric, published, b_respected", [
    (182, "velocity_error", 0.08987, True), (230, "altitude_error", 0.2902, True),
    # the throttle reaches 1, the fit's kink: the gain along the run falls below b there (2 runs of 1000)
    (1, "lambda_min", 65.65, False),
    # the elevator fault's largest deflection: effectiveness x 0.31 from 8.0 s
    (832, "max_elevator_deg", 10.69, True)])
def test_the_readmes_1000_run_campaign_worst_runs_reproduce_alone(system, index, metric, published, b_respected):
    """make campaign (seed 1, the default dispersions, the native FMUs): its worst runs, each run alone through
    the master on the pythonfmu FMUs (the same sensor noise to the bit)."""
    drawn = draw(load_dispersions(DEFAULT), 1, index)
    alone = simulate_ssp(system, stop_time=60.0, parameters=drawn, outputs=list(RECORDED))
    metrics = of_campaign_run(alone, drawn)
    assert metrics[metric] == pytest.approx(published, rel=5e-4)  # the README's four digits
    assert metrics["meets_spec"] and metrics["clean"] and metrics["b_respected"] == b_respected


def test_the_same_campaign_runs_on_an_existing_cluster_by_address(system, small_campaign, tmp_path):
    """--scheduler ADDRESS: a cluster this test starts on its own, reached only by its address; the rows equal the
    embedded cluster's, bit for bit (runs are pure functions of system, index and seed)."""
    from distributed import LocalCluster
    _, _, embedded, dispersions = small_campaign
    with LocalCluster(n_workers=1, threads_per_worker=1, processes=True, dashboard_address=":0") as cluster:
        _, table = run_campaign(system, dispersions, SMALL, 6, 7, tmp_path / "remote",
                                scheduler=cluster.scheduler_address, stop_time=2.0, flush_every=2)
    remote, local = table.sort_by("index"), embedded.sort_by("index")
    for column in ("index", "failure", "passed"):
        assert remote[column].to_pylist() == local[column].to_pylist(), column
    for column in ("velocity_error", "altitude_error", "max_alpha_deg"):  # NaN where a run failed: equal too
        np.testing.assert_array_equal(remote[column].to_numpy(zero_copy_only=False),
                                      local[column].to_numpy(zero_copy_only=False), err_msg=column)
