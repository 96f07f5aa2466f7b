"""Start-up cost of the command line against fmpy's: ``hypersonic-cosim --help``, ``fmpy --help`` and one-step runs.

    .venv/bin/python benchmarks/cli_startup.py [--rounds 15]

Interleaved rounds (one of each command per round, so the shared machine's load falls on all alike), each
command a fresh process timed from spawn to exit (wall time); prints the medians and their ratios to
``fmpy --help``. The goal: ``hypersonic-cosim --help`` within 1.3 times ``fmpy --help``. A one-step run
(``run SYSTEM --stop-time 0.001``) also unpacks and loads the system's three FMUs: its floor is fmpy doing
only that (benchmarks/fmpy_one_step.py: the same FMUs unpacked, loaded, stepped once, a CSV row), timed in
the same rounds, so the master's own cost is the run's ratio to that floor. Needs the built systems (make build).
"""
import argparse
import statistics
import subprocess
import sys
import tempfile
import time
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
BIN = Path(sys.executable).parent


def commands(out):
    runs = {"hypersonic-cosim --help": [str(BIN / "hypersonic-cosim"), "--help"],
            "fmpy --help": [str(BIN / "fmpy"), "--help"]}
    for system in ("HypersonicLoop", "HypersonicLoopAllNative"):
        path = str(ROOT / "build" / f"{system}.ssp")
        runs[f"one-step run, {system}"] = [str(BIN / "hypersonic-cosim"), "run", path, "--stop-time", "0.001",
                                           "--out", out]
        runs[f"fmpy floor, {system}"] = [sys.executable, str(ROOT / "benchmarks" / "fmpy_one_step.py"), path]
    return runs


def timed(command):
    start = time.perf_counter()
    subprocess.run(command, check=True, stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL)
    return time.perf_counter() - start


def main(argv=None):
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--rounds", type=int, default=15)
    args = parser.parse_args(argv)
    with tempfile.TemporaryDirectory() as out:
        runs = commands(out)
        for command in runs.values():  # warm the file cache and the .pyc files: not part of the measure
            timed(command)
        times = {name: [] for name in runs}
        for _ in range(args.rounds):
            for name, command in runs.items():
                times[name].append(timed(command))
    medians = {name: statistics.median(values) for name, values in times.items()}
    reference = medians["fmpy --help"]
    print(f"{args.rounds} interleaved rounds, median wall time per command (fresh process):")
    for name, median in medians.items():
        print(f"  {name:<40} {1000 * median:7.1f} ms   {median / reference:5.2f} x fmpy --help")
    ratio = medians["hypersonic-cosim --help"] / reference
    print(f"goal: hypersonic-cosim --help <= 1.3 x fmpy --help: {'met' if ratio <= 1.3 else 'NOT met'} "
          f"({ratio:.2f} x)")
    for system in ("HypersonicLoop", "HypersonicLoopAllNative"):
        run, floor = medians[f"one-step run, {system}"], medians[f"fmpy floor, {system}"]
        print(f"one-step run of {system}: {run / reference:.2f} x fmpy --help; its fmpy floor "
              f"{floor / reference:.2f} x; the master's own cost {run / floor:.2f} x the floor")
    return 0


if __name__ == "__main__":
    sys.exit(main())
