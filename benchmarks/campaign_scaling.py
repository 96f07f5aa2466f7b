"""Campaign scaling: the same campaign on 1 and on 2 local workers, in one run, and where its time goes.

    .venv/bin/python benchmarks/campaign_scaling.py [--system build/HypersonicLoop.ssp] [--runs 40]
        [--stop-time 10] [--workers 1 2] [--rounds 2]

Prints the wall time of each (``run_campaign`` in this process: no interpreter start-up, no figure), the
speed-up, and where the time goes: the cluster's start (LocalCluster: the worker processes spawned and
registered) and close, the wait from the cluster's start to the first outcome (the workers' imports, the
first load of the FMUs, the first run), the runs themselves (their own time in the workers, of which reset and
initialization, ``setup_seconds``: the first load of a worker is its largest; and the CPU time the worker
processes had, which says on a shared machine whether they got their cores), storing (this process: rows and
traces added, parts flushed, consolidated), and the rest (reading the system, checking the dispersions, the
verdict and summary, scheduling and transfers). Interleaved rounds, best of each (a shared machine).
"""
import argparse
import shutil
import tempfile
import time
from pathlib import Path

import distributed
import numpy as np

from hypersonic_cosim.campaign import store
from hypersonic_cosim.campaign.dispersions import load_dispersions
from hypersonic_cosim.campaign.engine import run_campaign

ROOT = Path(__file__).resolve().parents[1]


class Clock:
    """Seconds spent in the cluster's start and close and in the store's calls, and when the first outcome came:
    the engine's own objects, timed in place for one campaign."""

    def __init__(self):
        self.spent, self.marks, self.cpu = {}, {}, 0.0

    def add(self, name, seconds):
        self.spent[name] = self.spent.get(name, 0.0) + seconds

    def timed(self, name, function, first=None):
        def call(*args, **kwargs):
            start = time.perf_counter()
            if first is not None:
                self.marks.setdefault(first, start)
            try:
                return function(*args, **kwargs)
            finally:
                self.add(name, time.perf_counter() - start)
        return call


def one(system, dispersions, text, runs, stop_time, workers, folder):
    clock = Clock()
    cluster, methods = distributed.LocalCluster, {m: getattr(store.CampaignStore, m) for m in ("add", "flush",
                                                                                                  "consolidate")}

    class TimedCluster(cluster):
        def __init__(self, *args, **kwargs):
            clock.timed("cluster start", super().__init__)(*args, **kwargs)
            clock.marks["cluster started"] = time.perf_counter()

        def close(self, *args, **kwargs):
            # the CPU the workers had, against the wall time: on a shared machine, the cores they did not get
            with distributed.Client(self) as client:
                clock.cpu = sum(client.run(time.process_time).values())
            return clock.timed("cluster close", super().close)(*args, **kwargs)

    distributed.LocalCluster = TimedCluster  # the engine imports it when it starts a cluster
    for name, method in methods.items():
        setattr(store.CampaignStore, name, clock.timed("storing", method, "first outcome" if name == "add" else None))
    shutil.rmtree(folder, ignore_errors=True)
    try:
        start = time.perf_counter()
        _, table = run_campaign(system, dispersions, text, runs, 1, folder, workers=workers, stop_time=stop_time)
        wall = time.perf_counter() - start
    finally:
        distributed.LocalCluster = cluster
        for name, method in methods.items():
            setattr(store.CampaignStore, name, method)
    rows = table.to_pydict()
    first = clock.marks["first outcome"] - clock.marks["cluster started"]
    return wall, np.array(rows["seconds"]), np.array(rows["setup_seconds"]), clock.spent, first, clock.cpu


def main(argv=None):
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--system", type=Path, default=ROOT / "build" / "HypersonicLoop.ssp")
    parser.add_argument("--dispersions", type=Path, default=ROOT / "ssp" / "HypersonicLoop" / "dispersions.toml")
    parser.add_argument("--runs", type=int, default=40)
    parser.add_argument("--stop-time", type=float, default=10.0, help="[s] of each run")
    parser.add_argument("--workers", type=int, nargs="+", default=[1, 2])
    parser.add_argument("--rounds", type=int, default=2)
    args = parser.parse_args(argv)
    dispersions, text = load_dispersions(args.dispersions), args.dispersions.read_text()
    best = {}
    with tempfile.TemporaryDirectory() as work:
        for _ in range(args.rounds):
            for workers in args.workers:
                result = one(args.system, dispersions, text, args.runs, args.stop_time, workers, Path(work) / "c")
                if workers not in best or result[0] < best[workers][0]:
                    best[workers] = result
    print(f"{args.system.name}: {args.runs} runs of {args.stop_time:g} s, best of {args.rounds} interleaved rounds")
    for workers, (wall, seconds, setup, spent, first, cpu) in best.items():
        runs_wall = seconds.sum() / workers  # the runs' own time, shared by the workers
        rest = wall - runs_wall - spent["cluster start"] - spent["cluster close"] - spent["storing"]
        print(f"  {workers} worker(s): {wall:6.1f} s wall ({args.runs / wall:.1f} runs/s); the runs "
              f"{seconds.sum():.1f} s in the workers ({1e3 * seconds.mean():.0f} ms a run, {runs_wall:.1f} s of wall "
              f"over {workers}), of which reset + initialization {1e3 * np.median(setup):.1f} ms (median; first "
              f"load {1e3 * setup.max():.0f} ms); cluster start {spent['cluster start']:.2f} s, first outcome "
              f"{first:.2f} s after it, close {spent['cluster close']:.2f} s; storing {spent['storing']:.2f} s; "
              f"the rest {rest:.2f} s; the workers' CPU {cpu:.1f} s ({cpu / wall:.2f} cores over the wall time)")
    if 1 in best and 2 in best:
        print(f"speed-up 1 -> 2 workers: {best[1][0] / best[2][0]:.2f}")


if __name__ == "__main__":
    main()
