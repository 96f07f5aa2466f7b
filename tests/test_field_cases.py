"""The field cases (hypersonic_cosim.closed_loop.field): their metrics on hand-computed arrays, what the plant
receives, and docs/field-cases.md rerun case by case.

The table's figures are the pins: every printed figure must be within 2 % of the rerun (printed to three
significant digits, within 0.5 % of what was measured), so a 10 % change of any fails. After a meant change
of the controller or of a case, regenerate the page:
``.venv/bin/python -m hypersonic_cosim.closed_loop.field --markdown docs/field-cases.md``.
"""
import math
import re
from pathlib import Path

import numpy as np
import pytest

from hypersonic_cosim.closed_loop.field import (
    _settling,
    after_step,
    cases,
    errors_before,
    followed_windows,
    missing_parameters,
    passed,
    row,
    run_all,
    run_case,
    summary,
)
from hypersonic_cosim.closed_loop.metrics import commands, throttle_holds, time_on_limits, tracking
from hypersonic_cosim.fmu_plant.actuators import Actuators
from hypersonic_cosim.master import CoSimulation

PAGE = Path(__file__).resolve().parents[1] / "docs" / "field-cases.md"
PIN = 0.02
NUMBER = re.compile(r"-?\d+(?:\.\d+)?(?:e[-+]\d+)?")


@pytest.fixture(scope="module")
def system(built_fmus):
    if "AdaptiveSlidingControllerNative.fmu" not in built_fmus:
        pytest.skip("the native controller is not built: HypersonicLoopAllNative.ssp is not packed")
    return built_fmus["HypersonicPlant.fmu"].with_name("HypersonicLoopAllNative.ssp")


# -- the metrics on arrays whose answers are counted by hand ----------------------------------------------

def test_a_change_of_the_rate_limit_times_the_step_is_on_the_limit():
    """1 ms steps, limit 100 deg/s: 0.1 deg a step is on it (up to rounding), 0.0999 deg is not."""
    t = np.array([0.0, 1e-3, 2e-3, 3e-3, 4e-3])  # [s]
    delta_e = np.radians([0.0, 0.1, 0.2, 0.2999, 0.2999])  # [rad]: on, on, not, not
    beta_c = np.array([0.0, 0.5, 1.0, 1.0, 0.3])  # held over the steps from 0, 1, 2, 3 ms: at 0, -, at 1, at 1
    shares = time_on_limits(t, beta_c, delta_e, after=2e-3)
    assert shares["elevator_rate_limited_pct"] == pytest.approx(50.0)       # 2 of the 4 steps
    assert shares["elevator_rate_limited_late_pct"] == pytest.approx(0.0)   # the steps from 2 ms: neither
    assert shares["throttle_limited_pct"] == pytest.approx(75.0)
    assert shares["elevator_deflection_limited_pct"] == 0.0


def test_the_shares_weigh_each_step_by_its_length():
    """Steps of 1 s and 3 s; the deflection at its 20 deg limit over the 3 s one only: 75 % of the time."""
    t = np.array([0.0, 1.0, 4.0])  # [s]
    delta_e = np.radians([19.0, 20.0, 20.0])  # [rad]: 1 deg in 1 s, nowhere near 100 deg/s
    shares = time_on_limits(t, np.array([0.5, 0.5, 0.5]), delta_e, Actuators(), after=1.0)
    assert shares["elevator_deflection_limited_pct"] == pytest.approx(75.0)
    assert shares["elevator_rate_limited_pct"] == 0.0 and shares["throttle_limited_pct"] == 0.0
    assert math.isnan(time_on_limits(t, np.full(3, 0.5), delta_e, after=5.0)["elevator_rate_limited_late_pct"])


def test_the_windows_open_where_they_are_told():
    t = np.arange(11.0)  # [s]
    error = np.array([9.0, 8, 7, 6, 5, 4, 3, 2, 1, 0.5, 0.25])  # [ft/s], [ft]
    zero, flat = np.zeros(11), np.zeros(11)
    f = tracking(t, error, zero, 2 * error, zero, flat, flat, velocity_from=4.0, altitude_from=9.0)
    assert (f["velocity_error"], f["altitude_error"]) == (5.0, 1.0)
    assert math.isnan(tracking(t, error, zero, error, zero, flat, flat)["velocity_error"])  # ends before 20 s


def test_a_prefiltered_step_is_judged_10_and_15_s_after_it_is_within_1_percent():
    """1 - e^(-x) (1 + x + x^2/2 + x^3/6), the 4th-order filter's error at x = omega t: 0.0103 at 10 s,
    0.0049 at 11 s (1 rad/s); the 5th-order at 0.25 rad/s, x = 11.5 and 11.75 at 46 and 47 s: 0.0107, 0.0090."""
    assert _settling(1.0, 4) == 11.0 and _settling(0.25, 5) == 47.0
    # 25 s judged at least after a 20 s throttle hold: 76 s and 112 s, to the next 10 s
    assert after_step(5.0, 1.0, 4) == ((26.0, 31.0), 80.0)
    assert after_step(5.0, 0.25, 5) == ((62.0, 67.0), 120.0)


def test_the_throttle_holds_run_from_the_first_point_on_a_limit_to_the_point_it_left():
    t = np.arange(8.0)  # [s]
    beta_c = np.array([0.0, 0.0, 0.4, 1.0, 1.0, 1.0, 0.5, 0.0])  # at 0 over 0-2 s, at 1 over 3-6 s, at 0 at the end
    assert throttle_holds(t, beta_c) == [(0.0, 2.0), (3.0, 6.0), (7.0, 7.0)]
    assert throttle_holds(t, np.full(8, 0.5)) == []


def test_a_throttle_hold_after_the_step_postpones_the_windows_to_10_and_15_s_after_it():
    nominal = (26.0, 31.0)  # [s]
    assert followed_windows([], nominal, 5.0) == (nominal, None)
    assert followed_windows([(0.0, 1.5)], nominal, 5.0) == (nominal, None)  # the opening transient's: before the step
    assert followed_windows([(6.0, 12.0)], nominal, 5.0) == (nominal, None)  # over before the windows would move
    assert followed_windows([(6.0, 29.7)], nominal, 5.0) == ((39.7, 44.7), 29.7)
    assert followed_windows([(4.0, 20.0)], nominal, 5.0) == ((30.0, 35.0), 20.0)  # on the limit at the step
    # a hold the postponed window reaches postpones it again; one begun once the windows are open does not
    assert followed_windows([(6.0, 20.0), (28.0, 33.0), (50.0, 60.0)], nominal, 5.0) == ((43.0, 48.0), 33.0)
    assert followed_windows([(6.0, 20.0), (30.0, 33.0)], nominal, 5.0) == ((30.0, 35.0), 20.0)


def test_the_errors_before_the_windows_are_from_the_start_to_each_window():
    t = np.arange(10.0)  # [s]
    V_d, h_d = np.zeros(10), np.zeros(10)
    V = np.array([50.0, 0, 3, 0, 0, 0, 9, 0, 0, 0])  # [ft/s]: 50 before the start, 9 at the window's opening
    h = np.array([0.0, 0, 0, 0, 0, 7, 0, 8, 0, 0])  # [ft]: 8 at the altitude window's opening
    results = {"time": t, "plant.V": V, "reference.V_d": V_d, "plant.h": h, "reference.h_d": h_d}
    assert errors_before(results, 1.0, (6.0, 7.0)) == (3.0, 7.0)


def test_the_chatter_is_taken_from_where_it_is_told():
    t = np.arange(5.0)  # [s]
    delta_e = np.radians([0.0, 0.3, 0.3, 0.32, 0.32])  # [rad]: 0.3 deg over 0-1 s, 0.02 deg over 2-3 s
    late, all_of_it = (commands(t, np.full(5, 0.5), delta_e, np.zeros(5), chatter_from=start)["chatter_deg"]
                       for start in (1.5, 1.0))  # a change counts from the point it ends at
    assert late == pytest.approx(0.02) and all_of_it == pytest.approx(0.3)


def test_the_summary_counts_the_failing_maneuvers_asking_past_the_protection():
    """Asked 9.7 deg and failing: counted; 9.7 and passing, 9.5 and failing, no "asked" (not a maneuver): not."""
    results = [(None, {"asked": (9.7, 0.1, 0.9, 1.0), "passed": False}), (None, {"asked": (9.7, 0.1, 0.9, 1.0),
                                                                              "passed": True}),
               (None, {"asked": (9.5, 0.1, 0.9, 1.0), "failure": "refused"}), (None, {"passed": False}),
               (None, {"skipped": "needs x"})]
    assert summary(results) == ("1 of 4 cases run pass; 1 failed to run; 1 skipped; 1 of the 2 maneuvers that do "
                                "not pass ask alpha past the protection's 9.6 deg")


def test_passing_takes_the_spec_the_chatter_and_the_rate_limit_share():
    good = {"velocity_error": 0.9, "altitude_error": 0.9, "chatter_deg": 0.05, "elevator_rate_limited_late_pct": 1.0}
    assert passed(good)
    for name, bad in (("velocity_error", 1.0), ("altitude_error", math.nan), ("chatter_deg", 0.0501),
                      ("elevator_rate_limited_late_pct", 1.01)):
        assert not passed({**good, name: bad}), name


# -- the runs ---------------------------------------------------------------------------------------

@pytest.mark.parametrize("algorithm", ["gauss-seidel", "jacobi"])
def test_the_plant_receives_the_recorded_controller_delta_e(system, algorithm):
    """The module's choice: the plant's input delta_e read by fmi2GetReal equals the controller's output
    as the master records it, at every point of the first 1.2 s (the elevator on its rate limit, then free)."""
    with CoSimulation(system, step_size=1e-3, stop_time=1.2, algorithm=algorithm) as sim:
        moved = set()
        for _ in range(1200):
            sim.step()
            received, recorded = sim.get("plant.delta_e"), sim.get("controller.delta_e")
            assert received == recorded, sim.time
            moved.add(recorded)
    assert len(moved) > 1000


def test_a_parameter_the_fmu_lacks_is_named_and_the_case_skipped(system):
    assert missing_parameters(system, ["plant.trim_mach", "reference.no_such_thing"]) == ["reference.no_such_thing"]
    skipped = run_case(system, (("reference.no_such_thing", 1.0),), 1e-3, "gauss-seidel", 60.0, (20.0, 25.0))
    assert skipped == {"skipped": "needs the reference's no_such_thing"}


def _page_rows():
    """{(group, case): cells} of docs/field-cases.md's table."""
    rows = {}
    for line in PAGE.read_text(encoding="utf-8").splitlines():
        cells = [c.strip() for c in line.strip().strip("|").split("|")]
        if line.startswith("| ") and cells[0] in {"maneuver", "host step", "sensors", "fault"}:
            rows[(cells[0], cells[1])] = cells
    return rows


def _same_cell(printed, rerun):
    """The texts equal with the numbers taken out, and each number within 2 % (0 where it is 0)."""
    if NUMBER.sub("#", printed) != NUMBER.sub("#", rerun):
        return False
    return all(float(b) == pytest.approx(float(a), rel=PIN, abs=0.0)
               for a, b in zip(NUMBER.findall(printed), NUMBER.findall(rerun)))


def _check_rows(results, system):
    printed = _page_rows()
    for case, figures in results:
        cells = row(case, figures, system.name)
        expected = printed[(case.group, case.name)]
        wrong = [(i, a, b) for i, (a, b) in enumerate(zip(expected, cells)) if not _same_cell(a, b)]
        assert not wrong and len(cells) == len(expected), (case.name, wrong)


HANDFUL = ("Mach 15, 110,000 ft: the paper's (V +50 ft/s, h +-100 ft 0.05 Hz)", "Mach 12, 110,000 ft: V step +200 ft/s",
           "Mach 15, 110,000 ft: h sine +-300 ft, 0.05 Hz", "the paper's, 10 ms, jacobi",
           "Mach 18, 120,000 ft: climb +2,000 ft", "Mach 18, 120,000 ft: V step -100 ft/s")


def test_a_handful_of_cases_give_their_rows_of_the_page(system):
    """A quick check of a few rows (a pass, a step, a failure, a host step beyond the supported ones, a climb,
    a step the throttle's hold postpones the windows of):
    ``pytest -k handful`` while tuning."""
    chosen = [c for c in cases() if c.name in HANDFUL]
    assert len(chosen) == len(HANDFUL)
    _check_rows([(c, run_case(system, c.parameters, c.step, c.algorithm, c.stop, c.windows, c.maneuver_start, c.asks))
                 for c in chosen], system)


def test_every_row_of_the_page_is_current(system):
    """All cases rerun, two processes: docs/field-cases.md cannot go stale."""
    table = cases()
    assert set(_page_rows()) == {(c.group, c.name) for c in table}
    _check_rows(run_all(system, table, workers=2), system)
