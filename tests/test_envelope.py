"""Where the controller holds: the flight-condition grid and the host's steps, through the master (native FMUs).

Every figure is pinned to what was measured (README, "The controller where it is
dropped"): a 5 % change of either tracking error fails.
"""
from concurrent.futures import ProcessPoolExecutor
from multiprocessing import get_context

import pytest

from fmi_support import Slave
from hypersonic_cosim.closed_loop.envelope import (
    ALTITUDES,
    MACHS,
    STEPS,
    flight_condition,
    host_step,
    papers_law_overrides,
)
from hypersonic_cosim.closed_loop.metrics import CHATTER_LIMIT, is_clean

PIN = 0.05
#: (Mach, altitude [ft]): (max |V - V_d| t >= 20 s [ft/s], max |h - h_d| t >= 25 s [ft]), or why it is not flown
GRID = {
    (10.0, 100_000.0): (0.05788, 0.01976),
    (10.0, 110_000.0): (0.1469, 0.0355),
    (10.0, 120_000.0): "no trim: no trim at Mach 10, 120,000 ft",
    (12.0, 100_000.0): (0.04089, 0.002307),
    (12.0, 110_000.0): (0.06471, 0.003541),
    (12.0, 120_000.0): (0.1677, 0.008739),
    (15.0, 100_000.0): (0.02593, 0.01368),
    (15.0, 110_000.0): (0.03392, 0.01315),
    (15.0, 120_000.0): (0.05522, 0.01419),
    (18.0, 100_000.0): (0.01602, 0.01771),
    (18.0, 110_000.0): (0.02139, 0.01798),
    (18.0, 120_000.0): (0.02775, 0.01785),
}
#: (step [s], order, the paper's law): (velocity error [ft/s], altitude error [ft], max |delta_e| [deg]); the
#: default measured through the native loop to three digits (docs/field-cases.md), the same loop to 3e-14
STEP_TABLE = {
    (2.5e-4, "gauss-seidel", False): (0.0339, 0.0129, 0.765),
    (2.5e-4, "jacobi", False): (0.0339, 0.0129, 0.765),
    (5e-4, "gauss-seidel", False): (0.0339, 0.0130, 0.765),
    (5e-4, "jacobi", False): (0.0339, 0.0130, 0.765),
    (1e-3, "gauss-seidel", False): (0.0339, 0.0132, 0.765),
    (1e-3, "jacobi", False): (0.0339, 0.0131, 0.764),
    (2e-3, "gauss-seidel", False): (0.0339, 0.0135, 0.764),
    (2e-3, "jacobi", False): (0.0339, 0.0134, 0.764),
    # the filters of h' and h'' carry their estimates with fewer Taylor terms: an error of the step's order
    (5e-3, "gauss-seidel", False): (0.0338, 0.0173, 0.764),
    (5e-3, "jacobi", False): (0.0337, 0.0173, 0.763),
    # beyond max_step = 5 ms the boundary layer widens to Phi h / 5 ms: the errors grow with it
    (8e-3, "gauss-seidel", False): (0.0538, 0.0273, 0.763),
    (8e-3, "jacobi", False): (0.0536, 0.0272, 0.762),
    (1e-2, "gauss-seidel", False): (0.0667, 0.0337, 0.763),
    (1e-2, "jacobi", False): (0.0664, 0.0337, 0.761),
    # the paper's law (the default's options off)
    (5e-4, "jacobi", True): (0.4791, 0.06298, 8.552),
    (5e-3, "gauss-seidel", True): (0.4773, 0.06276, 8.702),
    (5e-3, "jacobi", True): (0.4756, 0.06253, 9.326),
    (1e-2, "gauss-seidel", True): (0.959, 0.126, 9.27),
    (1e-2, "jacobi", True): (0.951, 0.125, 11.70),
}
#: the elevator's rate limit [deg/s], which the plant must receive in both orders
ELEVATOR_RATE_LIMIT = 100.0


def _pool():
    return ProcessPoolExecutor(2, mp_context=get_context("spawn"))


@pytest.fixture(scope="module")
def grid(built_fmus):
    system = next(iter(built_fmus.values())).with_name("HypersonicLoopAllNative.ssp")
    conditions = [(m, a) for m in MACHS for a in ALTITUDES]
    with _pool() as pool:
        return dict(zip(conditions, pool.map(flight_condition, [system] * len(conditions), *zip(*conditions))))


def test_every_trimmed_flight_condition_meets_the_spec_unchanged(grid):
    assert set(grid) == set(GRID)
    for condition, expected in GRID.items():
        got = grid[condition]
        if isinstance(expected, str):
            assert isinstance(got, str) and got.startswith(expected), (condition, got)
            continue
        assert not isinstance(got, str), (condition, got)
        assert (got["velocity_error"], got["altitude_error"]) == pytest.approx(expected, rel=PIN), condition
        assert got["chatter_deg"] < CHATTER_LIMIT and got["max_elevator_deg"] <= 20.0, condition
    assert sum(not isinstance(f, str) and is_clean(f) for f in grid.values()) == 11  # all that trim


@pytest.fixture(scope="module")
def host_steps(built_fmus):
    system = next(iter(built_fmus.values())).with_name("HypersonicLoopAllNative.ssp")
    cases = list(STEP_TABLE)
    parameters = [papers_law_overrides() if paper else None for _, _, paper in cases]
    with _pool() as pool:
        return dict(zip(cases, pool.map(host_step, [system] * len(cases), [c[0] for c in cases],
                                        [c[1] for c in cases], parameters)))


def test_every_host_step_is_clean_in_both_orders(host_steps):
    """0.25 to 10 ms, Gauss-Seidel and Jacobi, 60 s: spec met, the elevator's step-to-step change after
    20 s under 0.05 deg (measured: 5.7e-5 deg per ms of step, the elevator's smooth motion), and what the
    plant receives (the recorded command: the master sets the plant's input from it) within the rate limit."""
    assert {s for s, _, paper in STEP_TABLE if not paper} == set(STEPS)
    for case, (velocity, altitude, max_elevator) in STEP_TABLE.items():
        f = host_steps[case]
        assert is_clean(f), (case, f)
        assert (f["velocity_error"], f["altitude_error"]) == pytest.approx((velocity, altitude), rel=PIN), case
        assert f["max_elevator_deg"] == pytest.approx(max_elevator, rel=PIN), case
        assert f["chatter_deg"] < 6e-5 * case[0] / 1e-3 + 1e-6, case
        assert f["max_elevator_rate_deg_s"] <= ELEVATOR_RATE_LIMIT * (1 + 1e-9), case


def test_a_step_beyond_max_step_is_warned_at_the_first_step(built_fmus):
    for step, warned in ((5e-3, False), (1e-2, True)):
        with Slave(built_fmus["AdaptiveSlidingController.fmu"]) as fmu:
            fmu.initialize()
            fmu.fmu.doStep(0.0, step)
            fmu.fmu.doStep(step, step)
            warnings = [text for status, text in fmu.messages if status == "WARNING"]
        if warned:
            assert len(warnings) == 1 and warnings[0].startswith(
                "the host's communication step = 0.01 s exceeds max_step = 0.005 s")
        else:
            assert warnings == []
