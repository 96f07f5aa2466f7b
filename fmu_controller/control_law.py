"""The control law (4.1)/(4.4)-(4.5) and the known-model law (2.8)/(2.10).

    u     = u_bar S_1                                                     (4.4)
    u_bar = -[S_e^T (f^a + v) + k_PD ||S|| + sigma_v ||v|| + sigma_f ||f^a||] / mu^c   (4.5)
    mu^c  = mu^a + delta_mu sgn_h(mu^a),   |mu^c| >= delta_mu / 2 > 0

With the option of section 17 a linear feedback on S, u - diag(k_lin) S / b, joins it; with the option of
section 18 a linear feedback inside the boundary layer alone, u - diag(k_layer) k_PD (1 - ||S|| / Phi) S~ / mu^c.

Four constituents: the switching law delta_mu sgn_h(mu^a) in the denominator,
the PD term k_PD S, the time-varying sliding terms sigma_v ||v|| S_1 and
sigma_f ||f^a|| S_1, and the estimators f^a, mu^a.
"""
from .reductions import dot, norm, quadratic_form
from .switching import sliding_unit_vector


def compensated_gain(mu_a, delta_mu, sign):
    """mu^c = mu^a + delta_mu sgn_h(mu^a), with ``sign`` the hysteresis sign of mu^a."""
    return mu_a + delta_mu * sign


def control_effort(S_e, S_norm, f_a, v, v_norm, mu_c, k_pd, sigma_v, sigma_f):
    """u_bar of (4.5) for the direction ``S_e`` and size ``S_norm`` of S, the estimate ``f_a``, the known
    term ``v`` (of norm ``v_norm``) and the gain ``mu_c``."""
    drift = tuple(f + w for f, w in zip(f_a, v))
    numerator = dot(S_e, drift) + k_pd * S_norm + sigma_v * v_norm + sigma_f * norm(f_a)
    return -numerator / mu_c


def control(u_bar, S, Phi, S_norm=None):
    """u = u_bar S_1 (4.4): the total effort apportioned along the direction of S."""
    return tuple(u_bar * s for s in sliding_unit_vector(S, Phi, S_norm))


def linear_feedback(u, S, k_lin, b):
    """u_i - k_lin,i S_i / b (docs/derivation.md, section 17): a feedback on S linear inside the boundary layer,
    where the paper's PD term k_PD ||S|| S / Phi falls with ||S||^2; b, Assumption 1's lower bound of mu,
    makes k_lin,i the least rate it adds to S_i."""
    return tuple(w - k * s / b for w, k, s in zip(u, k_lin, S))


def layer_feedback(u, S_filtered, S_norm, Phi, k_layer, k_pd, mu_c):
    """u_i - k_layer,i k_PD (1 - ||S|| / Phi) S~_i / mu^c inside the boundary layer, u outside it
    (docs/derivation.md, section 18): the paper's PD term is k_PD ||S|| S / (Phi mu^c) there, quadratic in S;
    this one is linear in the filtered surfaces S~ at small S and falls to 0 at the layer's edge, so that outside
    the layer the law is the paper's."""
    if S_norm >= Phi:
        return u
    weight = k_pd * (1.0 - S_norm / Phi) / mu_c
    return tuple(w - k * weight * s for w, k, s in zip(u, k_layer, S_filtered))


def known_model_control(S, f, v, B, k_pd):
    """Law (2.8)/(2.10) with the true f and B: u = -[S^T (f + v) + k_PD ||S||^2] / (S^T B S) S.

    It needs S^T B S != 0; Assumption 1 gives S^T B S = mu ||S||^2 >= b ||S||^2. At S = 0 it is 0.
    """
    quadratic = quadratic_form(S, B)
    if quadratic == 0.0:
        return (0.0,) * len(S)
    gain = -(dot(S, tuple(a + b for a, b in zip(f, v))) + k_pd * dot(S, S)) / quadratic
    return tuple(gain * s for s in S)
