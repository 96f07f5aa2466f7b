"""One run of a campaign, as a worker process executes it: a pure function of (system, run index, seed).

A worker unpacks and instantiates the system's FMUs once and reuses them for
every run it is given (:meth:`hypersonic_cosim.master.CoSimulation.reset`: fmi2Reset, then the
run's parameters and initialization); a run whose FMU ended fatal gets fresh
instances. Reuse changes no bit of a run (a test compares a reset instance with
a fresh one). The loaded simulations are a cache of the worker process, keyed
by what defines them; nothing a run computes depends on which worker ran it
or on what it ran before.
"""
import time
from typing import NamedTuple

import numpy as np

from hypersonic_cosim.master import CoSimulation, CoSimulationError
from hypersonic_cosim.master.errors import one_line
from hypersonic_cosim.master.fmu import quiet_fmu_reasons
from hypersonic_cosim.master.results import MemoryRecorder

from .dispersions import draw


class Job(NamedTuple):
    """What defines one run."""

    system: str             #: path of the .ssp (or .ssd, or system folder)
    index: int              #: the run's number in the campaign
    seed: int               #: the campaign's seed
    dispersions: tuple      #: hypersonic_cosim.campaign.dispersions.Dispersion entries
    stop_time: float        #: [s]
    step_size: float        #: [s], or None: the SSD's
    algorithm: str
    trace_every: int        #: steps between trace samples
    metrics: str            #: "module:function" computing the run's metrics from its columns and drawn values
    recorded: tuple = None  #: the signals the run records (None: RECORDED); the system's spec.toml names them
    traced: dict = None     #: {trace: (signal, subtracted or None)} (None: TRACED)


class Outcome(NamedTuple):
    index: int
    drawn: dict             #: {variable: value}
    metrics: dict           #: {name: value}; empty when the run failed before it could be judged
    failure: str            #: "" for a run that reached its stop time, else the reason
    trace: dict             #: {"time": array, signal: array} sampled every trace_every steps
    seconds: float          #: wall time of the run [s]
    setup_seconds: float    #: of which resetting (or loading) the FMUs [s]


#: the signals a HypersonicLoop run records, and those its trace keeps (ssp/HypersonicLoop/resources/spec.toml)
RECORDED = ("plant.V", "plant.gamma", "plant.h", "plant.alpha", "plant.q", "plant.beta", "plant.beta_dot",
            "reference.V_d", "reference.h_d", "controller.beta_c", "controller.delta_e", "controller.limited")
TRACED = {"e_V": ("plant.V", "reference.V_d"), "e_h": ("plant.h", "reference.h_d"),
          "delta_e": ("controller.delta_e", None), "beta_c": ("controller.beta_c", None)}

_SIMULATIONS = {}   # the worker process's loaded systems: {(system, step, stop, algorithm): CoSimulation}


def _simulation(job, parameters):
    key = (job.system, job.step_size, job.stop_time, job.algorithm)
    sim = _SIMULATIONS.get(key)
    if sim is not None:
        try:
            sim.reset(parameters)
            return sim
        except CoSimulationError:  # an instance left fatal (or refusing reset): load the system anew
            _drop(key)
    quiet_fmu_reasons()  # a failed run's reason is in its row: not also on the worker's standard error
    sim = CoSimulation(job.system, job.step_size, None, job.stop_time, parameters, job.algorithm)
    _SIMULATIONS[key] = sim
    return sim


def _drop(key):
    sim = _SIMULATIONS.pop(key, None)
    if sim is not None:
        sim.close()


def _metric_function(spec):
    module, _, name = spec.partition(":")
    return getattr(__import__(module, fromlist=[name]), name)


def run(job):
    """Run ``job``; returns an :class:`Outcome` (a failed run is an outcome, with its reason)."""
    start = time.perf_counter()
    drawn = draw(job.dispersions, job.seed, job.index)
    key = (job.system, job.step_size, job.stop_time, job.algorithm)
    try:
        sim = _simulation(job, drawn)
    except CoSimulationError as error:
        _drop(key)
        return Outcome(job.index, drawn, {}, f"initialization: {one_line(error)}", {}, time.perf_counter() - start,
                       time.perf_counter() - start)
    setup = time.perf_counter() - start
    # the metrics import the product's model modules (hypersonic_cosim.fmu_plant...), the FMUs run their own
    # copies (fmu_plant..., step loops compiled): other names, so neither order makes the FMUs interpreted
    metrics = _metric_function(job.metrics)
    recorded = list(job.recorded or RECORDED)
    selection = [sim.signals.index(name) for name in recorded]
    memory = MemoryRecorder(recorded, sim.steps + 1)
    failure = ""
    try:
        sim.record([memory], selection)
        sim.advance(sim.steps, [memory], 1, selection)
    except CoSimulationError as error:
        failure = one_line(error)  # one line: it is a row of the table and of summary.md
        if any(instance.fatal for instance in sim.instances.values()):
            _drop(key)
    columns = memory.result()
    figures = {} if failure else metrics(columns, drawn)
    trace = {"time": columns["time"][::job.trace_every]}
    for name, (signal, minus) in (job.traced or TRACED).items():
        values = columns[signal] - (columns[minus] if minus else 0.0)
        trace[name] = values[::job.trace_every].astype(np.float32)
    return Outcome(job.index, drawn, figures, failure, trace, time.perf_counter() - start, setup)
