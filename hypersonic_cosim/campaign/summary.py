"""A campaign's verdict: the pass rate with its confidence bound, the metrics' percentiles, the worst runs.

The pass rate is k / n over the runs made (a run passes when it reaches its stop
time meeting the spec); its one-sided 95 % lower confidence bound is
Clopper-Pearson's, the exact binomial bound: the p below which k or more passes
in n would have probability under 5 %. The metrics, their units and the spec
stated come from the system's spec (:mod:`hypersonic_cosim.campaign.spec`).
"""
import math

PERCENTILES = (50, 95, 99)
#: the runs table's own columns, not metrics (a table judged without a spec reports every other number)
BOOKKEEPING = {"index", "seed", "passed", "failure", "crashed", "seconds", "setup_seconds"}


def clopper_pearson_lower(passed, runs, confidence=0.95):
    """One-sided lower confidence bound of a binomial proportion (0 when nothing passed)."""
    if passed == 0:
        return 0.0
    # scipy.stats.beta.ppf's quantile (equal bit for bit for every 1 <= passed <= runs <= 200, and for runs of
    # 500, 1000, 2000 and 10,000), from scipy.special: scipy.stats costs ~2 s more of CPU to import, serial
    # time at a campaign's end
    from scipy.special import betaincinv
    return float(betaincinv(passed, runs - passed + 1, 1 - confidence))


def _numeric_columns(data):
    return [name for name, values in data.items() if name not in BOOKKEEPING and not name.startswith("drawn.")
            and any(isinstance(v, float) for v in values)]


def verdict(runs, spec=None):
    """{name: value} of the campaign from its runs table (a pyarrow Table), its metrics those of ``spec``
    (a :class:`~hypersonic_cosim.campaign.spec.Spec`; None: every numeric column)."""
    import numpy as np
    data = runs.to_pydict()
    n = len(data["index"])
    passed = sum(bool(p) for p in data["passed"])
    failed = [(i, r) for i, r, c in zip(data["index"], data["failure"], data["crashed"]) if r and not c]
    crashed = [(i, r) for i, r, c in zip(data["index"], data["failure"], data["crashed"]) if c]
    names = [m.name for m in spec.metrics] if spec else _numeric_columns(data)
    percentiles = {}
    for name in names:
        values = np.array([v for v in data.get(name, []) if v is not None], float)
        values = values[np.isfinite(values)]
        if values.size:
            percentiles[name] = [float(np.percentile(values, q)) for q in PERCENTILES] + [float(values.max())]
    judged = [m.name for m in spec.limited] if spec else names
    return {"runs": n, "passed": passed, "rate": passed / n if n else math.nan,
            "lower_bound": clopper_pearson_lower(passed, n), "failed": failed, "crashed": crashed,
            "percentiles": percentiles, "worst": _worst(data, judged)}


def _worst(data, names, count=5):
    """The runs with the largest values of the spec's metrics ``names``, by index."""
    worst = {}
    for name in names:
        values = [(v, i) for v, i in zip(data.get(name, []), data["index"]) if v is not None and math.isfinite(v)]
        worst[name] = [(i, v) for v, i in sorted(values, reverse=True)[:count]]
    return worst


def markdown(result, settings, spec):
    r = result
    units = {m.name: m.unit for m in spec.metrics}
    lines = [f"# Campaign: {settings['runs']} runs of {settings['system']}, seed {settings['seed']}", "",
             f"- passed (spec met: {spec.sentence()}): **{r['passed']} of {r['runs']} = {100 * r['rate']:.2f} %**",
             f"- one-sided 95 % lower confidence bound (Clopper-Pearson): **{100 * r['lower_bound']:.2f} %**",
             f"- failed (an FMU refused a step): {len(r['failed'])}; crashed (a worker died twice): "
             f"{len(r['crashed'])}", "",
             "| metric | p50 | p95 | p99 | max |", "|---|---|---|---|---|"]
    for name, values in r["percentiles"].items():
        lines.append(f"| {name} [{units[name]}] | " + " | ".join(f"{v:.4g}" for v in values) + " |")
    lines += ["", "Worst runs (index: value):", ""]
    for name, runs in r["worst"].items():
        lines.append(f"- {name}: " + ", ".join(f"{i}: {v:.4g}" for i, v in runs))
    if r["failed"] or r["crashed"]:
        lines += ["", "Runs that did not finish:", ""]
        lines += [f"- run {i}: {reason}" for i, reason in r["failed"] + r["crashed"]]
    lines += ["", "Reproduce one run alone: `hypersonic-cosim run SYSTEM --from-campaign FOLDER --run INDEX`"]
    return "\n".join(lines) + "\n"
