"""The process rig as its user's pythonfmu FMU (``pythonfmu build -f process_rig_fmu.py process_rig.py``): pump
flow, cart force and motor voltage in; the level, the cart's position and velocity, the turntable's angle, rate
and acceleration out (theta'' from the motor's current: the controller of an r = 3 output reads it); RK4
sub-steps of at most 0.25 ms inside each communication step. Written as pythonfmu 0.7.0 users write FMUs: no
units (pythonfmu has none), no dependencies declared."""
import math

import numpy as np
from process_rig import C, J, K, rates
from pythonfmu import Fmi2Causality, Fmi2Slave, Real

SUBSTEP = 2.5e-4  # s


class ProcessRig(Fmi2Slave):
    author = "a user"
    description = ("Process rig: pump flow q [m3/s], cart force F [N], motor voltage V [V] in; level h [m], cart "
                   "x [m], turntable theta [rad] and their derivatives out")

    def __init__(self, **kwargs):
        super().__init__(**kwargs)
        self.q, self.F, self.V = 0.0, 0.0, 0.0
        # off the references at t = 0 (h_d = 0.4 m, x_d = 0, theta_d = 0), at rest, no current
        self.h, self.x, self.x_dot, self.theta, self.theta_dot, self.current = 0.42, 0.05, 0.0, 0.05, 0.0, 0.0
        self.theta_ddot = 0.0
        for name in ("q", "F", "V"):
            self.register_variable(Real(name, causality=Fmi2Causality.input, description=f"command {name}"))
        for name in ("h", "x", "x_dot", "theta", "theta_dot", "theta_ddot"):
            self.register_variable(Real(name, causality=Fmi2Causality.output, description=f"measured {name}"))

    def do_step(self, current_time, step_size):
        s = np.array([self.h, self.x, self.x_dot, self.theta, self.theta_dot, self.current])
        u = np.array([self.q, self.F, self.V])
        n = max(1, math.ceil(step_size / SUBSTEP - 1e-9))
        dt = step_size / n
        for _ in range(n):
            k1 = rates(s, u)
            k2 = rates(s + 0.5 * dt * k1, u)
            k3 = rates(s + 0.5 * dt * k2, u)
            k4 = rates(s + dt * k3, u)
            s = s + dt / 6.0 * (k1 + 2.0 * (k2 + k3) + k4)
        self.h, self.x, self.x_dot, self.theta, self.theta_dot, self.current = (float(v) for v in s)
        self.theta_ddot = (K * self.current - C * self.theta_dot) / J  # the rig's acceleration, from its current
        return True
