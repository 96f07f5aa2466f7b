"""The controller FMU's variable table: one row per FMI variable.

The FMU is the general core configured for the two-output winged-cone loop:
y = (V, h) with relative degrees (3, 4), u = (beta_c, delta_e), and the seven
plant states as the networks' input; hence the units. The adapter
(:mod:`fmu_controller.controller_fmu`) registers its variables from this table
and the build step writes units, ranges and the model structure from it.

Each FMU package declares the row type itself: the FMU packages share no
runtime module (pythonfmu FMUs in one process share ``sys.modules``).
"""
from collections import namedtuple

#: One FMI variable; the fields are those fmu_build.model_description reads (see there).
Variable = namedtuple("Variable", "name causality unit description min max type depends_on",
                      defaults=(None, None, "Real", ()))


NETWORK_INPUTS = ("V", "gamma", "h", "alpha", "q", "beta", "beta_dot")
_NETWORK_UNITS = ("ft/s", "rad", "ft", "rad", "rad/s", "1", "1/s")
_MIXED = " (numeric, in the loop's US units: S_V in ft/s2, S_h in ft/s3)"

MEASURED_V = ("V", "V_dot", "V_ddot")
MEASURED_H = ("h", "h_dot", "h_ddot", "h_dddot")
REFERENCE_V = ("V_d", "V_d_dot", "V_d_ddot", "V_d_dddot")
REFERENCE_H = ("h_d", "h_d_dot", "h_d_ddot", "h_d_dddot", "h_d_ddddot")
_NETWORK_ONLY = ("gamma", "alpha", "q", "beta", "beta_dot")
ALL_INPUTS = REFERENCE_V + REFERENCE_H + MEASURED_V + MEASURED_H + _NETWORK_ONLY


def _input(name, unit, description):
    return Variable(name, "input", unit, description)


INPUTS = (
    _input("V_d", "ft/s", "Commanded velocity V_d"),
    _input("V_d_dot", "ft/s2", "First derivative of V_d"),
    _input("V_d_ddot", "ft/s3", "Second derivative of V_d"),
    _input("V_d_dddot", "ft/s4", "Third derivative of V_d (relative degree of V: 3)"),
    _input("h_d", "ft", "Commanded altitude h_d"),
    _input("h_d_dot", "ft/s", "First derivative of h_d"),
    _input("h_d_ddot", "ft/s2", "Second derivative of h_d"),
    _input("h_d_dddot", "ft/s3", "Third derivative of h_d"),
    _input("h_d_ddddot", "ft/s4", "Fourth derivative of h_d (relative degree of h: 4)"),
    _input("V", "ft/s", "Measured velocity (also network input 1)"),
    _input("V_dot", "ft/s2", "Measured first derivative of V"),
    _input("V_ddot", "ft/s3", "Measured second derivative of V"),
    _input("h", "ft", "Measured altitude (also network input 3)"),
    _input("h_dot", "ft/s", "Measured first derivative of h"),
    _input("h_ddot", "ft/s2", "Measured second derivative of h"),
    _input("h_dddot", "ft/s3", "Measured third derivative of h"),
    _input("gamma", "rad", "Flight-path angle (network input 2)"),
    _input("alpha", "rad", "Angle of attack (network input 4)"),
    _input("q", "rad/s", "Pitch rate (network input 5)"),
    _input("beta", "1", "Throttle setting (network input 6)"),
    _input("beta_dot", "1/s", "Rate of the throttle setting (network input 7)"),
)

_S_V = MEASURED_V + REFERENCE_V[:3]
_S_H = MEASURED_H + REFERENCE_H[:4]
OUTPUTS = (
    Variable("beta_c", "output", "1", "Command 1: throttle command, u = u_bar S_1 (4.4)", depends_on=ALL_INPUTS),
    Variable("delta_e", "output", "rad", "Command 2: elevator deflection, u = u_bar S_1 (4.4)", depends_on=ALL_INPUTS),
    Variable("e_V", "output", "ft/s", "Velocity tracking error V - V_d", depends_on=("V_d", "V")),
    Variable("e_h", "output", "ft", "Altitude tracking error h - h_d", depends_on=("h_d", "h")),
    Variable("S_V", "output", "ft/s2", "Sliding surface of V: e'' + 2 lambda_V e' + lambda_V^2 e", depends_on=_S_V),
    Variable("S_h", "output", "ft/s3", "Sliding surface of h: (d/dt + lambda_h)^3 e_h", depends_on=_S_H),
    Variable("S_norm", "output", "1", "||S||" + _MIXED, 0.0, depends_on=_S_V + _S_H),
    Variable("v_V", "output", "ft/s4", "Known term v of the V channel", depends_on=MEASURED_V[1:] + REFERENCE_V[1:]),
    Variable("v_h", "output", "ft/s4", "Known term v of the h channel", depends_on=MEASURED_H[1:] + REFERENCE_H[1:]),
    Variable("f_a_V", "output", "ft/s4", "Network estimate f^a of the V channel's drift", depends_on=NETWORK_INPUTS),
    Variable("f_a_h", "output", "ft/s4", "Network estimate f^a of the h channel's drift", depends_on=NETWORK_INPUTS),
    Variable("mu_a", "output", "ft/s4", "Network estimate mu^a of the gain function mu", depends_on=NETWORK_INPUTS),
    Variable("mu_c", "output", "ft/s4", "mu^a + delta_mu sgn_h(mu^a), the divisor of the law", depends_on=NETWORK_INPUTS),
    Variable("sgn_h", "output", "1", "Hysteresis sign of mu^a (4.2), +1 or -1", -1.0, 1.0, depends_on=NETWORK_INPUTS),
    Variable("rho", "output", "1", "Switch of the special sigma-modification (4.8)", 0.0, 1.0,
             depends_on=NETWORK_INPUTS),
    Variable("u_bar", "output", "1", "Total control effort u_bar (4.5)", depends_on=ALL_INPUTS),
)


def _parameter(name, unit, description, minimum=0.0, maximum=None, kind="Real"):
    return Variable(name, "parameter", unit, description, minimum, maximum, kind)


PARAMETERS = (
    _parameter("lambda_V", "1/s", "Bandwidth lambda of the V sliding surface (> 0)"),
    _parameter("lambda_h", "1/s", "Bandwidth lambda of the h sliding surface (> 0)"),
    _parameter("k_pd", "1/s", "PD gain k_PD (> 0)"),
    _parameter("sigma_v", "1", "Time-varying sliding gain on ||v||"),
    _parameter("sigma_f", "1", "Time-varying sliding gain on ||f^a||"),
    _parameter("sigma_mu", "1", "Gain of the special sigma-modification"),
    _parameter("delta_mu", "ft/s4", "Hysteresis width of the switching law"),
    _parameter("Delta", "ft/s4", "Width of rho's linear ramp (> 0)"),
    _parameter("b", "ft/s4", "Lower bound of mu, Assumption 1 (> 2 delta_mu + Delta)"),
    _parameter("eps_mu", "ft/s4", "Designer's bound on mu's approximation error (SAER = (delta_mu + eps_mu)/b < 1/2)"),
    _parameter("Phi", "1", "Boundary layer and dead zone of ||S|| (> 0)" + _MIXED),
    _parameter("k_f_V", "1/s3", "Adaptation gain of f^a of the V channel (> 0)"),
    _parameter("k_f_h", "1/s2", "Adaptation gain of f^a of the h channel (> 0)"),
    _parameter("k_mu", "1", "Adaptation gain of mu^a (> 0)" + _MIXED),
    _parameter("mu_initial", "ft/s4", "Initial estimate of mu: the fixed offset of mu^a", None),
    _parameter("f_width", "1", "Width sigma of the f networks' Gaussians, on the normalised input (> 0)"),
    _parameter("mu_width", "1", "Width sigma of the mu network's Gaussians, on the normalised input (> 0)"),
    *(_parameter(f"f_nodes[{k + 1}]", "1", f"Grid points of the f networks along {n}", 1, None, "Integer")
      for k, n in enumerate(NETWORK_INPUTS)),
    *(_parameter(f"mu_nodes[{k + 1}]", "1", f"Grid points of the mu network along {n}", 1, None, "Integer")
      for k, n in enumerate(NETWORK_INPUTS)),
    *(_parameter(f"net_centre[{k + 1}]", u, f"Centre of the normalisation of network input {n}", None)
      for k, (n, u) in enumerate(zip(NETWORK_INPUTS, _NETWORK_UNITS))),
    *(_parameter(f"net_scale[{k + 1}]", u, f"Half-width of the normalisation of network input {n} (> 0)")
      for k, (n, u) in enumerate(zip(NETWORK_INPUTS, _NETWORK_UNITS))),
    _parameter("hysteresis_initial", "1", "sgn_h before the first step: +1 or -1", -1, 1, "Integer"),
)

VARIABLES = PARAMETERS + INPUTS + OUTPUTS
