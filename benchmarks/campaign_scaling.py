"""Campaign scaling: the same 40-run campaign on 1 and on 2 local workers, in one run.

    .venv/bin/python benchmarks/campaign_scaling.py [--runs 40] [--stop-time 10]

Prints the wall time of each, the speed-up, and the per-run overhead beyond the
simulation itself: the FMUs' reset and initialization (``setup_seconds``, measured in
the worker) and what the campaign adds around the runs (scheduling, transfers,
storage: the wall time times the workers, less the runs' own time, per run). The
cluster's start is timed apart. Interleaved rounds, best of each (a shared machine).
"""
import argparse
import shutil
import tempfile
import time
from pathlib import Path

import numpy as np

from hypersonic_cosim.campaign.dispersions import load_dispersions
from hypersonic_cosim.campaign.engine import run_campaign

ROOT = Path(__file__).resolve().parents[1]


def one(system, dispersions, text, runs, stop_time, workers, folder):
    shutil.rmtree(folder, ignore_errors=True)
    start = time.perf_counter()
    _, table = run_campaign(system, dispersions, text, runs, 1, folder, workers=workers, stop_time=stop_time)
    wall = time.perf_counter() - start
    rows = table.to_pydict()
    return wall, np.array(rows["seconds"]), np.array(rows["setup_seconds"])


def main():
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--runs", type=int, default=40)
    parser.add_argument("--stop-time", type=float, default=10.0, help="[s] of each run")
    parser.add_argument("--rounds", type=int, default=2)
    args = parser.parse_args()
    system = ROOT / "build" / "HypersonicLoop.ssp"
    path = ROOT / "ssp" / "HypersonicLoop" / "dispersions.toml"
    dispersions, text = load_dispersions(path), path.read_text()
    best = {}
    with tempfile.TemporaryDirectory() as work:
        for _ in range(args.rounds):
            for workers in (1, 2):
                result = one(system, dispersions, text, args.runs, args.stop_time, workers, Path(work) / "c")
                if workers not in best or result[0] < best[workers][0]:
                    best[workers] = result
    print(f"{args.runs} runs of {args.stop_time:g} s, best of {args.rounds} interleaved rounds")
    for workers, (wall, seconds, setup) in best.items():
        around = (wall * workers - seconds.sum()) / len(seconds)
        print(f"  {workers} worker(s): {wall:6.1f} s wall; per run {seconds.mean():.3f} s in the worker, of which "
              f"reset + initialization {1e3 * np.median(setup):.1f} ms (median; first load "
              f"{1e3 * setup.max():.0f} ms); around the runs {1e3 * around:.0f} ms per run (cluster start included)")
    print(f"speed-up 1 -> 2 workers: {best[1][0] / best[2][0]:.2f}")


if __name__ == "__main__":
    main()
