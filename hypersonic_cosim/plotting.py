"""Plots of a results file's signals against time, labelled from the file's own units and descriptions.

    from hypersonic_cosim.plotting import plot
    plot("results/results.arrows", ["plant.alpha", "controller.delta_e"])   # -> results/results-plot.png

One panel per signal (or, with ``by_unit``, one per unit, the signals sharing it drawn together), time [s] on
the x axis, each y label ``name symbol [unit]`` with the unit the file records (an Arrow stream or a CSV with
units; a plain CSV holds none, so its labels carry no unit). Needs matplotlib (the ``plot`` extra), imported
only when a figure is drawn.
"""
import fnmatch
import re
from pathlib import Path

from hypersonic_cosim.master import formats

#: variable names (or their first part) drawn as Greek letters
_GREEK = frozenset(("alpha", "beta", "gamma", "delta", "epsilon", "lambda", "mu", "sigma", "rho", "theta", "phi",
                    "omega", "Delta", "Phi"))
_ACCENTS = {"dot": r"\dot", "ddot": r"\ddot"}
_SUPERSCRIPTS = str.maketrans("0123456789", "⁰¹²³⁴⁵⁶⁷⁸⁹")


def symbol(variable):
    """The mathtext symbol of a variable name (``alpha`` -> ``$\\alpha$``, ``delta_e`` -> ``$\\delta_e$``,
    ``V_d_dot`` -> ``$\\dot{V}_{d}$``), or None where the name is not a symbol (``Mach``, ``S_norm``)."""
    head, *rest = variable.split("_")
    if head in _GREEK:
        base = "\\" + head
    elif len(head) == 1 and head.isalpha():
        base = head
    else:
        return None
    subscripts, accent = [], None
    for part in rest:
        if part in _ACCENTS and accent is None:
            accent = _ACCENTS[part]
        elif part.isalnum() and len(part) <= 2 and accent is None:
            subscripts.append(part)
        else:
            return None
    if accent is not None:
        base = f"{accent}{{{base}}}"
    if subscripts:
        base += "_{" + ",".join(subscripts) + "}"
    return f"${base}$"


def unit_text(unit):
    """A unit as it is read on an axis: ``ft/s2`` -> ``ft/s²``, ``slug.ft2`` -> ``slug·ft²``."""
    text = re.sub(r"(?<=[A-Za-z])(\d+)", lambda m: m.group(1).translate(_SUPERSCRIPTS), unit)
    return re.sub(r"(?<=[A-Za-z²³⁴⁵])\.(?=[A-Za-z])", "·", text)


def label(name, unit):
    """``name symbol [unit]`` of the column ``name`` (``component.variable``); no brackets for an unknown unit."""
    mark = symbol(name.rsplit(".", 1)[-1])
    text = name if mark is None else f"{name}  {mark}"
    return f"{text} [{unit_text(unit)}]" if unit else text


def _chosen(available, signals):
    """The columns ``signals`` (names, or fnmatch patterns like ``plant.*``) name, in the order asked."""
    if isinstance(signals, str):
        signals = [signals]
    if not signals:
        raise ValueError(f"no signal to plot (the file has: {', '.join(available)})")
    chosen = []
    for asked in signals:
        matched = [n for n in available if fnmatch.fnmatchcase(n, asked)]
        if not matched:
            raise ValueError(f"no signal {asked!r} in the file (it has: {', '.join(available)})")
        chosen += [n for n in matched if n not in chosen]
    return chosen


def draw(results_path, signals, by_unit=False):
    """The matplotlib Figure (not shown, not saved) of ``signals`` of ``results_path`` against time."""
    from matplotlib.figure import Figure  # no pyplot: no global figure state, the Agg canvas on saving

    from hypersonic_cosim.master.results import read_results, read_signals

    path = Path(results_path)
    described = read_signals(path)
    chosen = _chosen([n for n in described if n != "time"], signals)
    data = read_results(path)
    panels = {}  # key -> the columns drawn in it
    for name in chosen:
        unit = described[name].unit
        panels.setdefault(unit if by_unit and unit else name, []).append(name)
    figure = Figure(figsize=(8, 1.2 + 2.0 * len(panels)), layout="constrained")
    axes = figure.subplots(len(panels), 1, sharex=True, squeeze=False)[:, 0]
    time = described["time"]
    for axis, columns in zip(axes, panels.values()):
        for name in columns:
            axis.plot(data["time"], data[name], linewidth=1.0, label=name)
        unit = described[columns[0]].unit
        if len(columns) == 1:
            axis.set_ylabel(label(columns[0], unit))
            axis.set_title(described[columns[0]].description, fontsize="small", loc="left")
        else:
            axis.set_ylabel(f"[{unit_text(unit)}]")
            axis.legend(loc="best", fontsize="small")
        axis.grid(True, alpha=0.3)
    axes[-1].set_xlabel(label("time", time.unit))
    figure.suptitle(path.name)
    return figure


def default_out(results_path):
    """``<results stem>-plot.png`` beside the results file (the stem without the format's suffix)."""
    path = Path(results_path)
    suffix = formats.of_path(path).suffix
    return path.with_name(f"{path.name[:-len(suffix)]}-plot.png")


def plot(results_path, signals, out=None, by_unit=False):
    """Draw ``signals`` (names or fnmatch patterns) of the results file ``results_path`` into a PNG: ``out``,
    default ``<results stem>-plot.png`` beside the file; returns its path. A signal the file lacks raises
    ValueError naming the ones it has."""
    figure = draw(results_path, signals, by_unit)
    out = Path(out) if out is not None else default_out(results_path)
    out.parent.mkdir(parents=True, exist_ok=True)
    figure.savefig(out, dpi=110)
    return out
