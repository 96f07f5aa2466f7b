"""Every unit in the three variable tables, by dimensional analysis from the equations.

The expected dimension of each variable is written here from the physics and
the paper's equations (not from the tables), in SI base dimensions
(M kg, L m, T s, A rad); the declared unit's exponents are what the build's
unit grammar reads from its name. Angles carry rad; an equation is homogeneous up to rad, as in SI.
"""
import pytest

from fmi_support import CONTROLLER_TABLE
from hypersonic_cosim.builder.units import lookup
from hypersonic_cosim.fmu_controller.description import winged_cone
from hypersonic_cosim.fmu_masses.variables import VARIABLES as MASSES
from hypersonic_cosim.fmu_plant.variables import VARIABLES as PLANT
from hypersonic_cosim.fmu_reference.variables import VARIABLES as REFERENCE
from hypersonic_cosim.registry import PACKAGES

BASES = ("kg", "m", "s", "rad")


def dim(**exponents):
    return tuple(exponents.get(b, 0) for b in BASES)


def times(*dims):
    return tuple(sum(d[i] for d in dims) for i in range(len(BASES)))


def power(d, k):
    return tuple(k * x for x in d)


def per_time(d, k=1):
    return times(d, dim(s=-k))


def declared(unit):
    exponents = lookup(unit).exponents
    return tuple(exponents.get(b, 0) for b in BASES)


ONE, MASS, LENGTH, TIME, ANGLE = dim(), dim(kg=1), dim(m=1), dim(s=1), dim(rad=1)
VELOCITY = per_time(LENGTH)
DENSITY = times(MASS, power(LENGTH, -3))
PRESSURE = times(DENSITY, power(VELOCITY, 2))            # qbar = rho V^2 / 2
FORCE = times(PRESSURE, power(LENGTH, 2))                # L = qbar S C_L


def _plant_expected():
    state = {"V": VELOCITY, "gamma": ANGLE, "h": LENGTH, "alpha": ANGLE, "q": per_time(ANGLE), "beta": ONE,
             "beta_dot": per_time(ONE)}
    expected = dict(state)
    expected.update({f"d{name}0": d for name, d in state.items()})
    expected.update(V_dot=per_time(VELOCITY), V_ddot=per_time(VELOCITY, 2), h_dot=per_time(LENGTH),
                    h_ddot=per_time(LENGTH, 2), h_dddot=per_time(LENGTH, 3), Mach=ONE, qbar=PRESSURE, lift=FORCE,
                    drag=FORCE, thrust=FORCE, mass=MASS, pitch_inertia=times(MASS, power(LENGTH, 2)),
                    reference_area=power(LENGTH, 2), mean_chord=LENGTH,
                    # C_M(delta_e) = c_e (delta_e - alpha) is a coefficient: c_e per radian
                    elevator_effectiveness=power(ANGLE, -1), engine_damping=ONE,
                    # beta'' = -w_n^2 (beta - beta_c): an angular frequency
                    engine_frequency=per_time(ANGLE), coefficient_set=ONE, trim_mach=ONE, trim_altitude=LENGTH,
                    alpha_limit=ANGLE, max_substep=TIME, V_trim=VELOCITY, alpha_trim=ANGLE, beta_trim=ONE,
                    delta_e_trim=ANGLE, beta_c=ONE, delta_e=ANGLE, density_factor=ONE, lift_factor=ONE,
                    drag_factor=ONE, moment_factor=ONE, thrust_factor=ONE,
                    elevator_limit=ANGLE, elevator_rate_limit=per_time(ANGLE), throttle_min=ONE, throttle_max=ONE,
                    # C_M(delta_e) = f c_e (delta_e - alpha) from the fault's time on: f a factor
                    elevator_fault_time=TIME, elevator_fault_factor=ONE, delta_e_actual=ANGLE, beta_c_actual=ONE,
                    noise_seed=ONE)
    # the sensors: each channel's noise, bias and reading in its own unit, its lag and sample period a time
    for channel, unit in (("V", VELOCITY), ("h", LENGTH), ("h_dot", VELOCITY), ("V_dot", per_time(LENGTH, 2)),
                          ("h_ddot", per_time(LENGTH, 2))):
        expected.update({f"{channel}_noise": unit, f"{channel}_bias": unit, f"{channel}_measured": unit,
                         f"{channel}_lag": TIME, f"{channel}_sample_period": TIME})
    return expected


def _reference_expected():
    expected = {"V_0": VELOCITY, "velocity_step": VELOCITY, "velocity_step_time": TIME,
                # omega^n / (s + omega)^n: omega has the dimension of s, 1/time (an angular frequency)
                "prefilter_bandwidth": per_time(ANGLE), "prefilter_order": ONE, "h_0": LENGTH,
                "altitude_amplitude": LENGTH, "altitude_frequency": per_time(ANGLE), "altitude_step": LENGTH,
                "altitude_step_time": TIME, "altitude_prefilter_bandwidth": per_time(ANGLE),
                "altitude_prefilter_order": ONE}
    for k, name in enumerate(("V_d", "V_d_dot", "V_d_ddot", "V_d_dddot")):
        expected[name] = per_time(VELOCITY, k)
    for k, name in enumerate(("h_d", "h_d_dot", "h_d_ddot", "h_d_dddot", "h_d_ddddot")):
        expected[name] = per_time(LENGTH, k)
    return expected


def _controller_expected():
    """From the paper's equations for y = (V, h), r = (3, 4), u = (beta_c, delta_e) a number and an angle."""
    y = {"V": VELOCITY, "h": LENGTH}
    r = {"V": 3, "h": 4}
    S = {n: per_time(y[n], r[n] - 1) for n in y}             # S_i = (d/dt + lambda)^(r-1) e_i      (2.2)
    f = {n: per_time(y[n], r[n]) for n in y}                 # y^(r) = f + B u                       (2.1)
    assert len(set(S.values())) == 1 and len(set(f.values())) == 1  # both channels: ft/s3 and ft/s4
    S_unit, f_unit = S["V"], f["V"]
    u = {"V": ONE, "h": ANGLE}                               # beta_c, delta_e, in the outputs' order
    gains = {n: times(f[n], power(u[n], -1)) for n in y}     # S^T B S = mu ||S||^2: mu in f_i per u_i  (Lemma 1)
    assert len(set(gains.values())) == 2                     # ft/s4 and ft/s4 per rad: no one unit of mu,
    mu = ONE                                                 # a plain number, and so k_mu (4.7)
    expected = {}
    for n in y:
        for k in range(r[n]):
            expected[n if k == 0 else f"{n}_{'d' * k}ot"] = per_time(y[n], k)
        for k in range(r[n] + 1):
            expected[f"{n}_d" if k == 0 else f"{n}_d_{'d' * k}ot"] = per_time(y[n], k)
        expected.update({f"e_{n}": y[n], f"S_{n}": S[n], f"v_{n}": f[n], f"f_a_{n}": f[n],
                         f"lambda_{n}": per_time(ONE),
                         # theta_f' = k_f S g_f with theta_f in units of f: k_f = f / (S T)   (4.7)
                         f"k_f_{n}": times(f[n], power(S[n], -1), dim(s=-1))})
    expected.update(gamma=ANGLE, alpha=ANGLE, q=per_time(ANGLE), beta=ONE, beta_dot=per_time(ONE),
                    beta_c=ONE, delta_e=ANGLE, S_norm=S_unit, mu_a=mu, mu_c=mu, sgn_h=ONE, rho=ONE, u_bar=ONE,
                    # k_PD ||S|| adds to S_e^T f in the numerator of (4.5)
                    k_pd=times(f_unit, power(S_unit, -1)), sigma_v=ONE, sigma_f=ONE, sigma_mu=ONE,
                    delta_mu=mu, Delta=mu, b=mu, eps_mu=mu, mu_initial=mu, Phi=S_unit,
                    # Phi >= G / omega, omega a bandwidth (section 12): G in Phi's unit per second
                    layer_gain=per_time(S_unit), layer_filter=TIME,
                    k_mu=ONE, f_width=ONE, mu_width=ONE, hysteresis_initial=ONE,
                    # the actuators' limits in the commands' units, their rates per second
                    beta_c_min=ONE, beta_c_max=ONE, beta_c_rate_limit=per_time(ONE), delta_e_min=ANGLE,
                    delta_e_max=ANGLE, delta_e_rate_limit=per_time(ANGLE), delta_e_actual=ANGLE, limited=ONE,
                    first_step=TIME, max_step=TIME)
    for n in y:  # sigma_i = S_i + k_I,i int S_i dt (section 11): k_I per second
        expected[f"k_I_{n}"] = per_time(ONE)
        # u_i - k_lin,i S_i / b (section 17): k_lin S_i in f_i's unit, as k_PD ||S||
        expected[f"k_lin_{n}"] = times(f[n], power(S[n], -1))
        # u_i - k_layer,i k_PD (1 - ||S|| / Phi) S~_i / mu^c (section 18): a multiple of k_PD
        expected[f"k_layer_{n}"] = ONE
        # the differentiator of order r - 1 + 1 (winged_cone.toml): L bounds y^(r + 1) (section 12)
        expected[f"L_{n}"] = per_time(f[n], winged_cone().design["differentiator_extra_order"])
        # y^(k+1) = y^(k) + ... + kappa h (y - y^) (section 12), p of (d/dt + a)^r p = 0 (section 15): per second
        expected[f"filter_crossover_{n}"] = expected[f"blend_rate_{n}"] = per_time(ONE)
        # y^(k) + tau y^(k+1) (section 12): tau y^(k+1) in y^(k)'s unit, a time
        expected[f"sensor_lead_{n}"] = TIME
    # S_h + gain dz(alpha) (section 16): the limit in alpha's unit, the gain in S_h's per alpha's
    expected.update(protection_limit=ANGLE, protection_gain=times(S["h"], power(ANGLE, -1)), protection_lead=TIME)
    expected["measurement"] = ONE
    for k, n in enumerate(winged_cone().network_inputs):
        unit = {"V": VELOCITY, "h": LENGTH}.get(n.name, expected.get(n.name))
        expected.update({f"f_nodes[{k + 1}]": ONE, f"mu_nodes[{k + 1}]": ONE, f"net_centre[{k + 1}]": unit,
                         f"net_scale[{k + 1}]": unit, f"net_centre_at_start[{k + 1}]": ONE,
                         f"net_centre_reference[{k + 1}]": ONE})
    return expected


def _masses_expected():
    """M q'' = u - K q - k3 (q1 - q2)^3 [1, -1] - C q' - g sin(q): every term a force."""
    expected = {name: MASS for name in ("m1", "m2", "m12")}
    expected.update({f"k{i}": times(FORCE_SI, power(LENGTH, -1)) for i in (1, 2)})
    expected.update(k3=times(FORCE_SI, power(LENGTH, -3)), g1=FORCE_SI, g2=FORCE_SI, u1=FORCE_SI, u2=FORCE_SI,
                    c1=times(FORCE_SI, power(VELOCITY, -1)), c2=times(FORCE_SI, power(VELOCITY, -1)),
                    max_substep=TIME)
    for q in ("q1", "q2"):
        expected.update({q: LENGTH, f"{q}_dot": VELOCITY, f"{q}_0": LENGTH, f"{q}_dot_0": VELOCITY})
    return expected


FORCE_SI = times(MASS, LENGTH, dim(s=-2))                # F = m a


@pytest.mark.parametrize("table, expected", [(PLANT, _plant_expected()), (REFERENCE, _reference_expected()),
                                             (CONTROLLER_TABLE, _controller_expected()),
                                             (MASSES, _masses_expected())],
                         ids=["plant", "reference", "controller", "coupled masses"])
def test_every_declared_unit_has_the_dimension_of_its_equation(table, expected):
    assert {v.name for v in table} == set(expected)  # every variable is checked
    wrong = {v.name: (v.unit, declared(v.unit), expected[v.name]) for v in table
             if declared(v.unit) != expected[v.name]}
    assert not wrong, wrong


#: every variable table an FMU of the registry is built from: its pythonfmu FMUs' and the paper's controller's
REGISTERED = {**{fmu.model_name: record.load(fmu.variables) for record in PACKAGES for fmu in record.fmus},
              "AdaptiveSlidingController": CONTROLLER_TABLE}


def test_the_dimensional_analysis_covers_every_registered_table():
    checked = (PLANT, REFERENCE, CONTROLLER_TABLE, MASSES)
    assert all(any(table is c for c in checked) for table in REGISTERED.values()), sorted(REGISTERED)


@pytest.mark.parametrize("model", sorted(REGISTERED))
def test_every_variable_has_a_description_and_a_unit_the_build_reads(model):
    for v in REGISTERED[model]:
        assert v.description and lookup(v.unit), v.name
