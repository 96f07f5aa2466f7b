"""Tracking errors, sliding surfaces and the known term v, eqs. (2.2)-(2.5).

For output i with relative degree r and bandwidth lambda:

    S_i = (d/dt + lambda)^(r-1) e_i = sum_k C(r-1, k) lambda^k e_i^(r-1-k)
    dS_i/dt = f_i(x) + sum_j b_ij(x) u_j + v_i
    v_i = -y_d^(r) + sum_{k=1}^{r-1} C(r-1, k) lambda^k e_i^(r-k)

(the binomial coefficients of (s + lambda)^(r-1), leading term removed in v).
"""
from math import comb

import numpy as np

from .reductions import dot


def tracking_errors(measured, reference):
    """e, e', ..., e^(r-1) of one output: ``measured`` holds y..y^(r-1), ``reference`` y_d..y_d^(r)."""
    r = len(measured)
    return np.asarray(measured, dtype=float) - np.asarray(reference[:r], dtype=float)


def surface_weights(r, lam):
    """Weights w_k of e^(r-1-k) in S: C(r-1, k) lambda^k, k = 0..r-1."""
    return np.array([comb(r - 1, k) * lam**k for k in range(r)])


def sliding_surface(errors, lam):
    """S = (d/dt + lambda)^(r-1) e, from ``errors`` = (e, e', ..., e^(r-1))."""
    r = len(errors)
    # errors[r-1-k] is e^(r-1-k)
    return dot(surface_weights(r, lam), errors[::-1])


def known_term(errors, reference_top, lam):
    """v = -y_d^(r) + sum_{k=1}^{r-1} C(r-1, k) lambda^k e^(r-k) (the part of dS/dt the controller knows)."""
    r = len(errors)
    weights = surface_weights(r, lam)[1:]  # k = 1..r-1 multiply e^(r-k) = errors[r-k]
    return -reference_top + dot(weights, errors[:0:-1])
