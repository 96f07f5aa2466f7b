"""The figures an engineer reads a run by: plot(), Figure 1 against the spec, the campaign's figure.

Results files are written here with known signals (a large opening transient, then a small error), so what
each axis must show is known independently of the controller's behaviour.
"""
import json
import math
from pathlib import Path

import numpy as np
import pytest

from hypersonic_cosim.master.results import Signal, open_writer

SPEC = Path(__file__).resolve().parents[1] / "ssp" / "HypersonicLoop" / "resources" / "spec.toml"


def _write(path, columns, signals=None):
    """A results file of ``columns`` {name: array} (``time`` first)."""
    names = [n for n in columns if n != "time"]
    writer = open_writer(path, names, signals=signals)
    writer.record(np.asarray(columns["time"]), np.column_stack([columns[n] for n in names]))
    writer.close()
    return path


def _loop_results(path, late_h_error, late_V_error):
    """A HypersonicLoop-like run of 40 s: errors of 500 ft and 50 ft/s in the first seconds, then sinusoids of
    amplitude ``late_*_error``."""
    t = np.linspace(0.0, 40.0, 4001)
    transient = np.exp(-t)
    h_d, V_d = 110_000 + 100 * np.sin(0.1 * math.pi * t), 15_060 + 50 * (1 - np.exp(-t / 2))
    columns = {"time": t, "reference.h_d": h_d, "reference.V_d": V_d,
               "plant.h": h_d - 500 * transient + late_h_error * np.sin(t),
               "plant.V": V_d - 50 * transient + late_V_error * np.cos(t),
               "plant.alpha": 0.03 + 0.01 * np.sin(t), "plant.gamma": 0.001 * np.sin(t),
               "controller.beta_c": 0.2 + 0.1 * transient, "controller.delta_e": -0.01 + 0.1 * transient,
               "controller.mu_a": 1000 - 30 * (1 - transient), "controller.limited": np.zeros_like(t)}
    return _write(path, columns)


def _axis(figure, text):
    """The one Axes whose y label holds ``text``."""
    found = [ax for ax in figure.axes if text in ax.get_ylabel()]
    assert len(found) == 1, [ax.get_ylabel() for ax in figure.axes]
    return found[0]


# -- plot() ---------------------------------------------------------------------------
@pytest.fixture
def described(tmp_path):
    t = np.linspace(0.0, 2.0, 21)
    signals = {"plant.alpha": Signal("rad", "Angle of attack", "output"),
               "plant.h": Signal("ft", "Altitude", "output"),
               "reference.h_d": Signal("ft", "Altitude command", "output"),
               "plant.V_dot": Signal("ft/s2", "dV/dt", "output")}
    columns = {"time": t, "plant.alpha": 0.01 * t, "plant.h": 1e5 + t, "reference.h_d": 1e5 + 2 * t,
               "plant.V_dot": t ** 2}
    return _write(tmp_path / "results.arrows", columns, signals)


def test_plot_writes_a_png_beside_the_results(described):
    from hypersonic_cosim.plotting import plot
    out = plot(described, ["plant.alpha", "plant.h"])
    assert out == described.with_name("results-plot.png")
    assert out.read_bytes()[:8] == b"\x89PNG\r\n\x1a\n" and out.stat().st_size > 5_000
    elsewhere = plot(described, "plant.h", out=described.parent / "sub" / "h.png")
    assert elsewhere.is_file()


def test_plot_labels_every_axis_with_the_files_units(described):
    from hypersonic_cosim.plotting import draw
    figure = draw(described, ["plant.alpha", "plant.h", "plant.V_dot"])
    labels = [ax.get_ylabel() for ax in figure.axes]
    assert labels == ["plant.alpha  $\\alpha$ [rad]", "plant.h  $h$ [ft]", "plant.V_dot  $\\dot{V}$ [ft/s²]"]
    assert figure.axes[-1].get_xlabel() == "time [s]"
    assert [len(ax.lines) for ax in figure.axes] == [1, 1, 1]


def test_plot_by_unit_puts_signals_of_one_unit_in_one_panel(described):
    from hypersonic_cosim.plotting import draw
    figure = draw(described, ["plant.h", "reference.h_d", "plant.alpha"], by_unit=True)
    assert [len(ax.lines) for ax in figure.axes] == [2, 1]
    assert figure.axes[0].get_ylabel() == "[ft]"


def test_plot_refuses_a_signal_the_file_lacks_naming_those_it_has(described):
    from hypersonic_cosim.plotting import plot
    with pytest.raises(ValueError, match=r"no signal 'plant\.beta'.*plant\.alpha, plant\.h"):
        plot(described, ["plant.h", "plant.beta"])
    assert not described.with_name("results-plot.png").exists()
    with pytest.raises(ValueError, match="no signal to plot"):
        plot(described, [])


def test_plot_of_a_plain_csv_has_no_unit_to_show(tmp_path):
    from hypersonic_cosim.plotting import draw
    path = _write(tmp_path / "r.csv", {"time": np.arange(3.0), "plant.h": np.arange(3.0)})
    assert draw(path, ["plant.*"]).axes[0].get_ylabel() == "plant.h  $h$"


# -- Figure 1 -------------------------------------------------------------------------
def test_figure1_error_axes_are_scaled_to_the_spec_not_the_transient(tmp_path):
    from hypersonic_cosim.closed_loop.figure import ELEVATOR_LIMIT_DEG, draw_figure1
    from hypersonic_cosim.closed_loop.metrics import TOLERANCE
    figure = draw_figure1(_loop_results(tmp_path / "r.arrows", 0.06, 0.5))
    for text, worst in (("h - h_d", 0.06), ("V - V_d", 0.5)):
        axis = _axis(figure, text)
        low, high = axis.get_ylim()
        assert -4 * TOLERANCE <= low < -TOLERANCE and TOLERANCE < high <= 4 * TOLERANCE, (text, low, high)
        assert "spec met" in axis.get_title() and f"{worst:.2g}" in axis.get_title()
        assert any("spec" in t.get_text() for t in axis.get_legend().get_texts())
    elevator = _axis(figure, "delta_e")
    assert sorted(line.get_ydata()[0] for line in elevator.lines[1:]) == [-ELEVATOR_LIMIT_DEG, ELEVATOR_LIMIT_DEG]
    assert ELEVATOR_LIMIT_DEG == 20.0  # the plant's default elevator_limit, 0.349 rad
    throttle = _axis(figure, "beta_c")
    assert sorted(line.get_ydata()[0] for line in throttle.lines[1:]) == [0.0, 1.0]
    for axis in figure.axes:
        assert "[" in axis.get_ylabel(), axis.get_ylabel()


def test_figure1_shows_an_error_beyond_the_spec_whole(tmp_path):
    from hypersonic_cosim.closed_loop.figure import draw_figure1
    figure = draw_figure1(_loop_results(tmp_path / "r.arrows", 3.0, 0.5))
    axis = _axis(figure, "h - h_d")
    assert axis.get_ylim()[1] > 3.0 and "NOT met" in axis.get_title()


def test_figure1_command_line_writes_the_png(tmp_path):
    from hypersonic_cosim.closed_loop.figure import main
    results = _loop_results(tmp_path / "r.arrows", 0.06, 0.5)
    assert main([str(results), "--out", str(tmp_path / "f.png")]) == 0
    assert (tmp_path / "f.png").stat().st_size > 20_000


# -- the campaign's figure --------------------------------------------------------------
def test_campaign_figure_states_the_verdict_and_counts_runs_in_whole_numbers(tmp_path):
    import pyarrow as pa
    import pyarrow.parquet as pq

    from hypersonic_cosim.campaign.figure import draw_figure, write_figure
    runs, passing = 12, 11
    velocity = np.linspace(0.2, 0.9, runs)
    velocity[-1] = 1.4  # one run outside the spec
    altitude = np.linspace(0.01, 0.2, runs)
    table = {"index": list(range(runs)), "seed": list(range(runs)), "velocity_error": velocity.tolist(),
             "altitude_error": altitude.tolist(), "passed": [v < 1.0 for v in velocity],
             "failure": [None] * runs, "crashed": [False] * runs}
    pq.write_table(pa.table(table), tmp_path / "runs.parquet")
    t = np.arange(0.0, 30.0, 0.5)
    traces = {"index": np.repeat(np.arange(runs), len(t)), "time": np.tile(t, runs),
              "e_V": np.concatenate([-40 * np.exp(-t) + v * np.sin(t) for v in velocity]),
              "e_h": np.concatenate([300 * np.exp(-t) + a * np.sin(t) for a in altitude])}
    pq.write_table(pa.table(traces), tmp_path / "traces.parquet")
    settings = {"runs": runs, "seed": 42, "system": "/x/HypersonicLoop.ssp", "spec": SPEC.read_text()}
    (tmp_path / "campaign.json").write_text(json.dumps(settings))

    path = write_figure(tmp_path)
    assert Path(path).stat().st_size > 20_000
    figure = draw_figure(tmp_path)
    title = figure.get_suptitle()
    assert f"{runs} runs" in title and "seed 42" in title and f"{passing} passed" in title
    assert f"{100 * passing / runs:.1f} %" in title and "95 % lower" in title
    histograms = [ax for ax in figure.axes if ax.get_ylabel() == "runs [count]"]
    assert len(histograms) == 2
    for ax in histograms:
        ticks = [t for t in ax.get_yticks() if ax.get_ylim()[0] <= t <= ax.get_ylim()[1]]
        assert ticks and all(float(t).is_integer() for t in ticks), ticks
        assert "from 2" in ax.get_xlabel() and "[ft" in ax.get_xlabel()  # the window and the unit
    assert "max abs(V - V_d) from 20 s [ft/s]" in [ax.get_xlabel() for ax in histograms]
    envelope = _axis(figure, "V - V_d [ft/s]")
    assert envelope.get_ylim()[1] <= 4 * 1.4  # scaled to the window's errors, not to the 40 ft/s transient
