"""Time the paper scenario through the SSP master (three FMUs) and through the direct loop, in one run.

    .venv/bin/python benchmarks/closed_loop_speed.py [--stop-time 60] [--repeat 1]

Prints both wall times, their ratio (master / direct) and the real-time factors.
The machine is shared: compare the ratio of one run, not absolute times across runs.
Needs the built system (make build).
"""
import argparse
import dataclasses
import tempfile
import time
from pathlib import Path

from closed_loop.direct import run as run_direct
from closed_loop.scenario import Scenario
from cosim.master import run as run_master

SYSTEM = Path(__file__).resolve().parents[1] / "build" / "HypersonicLoop.ssp"


def _timed(function):
    start = time.perf_counter()
    function()
    return time.perf_counter() - start


def main():
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--stop-time", type=float, default=60.0)
    parser.add_argument("--repeat", type=int, default=1, help="alternate the two this many times, keep the best")
    args = parser.parse_args()
    scenario = dataclasses.replace(Scenario(), duration=args.stop_time)
    master, direct = [], []
    with tempfile.TemporaryDirectory() as out:
        for _ in range(args.repeat):
            master.append(_timed(lambda: run_master(SYSTEM, Path(out) / "results.csv", stop_time=args.stop_time)))
            direct.append(_timed(lambda: run_direct(scenario)))
    steps = round(args.stop_time / scenario.step)
    m, d = min(master), min(direct)
    print(f"{args.stop_time:g} s at {scenario.step:g} s ({steps} steps)")
    print(f"master (3 FMUs, SSP): {m:7.2f} s  {1e6 * m / steps:6.1f} us/step  real-time factor {args.stop_time / m:5.2f}")
    print(f"direct loop (cores):  {d:7.2f} s  {1e6 * d / steps:6.1f} us/step  real-time factor {args.stop_time / d:5.2f}")
    print(f"ratio master / direct: {m / d:.2f}")


if __name__ == "__main__":
    main()
