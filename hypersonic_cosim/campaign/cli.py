"""``hypersonic-cosim montecarlo`` and ``hypersonic-cosim run --from-campaign``.

    hypersonic-cosim montecarlo build/HypersonicLoop.ssp --dispersions ssp/HypersonicLoop/dispersions.toml \\
        --runs 1000 --seed 1 --out campaign/          # embedded Dask cluster, a worker per core
    hypersonic-cosim montecarlo ... --scheduler tcp://10.0.0.5:8786      # an existing Dask cluster
    hypersonic-cosim run build/HypersonicLoop.ssp --from-campaign campaign/ --run 17 --out run17/

Exit status: 0 done, 1 done with runs that did not pass (or stopped: a part
could not be written, a full disk), 2 refused before any run (a malformed
system, dispersions file, campaign folder or option: one line naming it; every
option checked by its type and the store's limits before anything is made),
130 interrupted (the finished runs are kept; the same command resumes).
"""
import argparse
import math
import sys
import tempfile
from pathlib import Path

from hypersonic_cosim.master.schedule import ALGORITHMS

PROGRAM = "hypersonic-cosim"


#: the store's limits: a run's index is an int32 in traces.parquet, its seed an int64 in runs.parquet
MAX_RUNS, MAX_SEED = 2**31, 2**63 - 1
#: local worker processes at most (each a Python process of about 100 MB with its FMUs)
MAX_WORKERS = 256
#: runs held in memory before a part is written (what an interruption can lose)
MAX_BATCH = 100_000
#: seconds to wait for an existing scheduler before refusing its address
SCHEDULER_TIMEOUT = 10


def integer_in(low, high, what):
    """argparse type: an integer in [low, high], else one line naming the limit."""
    def parse(text):
        try:
            value = int(text)
        except ValueError:
            raise argparse.ArgumentTypeError(f"{text!r} is not an integer") from None
        if not low <= value <= high:
            raise argparse.ArgumentTypeError(f"{value} is outside {low} to {high} ({what})")
        return value
    return parse


def seconds(text):
    """argparse type: a finite time > 0 [s]."""
    try:
        value = float(text)
    except ValueError:
        raise argparse.ArgumentTypeError(f"{text!r} is not a number of seconds") from None
    if not (math.isfinite(value) and value > 0):
        raise argparse.ArgumentTypeError(f"{text} s must be finite and > 0")
    return value


def _address(text):
    """argparse type: a Dask scheduler address, PROTOCOL://HOST:PORT (tcp, tls, inproc, ucx, ws, wss)."""
    protocol, separator, rest = text.partition("://")
    host, colon, port = rest.rpartition(":")
    if not (separator and protocol in ("tcp", "tls", "ucx", "ws", "wss") and host and colon and port.isdigit()
            and 0 < int(port) < 65536):
        raise argparse.ArgumentTypeError(f"{text!r} is not a scheduler address (tcp://HOST:PORT)")
    return text


def add_commands(commands):
    """The ``montecarlo`` sub-command of the ``hypersonic-cosim`` parser."""
    mc = commands.add_parser("montecarlo", help="a dispersion campaign of an SSP system on Dask")
    mc.add_argument("system", type=Path)
    mc.add_argument("--dispersions", type=Path, required=True, help="the dispersions file (TOML)")
    mc.add_argument("--runs", type=integer_in(1, MAX_RUNS, "a run's index is an int32 in traces.parquet"),
                    required=True)
    mc.add_argument("--seed", type=integer_in(0, MAX_SEED, "the seed is an int64 in runs.parquet"), default=1,
                    help="the campaign's seed: run i draws from its i-th child")
    mc.add_argument("--out", type=Path, default=Path("campaign"), help="the campaign folder (resumed if it exists)")
    mc.add_argument("--workers", type=integer_in(1, MAX_WORKERS, "local worker processes"),
                    help="local worker processes (default: one per core)")
    mc.add_argument("--scheduler", type=_address, help="address of an existing Dask scheduler, tcp://HOST:PORT "
                                                       "(default: an embedded cluster)")
    mc.add_argument("--stop-time", type=seconds, help="[s] (default: the SSD's)")
    mc.add_argument("--step", type=seconds, help="communication step [s] (default: the SSD's)")
    mc.add_argument("--algorithm", choices=ALGORITHMS, default="gauss-seidel")
    mc.add_argument("--trace-interval", type=seconds, default=0.02, help="[s] between trace samples (default 0.02)")
    mc.add_argument("--batch", type=integer_in(1, MAX_BATCH, "runs held in memory before a part is written"),
                    default=20, help="runs stored per part (default 20): what an interruption can lose, to be run "
                                     "again on resume")
    mc.add_argument("--no-figure", action="store_true", help="skip the figure (no matplotlib needed)")


def _campaign_folder(out):
    """Create ``out`` (and its parts/) and prove it writable, before any FMU loads."""
    from hypersonic_cosim.master.errors import SystemDescriptionError
    try:
        (out / "parts").mkdir(parents=True, exist_ok=True)
        with tempfile.TemporaryFile(dir=out / "parts"):
            pass
    except OSError as error:
        raise SystemDescriptionError(f"--out {str(out)!r}: cannot write a campaign there: "
                                     f"{error.strerror or error}") from None


def _reachable(address):
    """Refuse, in one line after at most SCHEDULER_TIMEOUT s, a scheduler that does not answer."""
    import socket  # here, not at the top: the command line builds its parser from this module

    from hypersonic_cosim.master.errors import SystemDescriptionError
    protocol, _, rest = address.partition("://")
    host, _, port = rest.rpartition(":")
    if protocol in ("tcp", "tls", "ws", "wss"):  # a TCP connection answers whether anything listens there
        try:
            socket.create_connection((host.strip("[]"), int(port)), timeout=SCHEDULER_TIMEOUT).close()
        except OSError as error:
            raise SystemDescriptionError(f"--scheduler {address!r}: no scheduler answers there "
                                         f"({error.strerror or error or 'timed out'})") from None


def montecarlo(args):
    from hypersonic_cosim.master.errors import SystemDescriptionError

    from .dispersions import DispersionError, load_dispersions
    from .engine import quiet_shutdown, run_campaign
    from .store import CampaignMismatch
    if args.scheduler is not None:
        _reachable(args.scheduler)
    _campaign_folder(args.out)
    try:
        dispersions = load_dispersions(args.dispersions)
        text = args.dispersions.read_text(encoding="utf-8")
        result, _ = run_campaign(args.system, dispersions, text, args.runs, args.seed, args.out, args.workers,
                                 args.scheduler, args.stop_time, args.step, args.algorithm, args.trace_interval,
                                 flush_every=args.batch)
    except (DispersionError, CampaignMismatch) as error:
        raise SystemDescriptionError(str(error)) from None
    except OSError as error:  # writing a part: a full disk, a file-size limit (the parts written are whole)
        print(f"{PROGRAM}: campaign stopped: cannot write {error.filename or args.out}: "
              f"{error.strerror or error} (the finished runs are in {args.out}; the same command resumes)",
              file=sys.stderr)
        return 1
    except KeyboardInterrupt:
        quiet_shutdown()
        print(f"{PROGRAM}: interrupted: the finished runs are in {args.out}; the same command resumes",
              file=sys.stderr)
        return 130
    if not args.no_figure and (args.out / "traces.parquet").exists():  # no traces: no run got past initialization
        from .figure import write_figure
        write_figure(args.out)
    print((args.out / "summary.md").read_text())
    return 0 if result["passed"] == result["runs"] else 1


def campaign_run(folder, index, system):
    """(parameters, settings) of run ``index`` of the campaign in ``folder``, for ``system`` (refused if it is
    not the campaign's system, or the index is out of range)."""
    import tomllib

    from hypersonic_cosim.master.errors import SystemDescriptionError

    from .dispersions import DispersionError, draw, parse_dispersions
    from .engine import _digest
    from .store import CampaignMismatch, read_settings
    what = f"--from-campaign {str(folder)!r}"
    try:
        settings = read_settings(folder, what)
    except CampaignMismatch as error:
        raise SystemDescriptionError(str(error)) from None
    if not 0 <= index < settings["runs"]:
        raise SystemDescriptionError(f"--run {index}: the campaign has runs 0 to {settings['runs'] - 1}")
    if _digest(system) != settings["system_sha256"]:
        raise SystemDescriptionError(f"{system} is not the system the campaign ran ({settings['system']}: its "
                                     f"SystemStructure differs)")
    try:
        dispersions = parse_dispersions(tomllib.loads(settings["dispersions"]), f"{folder}/campaign.json")
    except (tomllib.TOMLDecodeError, DispersionError) as error:
        raise SystemDescriptionError(f"{what}: its dispersions cannot be read: {error}") from None
    return draw(dispersions, settings["seed"], index), settings
