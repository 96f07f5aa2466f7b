"""Speed of the all-native loop (issue 21): our master against the C floor and against the pythonfmu loop.

    .venv/bin/python benchmarks/native_speed.py [--stop-time 60] [--rounds 3] [--build build]

In one run, interleaved (one of each per round, ``--rounds`` rounds, best of each kept, a shared machine):
- the master on HypersonicLoopAllNative.ssp: the run call alone (``simulate_ssp``, every output recorded into
  the default results file, as ``hypersonic-cosim run`` does; FMU loading included), the same call for a single
  step (what loading and initialization cost: the rest over the steps is the master's per-step cost), the same
  run recording one output only (what recording costs), and the whole command ``hypersonic-cosim run``
  (interpreter start-up and writing included);
- the physical floor: tests/native_host/loop_host.c, compiled -O2, running the same three FMUs' binaries wired as
  the SSD wires them (every FMU stepped from the same time, an FMU state round trip every 1000 steps, the
  FMUs' start values: the host sets no parameters), its start-up measured apart (0 steps);
- the pythonfmu loop, HypersonicLoop.ssp, through the master.
Prints us/step, real-time factors and the ratios master/floor and pythonfmu/native. Needs the built systems (make
build), gcc and fmpy's FMI headers.
"""
import argparse
import json
import subprocess
import sys
import tempfile
import time
import zipfile
from pathlib import Path

import fmpy
from fmpy import read_model_description
from lxml import etree

ROOT = Path(__file__).resolve().parents[1]
HOST = ROOT / "tests" / "native_host" / "loop_host.c"
CLI = Path(sys.executable).with_name("hypersonic-cosim")

MASTER = """
import json, sys, time
from hypersonic_cosim.master import simulate_ssp
outputs = sys.argv[4:] or None
start = time.perf_counter()
simulate_ssp(sys.argv[1], stop_time=float(sys.argv[2]), output_file=sys.argv[3], in_memory=False, outputs=outputs)
print(json.dumps(time.perf_counter() - start))
"""


def _seconds(code, *args):
    done = subprocess.run([sys.executable, "-c", code, *map(str, args)], capture_output=True, text=True,
                          timeout=3600)
    if done.returncode != 0:
        raise RuntimeError(f"master: exit {done.returncode}: {done.stderr[-2000:]}")
    return json.loads(done.stdout.strip().splitlines()[-1])


def _wall(command):
    start = time.perf_counter()
    done = subprocess.run(command, capture_output=True, text=True, timeout=3600)
    wall = time.perf_counter() - start
    if done.returncode != 0:
        raise RuntimeError(f"{Path(command[0]).name}: exit {done.returncode}: {done.stderr[-2000:]}")
    return wall, done.stdout


def floor_host(system, folder):
    """The C host and its arguments over the FMUs of ``system`` (a .ssp) as its SSD wires them: (host, FMU
    arguments, wires)."""
    with zipfile.ZipFile(system) as archive:
        archive.extractall(folder / "system")
    root = etree.parse(str(folder / "system" / "SystemStructure.ssd")).getroot()
    fmus, index, references = [], {}, {}
    for component in root.iter("{*}Component"):
        fmu = folder / "system" / component.get("source")
        md = read_model_description(str(fmu))
        unzipped = folder / fmu.stem
        with zipfile.ZipFile(fmu) as archive:
            archive.extractall(unzipped)
        library = unzipped / "binaries" / "linux64" / f"{md.coSimulation.modelIdentifier}.so"
        index[component.get("name")] = len(fmus) // 2
        references[component.get("name")] = {v.name: v.valueReference for v in md.modelVariables}
        fmus += [str(library), md.guid]
    wires = [f"{index[c.get('endElement')]}:{references[c.get('endElement')][c.get('endConnector')]}<"
             f"{index[c.get('startElement')]}:{references[c.get('startElement')][c.get('startConnector')]}"
             for c in root.iter("{*}Connection") if c.get("startElement") in index and c.get("endElement") in index]
    host = folder / "loop_host"
    subprocess.run(["gcc", "-O2", "-std=c99", "-D_POSIX_C_SOURCE=200809L", f"-I{Path(fmpy.__file__).parent / 'c-code'}",
                    str(HOST), "-ldl", "-o", str(host)], check=True, capture_output=True)
    return host, fmus, wires


def main(argv=None):
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--stop-time", type=float, default=60.0, help="[s] of the scenario")
    parser.add_argument("--rounds", type=int, default=3, help="interleaved rounds; the best of each is kept")
    parser.add_argument("--build", type=Path, default=ROOT / "build", help="the folder of the built systems")
    args = parser.parse_args(argv)
    native, pythonfmu = args.build / "HypersonicLoopAllNative.ssp", args.build / "HypersonicLoop.ssp"
    step = 1e-3  # the SSD's baseStepSize [s]
    steps = round(args.stop_time / step)
    best = {}
    with tempfile.TemporaryDirectory() as work:
        work = Path(work)
        host, fmus, wires = floor_host(native, work)

        def floor(n):
            wall, out = _wall([str(host), repr(step), str(n), "0", "0", str(len(fmus) // 2), *fmus, *wires])
            assert float(out.split()[1]) == n * step or n == 0, out[:200]
            return wall

        measures = {
            "native: master, run call": lambda: _seconds(MASTER, native, args.stop_time, work / "n.arrows"),
            "native: master, one step": lambda: _seconds(MASTER, native, step, work / "n1.arrows"),
            "native: master, one output recorded": lambda: _seconds(MASTER, native, args.stop_time,
                                                                    work / "no.arrows", "plant.h"),
            "native: hypersonic-cosim run": lambda: _wall([str(CLI), "run", str(native), "--stop-time",
                                                           repr(args.stop_time), "--out", str(work / "cli")])[0],
            "native: C floor": lambda: floor(steps),
            "native: C floor, 0 steps": lambda: floor(0),
            "pythonfmu: master, run call": lambda: _seconds(MASTER, pythonfmu, args.stop_time, work / "p.arrows"),
        }
        for _ in range(args.rounds):
            for name, measure in measures.items():
                seconds = measure()
                best[name] = min(best.get(name, seconds), seconds)
    print(f"{args.stop_time:g} s scenario, {steps} steps of {1e3 * step:g} ms; best of {args.rounds} interleaved "
          "rounds")
    for name, seconds in best.items():
        whole = "one step" not in name and "0 steps" not in name  # the others are the fixed costs alone
        print(f"  {name:38s} {seconds:8.3f} s" + (f"  {1e6 * seconds / steps:8.2f} us/step  "
                                                   f"{args.stop_time / seconds:8.0f} x real time" if whole else ""))
    master = best["native: master, run call"]
    master_steps = (master - best["native: master, one step"]) / (steps - 1)
    floor_steps = (best["native: C floor"] - best["native: C floor, 0 steps"]) / steps
    recording = (master - best["native: master, one output recorded"]) / steps
    print(f"master, loading and initialization: {best['native: master, one step']:.3f} s; stepping "
          f"{1e6 * master_steps:.2f} us/step, of which recording every output {1e6 * recording:.2f} us/step")
    print(f"C floor: stepping {1e6 * floor_steps:.2f} us/step, start-up {best['native: C floor, 0 steps']:.3f} s")
    print(f"ratios: master run call / C floor {master / best['native: C floor']:.2f} (stepping alone "
          f"{master_steps / floor_steps:.2f}); whole command / C floor "
          f"{best['native: hypersonic-cosim run'] / best['native: C floor']:.2f}; master per-step overhead beyond "
          f"the FMUs {1e6 * (master_steps - floor_steps):.2f} us/step")
    print(f"pythonfmu / native through the master: {best['pythonfmu: master, run call'] / master:.1f}")
    print(f"targets: >= 500 x real time: {args.stop_time / master:.0f} x (run call), "
          f"{args.stop_time / best['native: hypersonic-cosim run']:.0f} x (whole command); within 3 x the C floor: "
          f"{master / best['native: C floor']:.2f} x")


if __name__ == "__main__":
    main()
