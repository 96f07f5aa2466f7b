"""The optional command transform (docs/derivation.md, section 13): the law works on T^T S and commands u = T w.

On a plant of the class written here, y'' = f(x) + B u with B = M^-1, M = [[12, 3], [3, 1]] (cond(B) = 54), flown
by the Python core with RK4 plant integration: without T the sampled loop inside the boundary layer chatters at a
10 ms step, with T = M^(1/2) (T^T B T = I) it is clean and inside the residual set |e_i| <= ||T^-1|| Phi / lambda_i.
Also: T = identity given explicitly gives the results of no T; the known-model law with T^T B T; the FMU parameters
T_<u>_<y> and the units the transform gives; the refusals (shape, non-finite, singular). The native core's
equivalence with a transform is a case of tests/test_controller_native_core.py (this description and plant).
"""
import math
import tomllib
from dataclasses import replace

import numpy as np
import pytest

from hypersonic_cosim.fmu_controller.controller import AdaptiveSlidingController
from hypersonic_cosim.fmu_controller.description import DescriptionError, parse_description
from hypersonic_cosim.fmu_controller.errors import InvalidParameterError
from hypersonic_cosim.fmu_controller.variables import controller_table
from mimo_plants import rk4

#: M [kg]: the plant's B is M^-1; the description's command transform is M^(1/2) to 4 digits (T^T B T = I)
M = np.array([[12.0, 3.0], [3.0, 1.0]])
T = np.array([[3.384, 0.7394], [0.7394, 0.6733]])

ILL_CONDITIONED = """
model_name = "IllConditioned"

[[outputs]]
name = "q1"
unit = "m"
relative_degree = 2

[[outputs]]
name = "q2"
unit = "m"
relative_degree = 2

[[commands]]
name = "u1"
unit = "N"
min = -10.0
max = 10.0

[[commands]]
name = "u2"
unit = "N"
min = -10.0
max = 10.0

[[network_inputs]]
name = "q1"
unit = "m"
centre = 0.0
half_width = 1.0
f_nodes = 3

[[network_inputs]]
name = "q1_dot"
unit = "m/s"
centre = 0.0
half_width = 2.0

[[network_inputs]]
name = "q2"
unit = "m"
centre = 0.0
half_width = 1.0
f_nodes = 3

[[network_inputs]]
name = "q2_dot"
unit = "m/s"
centre = 0.0
half_width = 2.0

[design]
command_transform = [[3.384, 0.7394], [0.7394, 0.6733]]   # N: M^(1/2), T^T B T = I to 4 digits, mu = 1
lambda = [2.0, 2.0]      # 1/s
k_f = [20.0, 20.0]       # 1/s2
k_pd = 2.0               # 1/s
sigma_v = 0.2
sigma_f = 0.2
sigma_mu = 2.0
delta_mu = 0.05          # mu and its constants: numbers (the law works on T^T S)
Delta = 0.05
b = 0.5                  # below lambda_min(sym(T^T B T)) = 1; above 2 (delta_mu + eps_mu) + Delta = 0.25
eps_mu = 0.05
Phi = 0.05               # the layer of ||T^T S||: residual set |e_i| <= ||T^-1|| Phi / lambda_i = 0.052 m
k_mu = 0.5
mu_initial = 1.0
f_width = 0.5
mu_width = 0.5
hysteresis_initial = 1
"""


def description(text=ILL_CONDITIONED):
    return parse_description(tomllib.loads(text), "ill_conditioned.toml")


def untransformed(record):
    """The same design without T: the constants in units of mu (1/kg now) set for mu in [0.078, 4.25] 1/kg,
    lambda_min(sym(B)) = 0.078 1/kg: b = 0.05 1/kg > 2 (delta_mu + eps_mu) + Delta = 0.04 1/kg."""
    return replace(record, command_transform=(), b=0.05, delta_mu=0.01, eps_mu=0.005, Delta=0.01)


class IllConditioned:
    """y'' = f(x) + M^-1 u, x = (q1, q1', q2, q2'), tracking two sinusoids; RK4 with the command held."""

    B = np.linalg.inv(M)

    def __init__(self, x=(0.2, 0.0, 0.1, 0.0)):
        self.x = np.array(x)

    @staticmethod
    def f(x):
        """[m/s2]: gains in 1/s2 on the positions [m], in 1/s on the velocities [m/s], the sines' in m/s2."""
        q1, v1, q2, v2 = x
        return np.array([-0.5 * q1 - 0.2 * v1 + 0.3 * math.sin(q2), -0.4 * q2 - 0.3 * v2 + 0.2 * math.sin(q1)])

    def rates(self, x, u):
        a = self.f(x) + self.B @ u
        return np.array([x[1], a[0], x[3], a[1]])

    def inputs(self, t):
        q1, v1, q2, v2 = (float(v) for v in self.x)
        references = ((0.5 * math.sin(0.5 * t), 0.25 * math.cos(0.5 * t), -0.125 * math.sin(0.5 * t)),
                      (0.3 * math.cos(0.3 * t), -0.09 * math.sin(0.3 * t), -0.027 * math.cos(0.3 * t)))
        return ((q1, v1), (q2, v2)), references, (q1, v1, q2, v2)

    @staticmethod
    def positions():
        return None, None

    def step(self, u, dt):
        self.x = rk4(self.rates, self.x, np.array(u), dt)


def fly(record, dt, seconds):
    """The sampled loop from the plant's start: the Signals of every step, and the core at the end."""
    core, plant, log = AdaptiveSlidingController(record), IllConditioned(), []
    for k in range(round(seconds / dt)):
        signals = core.evaluate(*plant.inputs(k * dt))
        log.append(signals)
        plant.step(signals.u, dt)
        core.advance(signals, dt)
    return log, core


def judged(log, dt, after=15.0):
    """After ``after`` s: the largest step-to-step change of the commands [N] and the largest |e_i| [m]."""
    late = log[round(after / dt):]
    u = np.array([s.u for s in late])
    return np.abs(np.diff(u, axis=0)).max(), np.abs([[e[0] for e in s.errors] for s in late]).max(axis=0)


def test_the_plant_is_ill_conditioned_and_the_transform_makes_it_the_identity():
    B = IllConditioned.B
    assert np.linalg.cond(B) == pytest.approx(54.3, abs=0.1)
    assert np.linalg.eigvalsh((B + B.T) / 2) == pytest.approx([0.0783, 4.255], abs=1e-3)
    np.testing.assert_array_equal(np.reshape(description().parameters().command_transform, (2, 2)), T)
    np.testing.assert_allclose(T.T @ B @ T, np.eye(2), atol=1e-3)  # M^(1/2) to 4 digits


def _residual_set(record):
    """||T^-1|| Phi / lambda_i: the layer bounds ||T^T S||, so each |S_i| by ||T^-1|| Phi."""
    return np.linalg.norm(np.linalg.inv(T), 2) * record.Phi / np.array(record.bandwidths)


def test_without_the_transform_the_loop_chatters_where_with_it_it_is_clean():
    """At a 10 ms step, after 15 s of 30: without T the commands jump between their limits (20 N from step to
    step) and the errors leave the residual set Phi / lambda = 0.025 m; with T = M^(1/2) the largest change is
    0.255 N and the errors (0.0088, 0.0259 m) stay inside the residual set ||T^-1|| Phi / lambda = 0.052 m.
    Measured over steps of 1 to 50 ms: without T clean up to 7 ms (2.5 N; outside the residual set at every step,
    0.044 m at 1 ms: the weak direction of B, lambda_min = 0.078 1/kg, is slow), 20 N from 8 ms; with T 0.024 N at
    1 ms, 0.66 N at 20 ms, 1.9 N at 40 ms, inside up to 50 ms (0.042 m): the step rule's q* is 2 / lambda_max of
    the gain the law sees, 1 with T against 4.3 / b without (docs/derivation.md, sections 13 and 14). Phi as
    designed at every step (max_step = the step: the controller would widen it beyond)."""
    record = replace(description().parameters(), max_step=10e-3)
    chatter, errors = judged(fly(untransformed(record), 10e-3, 30.0)[0], 10e-3)
    assert chatter == 20.0  # from one limit to the other
    assert (errors >= 0.9 * np.array([0.168, 0.837])).all()
    chatter, errors = judged(fly(record, 10e-3, 30.0)[0], 10e-3)
    assert chatter <= 1.1 * 0.255
    assert errors == pytest.approx([0.0088, 0.0259], rel=0.1)
    assert (errors < _residual_set(record)).all()


def test_an_identity_transform_gives_the_results_of_none():
    """T = I given explicitly: each command the correctly rounded w_i + 0 w_k = w_i, so every signal of every step
    and the weights at the end are those without T (-0.0 aside: 0.0 + -0.0 is 0.0)."""
    record = untransformed(description().parameters())
    none, core = fly(record, 1e-3, 5.0)
    identity, core_identity = fly(replace(record, command_transform=(1.0, 0.0, 0.0, 1.0)), 1e-3, 5.0)
    assert identity == none
    assert core_identity.get_state() == core.get_state()
    assert any(s.S_norm > record.Phi for s in none)  # the weights adapted


def test_the_known_model_law_takes_the_congruent_gain():
    """With exact estimates (4.4) and (2.8) work on the mixed S~ = T^T S, v~ = T^T v, f~ = T^T f with the gain
    A = T^T B T (mu = S~_e^T A S~_e, 1 to 1e-3 here) and command u = T w, w = -[S~_e^T (f~ + v~) + k_PD ||S~||] / mu
    S~_e: what the law of the plant T^T S' = f~ + v~ + A w asks."""
    record = replace(description().parameters(), sigma_v=0.0, sigma_f=0.0, delta_mu=0.0, Phi=0.01)
    core, plant, rng = AdaptiveSlidingController(record), IllConditioned(), np.random.default_rng(5)
    A = T.T @ plant.B @ T
    for _ in range(20):
        plant.x = rng.normal(size=4)
        outputs, references, x = plant.inputs(rng.uniform(0.0, 10.0))
        ours, law_2_8 = core.known_model_command(outputs, references, plant.f(x), plant.B)
        _, S, v, _ = core._surfaces(outputs, references)
        S_mixed, v_mixed, f_mixed = T.T @ S, T.T @ v, T.T @ plant.f(x)
        S_e = S_mixed / np.linalg.norm(S_mixed)
        mu = S_e @ A @ S_e
        wished = -(S_e @ (f_mixed + v_mixed) + record.k_pd * np.linalg.norm(S_mixed)) / mu * S_e
        assert np.linalg.norm(S_mixed) > record.Phi and mu == pytest.approx(1.0, abs=1e-3)
        np.testing.assert_allclose(ours, T @ wished, rtol=1e-12)
        np.testing.assert_allclose(law_2_8, ours, rtol=1e-12)


def test_the_transform_is_a_parameter_per_entry_and_sets_the_units():
    """T_<command>_<output> in units of the command (N): the law's w is a number, as are its surfaces T^T S, known
    terms, drift estimates and gain, which T^T mixes across channels. Without the key the FMU has no T parameters
    and its units are those of the plain law."""
    table = {v.name: v for v in controller_table(description()).table}
    entries = [table[f"T_{u}_{q}"] for u in ("u1", "u2") for q in ("q1", "q2")]
    assert [v.start for v in entries] == [3.384, 0.7394, 0.7394, 0.6733]
    assert [v.core for v in entries] == [("command_transform", k) for k in range(4)]
    assert {v.unit for v in entries} == {"N"} and all(v.min is None and v.max is None for v in entries)
    assert {table[name].unit for name in ("mu_a", "mu_c", "b", "delta_mu", "Delta", "eps_mu", "mu_initial", "S_q1",
                                          "S_norm", "v_q2", "f_a_q1", "u_bar", "k_mu")} == {"1"}
    assert "mixed by T^T" in table["S_q1"].description
    assert set(table["S_q1"].depends_on) == set(table["S_norm"].depends_on)  # T^T mixes every channel's surface
    plain = {v.name: v for v in controller_table(description(ILL_CONDITIONED.replace("command_transform", "#"))).table}
    assert not any(name.startswith("T_") for name in plain)
    assert plain["mu_a"].unit == "m/s2.N" and plain["u_bar"].unit == "N"


@pytest.mark.parametrize("value, reason", [
    ("[[12.0, 3.0]]", "[[12.0, 3.0]] must be 2 rows of 2 numbers"),
    ("[[12.0, 3.0], [3.0]]", "[[12.0, 3.0], [3.0]] must be 2 rows of 2 numbers"),
    ("12.0", "12.0 must be 2 rows of 2 numbers"),
    ("[[12.0, 3.0], [3.0, nan]]", "design.command_transform[2][2]: nan must be a finite number"),
    ("[[12.0, 3.0], [3.0, '1']]", "design.command_transform[2][2]: '1' must be a finite number"),
])
def test_a_malformed_transform_is_refused_naming_the_key(value, reason):
    text = ILL_CONDITIONED.replace("[[3.384, 0.7394], [0.7394, 0.6733]]", value)
    with pytest.raises(DescriptionError, match="^ill_conditioned.toml: design.command_transform") as error:
        description(text)
    assert reason in str(error.value)


@pytest.mark.parametrize("T, reason", [
    ((12.0, 3.0, 3.0), "command_transform has 3 entries, must hold 2 x 2 = 4 (row by row)"),
    ((12.0, 3.0, 3.0, math.inf), "command_transform = (12.0, 3.0, 3.0, inf) is not finite"),
    ((1.0, 2.0, 2.0, 4.0), "command_transform = (1.0, 2.0, 2.0, 4.0) is singular or badly conditioned: cond = inf "
                           "(infinity norm) must be at most 1e+08"),
    ((1.0, 2.0, 2.0, 4.0 + 1e-9), "command_transform = (1.0, 2.0, 2.0, 4.000000001) is singular or badly "
                                  "conditioned: cond = 3.6e+10 (infinity norm) must be at most 1e+08"),
])
def test_a_transform_of_the_wrong_shape_non_finite_or_singular_is_refused(T, reason):
    with pytest.raises(InvalidParameterError) as error:
        replace(description().parameters(), command_transform=T).check()
    assert str(error.value) == reason
