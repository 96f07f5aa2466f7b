"""Figure 1 of the seed paper from a results file: h and h_d, V and V_d, the errors against the spec, the
commands against the actuator limits, mu^a and alpha.

    python -m hypersonic_cosim.closed_loop.figure results/results.arrows [--out results/figure1.png]

Reads columns by name (``plant.h``, ``reference.h_d``, ...): the names the HypersonicLoop system records.
The error panels are scaled to the spec, not to the opening transient: the band |error| < 1 is drawn from the
window's start (V from 20 s, h from 25 s, :mod:`hypersonic_cosim.closed_loop.metrics`) with the largest error
inside it, the same number the reports print. The command panels carry the plant's actuator limits (its
parameters' defaults, :mod:`hypersonic_cosim.fmu_plant.variables`). Needs matplotlib (the ``plot`` extra).
"""
import argparse
import math
import sys
from pathlib import Path

import numpy as np

from hypersonic_cosim.closed_loop.metrics import ALTITUDE_FROM, TOLERANCE, VELOCITY_FROM, of_cosimulation
from hypersonic_cosim.fmu_plant.variables import PARAMETERS
from hypersonic_cosim.master.results import read_results

_PLANT = {v.name: v.start for v in PARAMETERS}
#: the plant's actuator limits and the largest alpha its model is trusted at, in the figure's units
ELEVATOR_LIMIT_DEG = math.degrees(_PLANT["elevator_limit"])
THROTTLE_RANGE = (_PLANT["throttle_min"], _PLANT["throttle_max"])
ALPHA_LIMIT_DEG = math.degrees(_PLANT["alpha_limit"])
#: an error axis spans this many times the larger of the spec's limit and the largest error in its window
ERROR_ZOOM = 2.0
#: (quantity, unit, measured, commanded, metric, window start [s]) of the two error panels
ERRORS = (("h", "ft", "plant.h", "reference.h_d", "altitude_error", ALTITUDE_FROM),
          ("V", "ft/s", "plant.V", "reference.V_d", "velocity_error", VELOCITY_FROM))
_LIMIT_STYLE = {"color": "tab:red", "linestyle": "--", "linewidth": 1.0}


def _limits(axis, values, label):
    """Horizontal lines at ``values``, named once in the legend."""
    for k, value in enumerate(values):
        axis.axhline(value, label=label if k == 0 else None, **_LIMIT_STYLE)


def _error_panel(axis, t, data, figures, quantity, unit, measured, commanded, metric, start):
    error = data[measured] - data[commanded]
    worst = figures[metric]
    verdict = "spec met" if worst < TOLERANCE else "spec NOT met"
    symbol = f"${quantity} - {quantity}_d$"
    axis.axvspan(t[0], start, color="0.9", label=f"transient, before the window (t < {start:g} s)")
    axis.fill_between([start, t[-1]], -TOLERANCE, TOLERANCE, color="tab:green", alpha=0.15,
                      label=f"spec: |{symbol}| < {TOLERANCE:g} {unit} from {start:g} s")
    axis.plot(t, error, color="tab:blue", linewidth=1.2, label=symbol)
    span = ERROR_ZOOM * max(TOLERANCE, worst) if math.isfinite(worst) else ERROR_ZOOM * TOLERANCE
    axis.set_ylim(-span, span)
    axis.set_ylabel(f"{'altitude' if quantity == 'h' else 'velocity'} error {symbol} [{unit}]")
    axis.set_title(f"largest |{symbol}| from {start:g} s: {worst:.2g} {unit} ({verdict})")
    axis.legend(loc="upper left", fontsize="small")


def draw_figure1(results):
    """The matplotlib Figure (not saved) of the results file ``results``."""
    from matplotlib.figure import Figure  # no pyplot: no global figure state, the Agg canvas on saving

    data = read_results(results)
    figures = of_cosimulation(data)
    t = data["time"]
    figure = Figure(figsize=(10, 10.5), layout="constrained")
    axes = figure.subplots(4, 2, sharex=True)
    (altitude, velocity), (h_error, v_error), (throttle, elevator), (mu, alpha) = axes

    altitude.plot(t, data["plant.h"], label="$h$")
    altitude.plot(t, data["reference.h_d"], "--", label="$h_d$ (command)")
    altitude.set(ylabel="altitude $h$ [ft]", title="altitude: 100 ft sinusoid")
    velocity.plot(t, data["plant.V"], label="$V$")
    velocity.plot(t, data["reference.V_d"], "--", label="$V_d$ (command)")
    velocity.set(ylabel="velocity $V$ [ft/s]", title="velocity: +50 ft/s step")
    for axis in (altitude, velocity):
        axis.ticklabel_format(axis="y", useOffset=False, style="plain")
        axis.legend(loc="lower right", fontsize="small")

    for axis, panel in zip((h_error, v_error), ERRORS):
        _error_panel(axis, t, data, figures, *panel)

    throttle.plot(t, data["controller.beta_c"], color="tab:blue", label=r"$\beta_c$")
    _limits(throttle, THROTTLE_RANGE, f"throttle limits [{THROTTLE_RANGE[0]:g}, {THROTTLE_RANGE[1]:g}]")
    throttle.set(ylabel=r"throttle command $\beta_c$ [-]", title="throttle command")
    elevator.plot(t, np.degrees(data["controller.delta_e"]), color="tab:blue", label=r"$\delta_e$")
    _limits(elevator, (-ELEVATOR_LIMIT_DEG, ELEVATOR_LIMIT_DEG), f"elevator limits $\\pm${ELEVATOR_LIMIT_DEG:g} deg")
    elevator.set(ylabel=r"elevator $\delta_e$ [deg]", title="elevator command")
    mu.plot(t, data["controller.mu_a"], color="tab:blue")
    mu.set(ylabel=r"$\mu^a$ [ft/s$^4$]", title=r"adaptive gain estimate $\mu^a$")
    alpha.plot(t, np.degrees(data["plant.alpha"]), color="tab:blue", label=r"$\alpha$")
    _limits(alpha, (-ALPHA_LIMIT_DEG, ALPHA_LIMIT_DEG), f"model trusted to $\\pm${ALPHA_LIMIT_DEG:g} deg")
    alpha.set(ylabel=r"angle of attack $\alpha$ [deg]", title="angle of attack")
    for axis in (throttle, elevator, alpha):
        axis.legend(loc="upper right", fontsize="small")

    for axis in axes.ravel():
        axis.grid(True, alpha=0.3)
    for axis in axes[-1]:
        axis.set_xlabel("time $t$ [s]")
    for axis in axes.ravel():
        axis.title.set_fontsize("medium")
    figure.suptitle("Adaptive sliding control of the winged-cone vehicle (Xu & Mirmirani 2001, Fig. 1)")
    return figure


def plot_figure1(results, png):
    """Draw the figure of the results file ``results`` into ``png``; returns its path."""
    png = Path(png)
    png.parent.mkdir(parents=True, exist_ok=True)
    draw_figure1(results).savefig(png, dpi=100)
    return png


def main(argv=None):
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("results", type=Path, help="a results file of the HypersonicLoop system (.arrows or .csv)")
    parser.add_argument("--out", type=Path, help="PNG (default: figure1.png beside the results)")
    args = parser.parse_args(argv)
    print(plot_figure1(args.results, args.out or args.results.with_name("figure1.png")))
    return 0


if __name__ == "__main__":
    sys.exit(main())
