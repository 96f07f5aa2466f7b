"""Each freshly built FMU against its committed reference result (FMI cross-check layout, tests/cross_check/).

Two criteria: fmpy's ``validate_result`` (the cross-check's band: no sample outside) and, stricter, every
value within 1e-12 of its signal's largest magnitude. A changed constant of any model fails the second.
Regenerate with ``python -m hypersonic_cosim.closed_loop.cross_check`` only for a deliberate change of a model.
"""
import numpy as np
import pytest
from fmpy.util import read_csv, read_ref_opt_file, validate_result

from hypersonic_cosim.closed_loop.cross_check import CASES, REFERENCES, simulate


@pytest.mark.parametrize("case", CASES, ids=[c.model for c in CASES])
def test_fmu_reproduces_its_reference_result(built_fmus, case):
    folder = REFERENCES / case.model
    options = read_ref_opt_file(str(folder / f"{case.model}_ref.opt"))
    assert (options["StopTime"], options["StepSize"]) == (case.stop_time, case.step_size)
    reference = read_csv(folder / f"{case.model}_ref.csv")
    result = simulate(built_fmus[f"{case.model}.fmu"], case)
    assert result.dtype.names == reference.dtype.names
    assert validate_result(result, reference, stop_time=case.stop_time) == 0
    for name in reference.dtype.names:
        scale = max(np.abs(reference[name]).max(), 1e-300)
        assert np.abs(result[name] - reference[name]).max() <= 1e-12 * scale, name
