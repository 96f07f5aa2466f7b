"""The campaign's figure: for each metric of the system's spec, the envelope of its trace across the runs
(h - h_d and V - V_d for the HypersonicLoop) scaled to the spec's window with the band drawn, and its histogram
against the limit, in the spec's units; titled with the runs, the seed, the pass rate and its 95 % lower bound."""
import json
from pathlib import Path

import numpy as np
import pyarrow.parquet as pq

from .spec import parse_spec
from .summary import verdict


def envelope(traces, signal):
    """(time, min, p5, p50, p95, max) of ``signal`` across the runs at each trace time (runs of full length)."""
    index = traces["index"].to_numpy()
    values = traces[signal].to_numpy()
    runs = np.unique(index)
    length = np.bincount(np.searchsorted(runs, index)).max()
    rows = [values[index == r] for r in runs]
    full = np.array([r for r in rows if len(r) == length], float)
    time = traces["time"].to_numpy()[index == runs[0]][:length]
    low, p5, p50, p95, high = (np.min(full, 0), *np.percentile(full, (5, 50, 95), axis=0), np.max(full, 0))
    return time, low, p5, p50, p95, high


#: an error axis spans this many times the larger of the limit and the envelope's extreme inside the window
ZOOM = 2.0


def _title(settings, result):
    """The campaign and its verdict in one line: runs, seed, pass rate and its one-sided 95 % lower bound."""
    return (f"{result['runs']} runs of {Path(settings['system']).name}, seed {settings['seed']}: "
            f"{result['passed']} passed = {100 * result['rate']:.1f} % "
            f"(one-sided 95 % lower confidence bound {100 * result['lower_bound']:.1f} %)")


def _envelope_panel(ax, traces, metric):
    unit, label = metric.unit, metric.trace_label or metric.trace
    t, low, p5, p50, p95, high = envelope(traces, metric.trace)
    ax.axvspan(t[0], metric.window, color="0.9", label=f"transient, before the window (t < {metric.window:g} s)")
    ax.fill_between([metric.window, t[-1]], -metric.limit, metric.limit, color="tab:green", alpha=0.12,
                    label=f"spec: |{label}| < {metric.limit:g} {unit} from {metric.window:g} s")
    ax.fill_between(t, low, high, color="tab:blue", alpha=0.2, label="min to max")
    ax.fill_between(t, p5, p95, color="tab:blue", alpha=0.4, label="5 to 95 %")
    ax.plot(t, p50, color="tab:blue", linewidth=1.0, label="median")
    inside = t >= metric.window
    extreme = float(np.max(np.abs([low[inside], high[inside]]))) if inside.any() else 0.0
    span = ZOOM * max(metric.limit, extreme)  # scaled to the spec's window, not to the opening transient
    ax.set_ylim(-span, span)
    ax.set(xlabel="time [s]", ylabel=f"{label} [{unit}]", title=f"{label} across the runs")
    ax.legend(loc="upper left", fontsize="small")


def _histogram_panel(ax, runs, metric):
    from matplotlib.ticker import MaxNLocator

    name, unit = metric.name, metric.unit
    values = np.array([v for v in runs.get(name, []) if v is not None], float)
    values = values[np.isfinite(values)]  # runs too short for the spec's window have none
    below = int(np.count_nonzero(values < metric.limit))
    top = 1.1 * max(metric.limit, float(values.max()) if values.size else 0.0)
    ax.hist(values, bins=np.linspace(0.0, top, 45), color="tab:green")  # from 0, the limit inside: bars to compare
    ax.axvline(metric.limit, color="tab:red", linestyle="--", label=f"spec limit: {metric.limit:g} {unit}")
    ax.yaxis.set_major_locator(MaxNLocator(integer=True))
    ax.set(xlabel=f"{metric.label} from {metric.window:g} s [{unit}]", ylabel="runs [count]",
           title=f"{below} of {len(values)} runs below the limit of {metric.limit:g} {unit}")
    ax.legend(loc="upper right", fontsize="small")


def draw_figure(folder):
    """The matplotlib Figure (not saved) of the campaign in ``folder``."""
    from matplotlib.figure import Figure  # no pyplot: no global figure state, the Agg canvas on saving

    folder = Path(folder)
    settings = json.loads((folder / "campaign.json").read_text())
    spec = parse_spec(settings["spec"], str(folder / "campaign.json"))
    limited = spec.limited
    traces = pq.read_table(folder / "traces.parquet")
    table = pq.read_table(folder / "runs.parquet")
    runs = table.to_pydict()
    figure = Figure(figsize=(6 * len(limited), 8.5), layout="constrained")
    axes = figure.subplots(2, len(limited), squeeze=False)
    for column, metric in enumerate(limited):
        if metric.trace is None:  # a spec metric without a trace: its histogram only
            axes[0, column].set_axis_off()
        else:
            _envelope_panel(axes[0, column], traces, metric)
        _histogram_panel(axes[1, column], runs, metric)
    for ax in axes.ravel():
        ax.grid(alpha=0.3)
        ax.title.set_fontsize("medium")
    figure.suptitle(_title(settings, verdict(table, spec)))
    return figure


def write_figure(folder, path=None):
    """Draw the figure of the campaign in ``folder`` into ``path`` (default: folder/figure.png)."""
    path = path or Path(folder) / "figure.png"
    draw_figure(folder).savefig(path, dpi=100)
    return path
