"""The two-link arm as its user's pythonfmu FMU (``pythonfmu build -f two_link_arm_fmu.py two_link_arm.py``):
torques in, joint angles and rates out, RK4 sub-steps of at most 0.25 ms inside each communication step.
Written as pythonfmu 0.7.0 users write FMUs: no units (pythonfmu has none), no dependencies declared."""
import math

import numpy as np
from pythonfmu import Fmi2Causality, Fmi2Slave, Fmi2Variability, Real
from two_link_arm import PAYLOAD, rates

SUBSTEP = 2.5e-4  # s


class TwoLinkArm(Fmi2Slave):
    author = "a user"
    description = "Horizontal two-link arm: joint torques tau1, tau2 [N.m] in, joint angles [rad] and rates out"

    def __init__(self, **kwargs):
        super().__init__(**kwargs)
        self.tau1, self.tau2 = 0.0, 0.0
        self.q1, self.q1_dot, self.q2, self.q2_dot = 1.0, 0.0, 0.7, 0.0
        self.payload = PAYLOAD
        for name in ("tau1", "tau2"):
            self.register_variable(Real(name, causality=Fmi2Causality.input, description=f"joint torque {name}"))
        for name in ("q1", "q1_dot", "q2", "q2_dot"):
            self.register_variable(Real(name, causality=Fmi2Causality.output, description=f"joint state {name}"))
        self.register_variable(Real("payload", causality=Fmi2Causality.parameter,
                                    variability=Fmi2Variability.tunable, description="payload at the tip [kg]"))

    def do_step(self, current_time, step_size):
        x = np.array([self.q1, self.q1_dot, self.q2, self.q2_dot])
        tau = np.array([self.tau1, self.tau2])
        n = max(1, math.ceil(step_size / SUBSTEP - 1e-9))
        h = step_size / n
        for _ in range(n):
            k1 = rates(x, tau, self.payload)
            k2 = rates(x + 0.5 * h * k1, tau, self.payload)
            k3 = rates(x + 0.5 * h * k2, tau, self.payload)
            k4 = rates(x + h * k3, tau, self.payload)
            x = x + h / 6.0 * (k1 + 2.0 * (k2 + k3) + k4)
        self.q1, self.q1_dot, self.q2, self.q2_dot = (float(v) for v in x)
        return True
