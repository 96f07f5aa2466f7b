"""The design procedure: the theorem's conditions and the sampled-loop rule applied to what is known of the plant
(docs/derivation.md, section 14).

* Assumption 1 on the gain the law sees, A = T^T B T (T the command transform; the identity without one):
  lambda_min((A + A^T)/2) > 0 over the workspace; b below it.
* mu^a is a network of x alone, while the gain along S, mu(x, S) = S_e^T A S_e, ranges over
  [lambda_min(x), lambda_max(x)] as S turns: its approximation error eps_mu is at least the spread
  max_x (lambda_max(x) - lambda_min(x)) / 2. With b > 2 (delta_mu + eps_mu) + Delta this bounds the
  conditioning the theorem covers (about lambda_max < 2 lambda_min): a command transform T = B0^(-1/2), B0 a
  nominal gain, brings A there where B stays within that factor of B0 (:func:`propose_transform`).
* Inside the boundary layer the sampled loop is S_{k+1} = S_k + h (f + v) - h kappa A S_{k-d}, kappa =
  N / (mu^c Phi), N the law's numerator, d = 0 (Gauss-Seidel) or 1 (Jacobi: a step of delay). It is stable
  when h kappa lambda lies inside the stability region of z^(d+1) - z^d + h kappa lambda for every eigenvalue
  lambda of A: with N at most N_max and mu^c at least b - Delta, Phi >= MARGIN h N_max / ((b - Delta) q*),
  q* the smallest of the largest stable h kappa over the eigenvalues.
"""
import math
from dataclasses import dataclass

import numpy as np

ORDERS = ("gauss-seidel", "jacobi")
#: the step rule's safety factor: the loop gain inside the layer at most 1/MARGIN of the stability limit
MARGIN = 2.0
#: largest lambda_i h: the surfaces stay a continuous-time design sampled at 20 or more steps a time constant
BANDWIDTH_PER_STEP = 0.05
#: b proposed at this fraction of the smallest eigenvalue of the symmetric part (Assumption 1 with a margin)
B_FRACTION = 0.9
#: eps_mu proposed at this multiple of the spread (the spread is its lower bound)
EPS_FACTOR = 1.1
#: with no spread (a scalar gain), eps_mu proposed at this fraction of lambda_min: the network's own error
EPS_FLOOR = 0.02


def largest_stable_gain(eigenvalues, delay):
    """Per eigenvalue lambda of A (Re lambda > 0), the largest q = h kappa for which S_{k+1} = S_k - q lambda
    S_{k-delay} is stable: 2 Re lambda / |lambda|^2 for delay 0; for delay 1 the roots of z^2 - z + q lambda,
    by bisection below 1 / |lambda| (|q lambda| < 1 is necessary: the product of the roots)."""
    lam = np.asarray(eigenvalues, dtype=complex)
    if delay == 0:
        return 2.0 * lam.real / np.abs(lam) ** 2
    low, high = np.zeros(lam.shape), 1.0 / np.abs(lam)
    for _ in range(60):
        mid = 0.5 * (low + high)
        root = np.sqrt(1.0 - 4.0 * mid * lam + 0j)
        stable = np.maximum(np.abs(1.0 + root), np.abs(1.0 - root)) / 2.0 < 1.0
        low, high = np.where(stable, mid, low), np.where(stable, high, mid)
    return low


def _round_up(value, digits=2):
    """``value`` rounded up to ``digits`` significant digits (a proposal on the safe side)."""
    if value <= 0:
        return value
    scale = 10.0 ** (math.floor(math.log10(value)) - digits + 1)
    return math.ceil(value / scale - 1e-9) * scale


def _round_down(value, digits=2):
    scale = 10.0 ** (math.floor(math.log10(value)) - digits + 1)
    return math.floor(value / scale + 1e-9) * scale


@dataclass(frozen=True)
class Finding:
    """One constant: what the procedure proposes, what the description has, the verdict and its reason."""

    key: str
    proposed: object
    current: object
    verdict: str     #: "ok", "warning" (the step rule, sufficient only) or "breaks" (a condition of the theorem)
    reason: str


@dataclass(frozen=True)
class Design:
    findings: tuple
    proposal: dict          #: the proposed [design] values, by key
    largest_step: dict      #: per order, the largest step the description's own constants allow [s]
    knowledge: object

    @property
    def breaks(self):
        return any(f.verdict == "breaks" for f in self.findings)


def _effort_bound(knowledge, reference_bound, design):
    """N_max: the law's numerator S_e^T (f^a + v) + k_PD ||S|| + sigma_v ||v|| + sigma_f ||f^a|| inside the layer,
    with f^a near f, v near -y_d^(r) (the errors small) and ||S|| <= Phi; all as the law sees them, mixed by
    T^T (the knowledge's drift already is)."""
    T = design.get("command_transform")
    F, Y = np.array(knowledge.drift_bound), np.array(reference_bound)
    if T is not None:
        Y = np.abs(np.asarray(T, dtype=float).T) @ Y
    return float(np.linalg.norm(F + Y) + design["sigma_v"] * np.linalg.norm(Y) + design["sigma_f"] * np.linalg.norm(F)
                 + design["k_pd"] * design["Phi"])


def step_gain(knowledge, order):
    """q*: the smallest, over A's eigenvalues, of the largest stable h kappa for ``order``."""
    return float(np.min(largest_stable_gain(knowledge.eigenvalues, ORDERS.index(order))))


def largest_step(Phi, b, Delta, effort, gain):
    """The largest communication step [s] the step rule allows a layer ``Phi``."""
    return Phi * (b - Delta) * gain / (MARGIN * effort)


def design(description, knowledge, step, order, reference_bound, tolerance=None):
    """The :class:`Design` of ``description`` (a ControllerDescription) for a host step ``step`` [s] in
    ``order``, from ``knowledge`` (PlantKnowledge), the references' bounds sup |y_d,i^(r_i)| and, optionally,
    the wanted bound of each |e_i| after the transient (``tolerance``, units of y_i)."""
    current = description.design
    findings = []

    def finding(key, proposed, verdict, reason):
        findings.append(Finding(key, proposed, current.get(key), verdict, reason))

    k = knowledge
    if not k.sym_eig_min > 0:
        finding("b", None, "breaks", f"lambda_min((A + A^T)/2) = {k.sym_eig_min:.4g} <= 0 somewhere in the workspace "
                                     f"({k.source}): Assumption 1 fails; no constant makes the theorem apply")
        return Design(tuple(findings), {}, {}, k)
    b = _round_down(B_FRACTION * k.sym_eig_min)
    eps_mu = _round_up(EPS_FACTOR * k.spread) if k.spread > 0 else _round_up(EPS_FLOOR * k.sym_eig_min)
    room = b - 2.0 * eps_mu
    gap = f"lambda in [{k.sym_eig_min:.4g}, {k.sym_eig_max:.4g}], sigma_max {k.sigma_max:.4g} ({k.source})"
    if room <= 0:
        finding("eps_mu", eps_mu, "breaks",
                f"mu^a is a network of x only, while the gain along S ranges over [lambda_min(x), lambda_max(x)] "
                f"as S turns: eps_mu >= the spread {k.spread:.4g}, and b > 2 (delta_mu + eps_mu) + Delta cannot "
                f"hold with b <= lambda_min = {k.sym_eig_min:.4g} ({gap}; condition number {k.condition:.3g}): "
                f"give [design].command_transform, a nominal B^-1, so that the gain the law sees is near the "
                f"identity")
        return Design(tuple(findings), {}, {}, k)
    delta_mu = Delta = _round_down(room / 4.0)
    mu_initial = float(f"{(k.sym_eig_min + k.sym_eig_max) / 2:.3g}")
    proposal = dict(b=b, eps_mu=eps_mu, delta_mu=delta_mu, Delta=Delta, mu_initial=mu_initial)
    saer = (delta_mu + eps_mu) / b
    for key, value, why in (
            ("b", b, f"{B_FRACTION} x lambda_min((A + A^T)/2) = {k.sym_eig_min:.4g} (Assumption 1: b at most it)"),
            ("eps_mu", eps_mu, f"{EPS_FACTOR} x the spread {k.spread:.4g} of the gain over the directions of S "
                               f"(mu^a cannot follow S's direction)"),
            ("delta_mu", delta_mu, f"a quarter of b - 2 eps_mu = {room:.4g}: b > 2 (delta_mu + eps_mu) + Delta, "
                                   f"SAER = {saer:.3g} < 1/2"),
            ("Delta", Delta, "as delta_mu"),
            ("mu_initial", mu_initial, f"the middle of the gain's range [{k.sym_eig_min:.4g}, {k.sym_eig_max:.4g}]")):
        finding(key, value, "ok", why)
    _check_current(current, k, findings)

    gain = step_gain(k, order)
    sized = {**current, **proposal}
    effort = _effort_bound(k, reference_bound, sized)
    Phi = _round_up(MARGIN * step * effort / ((b - Delta) * gain))
    proposal["Phi"] = Phi
    finding("Phi", Phi, "ok", f"the step rule for {step * 1e3:g} ms {order}: Phi >= {MARGIN:g} h N_max / "
                              f"((b - Delta) q*), N_max = {effort:.4g} (the law's numerator: f, the references' "
                              f"top derivatives), q* = {gain:.4g} (A's eigenvalues)")
    transform = current.get("command_transform")
    # the layer bounds the law's surfaces T^T S: the plant's S_i by ||T^-1|| Phi
    reach = 1.0 if transform is None else float(np.linalg.norm(np.linalg.inv(np.asarray(transform, float)), 2))
    lambdas = _bandwidths(description, reach * Phi, "Phi" if transform is None else "||T^-1|| Phi", step, tolerance,
                          findings, current)
    proposal["lambda"] = lambdas
    proposal.update(_grid(description, k, eps_mu))
    steps = {}
    if all(key in current for key in ("Phi", "b", "Delta")):
        own_effort = _effort_bound(k, reference_bound, current)
        steps = {o: largest_step(current["Phi"], current["b"], current["Delta"], own_effort, step_gain(k, o))
                 for o in ORDERS}
        if current["b"] - current["Delta"] <= 0 or steps[order] < step:
            allowed = steps[order]
            # a warning, not a refusal: the rule is sufficient, with N_max the workspace's worst case
            findings.append(Finding("Phi", Phi, current["Phi"], "warning",
                                    f"the description's Phi = {current['Phi']:.4g}, with its b - Delta = "
                                    f"{current['b'] - current['Delta']:.4g}, meets the step rule up to "
                                    f"{allowed * 1e3:.3g} ms {order}: at {step * 1e3:g} ms the commands may "
                                    f"alternate step to step (period-2 chatter) where the numerator nears "
                                    f"N_max; with the proposed b and Delta, Phi >= {Phi:.4g}"))
    return Design(tuple(findings), proposal, steps, k)


def _check_current(current, k, findings):
    """The description's own b, eps_mu and mu_initial against the plant's bounds."""
    if "b" in current and current["b"] > k.sym_eig_min:
        findings.append(Finding("b", None, current["b"], "breaks",
                                f"b = {current['b']:.4g} exceeds lambda_min((A + A^T)/2) = {k.sym_eig_min:.4g} "
                                f"({k.source}): Assumption 1 is not met with this b"))
    if "eps_mu" in current and current["eps_mu"] < k.spread:
        findings.append(Finding("eps_mu", None, current["eps_mu"], "breaks",
                                f"eps_mu = {current['eps_mu']:.4g} is below the spread {k.spread:.4g} of the gain "
                                f"over the directions of S: no mu^a(x) is that close to mu(x, S)"))
    if "mu_initial" in current and not k.sym_eig_min <= current["mu_initial"] <= k.sym_eig_max:
        findings.append(Finding("mu_initial", None, current["mu_initial"], "warning",
                                f"mu_initial = {current['mu_initial']:.4g} is outside the gain's range "
                                f"[{k.sym_eig_min:.4g}, {k.sym_eig_max:.4g}]: mu^a starts far from every value "
                                f"it can take"))


def _bandwidths(description, Phi, layer, step, tolerance, findings, current):
    """lambda_i: from the wanted |e_i| bound (residual set Phi / lambda_i^(r_i - 1), Phi the bound of every
    |S_i| in the layer), else the description's; each checked against the step (lambda_i h <= BANDWIDTH_PER_STEP)."""
    lambdas = []
    for i, output in enumerate(description.outputs):
        r = output.relative_degree
        own = current["lambda"][i] if "lambda" in current else None
        if tolerance is None or r == 1:
            value = own
            if tolerance is not None and Phi > tolerance[i]:
                findings.append(Finding(f"lambda[{i}]", value, own, "breaks",
                                        f"{output.name} has relative degree 1: its residual set is Phi = {Phi:.4g} "
                                        f"itself, above the tolerance {tolerance[i]:.4g} [{output.unit}]: a "
                                        f"smaller step lowers Phi"))
        else:  # the tolerance bounds lambda from below; a faster surface of the description's is kept
            value = max(_round_up((Phi / tolerance[i]) ** (1.0 / (r - 1))), own or 0.0)
        lambdas.append(value)
        if value is None:
            continue
        residual = Phi / value ** (r - 1)
        verdict = "ok" if value * step <= BANDWIDTH_PER_STEP else "warning"
        findings.append(Finding(f"lambda[{i}]", value, own, verdict,
                                f"residual set |e_{output.name}| <= {layer} / lambda^{r - 1} = {residual:.4g} "
                                f"[{output.unit}]; lambda h = {value * step:.3g}"
                                + ("" if verdict == "ok" else f" > {BANDWIDTH_PER_STEP}: the surface is no longer "
                                                              f"a sampled continuous-time design (a smaller step, "
                                                              f"or a looser tolerance)")))
    return lambdas


def _grid(description, k, eps_mu):
    """f_nodes and mu_nodes per network input: three points along an input that f (or the gain's middle by
    more than eps_mu) varies along, sampled; one otherwise. Stated bounds give no variation: kept."""
    if not k.f_variation:
        return {}
    return {"f_nodes": [3 if v > 0.1 else 1 for v in k.f_variation],
            "mu_nodes": [3 if v > eps_mu else 1 for v in k.mu_variation]}


def propose_transform(nominal_gain):
    """T = B0s^(-1/2) for a nominal gain B0 (B at the workspace's centre), B0s its symmetric part: the gain the
    law sees, T^T B T, is then the identity at the centre. None where B0s is not positive definite."""
    B0 = np.asarray(nominal_gain, dtype=float)
    values, vectors = np.linalg.eigh((B0 + B0.T) / 2)
    if not values[0] > 0:
        return None
    T = vectors @ np.diag(values ** -0.5) @ vectors.T
    return [[float(f"{x:.4g}") for x in row] for row in T]
