"""``hypersonic-cosim montecarlo`` and ``hypersonic-cosim run --from-campaign``.

    hypersonic-cosim montecarlo build/HypersonicLoop.ssp --dispersions ssp/HypersonicLoop/dispersions.toml \\
        --runs 1000 --seed 1 --out campaign/          # embedded Dask cluster, a worker per core
    hypersonic-cosim montecarlo ... --scheduler tcp://10.0.0.5:8786      # an existing Dask cluster
    hypersonic-cosim run build/HypersonicLoop.ssp --from-campaign campaign/ --run 17 --out run17/

Exit status: 0 done, 1 done with runs that did not pass, 2 refused before any
run (a malformed system, dispersions file or option: one line naming it), 130
interrupted (the finished runs are kept; the same command resumes).
"""
import json
import sys
import tomllib
from pathlib import Path

from hypersonic_cosim.master.schedule import ALGORITHMS

PROGRAM = "hypersonic-cosim"


def add_commands(commands):
    """The ``montecarlo`` sub-command of the ``hypersonic-cosim`` parser."""
    mc = commands.add_parser("montecarlo", help="a dispersion campaign of an SSP system on Dask")
    mc.add_argument("system", type=Path)
    mc.add_argument("--dispersions", type=Path, required=True, help="the dispersions file (TOML)")
    mc.add_argument("--runs", type=int, required=True)
    mc.add_argument("--seed", type=int, default=1, help="the campaign's seed: run i draws from its i-th child")
    mc.add_argument("--out", type=Path, default=Path("campaign"), help="the campaign folder (resumed if it exists)")
    mc.add_argument("--workers", type=int, help="local worker processes (default: one per core)")
    mc.add_argument("--scheduler", help="address of an existing Dask scheduler (default: an embedded cluster)")
    mc.add_argument("--stop-time", type=float, help="[s] (default: the SSD's)")
    mc.add_argument("--step", type=float, help="communication step [s] (default: the SSD's)")
    mc.add_argument("--algorithm", choices=ALGORITHMS, default="gauss-seidel")
    mc.add_argument("--trace-interval", type=float, default=0.02, help="[s] between trace samples (default 0.02)")
    mc.add_argument("--batch", type=int, default=20, help="runs stored per part (default 20): what an "
                                                         "interruption can lose, to be run again on resume")
    mc.add_argument("--no-figure", action="store_true", help="skip the figure (no matplotlib needed)")


def montecarlo(args):
    from hypersonic_cosim.master.errors import SystemDescriptionError

    from .dispersions import DispersionError, load_dispersions
    from .engine import run_campaign
    from .store import CampaignMismatch
    if args.runs < 1 or args.seed < 0 or args.batch < 1:
        raise SystemDescriptionError(f"--runs {args.runs} and --batch {args.batch} must be >= 1, --seed {args.seed} "
                                     f">= 0")
    try:
        dispersions = load_dispersions(args.dispersions)
        text = args.dispersions.read_text(encoding="utf-8")
        result, _ = run_campaign(args.system, dispersions, text, args.runs, args.seed, args.out, args.workers,
                                 args.scheduler, args.stop_time, args.step, args.algorithm, args.trace_interval,
                                 flush_every=args.batch)
    except (DispersionError, CampaignMismatch) as error:
        raise SystemDescriptionError(str(error)) from None
    except KeyboardInterrupt:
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
    from hypersonic_cosim.master.errors import SystemDescriptionError

    from .dispersions import draw, parse_dispersions
    from .engine import _digest
    path = Path(folder) / "campaign.json"
    try:
        settings = json.loads(path.read_text())
    except (OSError, ValueError) as error:
        raise SystemDescriptionError(f"--from-campaign {str(folder)!r}: no campaign there ({error})") from None
    if not 0 <= index < settings["runs"]:
        raise SystemDescriptionError(f"--run {index}: the campaign has runs 0 to {settings['runs'] - 1}")
    if _digest(system) != settings["system_sha256"]:
        raise SystemDescriptionError(f"{system} is not the system the campaign ran ({settings['system']}: its "
                                     f"SystemStructure differs)")
    dispersions = parse_dispersions(tomllib.loads(settings["dispersions"]), str(path))
    return draw(dispersions, settings["seed"], index), settings
