"""The adaptive sliding controller: its state (weights, hysteresis memory) and its operations.

* :meth:`AdaptiveSlidingController.evaluate` computes the command and the
  diagnostics from one set of inputs, without changing the state (an FMU
  recomputes its outputs whenever its inputs are set). It is
  :meth:`~AdaptiveSlidingController.law` applied to
  :meth:`~AdaptiveSlidingController.input_terms`: what depends on the inputs
  only (errors, surfaces, known terms, the Gaussians) is computed once per
  set of inputs and reused when only the weights changed.
* :meth:`AdaptiveSlidingController.advance` integrates the adaptive weights
  over a communication step with the inputs held and commits the hysteresis
  sign used at the step's start.

Inputs: ``outputs[i]`` = (y_i, ..., y_i^(r_i - 1)), ``references[i]`` =
(y_d,i, ..., y_d,i^(r_i)), ``network_input`` = the state the networks take.
Vectors are tuples of floats: the controller's vectors hold 2 to a few dozen
entries, where numpy's per-call cost exceeds the arithmetic.
"""
import math
from operator import sub, truediv
from typing import NamedTuple

from .adaptation import f_weight_factor, mu_weight_factor, weight_rates
from .control_law import (
    compensated_gain,
    control,
    control_effort,
    known_model_control,
    layer_feedback,
    linear_feedback,
)
from .differentiator import Differentiator
from .errors import InvalidInputError
from .network import GaussianBasis
from .parameters import INNOVATION_TIME, ControllerParameters, measured_orders, orders_below_highest
from .reductions import dot, fsum, matvec, norm, quadratic_form
from .surfaces import (
    blend_coefficients,
    blend_derivatives,
    dead_zone,
    integral_known_term,
    integral_surface,
    known_term,
    sliding_surface,
    tracking_errors,
)
from .switching import HysteresisSign, rho_switch, sliding_direction


class InputTerms(NamedTuple):
    """What one set of inputs determines, whatever the weights."""

    errors: tuple          #: per output, (e, ..., e^(r-1))
    S: tuple               #: sliding surfaces (2.2)
    S_norm: float          #: ||S||
    S_e: tuple             #: S / ||S|| (0 at S = 0)
    v: tuple               #: known terms (2.5)
    v_norm: float          #: ||v||
    g_f: tuple             #: f basis at the network input (N_f,)
    g_mu: tuple            #: mu basis at the network input (N_mu,)
    #: per output, what its filters and differentiator take in: the measured orders, the estimates above them
    samples: tuple = ()
    excess: float = 0.0    #: dz(x + tau x') of the protected network input: its excess over the protection limit
    protected: float = 0.0  #: the protected network input x, the next step's backward difference's start


class Signals(NamedTuple):
    """Everything one evaluation computes (tuples of length m unless noted)."""

    u: tuple               #: the command
    S: tuple               #: sliding surfaces
    S_norm: float          #: ||S||
    v: tuple               #: known term
    errors: tuple          #: per output, (e, ..., e^(r-1))
    f_a: tuple             #: estimate of f
    mu_a: float            #: estimate of mu
    mu_c: float            #: mu^a + delta_mu sgn_h(mu^a)
    sign: int              #: sgn_h(mu^a)
    u_bar: float           #: total control effort
    rho: float             #: sigma-modification switch
    g_f: tuple             #: f basis at the network input (N_f,)
    g_mu: tuple            #: mu basis at the network input (N_mu,)
    terms: InputTerms      #: the input-only part, for reuse
    u_law: tuple           #: the law's command before the actuators' limits (T w with a command transform)
    limited: bool          #: whether a limit changed it (the weights then stay: anti-windup)
    law_terms: InputTerms  #: the surfaces and known terms the law used (with the integral term, if any)
    #: the law's surfaces through the in-layer feedback's low-pass, S~ (section 18); () without that feedback
    S_filtered: tuple = ()


def _check_finite(name, values):
    if math.isfinite(sum(values)):  # one test for the usual case; a huge finite sum overflowing only costs a look
        return
    for k, value in enumerate(values):
        if not math.isfinite(value):
            raise InvalidInputError(f"input {name}[{k}] = {float(value)!r} is not finite")


class AdaptiveSlidingController:
    """Robust adaptive sliding controller for an m-output plant of relative degrees r_i."""

    def __init__(self, params: ControllerParameters):
        self.params = params.check()
        p = params
        self._centre(p.network_centre)
        #: (network input k, output i) pairs whose normalisation centres on y_d,i at every evaluation
        self._following = tuple((k, int(i) - 1) for k, i in enumerate(p.centre_reference) if i)
        self.theta_f = ((0.0,) * self.f_basis.size,) * p.outputs
        self.theta_mu = (0.0,) * self.mu_basis.size
        self.hysteresis = HysteresisSign(p.delta_mu, p.hysteresis_initial)
        self._k_f = tuple(float(k) for k in p.k_f)
        self.integral = (0.0,) * p.outputs  #: the integral of each surface [units of S times s]
        self._integrating = any(p.k_I)
        self._linear = any(p.k_lin)
        self._in_layer = any(p.k_layer)
        #: S~, the law's surfaces through the in-layer feedback's low-pass at the last committed step; None before
        self.layer_filtered = None
        self.previous_command = None  #: the last command (or the actuators' positions at the start), or None
        self.last_step = p.first_step  #: the communication step the rate limits assume [s]
        self._channels = tuple(zip(range(p.outputs), p.relative_degrees, p.bandwidths))
        T, m = p.command_transform, p.outputs
        #: the command transform's rows (u = T w), or () for none: the law's w is then the command itself
        self._transform = tuple(T[j * m:(j + 1) * m] for j in range(m)) if T else ()
        self._mixing = tuple(zip(*self._transform))  #: T^T's rows: what the law's surfaces are mixed by
        #: per output, how many of y_i, y_i', ... are measured: all r_i (measurement = 0), y_i alone (1), all but
        #: the highest (2)
        self._measured = tuple(measured_orders(r, p.measurement) for r in p.relative_degrees)
        #: measurement >= 1: per output, the differentiator of the highest measured order y_i^(m_i - 1), of order
        #: r_i - m_i + the extra order, estimating the rest (None where it has no order: all measured)
        extra = p.differentiator_extra_order
        self.differentiators = tuple(Differentiator(r - n + extra, L) if r - n + extra > 0 else None
                                     for r, n, L in zip(p.relative_degrees, self._measured, p.lipschitz)) \
            if p.measurement else ()
        #: per output, the mean innovation |y - z_0| of its differentiator (0 without one, or before a sample)
        self.innovation = (0.0,) * p.outputs
        self._widening = bool(p.layer_gain and self.differentiators)
        self._fit_boundary_layer()
        #: with output_filter (and more than y_i measured: measurement 0 or 2): per output, the complementary
        #: filters' y^ of its orders 0 ... max(1, r - 1) - 1; None before a step
        self._filtering = any(p.output_filter) and p.measurement != 1
        self._leading = any(p.output_lead)  #: the measured orders taken with a lead (output_lead)
        self.filtered = None
        #: (dt, (dt^0/0!, dt^1/1!, ...) up to the largest r - 1): the filters' Taylor coefficients, derived from the
        #: step and kept while it stays the same
        self._taylor = (None, ())
        self.elapsed = 0.0  #: the time since the first step [s]: the blend's clock
        self._blending = any(p.blend_rate)
        #: per output, the blend's coefficients (blend_coefficients), fixed at the first step; None before it
        self.blend = None
        self.previous_excess = None  #: dz(x + tau x') of the protected input at the last committed step, or None
        self.previous_protected = 0.0  #: the protected input x at the last committed step (with previous_excess)

    def _fit_boundary_layer(self):
        """Phi in use: the design's Phi up to max_step, beyond it Phi last_step / max_step, so that the step
        over the layer's width, which the boundary layer's discrete recursion is stable by, stays what the
        design verified (docs/derivation.md, section 14): a host stepping beyond max_step widens the layer
        (and the steady errors with it) instead of letting the commands chatter."""
        p = self.params
        self.Phi = p.Phi * max(1.0, self.last_step / p.max_step)  #: the boundary layer and dead zone in use
        if self._widening:  # no narrower than G / omega_i, omega_i = (L_i / e_i)^(1/(n_i+1)) (section 12)
            for d, e in zip(self.differentiators, self.innovation):
                if d is not None:
                    self.Phi = max(self.Phi, p.layer_gain * (e / d.lipschitz) ** (1.0 / (d.order + 1)))

    def _centre(self, centre):
        p = self.params
        self.network_centre = tuple(float(c) for c in centre)  #: the normalisation's centre in use
        self.f_basis = GaussianBasis(p.f_nodes, p.f_width, self.network_centre, p.network_scale)
        self.mu_basis = GaussianBasis(p.mu_nodes, p.mu_width, self.network_centre, p.network_scale)

    def start_at(self, network_input, positions=None):
        """Centre the normalisation of the inputs marked ``centre_at_start`` on their values now, and take
        ``positions`` (the actuators' present positions, None where unknown) as the previous command.

        Called before the first step with the state the loop starts from (the plant's trim):
        the networks are then where the vehicle flies, whatever the flight condition, and the
        first command's rate limit counts from where the actuators are (docs/derivation.md,
        sections 9 and 10). The weights are those of the start (zero).
        """
        _check_finite("network_input", network_input)
        flags = self.params.centre_at_start or (0,) * len(self.network_centre)
        self._centre([float(x) if flag else c for x, flag, c in zip(network_input, flags, self.params.network_centre)])
        if positions is not None:
            self.previous_command = tuple(None if p is None else float(p) for p in positions)

    # -- what the inputs alone determine -------------------------------------
    def measured_derivatives(self, outputs):
        """Per output, (y_i, y_i', ..., y_i^(r_i - 1)): as supplied, or with measurement >= 1 the measured
        orders y_i ... y_i^(m_i - 1) and the differentiator's estimates of the rest, the derivatives of
        y_i^(m_i - 1) (zero before its first sample: a signal at rest, as at the trim the loop starts from).
        Supplied derivatives above the measured orders are then ignored."""
        if not self.differentiators:
            return outputs
        estimated = []
        for (i, r, _), n, d in zip(self._channels, self._measured, self.differentiators):
            y = tuple(float(x) for x in outputs[i][:n])
            estimated.append((*y, *(d.z[1:r - n + 1] if d is not None and d.z is not None else (0.0,) * (r - n))))
        return estimated

    def _surfaces(self, outputs, references):
        """(errors, S, v, the measured orders with the differentiators' estimates above them): the last, what the
        filters and the differentiators take in over the step."""
        errors, S, v = [], [], []
        if self.differentiators:
            for i, n in enumerate(self._measured):
                _check_finite(f"y{i + 1}", outputs[i][:n])
            outputs = self.measured_derivatives(outputs)
        if self._leading:  # y^(k) + tau y^(k+1), each measured order led by the measured order above it
            outputs = [tuple(float(y[k]) + tau * float(y[k + 1]) if k + 1 < n else float(y[k]) for k in range(len(y)))
                       if tau else y for y, tau, n in zip(outputs, self.params.output_lead, self._measured)]
        composed = outputs
        if self._filtering and self.filtered is not None:  # y_i, ..., y_i^(n-1) -> their y^, y^(r-1) as supplied
            for i, y_hat in enumerate(self.filtered):
                _check_finite(f"y{i + 1}", outputs[i][:len(y_hat)])  # the measurements the filters take in next
            outputs = [(*y_hat, *y[len(y_hat):]) if kappa else y
                       for y, y_hat, kappa in zip(outputs, self.filtered, self.params.output_filter)]
        for i, r, lam in self._channels:
            measured, commanded = outputs[i], references[i]
            if len(measured) != r or len(commanded) != r + 1:
                raise InvalidInputError(f"output {i}: expected {r} measured derivatives and {r + 1} reference "
                                        f"derivatives, got {len(measured)} and {len(commanded)}")
            _check_finite(f"y{i + 1}", measured)
            _check_finite(f"y_d{i + 1}", commanded)
            e = tracking_errors(measured, commanded)
            errors.append(e)
            top = commanded[r]
            a = self.params.blend_rate[i] if self._blending else 0.0
            if a:  # S on e - p, v with y_d^(r) + p^(r) (docs/derivation.md, section 15)
                if self.blend is None:  # before the first step p passes through the errors: S = 0 exactly
                    blend = (*e, blend_derivatives(blend_coefficients(e, a), a, 0.0)[r])
                else:
                    blend = blend_derivatives(self.blend[i], a, self.elapsed)
                e, top = tuple(x - y for x, y in zip(e, blend)), top + blend[r]
            S.append(sliding_surface(e, lam))
            v.append(known_term(e, top, lam))
        return tuple(errors), tuple(S), tuple(v), composed

    def input_terms(self, outputs, references, network_input):
        """Errors, surfaces, known terms and the Gaussians at these inputs (checked: finite, sized)."""
        errors, S, v, composed = self._surfaces(outputs, references)
        _check_finite("network_input", network_input)
        p, excess, x = self.params, 0.0, 0.0
        if p.protection_gain:  # S_i + k dz(x + tau x'), v_i + k d/dt dz by backward differences (section 16)
            i, k = p.protected_output - 1, p.protection_gain
            x = float(network_input[p.protected_input - 1])
            slope = 0.0 if self.previous_excess is None else (x - self.previous_protected) / self.last_step
            excess = dead_zone(x + p.protection_lead * slope, p.protection_limit)
            rate = 0.0 if self.previous_excess is None else (excess - self.previous_excess) / self.last_step
            S = (*S[:i], S[i] + k * excess, *S[i + 1:])
            v = (*v[:i], v[i] + k * rate, *v[i + 1:])
        z = self._normalised(network_input, references)  # both networks share the normalisation
        S_norm = norm(S)
        # what the filters and differentiators take in over the step: (y_i, y_i', ..., y_i^(r_i - 1)), the
        # measured orders as measured and the differentiators' estimates above them
        samples = tuple(tuple(float(x) for x in y) for y in composed) if self._filtering or self.differentiators \
            else ()
        return InputTerms(errors, S, S_norm, sliding_direction(S, S_norm), v, norm(v), self.f_basis.at_normalised(z),
                          self.mu_basis.at_normalised(z), samples, excess, x)

    def _normalised(self, network_input, references):
        """z = (x - centre) / scale, the centre of each input marked in ``centre_reference`` the reference
        y_d,i now: the networks follow the flight, so what they learned stays where the vehicle is flown
        whatever the maneuver's size (docs/derivation.md, section 9)."""
        if not self._following:
            return self.f_basis.normalise(network_input)
        centre = list(self.network_centre)
        for k, i in self._following:
            centre[k] = float(references[i][0])
        return tuple(map(truediv, map(sub, network_input, centre), self.f_basis.scale))

    # -- the law ----------------------------------------------------------
    def _effort(self, terms, f_a, mu_a, sign):
        p = self.params
        mu_c = compensated_gain(mu_a, p.delta_mu, sign)
        return control_effort(terms.S_e, terms.S_norm, f_a, terms.v, terms.v_norm, mu_c, p.k_pd, p.sigma_v,
                              p.sigma_f), mu_c

    def _estimates(self, theta_f, theta_mu, g_f, g_mu):
        return matvec(theta_f, g_f), self.params.mu_initial + dot(theta_mu, g_mu)

    def _law_terms(self, terms):
        """``terms`` as the law uses them: with the optional integral term S -> sigma = S + k_I int S dt and
        v -> v + k_I S (section 11); with a command transform T both then mixed by T^T (section 13), so that the
        law's plant, T^T S' = T^T (f + v) + (T^T B T) w, has a gain congruent to B."""
        if not (self._integrating or self._transform):
            return terms
        S, v = terms.S, terms.v
        if self._integrating:
            S = integral_surface(terms.S, self.integral, self.params.k_I)
            v = integral_known_term(terms.v, terms.S, self.params.k_I)
        if self._transform:
            S, v = matvec(self._mixing, S), matvec(self._mixing, v)
        size = norm(S)
        return terms._replace(S=S, S_norm=size, S_e=sliding_direction(S, size), v=v, v_norm=norm(v))

    def law(self, terms):
        """The command and diagnostics for ``terms`` with the current weights; the state is not changed."""
        p = self.params
        plain, terms = terms, self._law_terms(terms)
        f_a, mu_a = self._estimates(self.theta_f, self.theta_mu, terms.g_f, terms.g_mu)
        sign = self.hysteresis.peek(mu_a)
        u_bar, mu_c = self._effort(terms, f_a, mu_a, sign)
        rho = rho_switch(mu_a, p.b, p.delta_mu, p.Delta)
        u_law = control(u_bar, terms.S, self.Phi, terms.S_norm)
        if self._linear:  # beyond the paper: a feedback on S linear inside the layer too (section 17)
            u_law = linear_feedback(u_law, terms.S, p.k_lin, p.b)
        S_filtered = ()
        if self._in_layer:  # beyond the paper: a feedback linear in the layer alone (section 18)
            S_filtered = self._layer_filtered(terms.S)
            u_law = layer_feedback(u_law, S_filtered, terms.S_norm, self.Phi, p.k_layer, p.k_pd, mu_c)
        if self._transform:  # u = T w: the law sees T^T f + (T^T B T) w (docs/derivation.md, section 13)
            u_law = matvec(self._transform, u_law)
        u = self.limited(u_law)
        return Signals(u, terms.S, terms.S_norm, terms.v, terms.errors, f_a, mu_a, mu_c, sign, u_bar, rho, terms.g_f,
                       terms.g_mu, plain, u_law, u != u_law, terms, S_filtered)

    def _layer_filtered(self, S):
        """S~ at these surfaces: S~_k = S~_(k-1) + h / (T + h) (S_k - S~_(k-1)) over the last step h (a backward
        Euler step of T S~' = S - S~), S itself before the first step and at T = 0."""
        previous = self.layer_filtered
        if previous is None:
            return S
        a = self.last_step / (self.params.layer_filter + self.last_step)
        return tuple(f + a * (s - f) for f, s in zip(previous, S))

    def limited(self, u_law):
        """The command within the actuators' range and, from the previous command, their rate (section 10)."""
        p, previous = self.params, self.previous_command
        if not (p.command_min or p.command_rate):
            return tuple(u_law)
        command = []
        for j, value in enumerate(u_law):
            if p.command_min:
                value = min(p.command_max[j], max(p.command_min[j], value))  # a bound itself when equal: no -0.0
            rate = p.command_rate[j] if p.command_rate else 0.0
            if rate > 0.0 and previous is not None and previous[j] is not None:
                reach = rate * self.last_step
                value = min(max(value, previous[j] - reach), previous[j] + reach)
            command.append(value)
        return tuple(command)

    def evaluate(self, outputs, references, network_input):
        """The command and diagnostics at these inputs; the state is not changed."""
        return self.law(self.input_terms(outputs, references, network_input))

    def known_model_command(self, outputs, references, f, B):
        """Estimators off: the law (4.4)-(4.5) with f^a = f and mu^a = S_e^T B S_e, and law (2.8).

        Returns (u of (4.4) with the exact estimates, u of (2.8)); with sigma_v =
        sigma_f = delta_mu = 0 and ||S|| > Phi the two coincide. With a command transform T
        the law's plant is T^T S' = T^T (f + v) + (T^T B T) w: both laws take the mixed surfaces,
        known terms and drift and T^T B T for B (mu = S_e^T (T^T B T) S_e), and both commands are u = T w.
        """
        errors, S, v, _ = self._surfaces(outputs, references)
        B = tuple(tuple(float(b) for b in row) for row in B)
        f = tuple(float(x) for x in f)
        T = self._transform
        if T:  # the law's plant: T^T S' = T^T (f + v) + (T^T B T) w
            mixed = tuple(tuple(dot(mix, column) for column in zip(*B)) for mix in self._mixing)  # T^T B
            B = tuple(tuple(dot(row, column) for column in zip(*T)) for row in mixed)  # (T^T B) T
            S, v, f = (matvec(self._mixing, x) for x in (S, v, f))
        S_norm = norm(S)
        terms = InputTerms(errors, S, S_norm, sliding_direction(S, S_norm), v, norm(v), (), ())
        mu = quadratic_form(terms.S_e, B)
        u_bar, _ = self._effort(terms, f, mu, self.hysteresis.peek(mu))
        laws = control(u_bar, S, self.Phi), known_model_control(S, f, v, B, self.params.k_pd)
        return tuple(matvec(T, w) for w in laws) if T else laws

    # -- adaptation -------------------------------------------------------
    def weight_rates(self, signals, theta_f=None, theta_mu=None):
        """(theta_f', theta_mu') of (4.7) at the evaluated ``signals``, for the given (default: current) weights."""
        p = self.params
        theta_f = self.theta_f if theta_f is None else tuple(tuple(map(float, row)) for row in theta_f)
        theta_mu = self.theta_mu if theta_mu is None else tuple(map(float, theta_mu))
        f_a, mu_a = self._estimates(theta_f, theta_mu, signals.g_f, signals.g_mu)
        u_bar, _ = self._effort(signals.law_terms, f_a, mu_a, signals.sign)
        rho = rho_switch(mu_a, p.b, p.delta_mu, p.Delta)
        return weight_rates(signals.S, signals.g_f, signals.g_mu, u_bar, rho, self._k_f, p.k_mu, p.sigma_mu, self.Phi,
                            signals.S_norm)

    def advance(self, signals, dt, adapt=True):
        """Integrate the weights over ``dt`` [s] with the inputs of ``signals`` held; commit sgn_h, the command
        (for the rate limits) and the integral term. ``adapt=False``: the weights stay (a baseline).

        With the inputs held every rate of (4.7) is a scalar factor times a fixed basis
        vector: theta_f,i moves along g_f at the constant rate k_f,i S_i (integrated
        exactly), theta_mu along g_mu by s(t), whose rate depends on the weights only
        through f^a(t) = f^a(0) + t k_f S ||g_f||^2 and mu^a(t) = mu^a(0) + s(t) ||g_mu||^2.
        Classical RK4 on the scalar s is RK4 on the whole weight vector, at a cost
        that does not grow with the number of Gaussians (docs/derivation.md, section 7).
        """
        self.hysteresis.value = signals.sign
        if self._blending and self.blend is None:  # the blend starts at the first step's errors
            self.blend = tuple(blend_coefficients(e, a) for e, a in zip(signals.terms.errors, self.params.blend_rate))
        self.elapsed += dt
        self.previous_excess = signals.terms.excess
        self.previous_protected = signals.terms.protected
        self.previous_command = signals.u
        if self._in_layer:
            self.layer_filtered = signals.S_filtered
        if self._widening:  # the innovation of the sample of t_k against the estimate carried to t_k
            decay = math.exp(-dt / INNOVATION_TIME)
            self.innovation = tuple(
                e if d is None or d.z is None else decay * e + (1.0 - decay) * abs(y[n - 1] - d.z[0])
                for d, n, y, e in zip(self.differentiators, self._measured, signals.terms.samples, self.innovation))
        for d, n, y in zip(self.differentiators, self._measured, signals.terms.samples):  # the samples of t_k
            if d is not None:
                d.step(y[n - 1], dt)
        if self._filtering:
            self.filtered = self._filter_step(signals.terms.samples, dt)
        p = self.params
        if self._integrating and not signals.limited:  # the integral runs in the dead zone too, not when limited
            self.integral = tuple(i + dt * s for i, s in zip(self.integral, signals.terms.S))
        Phi, self.last_step = self.Phi, dt  # this step's boundary layer; the next step's fits dt
        self._fit_boundary_layer()
        if signals.S_norm <= Phi or signals.limited or not adapt:
            return  # dead zone, or a command the actuators' limits changed: frozen (section 10)
        terms, sign, g_f, g_mu = signals.law_terms, signals.sign, signals.g_f, signals.g_mu
        f_factors = tuple(f_weight_factor(k, s) for k, s in zip(self._k_f, signals.S))
        G_f, G_mu = dot(g_f, g_f), dot(g_mu, g_mu)
        f_drift = tuple(c * G_f for c in f_factors)  # d f^a_i / dt
        f0, mu0 = signals.f_a, signals.mu_a

        def rate(t, s):  # ds/dt at time t into the step, s accumulated along g_mu
            f_a = tuple(f + t * d for f, d in zip(f0, f_drift))
            mu_a = mu0 + s * G_mu
            u_bar, _ = self._effort(terms, f_a, mu_a, sign)
            return mu_weight_factor(p.k_mu, signals.S_norm, u_bar, rho_switch(mu_a, p.b, p.delta_mu, p.Delta),
                                    p.sigma_mu)

        half = 0.5 * dt
        k1 = mu_weight_factor(p.k_mu, signals.S_norm, signals.u_bar, signals.rho, p.sigma_mu)  # rate(0, 0)
        k2 = rate(half, half * k1)
        k3 = rate(half, half * k2)
        k4 = rate(dt, dt * k3)
        s = dt / 6.0 * (k1 + 2.0 * (k2 + k3) + k4)
        self.theta_f = tuple(tuple(w + dt * c * g for w, g in zip(row, g_f)) for row, c in zip(self.theta_f, f_factors))
        self.theta_mu = tuple(w + s * g for w, g in zip(self.theta_mu, g_mu))

    def _filter_step(self, samples, dt):
        """Per filtered output and order i < n = max(1, r - 1): y^_i(k+1) = y^_i(k) + sum_(j=1)^(r-1-i)
        dt^j/j! y^(i+j)(k) + kappa dt (y^(i)(k) - y^_i(k)) (y^ starts at the first sample): the supplied higher
        derivatives carry each y^_i over the step, so an exact signal passes with no lag, and the measured
        y^(i) only corrects y^_i's drift, its noise through kappa / (s + kappa); the highest supplied
        derivative, y^(r-1), is taken as it is (docs/derivation.md, section 12)."""
        previous = self.filtered or tuple(tuple(y[:orders_below_highest(len(y))]) for y in samples)
        if self._taylor[0] != dt:
            self._taylor = (dt, tuple(dt ** j / math.factorial(j) for j in range(max(self.params.relative_degrees))))
        powers = self._taylor[1]
        stepped = []
        for y, y_hat, kappa in zip(samples, previous, self.params.output_filter):
            if not kappa:
                stepped.append(tuple(y[:len(y_hat)]))
                continue
            stepped.append(tuple(
                y_hat[i] + fsum([powers[j] * y[i + j] for j in range(1, len(y) - i)])
                + kappa * dt * (y[i] - y_hat[i]) for i in range(len(y_hat))))
        return tuple(stepped)

    # -- state ------------------------------------------------------------
    def set_weights(self, theta_f, theta_mu):
        """Set the weights from any nested sequences of numbers (m x N_f and N_mu)."""
        self.theta_f = tuple(tuple(float(w) for w in row) for row in theta_f)
        self.theta_mu = tuple(float(w) for w in theta_mu)
        if len(self.theta_f) != self.params.outputs or any(len(r) != self.f_basis.size for r in self.theta_f) \
                or len(self.theta_mu) != self.mu_basis.size:
            raise ValueError(f"weights must be {self.params.outputs} x {self.f_basis.size} and {self.mu_basis.size}")

    def get_state(self):
        """The whole internal state as plain, JSON-ready data."""
        return {"theta_f": [list(row) for row in self.theta_f], "theta_mu": list(self.theta_mu),
                "hysteresis": self.hysteresis.value, "centre": list(self.network_centre),
                "previous_command": None if self.previous_command is None else list(self.previous_command),
                "last_step": self.last_step, "integral": list(self.integral),
                "differentiators": [None if d is None or d.z is None else list(d.z) for d in self.differentiators],
                "innovation": list(self.innovation),
                "filtered": None if self.filtered is None else [list(y) for y in self.filtered],
                "elapsed": self.elapsed,
                "blend": None if self.blend is None else [list(c) for c in self.blend],
                "previous_excess": self.previous_excess, "previous_protected": self.previous_protected,
                "layer_filtered": None if self.layer_filtered is None else list(self.layer_filtered)}

    def set_state(self, state):
        self._centre(state["centre"])
        self.set_weights(state["theta_f"], state["theta_mu"])
        self.hysteresis.value = int(state["hysteresis"])
        previous = state["previous_command"]
        self.previous_command = None if previous is None else tuple(previous)
        self.last_step = state["last_step"]
        self.integral = tuple(float(i) for i in state["integral"])
        for d, z in zip(self.differentiators, state["differentiators"]):
            if d is not None:
                d.z = None if z is None else tuple(float(x) for x in z)
        self.innovation = tuple(float(e) for e in state["innovation"])
        self._fit_boundary_layer()
        filtered = state["filtered"]
        self.filtered = None if filtered is None else tuple(tuple(float(y) for y in f) for f in filtered)
        self.elapsed = float(state["elapsed"])
        blend = state["blend"]
        self.blend = None if blend is None else tuple(tuple(float(x) for x in c) for c in blend)
        excess = state["previous_excess"]
        self.previous_excess = None if excess is None else float(excess)
        self.previous_protected = float(state["previous_protected"])
        filtered = state["layer_filtered"]
        self.layer_filtered = None if filtered is None else tuple(float(s) for s in filtered)
