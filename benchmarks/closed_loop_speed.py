"""Per-step cost of the paper scenario through the master: pythonfmu and native plant, direct loop, an earlier master.

    .venv/bin/python benchmarks/closed_loop_speed.py [--stop-time 60] [--repeat 3] [--baseline c924460]

In one run, interleaved (one of each per round, ``--repeat`` rounds, best of
each kept): the master (three FMUs, Gauss-Seidel and Jacobi, every output
recorded at every step into the default results file), the same master with
the native plant FMU in the plant's place (HypersonicLoopNative.ssp), the
direct loop over the same cores (compiled, as the FMUs ship them:
hypersonic_cosim.builder.compiled), and the master of the baseline commit, checked out and built
into a temporary folder (its own cores and FMUs, this environment's
packages), recording as it did (CSV). Each run is a fresh process; its cost
is the wall time of the run call (set-up included) over its steps. The
machine is shared: compare ratios within one run, not times across runs.
Needs the built system (make build) and git.
"""
import argparse
import json
import subprocess
import sys
import tempfile
from pathlib import Path

from hypersonic_cosim.builder.compiled import compiled_package

ROOT = Path(__file__).resolve().parents[1]
SYSTEM = ROOT / "build" / "HypersonicLoop.ssp"
NATIVE_SYSTEM = ROOT / "build" / "HypersonicLoopNative.ssp"

MASTER = """
import json, sys, time
from hypersonic_cosim.master import simulate_ssp
start = time.perf_counter()
simulate_ssp(sys.argv[1], stop_time=float(sys.argv[2]), algorithm=sys.argv[3], output_file=sys.argv[4],
             in_memory=False)
print(json.dumps(time.perf_counter() - start))
"""
DIRECT = """
import dataclasses, importlib, importlib.abc, importlib.util, json, sys, time
sys.path[:0] = sys.argv[2].split("|")  # the cores as the FMUs ship them: compiled beside their sources


class Shipped(importlib.abc.MetaPathFinder, importlib.abc.Loader):
    # hypersonic_cosim.fmu_X... is the compiled fmu_X... the FMUs carry (one module object under both names)
    def find_spec(self, name, path=None, target=None):
        shipped = name.partition(".")[2]
        if name.startswith("hypersonic_cosim.fmu_") and shipped.split(".")[0] in PACKAGES:
            return importlib.util.spec_from_loader(name, self)
    def create_module(self, spec):
        return importlib.import_module(spec.name.partition(".")[2])
    def exec_module(self, module):
        pass


PACKAGES = ("fmu_plant", "fmu_controller", "fmu_reference")
sys.meta_path.insert(0, Shipped())
from hypersonic_cosim.closed_loop.direct import run
import hypersonic_cosim.fmu_controller.controller as controller, hypersonic_cosim.fmu_plant.dynamics as dynamics
assert controller.__file__.endswith(".so") and dynamics.__file__.endswith(".so")
from hypersonic_cosim.closed_loop.scenario import Scenario
scenario = dataclasses.replace(Scenario(), duration=float(sys.argv[1]))
start = time.perf_counter()
run(scenario)
print(json.dumps(time.perf_counter() - start))
"""
BASELINE = """
import json, sys, time
from cosim.master import run  # the baseline commit's own master, from its checkout (the working folder)
start = time.perf_counter()
run(sys.argv[1], sys.argv[4], stop_time=float(sys.argv[2]), algorithm=sys.argv[3])
print(json.dumps(time.perf_counter() - start))
"""


def _seconds(code, args, cwd):
    done = subprocess.run([sys.executable, "-c", code, *map(str, args)], capture_output=True, text=True, cwd=cwd,
                          timeout=3600)
    if done.returncode != 0:
        raise RuntimeError(f"{code.splitlines()[2]}: exit {done.returncode}: {done.stderr[-2000:]}")
    return json.loads(done.stdout.strip().splitlines()[-1])


def _baseline(commit, folder):
    """Check out ``commit`` into ``folder`` and build its FMUs there; returns (its .ssp, its folder)."""
    subprocess.run(["git", "-C", str(ROOT), "worktree", "add", "--detach", str(folder), commit], check=True,
                   capture_output=True)
    subprocess.run([sys.executable, "build_fmus.py", "--out", str(folder / "build")], cwd=folder, check=True,
                   capture_output=True)
    return folder / "build" / "HypersonicLoop.ssp"


def main(argv=None):
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--stop-time", type=float, default=60.0)
    parser.add_argument("--repeat", type=int, default=3, help="rounds; the best of each is kept")
    parser.add_argument("--baseline", default="c924460", help="the earlier master's commit ('' to skip)")
    args = parser.parse_args(argv)
    steps = round(args.stop_time / 1e-3)
    compiled_cores = "|".join(str(compiled_package(p).parent) for p in ("fmu_plant", "fmu_controller", "fmu_reference"))
    with tempfile.TemporaryDirectory(prefix="bench_") as work:
        work = Path(work)
        runs = {"master, Gauss-Seidel": (MASTER, (SYSTEM, args.stop_time, "gauss-seidel", work / "gs.arrows"), ROOT),
                "master, Jacobi": (MASTER, (SYSTEM, args.stop_time, "jacobi", work / "jacobi.arrows"), ROOT),
                "master, Gauss-Seidel, native plant": (
                    MASTER, (NATIVE_SYSTEM, args.stop_time, "gauss-seidel", work / "native.arrows"), ROOT),
                "direct loop (same cores)": (DIRECT, (args.stop_time, compiled_cores), ROOT)}
        try:
            if args.baseline:
                old = _baseline(args.baseline, work / "baseline")
                runs[f"master of {args.baseline}, Gauss-Seidel (CSV)"] = (
                    BASELINE, (old, args.stop_time, "gauss-seidel", work / "old.csv"), work / "baseline")
            best = {name: float("inf") for name in runs}
            for _ in range(args.repeat):
                for name, (code, run_args, cwd) in runs.items():
                    best[name] = min(best[name], _seconds(code, run_args, cwd))
        finally:
            if args.baseline:
                subprocess.run(["git", "-C", str(ROOT), "worktree", "remove", "--force", str(work / "baseline")],
                               capture_output=True)
    us = {name: 1e6 * seconds / steps for name, seconds in best.items()}
    direct = us["direct loop (same cores)"]
    print(f"{args.stop_time:g} s at 1 ms ({steps} steps), best of {args.repeat}, one run, interleaved")
    print(f"{'':48s} {'us/step':>8s} {'RTF':>6s} {'/direct':>8s}")
    for name, cost in us.items():
        print(f"{name:48s} {cost:8.1f} {1e6 / cost / 1e3:6.2f} {cost / direct:8.2f}")
    print(f"per-step cost, pythonfmu plant / native plant (Gauss-Seidel): "
          f"{us['master, Gauss-Seidel'] / us['master, Gauss-Seidel, native plant']:.2f}")
    if args.baseline:
        old = us[f"master of {args.baseline}, Gauss-Seidel (CSV)"]
        print(f"speed-up of the master over {args.baseline}: {old / us['master, Gauss-Seidel']:.2f} (Gauss-Seidel)")


if __name__ == "__main__":
    main()
