"""The ``hypersonic-cosim`` command: ``run`` a system, ``plot`` the paper's Figure 1.

    hypersonic-cosim run build/HypersonicLoop.ssp --stop-time 60 --step 1e-3 --out results/
    hypersonic-cosim plot results/results.csv --out results/figure1.png
    eval "$(hypersonic-cosim host-env)"   # before running the FMUs in a non-Python host (ecos, proxyfmu)

``run`` exits 2 on a malformed system (nothing ran) and 1 on an FMU failure
during the run (the rows so far are in the results file), printing the reason.
"""
import argparse
import sys
import time
from pathlib import Path

from .errors import CoSimulationError, SystemDescriptionError
from .master import run


def _progress_bar():
    """A progress callback for a terminal, or None when stderr is not one."""
    if not sys.stderr.isatty():
        return None
    start = time.perf_counter()
    shown = [-1]

    def show(k, steps):
        percent = 100 * k // steps
        if percent != shown[0]:
            shown[0] = percent
            bar = "#" * (percent // 4)
            sys.stderr.write(f"\r[{bar:<25}] {percent:3d}%  {time.perf_counter() - start:6.1f} s")
            if k == steps:
                sys.stderr.write("\n")
    return show


def _override(text):
    name, _, value = text.partition("=")
    if not value:
        raise argparse.ArgumentTypeError(f"{text!r} is not component.variable=value")
    try:
        return name, int(value)
    except ValueError:
        return name, float(value)


def main(argv=None):
    parser = argparse.ArgumentParser(prog="hypersonic-cosim", description=__doc__.splitlines()[0])
    commands = parser.add_subparsers(dest="command", required=True)
    run_parser = commands.add_parser("run", help="run an SSP system (.ssp, .ssd or its folder)")
    run_parser.add_argument("system", type=Path)
    run_parser.add_argument("--stop-time", type=float, help="[s] (default: the SSD's DefaultExperiment)")
    run_parser.add_argument("--step", type=float, help="communication step [s] (default: the SSD's baseStepSize)")
    run_parser.add_argument("--out", type=Path, default=Path("results"), help="folder for results.csv")
    run_parser.add_argument("--algorithm", choices=("gauss-seidel", "jacobi"), default="gauss-seidel")
    run_parser.add_argument("--set", type=_override, action="append", default=[], metavar="COMPONENT.VAR=VALUE",
                            help="override a parameter value (repeatable)")
    plot_parser = commands.add_parser("plot", help="draw the paper's Figure 1 from a results CSV")
    plot_parser.add_argument("results", type=Path)
    plot_parser.add_argument("--out", type=Path, help="PNG (default: figure1.png beside the results)")
    commands.add_parser("host-env", help="print the environment a non-Python FMI host needs for these FMUs")
    args = parser.parse_args(argv)

    if args.command == "host-env":
        from .host_environment import host_environment, shell_lines
        print(shell_lines(host_environment()))
        return 0
    if args.command == "plot":
        from .figure import plot_figure1
        print(plot_figure1(args.results, args.out or args.results.with_name("figure1.png")))
        return 0
    out = args.out / "results.csv"
    started = time.perf_counter()
    try:
        result = run(args.system, out, args.stop_time, args.step, args.algorithm, dict(args.set), _progress_bar())
    except SystemDescriptionError as error:
        print(f"hypersonic-cosim: refused: {error}", file=sys.stderr)
        return 2
    except CoSimulationError as error:
        print(f"hypersonic-cosim: run stopped: {error} (rows so far in {out})", file=sys.stderr)
        return 1
    elapsed = time.perf_counter() - started
    simulated = (result.rows - 1) * result.step
    print(f"{result.rows} rows x {len(result.columns)} signals -> {result.path} "
          f"({simulated:g} s simulated in {elapsed:.1f} s, real-time factor {simulated / elapsed:.2f})")
    return 0


if __name__ == "__main__":
    sys.exit(main())
