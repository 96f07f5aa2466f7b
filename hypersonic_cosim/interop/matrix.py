"""The interoperability matrix of docs/interoperability.md, on the full paper scenario.

    .venv/bin/python -m hypersonic_cosim.interop.matrix [--stop-time 60]      (needs make build)

Runs our master (Gauss-Seidel and Jacobi) and every other host that installs here on build/HypersonicLoop.ssp
(pythonfmu FMUs) and on build/HypersonicLoopAllNative.ssp (native FMUs), and prints, per system, one Markdown row
per host: version, what ran, and the largest differences of h, V, beta_c and delta_e (sampled every 0.1 s) against
our master's run of that system in each order; then each native FMU alone in fmpy against its reference.
"""
import argparse
import os
import tempfile
import time
from importlib.metadata import version
from pathlib import Path

from hypersonic_cosim.master import simulate_ssp
from hypersonic_cosim.master.host_environment import host_environment

from . import hosts

BUILD = Path(__file__).resolve().parents[2] / "build"
FMUS = [BUILD / n for n in ("ReferenceGenerator.fmu", "AdaptiveSlidingController.fmu", "HypersonicPlant.fmu")]
NATIVE_FMUS = [BUILD / n for n in ("ReferenceGeneratorNative.fmu", "AdaptiveSlidingControllerNative.fmu",
                                   "HypersonicPlantNative.fmu")]
#: s: each native FMU alone on at most this: the plant, open-loop unstable, fed the loop's commands amplifies the
#: rounding of fmpy's step sizes by about 1000 every 10 s after the first 10 (8e-15 of its magnitude at 2 s, 1.3e-13
#: at 10 s, 2.6e-7 at 30 s) until it leaves its envelope and refuses a step at 54.3 s
ALONE = 10.0
HEADER = ("| tool | what ran | result | max diff vs ours, Gauss-Seidel: h ft / V ft/s / beta_c / delta_e rad "
          "| vs ours, Jacobi |\n|---|---|---|---|---|")


def _cells(times, theirs, reference):
    d = hosts.differences(times, theirs, reference)
    return " / ".join(f"{d[s]:.2g}" if s in d else "-" for s in hosts.SIGNALS)


def _row(tool, ran, times, theirs, ours):
    return (f"| {tool} | {ran} | runs | {_cells(times, theirs, ours['gauss-seidel'])} "
            f"| {_cells(times, theirs, ours['jacobi'])} |")


def _samples(results):
    """Our master's ``results`` as a host's (times, {signal: values}) every 0.1 s."""
    times = results["time"][100::100]
    return times, hosts.at(results, times)


def _relative(theirs, ours):
    """The largest |difference| / largest |ours| over the signals and rows, with the signal."""
    return max((abs(theirs[n] - ours[n]).max() / max(abs(ours[n]).max(), 1e-300), n) for n in theirs)


def _alone(system, loop, stop, scratch):
    """Rows of each native FMU alone in fmpy (``fmpy.simulate_fmu``) on ``stop``, its inputs the loop's."""
    loop = loop[:round(stop / 1e-3) + 1]
    reference = hosts.run_fmpy_alone(system, "reference", loop, stop, scratch)
    plant = hosts.run_fmpy_alone(system, "plant", loop, stop, scratch)
    controller = hosts.run_fmpy_alone(system, "controller", loop, stop, scratch)
    twin = hosts.run_fmpy_alone(system, "controller", loop, stop, scratch,
                                fmu=BUILD / "AdaptiveSlidingController.fmu")
    first = max(abs(v[0] - loop[f"controller.{n}"][0]) for n, v in controller.items())
    cases = [("ReferenceGeneratorNative.fmu", "no inputs", "the loop's reference.*",
              _relative(reference, {n: loop[f"reference.{n}"] for n in reference})),
             ("HypersonicPlantNative.fmu", "the loop's commands (controller.beta_c, delta_e of t_k)",
              "the loop's plant.*", _relative(plant, {n: loop[f"plant.{n}"] for n in plant})),
             ("AdaptiveSlidingControllerNative.fmu", "the loop's plant and reference outputs of t_k",
              f"the pythonfmu AdaptiveSlidingController.fmu in fmpy on the same inputs (row 0 against the loop's: "
              f"{first:.2g})", _relative(controller, twin))]
    return [f"| {fmu} | {inputs} | {against} | {d:.2g} ({name if d else 'every signal'}) |"
            for fmu, inputs, against, (d, name) in cases]


def main():
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--stop-time", type=float, default=60.0)
    stop = parser.parse_args().stop_time
    system, native = BUILD / "HypersonicLoop.ssp", BUILD / "HypersonicLoopAllNative.ssp"
    started = time.perf_counter()
    with tempfile.TemporaryDirectory() as scratch:
        scratch = Path(scratch)
        ours = {a: simulate_ssp(system, stop_time=stop, algorithm=a) for a in ("gauss-seidel", "jacobi")}
        native_ours = {a: simulate_ssp(native, stop_time=stop, algorithm=a) for a in ("gauss-seidel", "jacobi")}
        proxy_environment = {**os.environ, **host_environment()}
        for folder in ("container", "native_container", "native_container_ecos"):
            (scratch / folder).mkdir()
        runs = [
            (f"libcosim {version('libcosimpy')} (libcosimpy)", "`CosimExecution.from_ssp_file` on the .ssp",
             lambda: hosts.run_libcosim(system, stop)),
            (f"Ecos {version('ecospy')} (ecospy, in process)", "`EcosSimulation(ssp_path=...)`, parameter set "
             "PaperScenario", lambda: hosts.run_ecospy(system, stop, scratch)),
            (f"Ecos {version('ecospy')} `ecos` CLI", "`ecos simulate --path ... --parameterSet PaperScenario` with "
             "`hypersonic-cosim host-env` (CSV: 6 decimals)", lambda: hosts.run_ecos_cli(system, stop, scratch)),
            (f"Ecos {version('ecospy')} proxyfmu", "the plant out of process (`proxyfmu://localhost?file=...`)",
             lambda: hosts.run_ecospy(hosts.proxied(system, scratch / "proxied.ssp"), stop, scratch,
                                      proxy_environment)),
            (f"fmu-manipulation-toolbox {version('fmu-manipulation-toolbox')}", "`fmucontainer` container FMU of "
             "the loop, simulated by fmpy", lambda: hosts.run_container(system, FMUS, stop, scratch / "container")),
        ]
        native_runs = [
            (f"libcosim {version('libcosimpy')} (libcosimpy)", "`CosimExecution.from_ssp_file` on the .ssp",
             lambda: hosts.run_libcosim(native, stop)),
            (f"Ecos {version('ecospy')} (ecospy, in process)", "`EcosSimulation(ssp_path=...)`, parameter set "
             "PaperScenario", lambda: hosts.run_ecospy(native, stop, scratch)),
            (f"Ecos {version('ecospy')} `ecos` CLI", "`ecos simulate --path ... --parameterSet PaperScenario` under "
             "`env -i` (nothing set; CSV: 6 decimals)", lambda: hosts.run_ecos_cli(native, stop, scratch,
                                                                                   hosts.NOTHING)),
            (f"Ecos {version('ecospy')} proxyfmu", "the native plant out of process (`proxyfmu://localhost?file=...`)",
             lambda: hosts.run_ecospy(hosts.proxied(native, scratch / "native_proxied.ssp"), stop, scratch)),
            (f"fmu-manipulation-toolbox {version('fmu-manipulation-toolbox')} + Ecos {version('ecospy')} `ecos` CLI",
             "`fmucontainer` container FMU of the three native FMUs, run by `ecos simulate --path loop.fmu` under "
             "`env -i` (CSV: 6 decimals)",
             lambda: hosts.run_container_ecos_cli(native, NATIVE_FMUS, stop, scratch / "native_container_ecos")),
            (f"fmu-manipulation-toolbox {version('fmu-manipulation-toolbox')}", "the same container FMU, simulated "
             "by fmpy", lambda: hosts.run_container(native, NATIVE_FMUS, stop, scratch / "native_container")),
        ]
        print(f"HypersonicLoop.ssp (pythonfmu FMUs), {stop:g} s:\n\n{HEADER}")
        for tool, ran, execute in runs:
            print(_row(tool, ran, *execute(), ours), flush=True)
        print(f"\nHypersonicLoopAllNative.ssp (native FMUs), {stop:g} s, against our master's all-native runs (our "
              f"master's row: against its pythonfmu-loop runs):\n\n{HEADER}")
        cells = [_cells(*_samples(native_ours[a]), ours[a]) for a in ("gauss-seidel", "jacobi")]
        print(f"| our master | `simulate_ssp` of the all-native .ssp, against ours on HypersonicLoop.ssp in the same "
              f"order | runs | {cells[0]} | {cells[1]} |", flush=True)
        for tool, ran, execute in native_runs:
            print(_row(tool, ran, *execute(), native_ours), flush=True)
        alone = min(stop, ALONE)
        print(f"\nEach native FMU alone in fmpy, `fmpy.simulate_fmu` at 1 ms on {alone:g} s (every row):\n\n"
              "| FMU | inputs | against | largest difference / largest magnitude (signal) |\n|---|---|---|---|")
        for row in _alone(native, native_ours["gauss-seidel"], alone, scratch):
            print(row, flush=True)
    print(f"\n(ran in {time.perf_counter() - started:.0f} s)")


if __name__ == "__main__":
    main()
