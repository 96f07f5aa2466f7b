"""A plant of the paper's class written outside the project, as a user would: a process rig of three outputs of
relative degrees 1, 2 and 3 in mixed units, driven from one supply.

    tank:     A(h) h' = q - a sqrt(2 g h)                        y1 = h [m],       r = 1, u1 = q [m3/s]
    cart:     m x''   = F - k x - d x' + k_hose q                y2 = x [m],       r = 2, u2 = F [N]
    motor:    J theta'' = K i - c theta',                        y3 = theta [rad], r = 3, u3 = V [V]
              L i'    = V - k_bus F - R i - K theta'

The tank's walls slope (A(h) = A0 + s h: its gain 1/A falls as it fills); the pump's discharge hose is clamped
to the cart and pushes it by k_hose per m3/s of flow; the cart's drive draws its current from the motor's
supply, whose sag takes k_bus per N of force off the motor's voltage. The motor is a slow turntable drive, a
large load behind a 1 H smoothing choke (electrical time constant L/R = 1 s), so that theta''' stays of the
order of the other channels' top derivatives. The motor's current is not measured: the controller reads
theta'' (the rig computes it from the current, theta'' = (K i - c theta') / J) and the model writes i from it.

Over the workspace (the controller's network box, h in [0.2, 0.8] m: B depends on h alone) B's condition number is
1.28 to 1.39 and the eigenvalues of its symmetric part lie in [0.79, 1.26] (tests/test_user_plant_process_rig.py
checks both): positive definite, within the factor of 2 the theorem covers without a command transform.
"""
import math

import numpy as np

G = 9.81                      # m/s2
A0, SLOPE = 0.7, 0.6          # m2 and m: the tank's cross-section A(h) = A0 + SLOPE h [m2]
OUTLET = 0.004                # m2: the drain's effective area
MASS, SPRING, DAMPING = 1.0, 1.0, 0.5        # kg, N/m, N.s/m: the cart on its centring spring
K_HOSE = 0.2                  # N.s/m3: N of push on the cart per m3/s of pump flow
J, C, K = 0.4, 0.05, 0.4      # kg.m2, N.m.s/rad, N.m/A (= V.s/rad): the turntable and its motor
L, R = 1.0, 1.0               # H, Ohm: winding plus choke
K_BUS = 0.15                  # V/N: the motor's voltage lost per N the cart's drive delivers


def area(h):
    """The tank's cross-section at level ``h`` [m2]."""
    return A0 + SLOPE * h


def rates(x, u):
    """d/dt of the state (h, x, x', theta, theta', i) under u = (q [m3/s], F [N], V [V])."""
    h, pos, vel, theta, omega, current = x
    q, force, volts = u
    return np.array([(q - OUTLET * math.sqrt(2.0 * G * max(h, 0.0))) / area(h),
                     vel,
                     (force - SPRING * pos - DAMPING * vel + K_HOSE * q) / MASS,
                     omega,
                     (K * current - C * omega) / J,
                     (volts - K_BUS * force - R * current - K * omega) / L])


def current_of(omega, alpha):
    """The motor's current [A] at theta' = ``omega`` and theta'' = ``alpha``: J theta'' = K i - c theta'."""
    return (J * alpha + C * omega) / K


def model(x):
    """(f, B) at the network inputs x = (h, x, x', theta, theta', theta''): (h', x'', theta''') = f + B u.
    theta''' = (K i' - c theta'') / J with i' from the winding's equation and i from theta', theta''."""
    h, pos, vel, _theta, omega, alpha = x
    winding = K / (J * L)     # rad/s3 per V
    f = np.array([-OUTLET * math.sqrt(2.0 * G * h) / area(h),
                  -(SPRING * pos + DAMPING * vel) / MASS,
                  -winding * (R * current_of(omega, alpha) + K * omega) - C / J * alpha])
    B = np.array([[1.0 / area(h), 0.0, 0.0],
                  [K_HOSE / MASS, 1.0 / MASS, 0.0],
                  [0.0, -winding * K_BUS, winding]])
    return f, B
