"""Adaptive laws with dead zone and the special sigma-modification, eqs. (4.6)-(4.8).

    ||S|| <= Phi:  all weights frozen (dead zone)                         (4.6)
    ||S|| >  Phi:  theta_f,i' = k_f,i S_i g_f(x)
                   theta_mu'  = k_mu ||S|| (u_bar + rho sigma_mu |u_bar|) g_mu(x)   (4.7)

Signs from the Lyapunov function (4.9), derived in docs/derivation.md: the
first law cancels -S^T (theta~_f^T g_f), the second -u_bar ||S|| theta~_mu^T g_mu;
the rho sigma_mu |u_bar| term is active only near mu^a = 0 and raises mu^a.
"""
import numpy as np

from .reductions import norm


def weight_rates(S, g_f, g_mu, u_bar, rho, k_f, k_mu, sigma_mu, Phi):
    """(theta_f', theta_mu'): shapes (m, N_f) and (N_mu,); zero inside the dead zone."""
    S_norm = norm(S)
    if S_norm <= Phi:
        return np.zeros((len(S), len(g_f))), np.zeros(len(g_mu))
    theta_f_rate = (np.asarray(k_f) * S)[:, None] * g_f[None, :]
    theta_mu_rate = k_mu * S_norm * (u_bar + rho * sigma_mu * abs(u_bar)) * g_mu
    return theta_f_rate, theta_mu_rate
