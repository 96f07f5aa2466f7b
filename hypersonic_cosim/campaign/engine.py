"""A campaign on Dask: the runs as tasks, their outcomes stored as they finish.

By default an embedded ``LocalCluster`` of process workers, one thread each
(pythonfmu holds the GIL on every FMI call: threads would only take turns), as
many as cores; ``scheduler`` sends the same tasks to an existing cluster.
A task is :func:`hypersonic_cosim.campaign.worker.run` of one :class:`~hypersonic_cosim.campaign.worker.Job`.

Faults: a run an FMU refuses is an outcome with its reason (failed). A worker
process that dies is replaced by its nanny and the scheduler gives its task to
another worker once (``distributed.scheduler.allowed-failures = 1`` on the
embedded cluster; an existing cluster keeps its own setting); a task that
kills a worker twice is recorded as crashed. Re-running with the same folder
skips the stored runs.

What a run records, its metrics function and the spec the summary states are the system's own
(``resources/spec.toml``, :mod:`hypersonic_cosim.campaign.spec`), stored in the campaign's settings.
"""
import hashlib
import os
import sys
from pathlib import Path

from hypersonic_cosim.master.simulation import check_parameters
from hypersonic_cosim.progress import Progress, percent_eta

from .dispersions import draw
from .spec import read_spec
from .store import CampaignStore
from .summary import markdown, verdict
from .worker import Job, run


def check_dispersions(system, dispersions):
    """Refuse, before any run, a dispersion whose variable or reachable values the FMUs would refuse (as --set)."""
    extremes = []
    for d in dispersions:
        for value in d.extremes():
            extremes.append({d.variable: value})
    check_parameters(system, extremes)


def _digest(path):
    path = Path(path)
    if path.is_dir():
        path = path / "SystemStructure.ssd"
    return hashlib.sha256(path.read_bytes()).hexdigest()


def settings_of(system, dispersions_text, runs, seed, stop_time, step_size, algorithm, trace_interval, metrics,
                spec):
    return {"system": str(system), "system_sha256": _digest(system), "dispersions": dispersions_text,
            "runs": runs, "seed": seed, "stop_time": stop_time, "step_size": step_size, "algorithm": algorithm,
            "trace_interval": trace_interval, "metrics": metrics, "spec": spec.text}


def job_of(settings, spec, dispersions, index, step_size_of_system):
    every = max(1, round(settings["trace_interval"] / (settings["step_size"] or step_size_of_system)))
    return Job(str(Path(settings["system"]).resolve()), index, settings["seed"], dispersions, settings["stop_time"],
               settings["step_size"], settings["algorithm"], every, settings["metrics"], spec.recorded, spec.traces)


def row_of(outcome, seed, crashed=False):
    row = {"index": outcome.index, "seed": seed}
    row.update({f"drawn.{k}": float(v) for k, v in outcome.drawn.items()})
    row.update(outcome.metrics)
    row.update(passed=bool(outcome.metrics.get("meets_spec", False)) and not outcome.failure,
               failure=outcome.failure, crashed=crashed, seconds=outcome.seconds, setup_seconds=outcome.setup_seconds)
    return row


class CampaignProgress:
    """Runs done of the total (the resumed ones included), those not passed, the ETA: a bar on a terminal,
    else a line every ~5 s (:class:`hypersonic_cosim.progress.Progress`)."""

    def __init__(self, total, done):
        self.failed = 0
        self.shown = Progress(total, self._line, initial=done, unit="run", desc="campaign")

    def _line(self, done, eta):
        total = self.shown.total
        return f"{done} of {total} runs done, {self.failed} not passed, {percent_eta(done, total, eta)}"

    def update(self, row):
        self.failed += not row["passed"]
        self.shown.update(self.shown.done + 1, f"{self.failed} not passed")

    def close(self):
        self.shown.close()


def _dashboard(client):
    """The Dask dashboard's address on stderr, where it serves (it needs bokeh)."""
    import importlib.util
    if importlib.util.find_spec("bokeh") is not None:
        print(f"Dask dashboard: {client.dashboard_link}", file=sys.stderr)


def execute(jobs, workers=None, scheduler=None, on_outcome=None):
    """Run ``jobs`` on Dask; calls ``on_outcome(outcome, crashed)`` as each finishes (in completion order)."""
    import dask
    from distributed import Client, LocalCluster, as_completed
    from distributed.scheduler import KilledWorker

    from .worker import Outcome
    with dask.config.set({"distributed.scheduler.allowed-failures": 1}):
        cluster = None
        if scheduler is None:
            cluster = LocalCluster(n_workers=workers or os.cpu_count(), threads_per_worker=1, processes=True,
                                   dashboard_address=":0")  # any free port: never a clash
        client = Client(scheduler or cluster)
        _dashboard(client)
        try:
            futures = {client.submit(run, job, key=f"run-{job.seed}-{job.index}", pure=False): job for job in jobs}
            for future in as_completed(futures):
                job = futures[future]
                try:
                    outcome, crashed = future.result(), False
                except KilledWorker:
                    outcome = Outcome(job.index, draw(job.dispersions, job.seed, job.index), {},
                                      "crashed: the worker process died twice running it", {}, 0.0, 0.0)
                    crashed = True
                on_outcome(outcome, crashed)
        finally:
            client.close()
            if cluster is not None:
                cluster.close()


def run_campaign(system, dispersions, dispersions_text, runs, seed, out, workers=None, scheduler=None,
                 stop_time=None, step_size=None, algorithm="gauss-seidel", trace_interval=0.02,
                 metrics=None, flush_every=20):
    """Run (or resume) a campaign into ``out``; returns (verdict, runs table). ``metrics`` ("module:function")
    replaces the spec's function (a test's hook); the system's spec (resources/spec.toml) is refused if absent."""
    from hypersonic_cosim.master.ssd import read_system
    description = read_system(system)
    spec = read_spec(description)
    stop_time = description.stop_time if stop_time is None else stop_time
    check_dispersions(system, dispersions)
    settings = settings_of(system, dispersions_text, runs, seed, stop_time, step_size, algorithm, trace_interval,
                           metrics or spec.function, spec)
    store = CampaignStore(out)
    finished = store.open(settings)
    todo = [job_of(settings, spec, dispersions, i, description.step_size) for i in range(runs) if i not in finished]
    progress = CampaignProgress(runs, len(finished))

    def stored(outcome, crashed):
        row = row_of(outcome, seed, crashed)
        store.add(row, outcome.trace)
        progress.update(row)
        if store.pending >= flush_every:
            store.flush()

    try:
        if todo:
            execute(todo, workers, scheduler, stored)
    finally:
        progress.close()
        store.flush()
    table = store.consolidate()
    result = verdict(table, spec)
    (Path(out) / "summary.md").write_text(markdown(result, settings, spec))
    return result, table
