"""The master's compiled loop (master.stepping): its calls, times, records and failures against a written-out
sequence, on fake FMI functions (ctypes callbacks); and that a run of the real system stays in it."""
import math
import sys
from ctypes import CFUNCTYPE, POINTER, addressof, c_double, c_int, c_size_t, c_ssize_t, c_uint, c_void_p, cast
from pathlib import Path

import numpy as np
import pytest

import hypersonic_cosim.master
import hypersonic_cosim.master.stepping
from hypersonic_cosim.master import CoSimulation
from hypersonic_cosim.master.results import BLOCK_ROWS, MemoryRecorder
from hypersonic_cosim.master.stepping import CALL, STEP, StepLoop

TRANSFER = CFUNCTYPE(c_int, c_void_p, POINTER(c_uint), c_size_t, POINTER(c_double))
DO_STEP = CFUNCTYPE(c_int, c_void_p, c_double, c_double, c_int)


class FakeSystem:
    """Two fake FMUs: ``a`` outputs (k, 2k) after its k-th step; ``b`` takes one input, converted by
    factor 3 and offset 0.5, and outputs it. Every call is logged; ``fail`` = (log length, status) makes
    that call return the status."""

    def __init__(self, fail=None):
        self.log, self.fail, self.steps_of_a, self.input_of_b = [], fail, 0, 0.0
        self.values = (c_double * 3)()
        self.buffer = (c_double * 1)()
        self.vrs = (c_uint * 2)(7, 8)
        self.sources = (c_ssize_t * 1)(1)
        self.factor, self.offset = (c_double * 1)(3.0), (c_double * 1)(0.5)
        self.functions = [TRANSFER(self._get_a), TRANSFER(self._set_b), TRANSFER(self._get_b),
                          DO_STEP(self._step)]
        get_a, set_b, get_b, step = (cast(f, c_void_p).value for f in self.functions)
        at = addressof(self.values)
        table = [(False, get_a, 1, addressof(self.vrs), 2, at, 0, 0, 0),
                 (True, set_b, 2, addressof(self.vrs), 1, addressof(self.buffer), addressof(self.sources),
                  addressof(self.factor), addressof(self.offset)),
                 (False, get_b, 2, addressof(self.vrs), 1, at + 16, 0, 0, 0)]
        self.loop = StepLoop(table, [(step, 1), (step, 2)], at, 3, None)

    def _status(self, entry):
        self.log.append(entry)
        return self.fail[1] if self.fail and len(self.log) == self.fail[0] else 0

    def _get_a(self, component, vrs, n, values):
        values[0], values[1] = self.steps_of_a, 2.0 * self.steps_of_a
        return self._status(("get", component, [vrs[i] for i in range(n)]))

    def _set_b(self, component, vrs, n, values):
        self.input_of_b = values[0]
        return self._status(("set", component, values[0]))

    def _get_b(self, component, vrs, n, values):
        values[0] = self.input_of_b
        return self._status(("get", component, [vrs[i] for i in range(n)]))

    def _step(self, component, t, h, no_set_prior):
        self.steps_of_a += component == 1
        return self._status(("step", component, t, h, no_set_prior))


def _expected_log(t0, h, steps):
    log = []
    for k in range(steps):
        log += [("step", 1, t0 + k * h, h, 1), ("step", 2, t0 + k * h, h, 1),
                ("get", 1, [7, 8]), ("set", 2, 3.0 * (2.0 * (k + 1)) + 0.5), ("get", 2, [7])]
    return log


def test_a_step_is_every_dostep_at_t_k_then_the_transfers_in_order_and_records_every_nth_and_the_last():
    fake = FakeSystem()
    t0, h = 0.1, 0.003  # a grid whose running sum would drift from t0 + k h
    times, rows = np.empty(5), np.empty((5, 3))
    made, recorded, failure = fake.loop.advance(0, 0, 10, 10, t0, h, 3, times, rows)
    assert (made, recorded, failure) == (10, 4, None)
    assert fake.log == _expected_log(t0, h, 10)
    assert list(times[:4]) == [t0 + k * h for k in (3, 6, 9, 10)]  # steps 3, 6, 9 and the last
    assert [list(r) for r in rows[:4]] == [[k, 2.0 * k, 6.0 * k + 0.5] for k in (3, 6, 9, 10)]


def test_a_chunk_of_a_run_counts_the_runs_steps_not_its_own():
    fake = FakeSystem()
    times, rows = np.empty(3), np.empty((3, 3))
    assert fake.loop.advance(4, 4, 4, 9, 0.0, 1.0, 3, times, rows) == (4, 1, None)  # steps 5 to 8 of 9: 6
    assert times[0] == 6.0
    assert fake.loop.advance(8, 8, 1, 9, 0.0, 1.0, 3, times, rows) == (1, 1, None)  # step 9, the last
    assert times[0] == 9.0


@pytest.mark.parametrize("fail, expected", [
    ((12, 3), (2, (STEP, 1, 3, 0.1 + 2 * 0.003, None))),   # b's doStep of the third step: not made
    ((14, 2), (3, (CALL, 1, 2, 0.1 + 3 * 0.003, None))),   # the set after it: made, the FMUs at the new time
    ((14, 4), (3, (CALL, 1, 4, 0.1 + 3 * 0.003, None))),
    ((14, 1), (10, None)),                          # a warning goes on
])
def test_a_failure_stops_the_loop_at_that_call_and_names_it(fail, expected):
    fake = FakeSystem(fail)
    times, rows = np.empty(11), np.empty((11, 3))
    made, recorded, failure = fake.loop.advance(0, 0, 10, 10, 0.1, 0.003, 1, times, rows)
    assert (made, failure) == expected
    assert fake.log == _expected_log(0.1, 0.003, 10)[:fail[0] if failure else None]
    assert recorded == made - (failure is not None and failure[0] == CALL)  # every step before the failure


def test_a_propagation_alone_makes_the_transfers_and_names_a_failure():
    fake = FakeSystem(fail=(2, 3))
    assert fake.loop.propagate(1.5) == (CALL, 1, 3, 1.5, None)
    assert fake.log == [("get", 1, [7, 8]), ("set", 2, 0.5)]
    fake.fail = None
    assert fake.loop.propagate(1.5) is None and len(fake.log) == 5


def test_too_few_rows_for_the_chunk_are_refused_before_any_call():
    fake = FakeSystem()
    with pytest.raises(ValueError, match="need at least 4 rows of 3 values"):
        fake.loop.advance(0, 0, 10, 10, 0.0, 1.0, 3, np.empty(3), np.empty((3, 3)))
    assert fake.log == []


def _master_calls(sim, steps):
    """Calls of Python functions of the master (cosim) while ``sim`` advances ``steps`` steps, recording."""
    folder = str(Path(hypersonic_cosim.master.__file__).parent)
    counted = []

    def hook(frame, event, arg):
        if event == "call" and frame.f_code.co_filename.startswith(folder):
            counted.append(frame.f_code.co_name)
    memory = MemoryRecorder(sim.signals, steps)
    sys.setprofile(hook)
    try:
        sim.advance(steps, [memory])
    finally:
        sys.setprofile(None)
    return counted


def test_the_master_steps_in_its_compiled_loop_with_python_only_per_block(built_fmus):
    """A Python loop would call at least one function of ours per FMI call (8 a step); the compiled one
    returns to Python once a block, to hand the rows to the recorders."""
    assert hypersonic_cosim.master.stepping.__file__.endswith(".so")
    system = next(iter(built_fmus.values())).with_name("HypersonicLoop.ssp")
    with CoSimulation(system, stop_time=5.0) as sim:
        one_block = _master_calls(sim, BLOCK_ROWS)
        three_blocks = _master_calls(sim, 3 * BLOCK_ROWS)
    # once a call: advance and its state check (_require); once a block: record
    assert one_block == ["advance", "_require", "record"], one_block
    assert three_blocks == ["advance", "_require"] + ["record"] * 3, three_blocks
    assert math.isclose(sim.time, 4.0)
