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
import itertools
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


#: tasks in flight per worker: enough to keep each busy, few enough that --runs 10**9 holds no more futures
IN_FLIGHT_PER_WORKER = 4


def quiet_shutdown():
    """Dask's own reports of a shutdown (a Ctrl-C, a worker stopped mid-task) silenced: its loggers to
    CRITICAL, so the campaign's one line is the only one."""
    import logging
    for name in ("distributed", "tornado", "asyncio", "bokeh"):
        logging.getLogger(name).setLevel(logging.CRITICAL)


def quiet_worker():
    """An embedded worker's Dask loggers silenced but for memory pressure: in our own cluster all a worker can
    say of a run reaches the campaign through the run's future (its outcome, its exception, a KilledWorker),
    and the scheduler lives in this process, so its own log adds only the teardown's race (a heartbeat to
    the scheduler just closed by a Ctrl-C: an ERROR and a traceback) and cancelled tasks' reports."""
    import logging
    logging.getLogger("distributed.worker").setLevel(logging.CRITICAL)
    logging.getLogger("distributed.worker.memory").setLevel(logging.WARNING)  # a worker near its memory limit


def execute(jobs, workers=None, scheduler=None, on_outcome=None):
    """Run ``jobs`` (any iterable, taken lazily) on Dask; calls ``on_outcome(outcome, crashed)`` as each
    finishes (in completion order)."""
    import signal

    import dask
    from distributed import Client, LocalCluster, as_completed
    from distributed.scheduler import KilledWorker

    from .worker import Outcome
    with dask.config.set({"distributed.scheduler.allowed-failures": 1}):
        cluster = None
        if scheduler is None:
            # the worker processes inherit an ignored SIGINT: a Ctrl-C at the terminal reaches the whole
            # process group, and each worker would print its own traceback; this process stops them
            previous = signal.signal(signal.SIGINT, signal.SIG_IGN)
            try:
                cluster = LocalCluster(n_workers=workers or os.cpu_count(), threads_per_worker=1, processes=True,
                                       dashboard_address=":0")  # any free port: never a clash
            finally:
                signal.signal(signal.SIGINT, previous)
        client = Client(scheduler or cluster)
        if cluster is not None:  # our own workers: their reports of a Ctrl-C's teardown silenced too
            from distributed.diagnostics.plugin import WorkerPlugin

            class QuietWorker(WorkerPlugin):
                def setup(self, worker):
                    quiet_worker()
            client.register_plugin(QuietWorker(), name="quiet-worker")
        _dashboard(client)
        try:
            jobs = iter(jobs)
            window = IN_FLIGHT_PER_WORKER * max(1, len(client.scheduler_info()["workers"]))
            futures = {}

            def submit(count):
                for job in itertools.islice(jobs, count):
                    futures[client.submit(run, job, key=f"run-{job.seed}-{job.index}", pure=False)] = job
            submit(window)
            running = as_completed(list(futures))
            for future in running:
                job = futures.pop(future)
                try:
                    outcome, crashed = future.result(), False
                except KilledWorker:
                    outcome = Outcome(job.index, draw(job.dispersions, job.seed, job.index), {},
                                      "crashed: the worker process died twice running it", {}, 0.0, 0.0)
                    crashed = True
                before = set(futures)
                submit(1)  # one in, one out: the in-flight count stays at the window
                running.update(set(futures) - before)
                on_outcome(outcome, crashed)
        except BaseException:
            quiet_shutdown()  # an interrupted or failed campaign: its one line, not Dask's reports of the teardown
            raise
        finally:
            client.close()
            if cluster is not None:
                cluster.close()


def jobs_to_run(settings, spec, dispersions, finished, step_size_of_system):
    """The jobs of the runs not yet ``finished``, made one at a time as they are taken (a generator: any
    ``runs`` the store can hold starts at once, in flat memory)."""
    return (job_of(settings, spec, dispersions, i, step_size_of_system) for i in range(settings["runs"])
            if i not in finished)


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
    for name, reason in store.set_aside:
        print(f"{name} set aside in parts/set-aside/ ({reason}): its runs run again", file=sys.stderr)
    todo = jobs_to_run(settings, spec, dispersions, finished, description.step_size)
    progress = CampaignProgress(runs, len(finished))

    def stored(outcome, crashed):
        row = row_of(outcome, seed, crashed)
        store.add(row, outcome.trace)
        progress.update(row)
        if store.pending >= flush_every:
            store.flush()

    try:
        if len(finished) < runs:
            execute(todo, workers, scheduler, stored)
    finally:
        progress.close()
        store.flush()
    table = store.consolidate()
    result = verdict(table, spec)
    text = markdown(result, settings, spec)
    if store.set_aside:
        text += "\nSet aside on resume (moved to parts/set-aside/, their runs run again):\n\n" + "".join(
            f"- {name}: {reason}\n" for name, reason in store.set_aside)
    (Path(out) / "summary.md").write_text(text)
    return result, table
