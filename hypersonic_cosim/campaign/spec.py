"""A system's campaign spec: ``resources/spec.toml`` beside its SSD (packed into the .ssp with it).

It names the function judging a run (``module:function`` of the run's columns and drawn values, returning
{metric: value} with a ``meets_spec`` flag), the signals each run records, the traces kept (a signal, or a
difference of two), and the metrics the summary reports: each with its unit, and for the spec's own
metrics their label, limit and window (the run passes below the limit from the window's start on). So the
summary and the figure of a campaign of any system state that system's spec, in its units.
"""
import tomllib
from typing import NamedTuple

from hypersonic_cosim.master.errors import SystemDescriptionError

#: where the spec lives in a system's folder or archive
SPEC_PATH = "resources/spec.toml"


class Metric(NamedTuple):
    name: str
    unit: str
    label: str = ""                  #: what the metric is, in the summary's spec line
    limit: float | None = None       #: the spec's bound [unit]; None: reported, not a spec metric
    window: float | None = None      #: [s] from which the spec holds
    trace: str | None = None         #: the trace whose envelope the figure draws
    trace_label: str = ""


class Spec(NamedTuple):
    function: str        #: "module:function" computing a run's metrics
    recorded: tuple      #: the signals each run records
    traces: dict         #: {trace: (signal, subtracted signal or None)}
    metrics: tuple       #: of Metric, in the summary's order
    text: str            #: the file's text (stored in the campaign's settings)

    @property
    def limited(self):
        """The spec's own metrics (those with a limit)."""
        return tuple(m for m in self.metrics if m.limit is not None)

    def sentence(self):
        """The spec in words: "max abs(V - V_d) < 1 ft/s after 20 s, ..."."""
        return ", ".join(f"{m.label} < {m.limit:g} {m.unit} after {m.window:g} s" for m in self.limited)


def parse_spec(text, label):
    """The :class:`Spec` of the TOML ``text``; a malformed one is refused in one line naming ``label``."""
    try:
        data = tomllib.loads(text)
    except tomllib.TOMLDecodeError as error:
        raise SystemDescriptionError(f"{label}: not valid TOML: {error}") from None

    def refuse(what):
        raise SystemDescriptionError(f"{label}: {what}")
    function, recorded = data.get("metrics"), data.get("recorded")
    if not isinstance(function, str) or ":" not in function:
        refuse("metrics must be a 'module:function' string")
    if not isinstance(recorded, list) or not recorded or not all(isinstance(s, str) for s in recorded):
        refuse("recorded must be a non-empty list of component.variable names")
    traces = {}
    for name, signals in data.get("traces", {}).items():
        if not isinstance(signals, list) or not 1 <= len(signals) <= 2 or any(s not in recorded for s in signals):
            refuse(f"traces.{name} must be [signal] or [signal, subtracted signal], both among recorded")
        traces[name] = (signals[0], signals[1] if len(signals) == 2 else None)
    metrics = []
    for k, entry in enumerate(data.get("metric", []), 1):
        unknown = set(entry) - set(Metric._fields)
        if unknown or not isinstance(entry.get("name"), str) or not isinstance(entry.get("unit"), str):
            refuse(f"metric {k}: needs name and unit (keys: {', '.join(Metric._fields)})"
                   + (f"; unknown {', '.join(sorted(unknown))}" if unknown else ""))
        metric = Metric(**entry)
        if metric.limit is not None and (metric.window is None or not metric.label):
            refuse(f"metric {k} ({metric.name}): a limit needs its window [s] and label")
        if metric.trace is not None and metric.trace not in traces:
            refuse(f"metric {k} ({metric.name}): trace {metric.trace!r} is not among traces")
        metrics.append(metric)
    if not any(m.limit is not None for m in metrics):
        refuse("no metric has a limit: the spec states none")
    return Spec(function, tuple(recorded), traces, tuple(metrics), text)


def read_spec(description):
    """The spec of a read system (:class:`hypersonic_cosim.master.ssd.SystemDescription`), refused if absent."""
    files = description.files
    where = f"{files.path}: {SPEC_PATH}"
    if not files.exists(SPEC_PATH):
        raise SystemDescriptionError(f"{where}: no campaign spec in the system (the metrics, their units and "
                                     f"limits; see ssp/HypersonicLoop/resources/spec.toml)")
    try:
        text = files.read(SPEC_PATH).decode("utf-8")
    except UnicodeDecodeError as error:
        raise SystemDescriptionError(f"{where}: not UTF-8 text ({error})") from None
    return parse_spec(text, where)
