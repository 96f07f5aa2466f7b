"""The controller's actuator limits, anti-windup, operating point and integral option (docs/derivation.md 9-11).

On the coupled-masses plant of mimo_plants (not the vehicle): the behaviour is the
design's, not the winged cone's tuning.
"""
import numpy as np
import pytest

from hypersonic_cosim.fmu_controller.controller import AdaptiveSlidingController
from mimo_plants import CoupledMasses, coupled_masses_params, rk4

LIMITS = dict(command_min=(-1.0, -2.0), command_max=(1.0, 2.0), command_rate=(0.0, 10.0), first_step=1e-3)
RNG = np.random.default_rng(11)


def _inputs(q1=0.3, q2=-0.2, rates=(0.0, 0.0), references=((0.0, 0.0, 0.0), (0.0, 0.0, 0.0))):
    x = np.array([q1, rates[0], q2, rates[1]])
    return CoupledMasses.outputs(x), [np.array(r) for r in references], x


def test_commands_are_clipped_to_the_range_and_rate_counted_from_the_previous_command():
    controller = AdaptiveSlidingController(coupled_masses_params(**LIMITS))
    assert controller.limited((5.0, -5.0)) == (1.0, -2.0)  # no previous command: the range only
    controller.start_at(np.zeros(4), (None, 0.5))           # the actuator's position at the start
    # u_2 within 10 /s x first_step = 0.01 of 0.5; u_1 has no rate limit
    assert controller.limited((5.0, -5.0)) == (1.0, 0.49)
    assert controller.limited((0.2, 0.505)) == (0.2, 0.505)
    signals = controller.evaluate(*_inputs())
    controller.advance(signals, 0.004)                       # the host's step replaces first_step
    assert controller.last_step == 0.004 and controller.previous_command == signals.u
    assert controller.limited((0.0, 10.0))[1] == pytest.approx(signals.u[1] + 0.04, abs=1e-15)


def test_the_law_never_commands_outside_the_limits_and_flags_when_it_is_held():
    controller = AdaptiveSlidingController(coupled_masses_params(**{**LIMITS, "command_rate": (0.0, 1000.0)}))
    controller.start_at(np.zeros(4), (None, 0.0))
    seen_limited = seen_free = False
    for _ in range(300):
        q1, q2 = RNG.uniform(-1.5, 1.5, 2)
        signals = controller.evaluate(*_inputs(q1, q2, RNG.uniform(-2, 2, 2)))
        u, u_law = np.array(signals.u), np.array(signals.u_law)
        assert np.all(u >= LIMITS["command_min"]) and np.all(u <= LIMITS["command_max"])
        assert signals.limited == bool(np.any(u != u_law))
        seen_limited |= signals.limited
        seen_free |= not signals.limited
        controller.advance(signals, 1e-3)
    assert seen_limited and seen_free


def test_adaptation_freezes_while_the_command_is_held():
    """Anti-windup by freezing (section 10): outside the dead zone, a held command leaves weights and integral."""
    def advanced(**changes):
        controller = AdaptiveSlidingController(coupled_masses_params(k_I=(0.5, 0.5), **changes))
        signals = controller.evaluate(*_inputs(1.0, -1.0))
        assert signals.S_norm > controller.params.Phi
        controller.advance(signals, 1e-2)
        return signals.limited, controller.get_state()

    held, frozen = advanced(command_min=(-1e-3, -1e-3), command_max=(1e-3, 1e-3))
    free, moved = advanced()
    assert held and not free
    assert frozen["theta_f"] == [[0.0] * len(row) for row in frozen["theta_f"]] and not any(frozen["theta_mu"])
    assert frozen["integral"] == [0.0, 0.0]
    assert any(any(row) for row in moved["theta_f"]) and any(moved["theta_mu"]) and all(moved["integral"])


def test_the_integral_runs_inside_the_dead_zone():
    controller = AdaptiveSlidingController(coupled_masses_params(k_I=(0.5, 2.0), Phi=10.0))
    signals = controller.evaluate(*_inputs(0.01, 0.02))
    assert signals.S_norm <= controller.params.Phi
    controller.advance(signals, 0.1)
    np.testing.assert_allclose(controller.integral, 0.1 * np.array(signals.S), rtol=1e-15)
    again = controller.evaluate(*_inputs(0.01, 0.02))
    # sigma = S + k_I int S: the law's surfaces
    np.testing.assert_allclose(again.law_terms.S, np.array(signals.S) * (1 + np.array([0.5, 2.0]) * 0.1))


def test_the_integral_term_is_the_derivative_of_sigma():
    """d sigma/dt = dS/dt + k_I S = f + v + B u + k_I S: the law's known term is v + k_I S, by finite differences
    of sigma along a trajectory of the coupled masses."""
    plant, k_I, dt = CoupledMasses(), (0.7, 1.3), 1e-5
    controller = AdaptiveSlidingController(coupled_masses_params(k_I=k_I))
    x, u = np.array([0.3, 0.1, -0.2, 0.05]), np.array([0.2, -0.1])
    references = [np.zeros(3), np.zeros(3)]
    first = controller.evaluate(plant.outputs(x), references, x)
    controller.advance(first._replace(limited=False), dt)
    x_next = rk4(plant.rates, x, u, dt)
    second = controller.evaluate(plant.outputs(x_next), references, x_next)
    rate = (np.array(second.law_terms.S) - np.array(first.law_terms.S)) / dt
    expected = plant.f(x) + plant.B(x) @ u + np.array(first.law_terms.v)
    np.testing.assert_allclose(rate, expected, rtol=2e-4)


class BiasedMasses(CoupledMasses):
    def rates(self, x, u):
        return super().rates(x, u) + np.array([0.0, 0.8, 0.0, -0.5])  # constant accelerations [m/s2]


def test_the_integral_removes_the_boundary_layers_offset():
    """A constant disturbance inside the boundary layer: the paper's law keeps an offset, the integral option
    drives the tracking error to zero (the high-accuracy reference: 0)."""
    biased = BiasedMasses()

    def final_error(**changes):
        controller = AdaptiveSlidingController(coupled_masses_params(Phi=1.0, **changes))
        x = np.zeros(4)
        for _ in range(20_000):
            signals = controller.evaluate(biased.outputs(x), [np.zeros(3), np.zeros(3)], x)
            x = rk4(biased.rates, x, np.array(signals.u), 1e-3)
            controller.advance(signals, 1e-3, adapt=False)
        return np.abs([x[0], x[2]]).max()

    paper, integral = final_error(), final_error(k_I=(1.0, 1.0))
    print(f"|e| after 20 s: paper's law {paper:.3g}, integral option {integral:.3g}")
    assert paper > 0.05 and integral < 1e-3 * paper


def test_the_networks_centre_on_the_state_at_the_start():
    """centre_at_start (section 9): the flagged inputs' centre moves to the start; the Gaussians there are those
    of the nominal centre at the nominal point, wherever the start is."""
    flags = (1, 0, 1, 0)
    controller = AdaptiveSlidingController(coupled_masses_params(centre_at_start=flags))
    nominal = controller.f_basis(np.zeros(4))
    start = np.array([5.0, 0.0, -3.0, 0.0])
    controller.start_at(start)
    assert controller.network_centre == (5.0, 0.0, -3.0, 0.0)
    np.testing.assert_array_equal(controller.f_basis(start), nominal)
    controller.start_at(np.array([1.0, 2.0, 3.0, 4.0]))
    assert controller.network_centre == (1.0, 0.0, 3.0, 0.0)  # unflagged inputs keep their centre
