"""Metrics hooks the campaign tests give their workers (importable in a worker process: tests/ is on its path)."""
import os

from hypersonic_cosim.closed_loop.metrics import of_campaign_run


def die_when_dV0_is_one(column, drawn):
    """The worker process dies on the runs drawn with plant.dV0 = 1 (a crash the campaign must survive)."""
    if drawn.get("plant.dV0") == 1.0:
        os._exit(3)
    return of_campaign_run(column, drawn)
