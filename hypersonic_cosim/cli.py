"""The ``hypersonic-cosim`` command: run an SSP system or one FMU, inspect, plot and convert results.

    hypersonic-cosim info build/HypersonicLoop.ssp        # components and their component.variable names
    hypersonic-cosim run build/HypersonicLoop.ssp --stop-time 60 --step 1e-3 --out results/
    hypersonic-cosim run build/HypersonicLoop.ssp --format csv --output-interval 0.01 --outputs 'plant.*'
    hypersonic-cosim run build/CoupledMasses.fmu --input-file forces.csv --stop-time 10 --out masses/
    hypersonic-cosim plot results/results.arrows plant.h reference.h_d --out h.png
    hypersonic-cosim convert results/results.arrows results/results.csv
    hypersonic-cosim export-controller fmu_controller/descriptions/coupled_masses.toml --out build/  # native (C)
    hypersonic-cosim export-controller fmu_controller/descriptions/coupled_masses.toml --pythonfmu --out build/
    hypersonic-cosim export-reference fmu_reference/descriptions/winged_cone.toml --out build/  # its reference
    eval "$(hypersonic-cosim host-env)"   # before running the FMUs in a non-Python host (ecos, proxyfmu)

``run`` exits 2 on a malformed system or option (nothing ran), 1 on an FMU
failure during the run (the rows so far are in the results file) and 130 when
interrupted (the rows so far kept), printing one line with the reason; 70 is a
fault of this program (one line, please report it). No traceback reaches the
user. A run of a single FMU (``run X.fmu``) names its signals by the FMU's bare
variable names, as ``fmpy simulate`` does (:mod:`hypersonic_cosim.single_fmu`).

Start-up imports only the standard library: numpy, scipy, pyarrow, dask, fmpy
and matplotlib load inside the command that needs them (tests/test_cli_startup.py).
"""
import argparse
import math
import os
import signal
import sys
import tempfile
import time
import warnings
from pathlib import Path

from . import __version__
from .master import formats
from .master.errors import CoSimulationError, SystemDescriptionError, one_line
from .master.schedule import ALGORITHMS

PROGRAM = "hypersonic-cosim"


EXIT_REFUSED, EXIT_FAILED, EXIT_INTERRUPTED, EXIT_SOFTWARE = 2, 1, 130, 70
#: standard output closed by its reader: 128 + SIGPIPE, what a command killed by the signal returns
EXIT_BROKEN_PIPE = 141


class _Parser(argparse.ArgumentParser):
    """argparse, its errors in one line (argparse prints the usage first) with exit code 2."""

    def error(self, message):
        self.exit(EXIT_REFUSED, f"{PROGRAM}: refused: {self.prog}: {one_line(message)} (see --help)\n")


class _Interruption:
    """SIGINT during a run: a request, taken between two steps.

    Raised straight from the handler, KeyboardInterrupt would land wherever Python code runs,
    often inside a pythonfmu FMU's step (same interpreter), which turns it into fmi2Fatal and
    a run blamed on that FMU. The handler only notes it; the progress callback, called
    between steps, raises it there, so the results file ends on a whole step and the work
    folder is removed. Only a third Ctrl-C raises at once (an FMU that hangs).
    """

    def __init__(self, requested=False):
        self.requested = requested  #: a Ctrl-C noted before this handler (hypersonic_cosim.console)
        self._previous = signal.signal(signal.SIGINT, self._handle)

    def _handle(self, signum, frame):
        if self.requested:  # a second Ctrl-C: Python's own handling again, so a third stops at once
            signal.signal(signal.SIGINT, signal.default_int_handler)
        self.requested = True

    def restore(self):
        signal.signal(signal.SIGINT, self._previous)


class _RunProgress:
    """The run's progress callback, ``(k, steps)``: a tqdm bar with the simulated time and ETA on a terminal's
    stderr, else a line every ~5 s; and the interruption, taken between steps."""

    def __init__(self, interruption, start, stop):
        self.interruption, self.start, self.span, self.shown = interruption, start, stop - start, None

    def __call__(self, k, steps):
        if self.interruption.requested:
            raise KeyboardInterrupt
        if self.shown is None:
            from .progress import Progress, percent_eta

            def line(done, eta):
                return f"{self._simulated(done, steps)} simulated, {percent_eta(done, steps, eta)}"
            self.shown = Progress(steps, line, unit="step", desc="run")  # tqdm's bar, the simulated time after it
        self.shown.update(k, self._simulated(k, steps))

    def _simulated(self, k, steps):
        return f"t = {self.start + self.span * k / steps:.4g} s of {self.start + self.span:g} s"

    def close(self):
        if self.shown is not None:
            self.shown.close()


def _override(text):
    name, _, value = text.partition("=")
    if not name or not value:
        raise argparse.ArgumentTypeError(f"{text!r} is not component.variable=value")
    for kind in (int, float):
        try:
            return name, kind(value)
        except ValueError:
            pass
    if value in ("true", "false"):
        return name, value == "true"
    return name, value


def _writable_folder(folder):
    """Create ``folder`` and prove it writable, before any FMU is loaded."""
    try:
        folder.mkdir(parents=True, exist_ok=True)
        with tempfile.TemporaryFile(dir=folder):
            pass
    except OSError as error:
        raise SystemDescriptionError(f"--out {str(folder)!r}: cannot write results there: "
                                     f"{error.strerror or error}") from None


def _results_file(folder, format):
    """The results file in ``--out`` ``folder``, the folder and the file probed before any FMU loads: the
    folder writable, the file not a link, a folder or read-only (a writer creates it anew)."""
    from .master.results import check_results_path
    _writable_folder(folder)
    out = folder / f"results{formats.named(format).suffix}"
    check_results_path(out, f"--out {str(folder)!r}: {out.name} there")
    return out


def _parser():
    from hypersonic_cosim.campaign.cli import MAX_RUNS, add_commands, integer_in, seconds  # the standard library's only
    parser = _Parser(prog=PROGRAM, description=__doc__.splitlines()[0])
    parser.add_argument("--version", action="version", version=f"{PROGRAM} {__version__}")
    commands = parser.add_subparsers(dest="command", required=True)
    run = commands.add_parser("run", help="run an SSP system (.ssp, .ssd or its folder) or one FMU (.fmu)")
    run.add_argument("system", type=Path, help="the system, or an FMU: its signals then its bare variable names")
    run.add_argument("--start-time", type=float, help="[s] (default: the SSD's DefaultExperiment, else 0)")
    run.add_argument("--stop-time", type=float, help="[s] (default: the SSD's DefaultExperiment)")
    run.add_argument("--step", type=float, help="communication step [s] (default: the SSD's baseStepSize)")
    run.add_argument("--output-interval", type=float, help="[s], a multiple of the step (default: every step)")
    run.add_argument("--outputs", nargs="+", metavar="PATTERN",
                     help="outputs to record: component.variable names or patterns such as 'plant.*' (default: all)")
    run.add_argument("--out", type=Path, default=Path("results"), help="folder for the results file")
    run.add_argument("--format", choices=[f.name for f in formats.FORMATS], default=formats.DEFAULT.name,
                     help="; ".join(f"{f.name}: results{f.suffix}, {f.label}" for f in formats.FORMATS))
    run.add_argument("--algorithm", choices=ALGORITHMS, default="gauss-seidel")
    run.add_argument("--set", type=_override, action="append", default=[], metavar="COMPONENT.VAR=VALUE",
                     help="override a parameter value, in the variable's unit (repeatable)")
    run.add_argument("--from-campaign", type=Path, metavar="FOLDER",
                     help="run one run of a campaign alone, bit for bit: its drawn values (with --run)")
    run.add_argument("--run", type=integer_in(0, MAX_RUNS - 1, "a campaign's run indices"), metavar="INDEX",
                     help="the campaign run to reproduce")
    run.add_argument("--input-file", type=Path, metavar="CSV", help="an FMU's inputs, fmpy's CSV layout: time [s], "
                                                                 "then one column per input (a single FMU only)")
    info = commands.add_parser("info", help="the components of a system (or an FMU) and their variables: the "
                                            "component.variable names to --set or record")
    info.add_argument("system", type=Path, metavar="SYSTEM|FMU")
    plot = commands.add_parser("plot", help="plot signals of a results file against time (PNG)")
    plot.add_argument("results", type=Path)
    plot.add_argument("signals", nargs="+", metavar="SIGNAL", help="component.variable names or patterns ('plant.*')")
    plot.add_argument("--out", type=Path, help="the PNG (default: beside the results file)")
    convert = commands.add_parser("convert", help="convert a results file (.arrows, .csv or .units.csv) to "
                                                 "another of these formats")
    convert.add_argument("source", type=Path)
    convert.add_argument("target", type=Path)
    commands.add_parser("host-env", help="print the environment a non-Python FMI host needs for these FMUs")
    for name, what, inside in (("export-controller", "a controller FMU from a controller description", "the law"),
                               ("export-reference", "a reference FMU (signals with their exact derivatives) from a "
                                                    "reference description", "the signals")):
        export = commands.add_parser(name, help=f"export {what} (TOML)")
        export.add_argument("description", type=Path)
        export.add_argument("--out", type=Path, default=Path("build"), help="destination folder (default: build/)")
        export.add_argument("--pythonfmu", action="store_true", help=f"the pythonfmu FMU ({inside} in Python, "
                            "editable; needs a host with CPython and numpy) instead of the native source FMU (C, any "
                            "FMI host)")
    design = commands.add_parser("design", help="propose and check a controller description's constants for a "
                                                 "host step (the theorem's conditions, the sampled-loop rule)")
    design.add_argument("description", type=Path, help="the controller description (TOML) with its [plant] table")
    design.add_argument("--step", type=seconds, required=True, help="the host's communication step [s]")
    design.add_argument("--algorithm", choices=ALGORITHMS, default="gauss-seidel",
                        help="the host's order: jacobi delays every input by a step (default: gauss-seidel)")
    add_commands(commands)  # the Monte Carlo: a campaign of runs of this master
    return parser


def _export(args):
    """Export the controller or the reference FMU; a description the method does not cover or the FMU cannot give
    is refused, naming the key."""
    if args.command == "export-controller":
        from hypersonic_cosim.builder.export import export_controller as export
        from hypersonic_cosim.fmu_controller.errors import ControllerError as Refused
    else:
        from hypersonic_cosim.builder.reference_description import ReferenceDescriptionError as Refused
        from hypersonic_cosim.builder.reference_export import export_reference as export
    _writable_folder(args.out)
    try:
        path = export(args.description, args.out, native=not args.pythonfmu)
    except Refused as error:
        raise SystemDescriptionError(str(error)) from None
    print(f"{path} (fmpy validate: no problems)")
    return 0


def _design(args):
    """The design procedure's report; exit 0 when the description meets the theorem's conditions (the step rule,
    sufficient only, warns), 1 when one breaks."""
    from hypersonic_cosim.design.knowledge import KnowledgeError
    from hypersonic_cosim.design.report import design_report
    from hypersonic_cosim.fmu_controller.errors import ControllerError
    try:
        text, code = design_report(args.description, args.step, args.algorithm)
    except (ControllerError, KnowledgeError, OSError) as error:
        raise SystemDescriptionError(str(error)) from None
    print(text, end="")
    return code


def _campaign_options(args):
    """The parameters (and step, stop time, algorithm) of ``--from-campaign FOLDER --run INDEX``, under --set."""
    if (args.from_campaign is None) != (args.run is None):
        raise SystemDescriptionError("--from-campaign and --run go together")
    if args.from_campaign is None:
        return dict(args.set)
    from hypersonic_cosim.campaign.cli import campaign_run
    drawn, settings = campaign_run(args.from_campaign, args.run, args.system)
    args.stop_time = settings["stop_time"] if args.stop_time is None else args.stop_time
    args.step = settings["step_size"] if args.step is None else args.step
    args.algorithm = settings["algorithm"]
    return {**drawn, **dict(args.set)}


def _kept(out):
    """What a stopped run leaves, for its message."""
    return f"rows so far in {out}" if out.is_file() else "no rows written"


def _single_fmu(args):
    """``run X.fmu``: refused with the options of a system only; returns the run's function."""
    if args.from_campaign is not None or args.run is not None:
        raise SystemDescriptionError("--from-campaign and --run reproduce a campaign's system, not a single FMU")
    from .single_fmu import experiment, simulate_single_fmu
    start, stop, step = experiment(args.system, args.start_time, args.stop_time, args.step)

    def simulate(out, progress):
        return simulate_single_fmu(args.system, start, stop, step, args.output_interval, args.outputs,
                                   dict(args.set), args.input_file, out, args.format, progress)
    return simulate, start, stop


def _system(args):
    """``run SYSTEM``: the system read (a malformed one refused), and its run's function."""
    if args.input_file is not None:
        raise SystemDescriptionError("--input-file feeds a single FMU's inputs (run X.fmu); a system's inputs "
                                     "are its connections")
    from .master.simulation import simulate_ssp
    from .master.ssd import read_system
    parameters = _campaign_options(args)
    system = read_system(args.system)

    def simulate(out, progress):
        return simulate_ssp(system, args.start_time, args.stop_time, args.step, args.output_interval, args.outputs,
                            parameters, args.algorithm, out, args.format, progress, in_memory=False)
    start = system.start_time if args.start_time is None else args.start_time
    return simulate, start, system.stop_time if args.stop_time is None else args.stop_time


def _run(args, interruption):
    from .master.fmu import quiet_fmu_reasons
    single = args.system.suffix.lower() == ".fmu"
    simulate, start, stop = _single_fmu(args) if single else _system(args)
    out = _results_file(args.out, args.format)
    quiet_fmu_reasons()  # an FMU's reason is quoted in the one line below, not also written on its own
    # the bar's simulated time (no stop time: simulate_ssp refuses the run before any step)
    progress = _RunProgress(interruption, start, stop if stop is not None else math.nan)
    started = time.perf_counter()
    try:
        try:
            written = simulate(out, progress)
        finally:
            progress.close()  # the bar's line ended before any message
    except CoSimulationError as error:
        if not out.is_file():  # refused at initialization (the results file opens after it): nothing ran
            print(f"{PROGRAM}: refused: {one_line(error)} (nothing ran)", file=sys.stderr)
            return EXIT_REFUSED
        print(f"{PROGRAM}: run stopped: {one_line(error)} ({_kept(out)})", file=sys.stderr)
        return EXIT_FAILED
    except OSError as error:  # writing the results: a full disk, a vanished folder
        print(f"{PROGRAM}: run stopped: cannot write {out}: {error.strerror or one_line(error)} ({_kept(out)})",
              file=sys.stderr)
        return EXIT_FAILED
    except KeyboardInterrupt:
        print(f"{PROGRAM}: interrupted ({_kept(out)})", file=sys.stderr)
        return EXIT_INTERRUPTED
    elapsed = time.perf_counter() - started
    simulated = written.stop_time - written.start_time
    print(f"{written.rows} rows x {len(written.signals)} signals -> {out} "
          f"({simulated:g} s simulated in {elapsed:.1f} s, real-time factor {simulated / elapsed:.2f})")
    return 0


def _convert(args):
    import numpy as np

    from .master.results import BLOCK_ROWS, CutResultsWarning, open_writer, read_results, read_signals
    try:
        with warnings.catch_warnings(record=True) as cut:
            warnings.simplefilter("always", CutResultsWarning)
            rows = read_results(args.source)
        signals = read_signals(args.source)  # units and descriptions go where the target format holds them
    except (OSError, ValueError) as error:
        raise SystemDescriptionError(f"{args.source}: {error}") from None
    for warning in (w for w in cut if issubclass(w.category, CutResultsWarning)):  # its whole rows, said so
        print(f"{PROGRAM}: warning: {one_line(warning.message)}", file=sys.stderr)
    try:
        writer = open_writer(args.target, rows.dtype.names[1:], signals=signals)
    except OSError as error:
        raise SystemDescriptionError(f"{args.target}: cannot write it: {error.strerror or error}") from None
    try:
        table = rows.view(np.float64).reshape(len(rows), -1)
        for block in (table[k:k + BLOCK_ROWS] for k in range(0, len(table), BLOCK_ROWS)):
            writer.record(block[:, 0], block[:, 1:])
    finally:
        writer.close()
    print(f"{len(rows)} rows -> {args.target}")
    return 0


def _info(args):
    from .info import describe
    print(describe(args.system))
    return 0


def _plot(args):
    """The signals of a results file against time, by :func:`hypersonic_cosim.plotting.plot`."""
    from .plotting import plot  # matplotlib: only for this command
    if not args.results.is_file():
        raise SystemDescriptionError(f"{args.results}: no such results file")
    try:
        path = plot(args.results, args.signals, args.out)
    except (OSError, ValueError, KeyError) as error:
        raise SystemDescriptionError(f"{args.results}: {one_line(error)}") from None
    print(path)
    return 0


def _end_of_bar():
    """A line break where a progress bar may be mid-line (a terminal), else nothing: one line of message."""
    return "\n" if sys.stderr.isatty() else ""


def _host_env(args):
    from .master.host_environment import host_environment, shell_lines
    print(shell_lines(host_environment()))
    return 0


def _montecarlo(args):
    from hypersonic_cosim.campaign.cli import montecarlo
    return montecarlo(args)


def main(argv=None, interrupted=False):
    """The command line; returns the exit code (every outcome, --help and refused options included).

    Ctrl-C is noted, not raised, from the first line on: a KeyboardInterrupt raised inside the import of a
    C extension (numpy, fmpy, lxml load here) becomes an ImportError, or is swallowed where the import is
    optional. ``run`` takes the note between steps; the other commands get Python's KeyboardInterrupt back
    once everything is imported.
    """
    interruption = _Interruption(interrupted)
    try:
        try:
            args = _parser().parse_args(argv)
        except SystemExit as exit_:  # --help (0) or an option refused in one line (2)
            return exit_.code
        if args.command == "run":
            return _run(args, interruption)
        interruption.restore()
        if interruption.requested:
            raise KeyboardInterrupt
        return {"convert": _convert, "export-controller": _export, "export-reference": _export,
                "host-env": _host_env, "info": _info, "plot": _plot, "montecarlo": _montecarlo,
                "design": _design}[args.command](args)
    except SystemDescriptionError as error:
        print(f"{PROGRAM}: refused: {one_line(error)}", file=sys.stderr)
        return EXIT_REFUSED
    except KeyboardInterrupt:  # before the run's own handling (starting up, unpacking), or another command
        print(f"{_end_of_bar()}{PROGRAM}: interrupted", file=sys.stderr)
        return EXIT_INTERRUPTED
    except BrokenPipeError:  # the reader of standard output left (| head): nothing to report, as for git or ls
        os.dup2(os.open(os.devnull, os.O_WRONLY), sys.stdout.fileno())  # the flush at exit would fail again
        return EXIT_BROKEN_PIPE
    except Exception as error:  # a fault of this program, not of the input: still one line, no traceback
        print(f"{PROGRAM}: internal error ({type(error).__name__}): {one_line(error)}; please report it with "
              f"the command that caused it", file=sys.stderr)
        return EXIT_SOFTWARE
    finally:
        interruption.restore()


def console(interrupted=False):
    """The ``hypersonic-cosim`` executable (through :mod:`hypersonic_cosim.console`): :func:`main`, then Ctrl-C
    ignored while the process exits (a late one would otherwise end it by SIGINT after its one line was
    printed, or interrupt the clean-up). ``interrupted``: a Ctrl-C came while this module was imported."""
    code = main(interrupted=interrupted)
    signal.signal(signal.SIGINT, signal.SIG_IGN)
    sys.exit(code)


if __name__ == "__main__":
    console()
