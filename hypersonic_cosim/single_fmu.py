"""``hypersonic-cosim run X.fmu``: one co-simulation FMU alone, through fmpy's ``simulate_fmu``.

As ``fmpy simulate`` does: the signals are the FMU's bare variable names (``time`` first; the FMU is no
component of a system, so no ``component.`` prefix), the default outputs are the FMU's outputs, and
``--input-file`` is fmpy's CSV input layout (first column ``time`` [s], then one column per input variable,
read with ``fmpy.util.read_csv``). ``--step`` is the communication step (fmpy's ``output_interval`` for
co-simulation); ``--output-interval`` keeps every n-th point of it, the last one always. The results are
written by the master's writers (:func:`hypersonic_cosim.master.results.open_writer`) once the run ends,
or with the rows so far when an FMU fails or the run is interrupted.
"""
import fnmatch
import math
import shutil
import tempfile
from pathlib import Path

from .master.errors import CoSimulationError, SystemDescriptionError, one_line


def _times(md, start, stop, step):
    """(start, stop, step) [s] from the options, else the FMU's DefaultExperiment (step: fmpy's default)."""
    from fmpy.simulation import auto_interval
    experiment = md.defaultExperiment
    if start is None:
        start = experiment.startTime if experiment and experiment.startTime is not None else 0.0
    if stop is None:
        if not experiment or experiment.stopTime is None:
            raise SystemDescriptionError(f"model {md.modelName}: no --stop-time given and none in its "
                                         f"DefaultExperiment")
        stop = experiment.stopTime
    start, stop = float(start), float(stop)
    if not stop > start:
        raise SystemDescriptionError(f"stop time {stop:g} s must be after the start time {start:g} s")
    if step is None:
        step = experiment.stepSize if experiment and experiment.stepSize is not None else auto_interval(stop - start)
    step = float(step)
    if not (math.isfinite(step) and step > 0):
        raise SystemDescriptionError(f"--step {step!r} s must be > 0")
    return start, stop, step


def experiment(path, start_time=None, stop_time=None, step_size=None):
    """(start, stop, step) [s] of a run of the FMU ``path``: the options, else its DefaultExperiment's."""
    from .info import model_description
    if not Path(path).is_file():
        raise SystemDescriptionError(f"{path}: no such file")
    return _times(model_description(path, str(path)), start_time, stop_time, step_size)


def _every(interval, step):
    if interval is None:
        return 1
    every = round(interval / step)
    if every < 1 or not math.isclose(every * step, interval, rel_tol=1e-9):
        raise SystemDescriptionError(f"--output-interval {interval:g} s is not a whole multiple of the step "
                                     f"{step:g} s")
    return every


def _selected(md, patterns):
    if not patterns:
        return [v.name for v in md.modelVariables if v.causality == "output"]
    names = [v.name for v in md.modelVariables]
    chosen = []
    for pattern in patterns:
        matched = [n for n in names if fnmatch.fnmatchcase(n, pattern)]
        if not matched:
            raise SystemDescriptionError(f"--outputs {pattern!r}: no variable of model {md.modelName} matches "
                                         f"(see hypersonic-cosim info)")
        chosen += [n for n in matched if n not in chosen]
    return chosen


def _inputs(md, input_file):
    """fmpy's input signals from the CSV ``input_file`` (None: none), each column an input of the FMU."""
    if input_file is None:
        return None
    from fmpy.util import read_csv
    try:
        signals = read_csv(input_file)
    except (OSError, ValueError, IndexError) as error:
        raise SystemDescriptionError(f"--input-file {str(input_file)!r}: not fmpy's CSV input layout (time, then "
                                     f"input columns): {getattr(error, 'strerror', None) or one_line(error)}") from None
    names = signals.dtype.names
    if names[0] != "time":
        raise SystemDescriptionError(f"--input-file {str(input_file)!r}: its first column is {names[0]!r}, not time")
    inputs = {v.name for v in md.modelVariables if v.causality == "input"}
    unknown = [n for n in names[1:] if n not in inputs]
    if unknown:
        raise SystemDescriptionError(f"--input-file {str(input_file)!r}: {', '.join(map(repr, unknown))} is not an "
                                     f"input of model {md.modelName} (inputs: {', '.join(sorted(inputs)) or 'none'})")
    return signals


def simulate_single_fmu(path, start_time=None, stop_time=None, step_size=None, output_interval=None, outputs=None,
                        parameters=None, input_file=None, output_file=None, output_format=None, progress=None):
    """Run the co-simulation FMU ``path``; writes ``output_file`` and returns its
    :class:`hypersonic_cosim.master.simulation.Written`. A bad option raises SystemDescriptionError (nothing
    loaded); an FMU failure CoSimulationError (the rows so far written when it got past initialization)."""
    import numpy as np
    from fmpy import extract, instantiate_fmu, simulate_fmu

    from .info import model_description
    from .master.results import describe, open_writer
    from .master.simulation import Written
    md = model_description(path, str(path))
    if md.coSimulation is None:
        raise SystemDescriptionError(f"{path}: model {md.modelName} is not a co-simulation FMU")
    start, stop, step = _times(md, start_time, stop_time, step_size)
    every = _every(output_interval, step)
    names = _selected(md, outputs)
    variables = {v.name: v for v in md.modelVariables}
    for name in parameters or {}:
        if name not in variables:
            raise SystemDescriptionError(f"--set {name}: model {md.modelName} has no variable {name!r} (see "
                                         f"hypersonic-cosim info {path})")
    signals = _inputs(md, input_file)
    steps = max(1, round((stop - start) / step))
    last = {}  # fmpy's recorder and the time of the last finished step

    def step_finished(time, recorder):
        last.update(time=time, recorder=recorder)
        if progress is not None:
            progress(min(steps, round((time - start) / step)), steps)
        return True

    folder = tempfile.mkdtemp(prefix="hypersonic-cosim-fmu-")
    failure = None
    try:
        unzipped = extract(str(path), unzipdir=folder)
        logged = []  # the FMU's messages above ok: its reason, quoted in the one line of a failure

        def log(environment, instance, status, category, message):
            if status > 0:
                logged.append(one_line(message.decode("utf-8", "replace")))

        def reasons():
            return "; ".join(logged[-5:]) or "no message logged"
        try:  # debug_logging (loggingOn): pythonfmu FMUs pass their reasons to the logger only with it
            instance = instantiate_fmu(unzipped, md, "CoSimulation", debug_logging=True, logger=log)
        except Exception as error:  # fmpy: a missing binary, a refused instantiation
            raise CoSimulationError(f"{md.modelName}: cannot be instantiated: {one_line(error)}: "
                                    f"{reasons()}") from None
        try:
            rows = simulate_fmu(unzipped, model_description=md, fmu_instance=instance, start_time=start,
                                stop_time=stop, output_interval=step, start_values=dict(parameters or {}),
                                input=signals, output=names, step_finished=step_finished)
        except KeyboardInterrupt:
            rows, failure = None, KeyboardInterrupt()
        except Exception as error:  # fmpy raises FMICallException and bare Exceptions for an FMU's failure
            where = f" at t = {last['time']:g} s" if last else ""
            reason = one_line(error).rstrip('.')
            rows, failure = None, CoSimulationError(f"{md.modelName}{where}: {reason}: {reasons()}")
        finally:
            try:
                instance.freeInstance()
            except Exception:  # an instance left fatal may refuse even that: its failure is the one reported
                pass
        if rows is not None and rows["time"][-1] < stop - step / 2:  # fmpy ends quietly on a discarded step
            failure = CoSimulationError(f"{md.modelName} at t = {rows['time'][-1]:g} s: the FMU discarded the step "
                                        f"and ended the run before the stop time {stop:g} s: {reasons()}")
        if rows is None:
            if not last:  # failed before the first step (instantiation, initialization): nothing ran
                raise failure
            rows = last["recorder"].result()
        table = np.column_stack([rows[n].astype(np.float64) for n in ("time", *names)])
        keep = np.zeros(len(table), bool)
        keep[::every] = True
        keep[-1] = True
        table = table[keep]
        writer = open_writer(output_file, names, output_format,
                             signals={n: describe(variables[n]) for n in names})
        try:
            writer.record(table[:, 0], table[:, 1:])
        finally:
            writer.close()
    finally:
        shutil.rmtree(folder, ignore_errors=True)
    if failure is not None:
        raise failure
    return Written(output_file, len(table), tuple(names), start, float(table[-1, 0]))
