"""What the design knows of the plant over the workspace: the conditioning of the gain the law sees,
A = T^T B T (T the description's command transform, the identity without one: the law mixes its surfaces by
T^T and its commands by T), and the size of the drift it sees, T^T f.

Either stated in the description's ``[plant]`` table (bounds) or sampled from a Python function the user
names, ``function = "module:name"``, which takes the network inputs x (in the description's order and units)
and returns ``(f, B)``: the drift (m values, in units of y_i^(r_i)) and the gain matrix (m x m, y_i^(r_i) per
unit of u_j) there. The workspace is the box the networks normalise: each network input's centre +- half_width.
"""
import importlib
import sys
from dataclasses import dataclass
from pathlib import Path

import numpy as np

#: points drawn in the workspace box when sampling (besides its centre)
DEFAULT_SAMPLES = 400
#: the seed of the draw: the same report in every run
SEED = 1
#: of the drawn points, those the inputs' sensitivities are measured at (each costs a call per input)
SENSITIVITY_POINTS = 50


class KnowledgeError(ValueError):
    """The [plant] table or the function it names cannot give what the design needs (names the key)."""


@dataclass(frozen=True)
class PlantKnowledge:
    """The bounds the design procedure works from, over the workspace."""

    sym_eig_min: float       #: min of lambda_min((A + A^T)/2) [units of mu]
    sym_eig_max: float       #: max of lambda_max((A + A^T)/2)
    sigma_max: float         #: max of A's largest singular value
    spread: float            #: max over x of (lambda_max(x) - lambda_min(x)) / 2: what no mu^a(x) can follow
    drift_bound: tuple       #: per channel, sup |f_i| [units of y_i^(r_i)]
    eigenvalues: tuple       #: eigenvalues of A (complex) the step rule is checked on
    source: str              #: where the numbers come from, for the report
    f_variation: tuple = ()  #: per network input, what it changes of T^T f / sup ||T^T f|| (sampled)
    mu_variation: tuple = ()  #: per network input, what it changes of the gain's middle [units of mu] (sampled)
    nominal_gain: tuple = ()  #: B at the workspace's centre (sampled), for a proposed transform

    @property
    def condition(self):
        """sigma_max / lambda_min of the symmetric part: the width of the range of gains the law meets."""
        return self.sigma_max / self.sym_eig_min


def _number(table, key, where, positive=True):
    value = table[key]
    if isinstance(value, bool) or not isinstance(value, (int, float)) or not np.isfinite(value) \
            or (positive and not value > 0):
        raise KnowledgeError(f"{where}.{key}: {value!r} must be a finite number{' > 0' if positive else ''}")
    return float(value)


def per_channel(table, key, m):
    """The [plant] table's ``key``: a list of m finite numbers, one per output."""
    values = table[key]
    if not isinstance(values, list) or len(values) != m:
        raise KnowledgeError(f"[plant].{key}: must be a list of {m} numbers, one per output")
    return tuple(_number({key: v}, key, "[plant]", positive=False) for v in values)


def _boundary(low, high):
    """Eigenvalues standing for every lambda with Re lambda >= low and |lambda| <= high (stated bounds only):
    the region's boundary, where the step rule is tightest."""
    arc = high * np.exp(1j * np.linspace(-np.arccos(min(1.0, low / high)), np.arccos(min(1.0, low / high)), 41))
    side = low + 1j * np.linspace(-1.0, 1.0, 41) * np.sqrt(max(0.0, high**2 - low**2))
    return tuple(arc) + tuple(side) + tuple(np.linspace(low, high, 21) + 0j)


def stated(table, m, transform):
    """PlantKnowledge from the bounds of a [plant] table (of the gain the law sees, T^T B T if a transform is
    given, and of the drift it sees, T^T f: the user's own analysis)."""
    where = "[plant]"
    low, high = _number(table, "sym_eig_min", where), _number(table, "sym_eig_max", where)
    if not low <= high:
        raise KnowledgeError(f"{where}.sym_eig_max: {high!r} is below sym_eig_min = {low!r}")
    sigma = _number(table, "sigma_max", where) if "sigma_max" in table else high
    if sigma < high:
        raise KnowledgeError(f"{where}.sigma_max: {sigma!r} is below sym_eig_max = {high!r} (it bounds it)")
    spread = _number(table, "spread", where, positive=False) if "spread" in table else (high - low) / 2
    source = "stated in [plant]" + (" (of T^T B T)" if transform is not None else "")
    return PlantKnowledge(low, high, sigma, spread, per_channel(table, "drift_bound", m),
                          _boundary(low, sigma), source)


def _function(name, folder):
    module_name, _, attribute = name.partition(":")
    if not module_name or not attribute:
        raise KnowledgeError(f"[plant].function: {name!r} must be 'module:function'")
    sys.path.insert(0, str(folder))
    try:
        module = importlib.import_module(module_name)
    except ImportError as error:
        raise KnowledgeError(f"[plant].function: module {module_name!r} cannot be imported from {folder} or the "
                             f"path: {error}") from None
    finally:
        sys.path.remove(str(folder))
    try:
        return getattr(module, attribute)
    except AttributeError:
        raise KnowledgeError(f"[plant].function: module {module_name!r} has no {attribute!r}") from None


def _evaluate(function, x, m, name):
    try:
        f, B = function(tuple(float(v) for v in x))
    except Exception as error:  # the user's code: its failure is reported with where it was called
        raise KnowledgeError(f"[plant].function {name} at x = {tuple(np.round(x, 6))}: "
                             f"{type(error).__name__}: {error}") from None
    f, B = np.asarray(f, dtype=float), np.asarray(B, dtype=float)
    if f.shape != (m,) or B.shape != (m, m) or not (np.all(np.isfinite(f)) and np.all(np.isfinite(B))):
        raise KnowledgeError(f"[plant].function {name} at x = {tuple(np.round(x, 6))}: must return (f, B) of "
                             f"{m} and {m} x {m} finite numbers; got shapes {f.shape}, {B.shape}")
    return f, B


def _sensitivity(function, points, centre, name, m, T):
    """Per network input k, the largest change of T^T f and of the gain's middle over ``points`` when input k
    alone is put back to its centre: what each input does to them, interactions included."""
    f_change, mid_change = np.zeros(len(centre)), np.zeros(len(centre))
    for x in points:
        f, B = _evaluate(function, x, m, name)
        base_f, base_mid = T.T @ f, _middle(T.T @ B @ T)
        for k in range(len(centre)):
            moved = x.copy()
            moved[k] = centre[k]
            g, C = _evaluate(function, moved, m, name)
            f_change[k] = max(f_change[k], np.linalg.norm(T.T @ g - base_f))
            mid_change[k] = max(mid_change[k], abs(_middle(T.T @ C @ T) - base_mid))
    return f_change, mid_change


def _middle(A):
    low, high = np.linalg.eigvalsh((A + A.T) / 2)[[0, -1]]
    return (low + high) / 2


def sampled(table, centre, half_width, m, transform, folder):
    """PlantKnowledge from the function the [plant] table names, sampled over the workspace box."""
    name = table["function"]
    if not isinstance(name, str):
        raise KnowledgeError(f"[plant].function: {name!r} must be a string 'module:function'")
    function = _function(name, folder)
    count = int(_number(table, "samples", "[plant]")) if "samples" in table else DEFAULT_SAMPLES
    centre, half_width = np.asarray(centre, dtype=float), np.asarray(half_width, dtype=float)
    drawn = centre + half_width * np.random.default_rng(SEED).uniform(-1.0, 1.0, (count, len(centre)))
    T = np.eye(m) if transform is None else np.asarray(transform, dtype=float)
    # the law's surfaces are T^T S: it sees the drift T^T f and the gain T^T B T (congruent to B: Assumption 1
    # holds for it wherever it holds for B)
    lows, highs, sigmas, drifts, eigenvalues = [], [], [], [], []
    for x in [centre, *drawn]:
        f, B = _evaluate(function, x, m, name)
        A = T.T @ B @ T
        low, high = np.linalg.eigvalsh((A + A.T) / 2)[[0, -1]]
        lows.append(low)
        highs.append(high)
        sigmas.append(np.linalg.svd(A, compute_uv=False)[0])
        drifts.append(np.abs(T.T @ f))
        eigenvalues.extend(np.linalg.eigvals(A))
    lows, highs, drifts = np.array(lows), np.array(highs), np.array(drifts)
    spread = float(np.max(highs - lows) / 2)
    f_change, mid_change = _sensitivity(function, drawn[:SENSITIVITY_POINTS], centre, name, m, T)
    f_size = max(float(np.max(np.linalg.norm(drifts, axis=1))), 1e-300)
    _, nominal = _evaluate(function, centre, m, name)
    return PlantKnowledge(float(np.min(lows)), float(np.max(highs)), float(np.max(sigmas)), spread,
                          tuple(float(v) for v in drifts.max(axis=0)), tuple(eigenvalues),
                          f"sampled: {name} at {1 + count} points of the workspace box",
                          tuple(float(v) for v in f_change / f_size), tuple(float(v) for v in mid_change),
                          tuple(map(tuple, nominal)))


def plant_knowledge(table, description, folder):
    """The PlantKnowledge of a description's [plant] table: sampled if it names a function, else stated."""
    m = len(description.outputs)
    transform = description.design.get("command_transform")
    if "function" in table:
        return sampled(table, [n.centre for n in description.network_inputs],
                       [n.half_width for n in description.network_inputs], m, transform, Path(folder))
    missing = [k for k in ("sym_eig_min", "sym_eig_max", "drift_bound") if k not in table]
    if missing:
        raise KnowledgeError(f"[plant]: give function = 'module:function' (sampled), or the bounds "
                             f"{', '.join(missing)} (with sigma_max and spread if known)")
    return stated(table, m, transform)
