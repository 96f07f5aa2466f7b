"""What the speed work must keep: one evaluation of the law's input terms per step in either order."""
import sys

import pytest

from hypersonic_cosim.master import CoSimulation


@pytest.mark.parametrize("algorithm", ["gauss-seidel", "jacobi"])
def test_the_controller_evaluates_its_input_terms_once_per_step(built_fmus, monkeypatch, algorithm):
    """pythonfmu runs the controller FMU's own package (``fmu_controller``, unpacked) in this process, so once it
    is loaded the core's methods can be counted in place. A Jacobi master reads the outputs before it sets the
    next inputs: they hold the command the step committed, so nothing is recomputed there; one evaluation of
    the input terms and of the law per step in either order."""
    counts = {"input_terms": 0, "law": 0}
    system = next(iter(built_fmus.values())).with_name("HypersonicLoop.ssp")
    with CoSimulation(system, stop_time=1.0, algorithm=algorithm) as sim:
        core = sys.modules["fmu_controller.controller"].AdaptiveSlidingController
        assert "hypersonic_cosim" not in core.__module__  # the FMU's copy, not the product's
        for name in counts:
            original = getattr(core, name)

            def counted(self, *args, _original=original, _name=name):
                counts[_name] += 1
                return _original(self, *args)
            monkeypatch.setattr(core, name, counted)
        start = dict(counts)
        sim.step(500)
    assert counts["input_terms"] - start["input_terms"] == 500
    assert counts["law"] - start["law"] == 500
