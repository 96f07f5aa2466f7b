"""Tracking errors, sliding surfaces and the known term v, eqs. (2.2)-(2.5).

For output i with relative degree r and bandwidth lambda:

    S_i = (d/dt + lambda)^(r-1) e_i = sum_k C(r-1, k) lambda^k e_i^(r-1-k)
    dS_i/dt = f_i(x) + sum_j b_ij(x) u_j + v_i
    v_i = -y_d^(r) + sum_{k=1}^{r-1} C(r-1, k) lambda^k e_i^(r-k)

(the binomial coefficients of (s + lambda)^(r-1), leading term removed in v).

The optional integral term (docs/derivation.md, section 11; k_I = 0 is the
paper's law) replaces S by sigma = S + k_I int S dt and v by v + k_I S, since
d sigma/dt = f + v + B u + k_I S.

The optional blend (section 15; blend_rate = 0 is the paper's law) takes the
surfaces on e - p, p the solution of (d/dt + a)^r p = 0 through the first
step's errors and their derivatives: the law of the reference y_d + p, which
starts at the vehicle's state (S(0) = 0) and blends into y_d.
"""
from functools import lru_cache
from math import comb, exp, factorial, perm
from operator import sub

from .reductions import dot


def tracking_errors(measured, reference):
    """e, e', ..., e^(r-1) of one output: ``measured`` holds y..y^(r-1), ``reference`` y_d..y_d^(r)."""
    return tuple(map(sub, measured, reference))  # map stops after measured's r entries


@lru_cache(maxsize=64)
def surface_weights(r, lam):
    """Weights w_k of e^(r-1-k) in S: C(r-1, k) lambda^k, k = 0..r-1 (computed once per (r, lambda))."""
    return tuple(comb(r - 1, k) * lam**k for k in range(r))


def sliding_surface(errors, lam):
    """S = (d/dt + lambda)^(r-1) e, from ``errors`` = (e, e', ..., e^(r-1))."""
    return dot(surface_weights(len(errors), lam), errors[::-1])  # errors[r-1-k] is e^(r-1-k)


def known_term(errors, reference_top, lam):
    """v = -y_d^(r) + sum_{k=1}^{r-1} C(r-1, k) lambda^k e^(r-k) (the part of dS/dt the controller knows)."""
    weights = surface_weights(len(errors), lam)[1:]  # k = 1..r-1 multiply e^(r-k) = errors[r-k]
    return -reference_top + dot(weights, errors[:0:-1])


def integral_surface(S, integral, k_I):
    """sigma_i = S_i + k_I,i int S_i dt, from ``integral`` = the integrals of S."""
    return tuple(s + k * i for s, i, k in zip(S, integral, k_I))


def integral_known_term(v, S, k_I):
    """v_i + k_I,i S_i: the known part of d sigma_i / dt."""
    return tuple(w + k * s for w, s, k in zip(v, S, k_I))


def blend_coefficients(initial, a):
    """c_0..c_(r-1) of the blend p(t) = exp(-a t) sum_j c_j t^j, the solution of (d/dt + a)^r p = 0 with
    p^(n)(0) = ``initial[n]`` (n = 0..r-1): p^(n)(0) = sum_(j<=n) C(n, j) (-a)^(n-j) j! c_j, solved in order."""
    c = []
    for n, value in enumerate(initial):
        known = sum(comb(n, j) * (-a) ** (n - j) * factorial(j) * c[j] for j in range(n))
        c.append((value - known) / factorial(n))
    return tuple(c)


def blend_derivatives(c, a, t):
    """(p, p', ..., p^(r)) at t >= 0 of the blend with coefficients ``c`` (r = len(c)): Leibniz's rule on
    exp(-a t) q(t), q^(j) = sum_k c_k k!/(k-j)! t^(k-j)."""
    r = len(c)
    q = [sum(c[k] * perm(k, j) * t ** (k - j) for k in range(j, r)) for j in range(r)]
    decay = exp(-a * t)
    return tuple(decay * sum(comb(n, j) * (-a) ** (n - j) * q[j] for j in range(min(n, r - 1) + 1))
                 for n in range(r + 1))


def dead_zone(x, limit):
    """x - clip(x, -limit, limit): 0 inside +-limit, the excess beyond it."""
    return x - min(limit, max(-limit, x))
