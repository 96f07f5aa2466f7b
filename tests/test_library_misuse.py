"""The library's CoSimulation refuses use after close, before initialize and after a failure, with a clear error.

Before: ``step()`` after ``close()`` (or after its ``with`` block) stepped freed FMU instances in the compiled
loop, a segmentation fault (exit 139); ``get()`` before ``initialize()`` an AttributeError. Each method is
tried in each state; a segmentation fault would end pytest itself, so each misuse runs in this process on
purpose: the test fails loudly if the guard is gone.
"""
from pathlib import Path

import pytest

from hypersonic_cosim.master import CoSimulation
from hypersonic_cosim.master.errors import CoSimulationError

SYSTEM = Path(__file__).resolve().parents[1] / "build" / "CoupledMasses.ssp"

CALLS = {
    "step()": lambda sim: sim.step(),
    "advance()": lambda sim: sim.advance(1),
    "record()": lambda sim: sim.record([]),
    "get()": lambda sim: sim.get(sim.signals[0]),
    "set()": lambda sim: sim.set("x.y", 1.0),
    "reset()": lambda sim: sim.reset(),
    "initialize()": lambda sim: sim.initialize(),
}


@pytest.fixture(scope="module")
def signal_name():
    with CoSimulation(SYSTEM, initialize=False) as sim:
        return sim.signals[0]


@pytest.mark.parametrize("method", sorted(CALLS))
def test_every_method_after_close_is_refused_naming_it(method):
    sim = CoSimulation(SYSTEM, stop_time=0.1)
    sim.step()
    sim.close()
    with pytest.raises(CoSimulationError, match=rf"^{method.replace('(', '[(]').replace(')', '[)]')}: this "
                                                rf"CoSimulation is closed"):
        CALLS[method](sim)
    sim.close()  # still idempotent


@pytest.mark.parametrize("method", ["step()", "get()", "reset()"])
def test_methods_after_the_with_block_are_refused(method):
    with CoSimulation(SYSTEM, stop_time=0.1) as sim:
        sim.step()
    with pytest.raises(CoSimulationError, match="this CoSimulation is closed"):
        CALLS[method](sim)


@pytest.mark.parametrize("method", ["step()", "advance()", "record()", "get()", "set()"])
def test_methods_before_initialize_are_refused(method):
    with CoSimulation(SYSTEM, stop_time=0.1, initialize=False) as sim:
        with pytest.raises(CoSimulationError, match="not initialized: call initialize"):
            CALLS[method](sim)


def test_a_second_initialize_is_refused_and_reset_starts_again():
    with CoSimulation(SYSTEM, stop_time=0.1) as sim:
        with pytest.raises(CoSimulationError, match="already initialized"):
            sim.initialize()
        name = sim.signals[0]
        first = sim.get(name)
        sim.step(5)
        sim.reset()
        assert sim.time == sim.start_time and sim.get(name) == first


def test_a_failed_run_refuses_steps_until_reset(monkeypatch):
    with CoSimulation(SYSTEM, stop_time=0.1) as sim:
        loop = sim._transfers.loop

        class Failing:  # the compiled loop's answer for a doStep refused at once (kind, index, status, time)
            size = loop.size

            def advance(self, *args):
                return 0, 0, (1, 0, 3, sim.time, None)

        sim._transfers.loop = Failing()
        with pytest.raises(CoSimulationError):
            sim.step()
        sim._transfers.loop = loop
        with pytest.raises(CoSimulationError, match="this CoSimulation failed .*: reset"):
            sim.step()
        sim.get(sim.signals[0])  # the values of the last good step stay readable
        sim.reset()
        assert sim.step() > sim.start_time
