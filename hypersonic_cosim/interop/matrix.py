"""The interoperability matrix of docs/interoperability.md, on the full paper scenario.

    .venv/bin/python -m hypersonic_cosim.interop.matrix [--stop-time 60]      (needs make build)

Runs our master (Gauss-Seidel and Jacobi) and every other host that installs here on build/HypersonicLoop.ssp,
and prints one Markdown row per host: version, what ran, and the largest differences of h, V, beta_c and
delta_e (sampled every 0.1 s) against our master in each order.
"""
import argparse
import os
import tempfile
from importlib.metadata import version
from pathlib import Path

from hypersonic_cosim.master import simulate_ssp
from hypersonic_cosim.master.host_environment import host_environment

from . import hosts

BUILD = Path(__file__).resolve().parents[2] / "build"
FMUS = [BUILD / n for n in ("ReferenceGenerator.fmu", "AdaptiveSlidingController.fmu", "HypersonicPlant.fmu")]


def _row(tool, ran, times, theirs, ours):
    def cells(reference):
        d = hosts.differences(times, theirs, reference)
        return " / ".join(f"{d[s]:.2g}" if s in d else "-" for s in hosts.SIGNALS)
    return f"| {tool} | {ran} | runs | {cells(ours['gauss-seidel'])} | {cells(ours['jacobi'])} |"


def main():
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--stop-time", type=float, default=60.0)
    stop = parser.parse_args().stop_time
    system = BUILD / "HypersonicLoop.ssp"
    with tempfile.TemporaryDirectory() as scratch:
        scratch = Path(scratch)
        ours = {a: simulate_ssp(system, stop_time=stop, algorithm=a) for a in ("gauss-seidel", "jacobi")}
        proxy_environment = {**os.environ, **host_environment()}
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
        (scratch / "container").mkdir()
        print("| tool | what ran | result | max diff vs ours, Gauss-Seidel: h ft / V ft/s / beta_c / delta_e rad "
              "| vs ours, Jacobi |")
        print("|---|---|---|---|---|")
        for tool, ran, execute in runs:
            print(_row(tool, ran, *execute(), ours), flush=True)


if __name__ == "__main__":
    main()
