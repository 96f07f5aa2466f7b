"""Campaign folders that heal: a damaged or foreign part is set aside and its runs run again; a cut
campaign.json is refused in one line; the job list is made lazily; Ctrl-C prints one line.
"""
import os
import shutil
import signal
import subprocess
import sys
import time
import tracemalloc
from pathlib import Path
from types import SimpleNamespace

import pyarrow as pa
import pyarrow.parquet as pq
import pytest

from hypersonic_cosim.campaign.store import CampaignMismatch, CampaignStore

ROOT = Path(__file__).resolve().parents[1]
SYSTEM = ROOT / "build" / "HypersonicLoop.ssp"
COMMAND = str(Path(sys.executable).with_name("hypersonic-cosim"))
SETTINGS = {"system": "s.ssp", "system_sha256": "0" * 64, "dispersions": "", "runs": 9, "seed": 3,
            "stop_time": 2.0, "step_size": None, "algorithm": "gauss-seidel", "trace_interval": 0.02,
            "metrics": "m:f", "spec": ""}


def _stored(folder, batches):
    """A campaign folder with a part per batch of run indices; returns its store."""
    store = CampaignStore(folder)
    assert store.open(SETTINGS) == set()
    for batch in batches:
        for i in batch:
            store.add({"index": i, "seed": SETTINGS["seed"], "passed": True}, {"time": [0.0, 1.0], "e": [1, 2]})
        store.flush()
    return store


def test_a_resume_reads_its_own_parts_and_sets_aside_the_rest(tmp_path):
    parts = tmp_path / "parts"
    _stored(tmp_path, [[0, 1], [2, 3], [4, 5]])
    cut = parts / "runs-00001.parquet"
    cut.write_bytes(cut.read_bytes()[:-40])                                      # damaged: cut short
    shutil.copy(parts / "runs-00000.parquet", parts / "runs-copy.parquet")        # not a name it writes
    shutil.copy(parts / "runs-00002.parquet", parts / "runs-00007.parquet")       # a copy: runs stored twice
    pq.write_table(pa.table({"index": [8], "seed": [3]}), parts / "runs-00008.parquet")  # not written by it
    (parts / "traces-00009.parquet").write_bytes(b"PAR1")                         # traces without runs
    (parts / "runs-00010.parquet").symlink_to(parts / "runs-00000.parquet")      # a link
    store = CampaignStore(tmp_path)
    assert store.open(SETTINGS) == {0, 1, 4, 5}  # part 1's runs (2, 3) run again
    aside = dict(store.set_aside)
    assert set(aside) == {f"parts/{n}" for n in ("runs-00001.parquet", "traces-00001.parquet", "runs-copy.parquet",
                                                 "runs-00007.parquet", "runs-00008.parquet", "traces-00009.parquet",
                                                 "runs-00010.parquet")}
    assert aside["parts/runs-00001.parquet"].startswith("damaged")
    assert "already stored" in aside["parts/runs-00007.parquet"]
    assert "not written by this campaign" in aside["parts/runs-00008.parquet"]
    assert sorted(p.name for p in (parts / "set-aside").iterdir()) == sorted(n.split("/")[1] for n in aside)
    store.add({"index": 2, "seed": 3, "passed": True}, {})
    store.add({"index": 3, "seed": 3, "passed": True}, {})
    store.flush()  # numbered after every part seen, set aside or not: nothing overwritten
    assert (parts / "runs-00010.parquet").exists() and not (parts / "runs-00010.parquet").is_symlink()
    assert store.consolidate().column("index").to_pylist() == [0, 1, 2, 3, 4, 5]
    again = CampaignStore(tmp_path)
    assert again.open(SETTINGS) == {0, 1, 2, 3, 4, 5} and again.set_aside == []


def test_a_part_of_another_seed_or_out_of_range_is_set_aside(tmp_path):
    _stored(tmp_path, [[0], [1]])
    other = CampaignStore(tmp_path / "other")
    other.open({**SETTINGS, "seed": 4})
    other.add({"index": 5, "seed": 4}, {})
    other.flush()
    shutil.copy(tmp_path / "other" / "parts" / "runs-00000.parquet", tmp_path / "parts" / "runs-00005.parquet")
    store = CampaignStore(tmp_path)
    assert store.open(SETTINGS) == {0, 1}
    assert [name for name, _ in store.set_aside] == ["parts/runs-00005.parquet"]


@pytest.mark.parametrize("text", ['{"runs": 9, "se', "", "\xff", "[]", "null"])
def test_a_cut_campaign_json_is_refused_in_one_line(tmp_path, text):
    (tmp_path / "campaign.json").write_bytes(text.encode("latin-1"))
    with pytest.raises(CampaignMismatch) as refused:
        CampaignStore(tmp_path).open(SETTINGS)
    assert "\n" not in str(refused.value) and "campaign.json" in str(refused.value)


def test_the_job_list_of_a_billion_runs_starts_at_once_in_flat_memory():
    from hypersonic_cosim.campaign.dispersions import parse_dispersions
    from hypersonic_cosim.campaign.engine import jobs_to_run
    spec = SimpleNamespace(recorded=("plant.h",), traces={})  # what a job takes of the system's spec
    dispersions = parse_dispersions({"dispersion": [{"variable": "plant.mass", "distribution": "uniform",
                                                      "low": 1.0, "high": 2.0}]})
    settings = {**SETTINGS, "runs": 10**9, "step_size": 1e-3}
    tracemalloc.start()
    started = time.perf_counter()
    jobs = jobs_to_run(settings, spec, dispersions, {0, 2}, 1e-3)
    first = [next(jobs) for _ in range(3)]
    seconds = time.perf_counter() - started
    peak = tracemalloc.get_traced_memory()[1]
    tracemalloc.stop()
    assert [job.index for job in first] == [1, 3, 4]
    assert seconds < 1 and peak < 1 << 20, (seconds, peak)


def _montecarlo(out, dispersions, runs):
    return [COMMAND, "montecarlo", str(SYSTEM), "--dispersions", str(dispersions), "--runs", str(runs), "--seed",
            "5", "--out", str(out), "--stop-time", "1", "--workers", "1", "--batch", "1", "--no-figure"]


def test_ctrl_c_prints_one_line_and_a_damaged_folder_heals_on_resume(tmp_path):
    dispersions = tmp_path / "d.toml"
    dispersions.write_text('[[dispersion]]\nvariable = "plant.mass"\ndistribution = "uniform"\nlow = 9000.0\n'
                           'high = 9700.0\n')
    out = tmp_path / "c"
    command = _montecarlo(out, dispersions, 8)
    process = subprocess.Popen(command, stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True,
                               start_new_session=True)
    deadline = time.monotonic() + 120
    while len(list((out / "parts").glob("runs-*.parquet"))) < 3 and time.monotonic() < deadline:
        time.sleep(0.2)
    os.killpg(process.pid, signal.SIGINT)  # as a terminal's Ctrl-C: the whole process group, workers included
    _, stderr = process.communicate(timeout=120)
    assert process.returncode == 130, stderr
    lines = [line for line in stderr.splitlines() if " runs done, " not in line]  # the progress lines
    assert lines == [f"hypersonic-cosim: interrupted: the finished runs are in {out}; the same command resumes"]
    parts = sorted((out / "parts").glob("runs-*.parquet"))
    damaged = parts[0]
    lost = pq.read_table(damaged).column("index").to_pylist()
    damaged.write_bytes(damaged.read_bytes()[:100])
    shutil.copy(parts[1], out / "parts" / "runs-copy.parquet")
    done = subprocess.run(command, capture_output=True, text=True, timeout=300)
    assert done.returncode in (0, 1), done.stderr
    assert f"parts/{damaged.name} set aside" in done.stderr
    assert pq.read_table(out / "runs.parquet").column("index").to_pylist() == list(range(8))
    summary = (out / "summary.md").read_text()
    assert f"- parts/{damaged.name}: damaged" in summary and "- parts/runs-copy.parquet: not a part" in summary
    assert lost and (out / "parts" / "set-aside" / damaged.name).exists()


def test_an_embedded_worker_keeps_the_teardowns_race_off_the_terminal():
    """The race the Ctrl-C test above can lose (1 in 4 runs under load): a worker's heartbeat to the scheduler
    the interrupt just closed logs an ERROR and a traceback on the terminal. Our own workers drop it, and keep
    reporting memory pressure."""
    import logging

    from hypersonic_cosim.campaign.engine import quiet_worker
    names = ("distributed.worker", "distributed.worker.memory")
    levels = [logging.getLogger(name).level for name in names]
    try:
        quiet_worker()
        worker, memory = (logging.getLogger(name) for name in names)
        assert not worker.isEnabledFor(logging.ERROR)  # "Failed to communicate with scheduler during heartbeat."
        assert not logging.getLogger("distributed.worker.state_machine").isEnabledFor(logging.ERROR)
        assert memory.isEnabledFor(logging.WARNING)
    finally:
        for name, level in zip(names, levels):
            logging.getLogger(name).setLevel(level)


def test_a_full_disk_stops_the_campaign_in_one_line_and_the_resume_loses_no_run(tmp_path, monkeypatch, capsys):
    import errno

    import hypersonic_cosim.campaign.store as store
    from hypersonic_cosim.cli import main
    dispersions = tmp_path / "d.toml"
    dispersions.write_text('[[dispersion]]\nvariable = "plant.mass"\ndistribution = "uniform"\nlow = 9000.0\n'
                           'high = 9700.0\n')
    out = tmp_path / "c"
    command = _montecarlo(out, dispersions, 4)[1:]
    written = store._write_parquet
    calls = []

    def filling(table, path):  # the disk fills at the third part file
        calls.append(path)
        if len(calls) == 3:
            raise OSError(errno.ENOSPC, os.strerror(errno.ENOSPC), str(path))
        written(table, path)
    monkeypatch.setattr(store, "_write_parquet", filling)
    assert main(command) == 1
    err = [line for line in capsys.readouterr().err.splitlines() if " runs done, " not in line]
    assert len(err) == 1 and err[0].startswith("hypersonic-cosim: campaign stopped: cannot write ") and \
        "No space left on device" in err[0] and "the same command resumes" in err[0], err
    assert not list((out / "parts").glob("*.partial"))
    monkeypatch.setattr(store, "_write_parquet", written)
    assert main(command) in (0, 1)
    assert pq.read_table(out / "runs.parquet").column("index").to_pylist() == [0, 1, 2, 3]
