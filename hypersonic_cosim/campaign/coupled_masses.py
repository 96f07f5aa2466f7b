"""The metrics of a CoupledMasses campaign run (named by ssp/CoupledMasses/resources/spec.toml).

The spec is the theorem's: each output's tracking error inside the residual set Phi / lambda^(r-1) of the
exported controller's description after the transient (:mod:`hypersonic_cosim.closed_loop.coupled_masses`).
"""
import math
from functools import cache

import numpy as np

from hypersonic_cosim.closed_loop.coupled_masses import SETTLED_FROM, residual_set

_residual_set = cache(residual_set)  # the controller description, read once per worker process


def _largest(values):
    """max of ``values``; NaN for a run too short to reach the window (it cannot meet the spec)."""
    return float(values.max()) if values.size else math.nan


def of_campaign_run(column, drawn):
    """Max |e_q1|, |e_q2| [m] for t >= 25 s, the largest forces |u1|, |u2| [N], and the spec flag."""
    late = column["time"] >= SETTLED_FROM
    figures = {f"{q}_error": _largest(np.abs(column[f"controller.e_{q}"][late])) for q in ("q1", "q2")}
    figures.update({f"max_{u}": float(np.abs(column[f"controller.{u}"]).max()) for u in ("u1", "u2")})
    bounds = _residual_set()
    figures["meets_spec"] = figures["q1_error"] < bounds[0] and figures["q2_error"] < bounds[1]
    return figures
