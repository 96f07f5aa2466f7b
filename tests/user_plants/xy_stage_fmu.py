"""The XY stage as its user's pythonfmu FMU (``pythonfmu build -f xy_stage_fmu.py xy_stage.py``): the forces
along x and y in, the carriage's position and velocity out, RK4 sub-steps of at most 0.25 ms inside each
communication step. Written as pythonfmu 0.7.0 users write FMUs: no units (pythonfmu has none), no dependencies
declared."""
import math

import numpy as np
from pythonfmu import Fmi2Causality, Fmi2Slave, Real
from xy_stage import rates

SUBSTEP = 2.5e-4  # s


class XYStage(Fmi2Slave):
    author = "a user"
    description = "H-bot XY stage: forces F1 (along x), F2 (along y) [N] in, carriage position [m] and velocity out"

    def __init__(self, **kwargs):
        super().__init__(**kwargs)
        self.F1, self.F2 = 0.0, 0.0
        # at rest at the circle's start (0.2, 0.1) m, where the reference moves at 0.1 m/s along y
        self.x, self.x_dot, self.y, self.y_dot = 0.2, 0.0, 0.1, 0.0
        for name in ("F1", "F2"):
            self.register_variable(Real(name, causality=Fmi2Causality.input, description=f"force {name}"))
        for name in ("x", "x_dot", "y", "y_dot"):
            self.register_variable(Real(name, causality=Fmi2Causality.output, description=f"carriage {name}"))

    def do_step(self, current_time, step_size):
        s = np.array([self.x, self.x_dot, self.y, self.y_dot])
        force = np.array([self.F1, self.F2])
        n = max(1, math.ceil(step_size / SUBSTEP - 1e-9))
        h = step_size / n
        for _ in range(n):
            k1 = rates(s, force)
            k2 = rates(s + 0.5 * h * k1, force)
            k3 = rates(s + 0.5 * h * k2, force)
            k4 = rates(s + h * k3, force)
            s = s + h / 6.0 * (k1 + 2.0 * (k2 + k3) + k4)
        self.x, self.x_dot, self.y, self.y_dot = (float(v) for v in s)
        return True
