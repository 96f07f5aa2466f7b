"""A plant of the paper's class written outside the project, as a user would: a horizontal (SCARA) two-link arm
driven by joint torques, with a payload at the tip that the design ignores.

    M(q) q'' + c(q, q') + D q' = tau,   y = (q1, q2), r = (2, 2), B(q) = M(q)^-1 [rad/s2 per N.m]

Links of 20 and 1 kg (inertias about their centres of mass 3 and 0.02 kg.m2), 1 m and 0.5 m long, a 0.2 kg
payload at the tip, joint friction 0.5 N.m.s/rad. Over the workspace q2 in [0.3, 1.3] rad, B's condition
number is 75 to 91 with the payload (115 to 134 without it): the light outer link sees a gain a hundred times
its shoulder's.
"""
import math

import numpy as np

M1, M2 = 20.0, 1.0           # kg
L1, L2 = 1.0, 0.5            # m
C1, C2 = 0.5, 0.25           # m, joint to centre of mass
I1, I2 = 3.0, 0.02           # kg.m2, about the centre of mass
FRICTION = 0.5               # N.m.s/rad
PAYLOAD = 0.2                # kg at the tip of link 2


def mass_matrix(q2, payload=PAYLOAD):
    """M(q) [kg.m2]: it depends on the elbow angle q2 only."""
    c = math.cos(q2)
    m11 = (M1 * C1**2 + I1 + I2 + M2 * (L1**2 + C2**2 + 2 * L1 * C2 * c)
           + payload * (L1**2 + L2**2 + 2 * L1 * L2 * c))
    m12 = I2 + M2 * (C2**2 + L1 * C2 * c) + payload * (L2**2 + L1 * L2 * c)
    m22 = I2 + M2 * C2**2 + payload * L2**2
    return np.array([[m11, m12], [m12, m22]])


def bias(q, q_dot, payload=PAYLOAD):
    """Coriolis and centrifugal torques plus friction [N.m] (no gravity in the horizontal plane)."""
    h = -(M2 * L1 * C2 + payload * L1 * L2) * math.sin(q[1])
    return np.array([h * (2 * q_dot[0] * q_dot[1] + q_dot[1] ** 2), -h * q_dot[0] ** 2]) + FRICTION * np.asarray(q_dot)


def rates(x, tau, payload=PAYLOAD):
    """d/dt (q1, q1', q2, q2') under the torques ``tau`` [N.m]."""
    q, q_dot = np.array([x[0], x[2]]), np.array([x[1], x[3]])
    q_ddot = np.linalg.solve(mass_matrix(q[1], payload), np.asarray(tau) - bias(q, q_dot, payload))
    return np.array([q_dot[0], q_ddot[0], q_dot[1], q_ddot[1]])


def model(x, payload=PAYLOAD):
    """(f, B) at the network inputs x = (q1, q1', q2, q2'): q'' = f + B tau."""
    q, q_dot = np.array([x[0], x[2]]), np.array([x[1], x[3]])
    gain = np.linalg.inv(mass_matrix(q[1], payload))
    return -gain @ bias(q, q_dot, payload), gain


def nominal(x):
    """What the user's design knows: the arm without its payload."""
    return model(x, payload=0.0)
