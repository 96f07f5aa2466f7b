"""A plant of the paper's class written outside the project, as a user would: an H-bot XY positioning stage, one
belt driven by two frame-mounted motors, its carriage tracing a circle.

    M (x'', y'') = (F1, F2) - friction(x', y'),   y = (x, y) [m], r = (2, 2), B = M^-1 [m/s2 per N]

The motors' belt displacements are p1 = x + y and p2 = x - y, so the drive that turns the force commands F1
(along x) and F2 (along y) [N] into the motors' belt forces gives them (F1 + F2) / 2 and (F1 - F2) / 2. The
gantry and carriage move in x (5 kg), the carriage alone in y (1 kg); each motor's rotor adds J / r_pulley^2 on
its belt, 2 kg for motor 1 (it carries a holding brake) and 0.8 kg for motor 2: kinetic energy
1/2 (j1 (x' + y')^2 + j2 (x' - y')^2), whose cross term (j1 - j2) couples the axes. M = [[7.8, 1.2], [1.2, 3.8]]
kg: B = M^-1 is constant, condition number 2.34 (eigenvalues of its symmetric part 0.123 and 0.288 1/kg), past
the factor of 2 the theorem covers without a command transform. Friction: viscous and a smoothed Coulomb force on
each axis.
"""
import numpy as np

GANTRY, CARRIAGE = 4.0, 1.0         # kg
BRAKED_ROTOR, ROTOR = 2.0, 0.8      # kg: J / r_pulley^2 of motor 1 (with its brake) and motor 2
VISCOUS = np.array([4.0, 1.5])      # N.s/m, along x and y
COULOMB = np.array([1.5, 0.5])      # N
SLIP = 0.02                         # m/s: the speed over which the Coulomb force builds up (tanh)

MASS = np.array([[GANTRY + CARRIAGE + BRAKED_ROTOR + ROTOR, BRAKED_ROTOR - ROTOR],
                 [BRAKED_ROTOR - ROTOR, CARRIAGE + BRAKED_ROTOR + ROTOR]])   # kg
GAIN = np.linalg.inv(MASS)          # 1/kg


def friction(velocity):
    """The friction forces [N] along x and y at the velocities [m/s]."""
    velocity = np.asarray(velocity, dtype=float)
    return VISCOUS * velocity + COULOMB * np.tanh(velocity / SLIP)


def rates(x, force):
    """d/dt (x, x', y, y') under the forces ``force`` = (F1, F2) [N]."""
    acceleration = GAIN @ (np.asarray(force, dtype=float) - friction((x[1], x[3])))
    return np.array([x[1], acceleration[0], x[3], acceleration[1]])


def model(x):
    """(f, B) at the network inputs x = (x, x', y, y'): (x'', y'') = f + B (F1, F2)."""
    return -GAIN @ friction((x[1], x[3])), GAIN
