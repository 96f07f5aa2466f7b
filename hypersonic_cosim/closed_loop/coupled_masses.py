"""The coupled-masses system's figures (``python -m hypersonic_cosim.closed_loop.coupled_masses RESULTS.arrows``).

The second plant of the paper's class (fmu_masses) under the exported controller
(``fmu_controller/descriptions/coupled_masses.toml``): the largest tracking errors
after 25 s against the theorem's residual set Phi / lambda_i^(r_i - 1).
"""
import sys

import numpy as np

from hypersonic_cosim.fmu_controller.description import DESCRIPTIONS, load_description
from hypersonic_cosim.master.results import read_results

SETTLED_FROM = 25.0  #: [s]


def residual_set():
    p = load_description(DESCRIPTIONS / "coupled_masses.toml").parameters()
    return [p.Phi / lam ** (r - 1) for lam, r in zip(p.bandwidths, p.relative_degrees)]


def main(argv=None):
    column = read_results((argv or sys.argv[1:])[0])
    late = column["time"] >= SETTLED_FROM
    bounds = residual_set()
    lines = ["| output | max abs(e), t >= 25 s | residual set Phi / lambda^(r-1) | inside |", "|---|---|---|---|"]
    for name, bound in zip(("q1", "q2"), bounds):
        error = float(np.abs(column[f"controller.e_{name}"][late]).max())
        lines.append(f"| {name} | {error:.4f} m | {bound:.4f} m | {'yes' if error < bound else 'no'} |")
    print("\n".join(lines))
    return 0


if __name__ == "__main__":
    sys.exit(main())
