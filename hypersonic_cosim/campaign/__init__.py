"""Monte Carlo dispersion campaigns of an SSP system, through its FMUs, on Dask.

* :mod:`hypersonic_cosim.campaign.dispersions`: the dispersions file (TOML) and the draws of run i
  from ``SeedSequence(seed)``'s i-th child;
* :mod:`hypersonic_cosim.campaign.worker`: one run, a pure function of (system, run index, seed),
  on FMU instances a worker loads once and resets;
* :mod:`hypersonic_cosim.campaign.engine`: the runs on an embedded ``LocalCluster`` or an existing
  Dask cluster, faults recorded, interrupted campaigns resumed;
* :mod:`hypersonic_cosim.campaign.store`: the campaign folder (settings, Parquet parts, tables);
* :mod:`hypersonic_cosim.campaign.spec`: the system's spec.toml; :mod:`hypersonic_cosim.campaign.coupled_masses`: the
  metrics of a CoupledMasses run;
* :mod:`hypersonic_cosim.campaign.summary`: pass rate, Clopper-Pearson bound, percentiles, worst runs;
* :mod:`hypersonic_cosim.campaign.figure`: the envelope of the tracking errors and the histograms;
* :mod:`hypersonic_cosim.campaign.cli`: ``hypersonic-cosim montecarlo`` and ``run --from-campaign``.

What a run records, the function computing its metrics and the spec the summary and the figure state, in
their units, are the system's own: ``resources/spec.toml`` in its .ssp (:mod:`hypersonic_cosim.campaign.spec`;
HypersonicLoop's names ``hypersonic_cosim.closed_loop.metrics:of_campaign_run``, the report's definitions).
"""
__all__ = ["run_campaign"]


def __getattr__(name):
    """``run_campaign`` imported on first use (PEP 562): the command line's parser imports this package's
    ``cli`` without numpy, pyarrow, scipy or dask."""
    if name == "run_campaign":
        from .engine import run_campaign
        return run_campaign
    raise AttributeError(f"module {__name__!r} has no attribute {name!r}")
