"""How the master's per-step cost grows: with the networks' size and with the run's length.

    .venv/bin/python benchmarks/scaling.py [--long 600]

* Gaussians: the f networks with 3, 27 and 243 nodes (grids of 3 points along
  beta; beta and h; beta, h, V, q and beta_dot), 10 s of the paper scenario.
* Run length: 60 s and ``--long`` s (600 by default) with every output
  recorded to an Arrow stream and nothing kept in memory: the cost per step
  should not change and the peak resident memory should stay flat.

Each run is a fresh process; cost = wall time of the run / steps. Needs make build.
"""
import argparse
import json
import subprocess
import sys
import tempfile
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
SYSTEM = ROOT / "build" / "HypersonicLoop.ssp"
RUN = """
import json, resource, sys, time
from hypersonic_cosim.master import simulate_ssp
stop, nodes = float(sys.argv[2]), json.loads(sys.argv[4])
parameters = {f"controller.f_nodes[{k + 1}]": n for k, n in enumerate(nodes)}
start = time.perf_counter()
simulate_ssp(sys.argv[1], stop_time=stop, parameters=parameters, output_file=sys.argv[3], in_memory=False)
elapsed = time.perf_counter() - start
print(json.dumps([elapsed, resource.getrusage(resource.RUSAGE_SELF).ru_maxrss / 1024]))
"""
#: f-network grids (V, gamma, h, alpha, q, beta, beta_dot) and their sizes
GRIDS = {3: (1, 1, 1, 1, 1, 3, 1), 27: (1, 1, 3, 1, 1, 3, 3), 243: (3, 1, 3, 1, 3, 3, 3)}


def _run(stop, nodes, out):
    done = subprocess.run([sys.executable, "-c", RUN, str(SYSTEM), repr(stop), str(out), json.dumps(nodes)],
                          capture_output=True, text=True, cwd=ROOT, timeout=7200)
    if done.returncode != 0:
        raise RuntimeError(done.stderr[-2000:])
    return json.loads(done.stdout.strip().splitlines()[-1])


def main(argv=None):
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--long", type=float, default=600.0)
    args = parser.parse_args(argv)
    with tempfile.TemporaryDirectory() as work:
        print("| f network | us/step (10 s run) |\n|---|---|")
        for size, nodes in GRIDS.items():
            elapsed, _ = _run(10.0, nodes, Path(work) / "n.arrows")
            print(f"| {size} Gaussians | {1e6 * elapsed / 10_000:.1f} |", flush=True)
        print("\n| run | us/step | peak resident memory [MiB] | results file [MB] |\n|---|---|---|---|")
        for stop in (60.0, args.long):
            out = Path(work) / f"run{stop:g}.arrows"
            elapsed, rss = _run(stop, GRIDS[3], out)
            print(f"| {stop:g} s | {1e6 * elapsed / round(stop / 1e-3):.1f} | {rss:.0f} | "
                  f"{out.stat().st_size / 1e6:.0f} |", flush=True)


if __name__ == "__main__":
    main()
