"""Where one communication step of the master goes: what each FMU does with each FMI call, timed in place.

    .venv/bin/python benchmarks/step_profile.py [--stop-time 30] [--algorithm gauss-seidel]

The master's loop is C (hypersonic_cosim.master.stepping) and cannot be timed call by call, so
the timers sit on the other side: pythonfmu loads the FMUs' modules into this
process, where each adapter's ``do_step``, ``get_real`` and ``set_real`` (what
pythonfmu's C++ layer calls) and the model cores' methods inside them are
wrapped with a timer (about 0.1 us each). The run is made twice on one
system: untimed (the real per-step cost), then timed; what the timed run
spends outside the adapters is pythonfmu's C++ layer (argument lists,
method lookup, the GIL), the master's compiled loop and the recording.
Needs the built system (make build).
"""
import argparse
import importlib
import tempfile
import time
from collections import defaultdict
from pathlib import Path

from hypersonic_cosim.master import CoSimulation
from hypersonic_cosim.master.results import open_writer

SYSTEM = Path(__file__).resolve().parents[1] / "build" / "HypersonicLoop.ssp"
ADAPTERS = (("fmu_controller.adapter", "ControllerSlave", "controller"),
            ("fmu_plant.adapter", "HypersonicPlant", "plant"),
            ("fmu_reference.adapter", "ReferenceGenerator", "reference"))
CORES = (("fmu_controller.controller", "AdaptiveSlidingController", ("input_terms", "law", "advance")),
         ("fmu_plant.simulation", "PlantSimulation", ("step", "output_derivatives", "flight_condition")),
         ("fmu_reference.commands", "PrefilteredStep", ("derivatives",)),
         ("fmu_reference.commands", "SinusoidCommand", ("derivatives",)))


def _timed(totals, name, function, label=None):
    """``function`` with its time added to ``totals[name]`` (or to ``totals[label(args)]``)."""
    clock = time.perf_counter

    def timed(*args):
        start = clock()
        result = function(*args)
        totals[name if label is None else label(args)] += clock() - start
        return result
    return timed


def _instrument(totals):
    for module, cls, component in ADAPTERS:
        owner = getattr(importlib.import_module(module), cls)
        owner.do_step = _timed(totals, f"doStep {component}", owner.do_step)
        for call, method in (("get", "get_real"), ("set", "set_real")):
            owner_method = getattr(owner, method)
            setattr(owner, method, _timed(totals, None, owner_method,
                                          lambda args, c=component, k=call: f"{k} {c} ({len(args[1])} values)"))
    for module, cls, methods in CORES:
        owner = getattr(importlib.import_module(module), cls)
        for method in methods:
            setattr(owner, method, _timed(totals, f"  core {cls}.{method}", getattr(owner, method)))


def _run(sim, steps):
    writer = open_writer(Path(tempfile.gettempdir()) / "step_profile.arrows", sim.signals)
    start = time.perf_counter()
    sim.advance(steps, [writer])
    elapsed = time.perf_counter() - start
    writer.close()
    return elapsed


def main(argv=None):
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--stop-time", type=float, default=30.0)
    parser.add_argument("--algorithm", default="gauss-seidel")
    args = parser.parse_args(argv)
    totals = defaultdict(float)
    with CoSimulation(SYSTEM, stop_time=args.stop_time, algorithm=args.algorithm) as sim:
        steps = sim.steps
        untimed = _run(sim, steps)
        sim.reset()
        _instrument(totals)
        timed = _run(sim, steps)
    print(f"{args.stop_time:g} s, {args.algorithm}: {1e6 * untimed / steps:.1f} us per step untimed, "
          f"{1e6 * timed / steps:.1f} timed")
    for name, seconds in sorted(totals.items(), key=lambda item: (item[0].startswith("  "), -item[1])):
        print(f"{name:52s} {1e6 * seconds / steps:6.1f} us")
    outside = timed - sum(v for k, v in totals.items() if not k.startswith("  "))
    print(f"{'pythonfmu C++, master loop, recording (by difference)':52s} {1e6 * outside / steps:6.1f} us")


if __name__ == "__main__":
    main()
