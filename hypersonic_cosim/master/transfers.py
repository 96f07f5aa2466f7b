"""The communication loop's call table: one communication point's gets and sets, and every FMU's step.

``values`` holds every fetched output, laid out so that each get batch of
the schedule (:mod:`hypersonic_cosim.master.schedule`) fills one contiguous slice of it: the
FMU writes straight into it with no copy. A set batch gathers its sources
into the input buffer it hands the FMU, converting units (factor and offset)
only where a connection needs it. Everything is allocated here, once, and
laid out for :class:`hypersonic_cosim.master.stepping.StepLoop`, which makes the calls in C.
"""
from ctypes import addressof, c_double, c_ssize_t

import numpy as np

from .fmu import value_references
from .stepping import CALL, StepLoop


def signal_names(batches):
    """``component.variable`` of every output the schedule's get batches read, in their order."""
    return tuple(f"{batch.component}.{name}" for batch in batches if batch.kind == "get" for name in batch.variables)


class Transfers:
    """Parameters: ``batches`` from :func:`~hypersonic_cosim.master.schedule.plan`, ``instances``
    {component: FmuInstance}
    (instantiated; they step in this order), ``connections`` with factor and offset known (one per
    connected input)."""

    def __init__(self, batches, instances, connections):
        signals = self.signals = signal_names(batches)  #: ``component.variable`` of every entry of ``values``
        self.index = {name: i for i, name in enumerate(signals)}
        self._store = (c_double * len(signals))()
        self.values = np.ctypeslib.as_array(self._store)  #: a numpy view of the same memory
        source = {c.end: c for c in connections}
        owned = []  # the ctypes arrays behind the table's addresses
        table = []
        self._calls = []  # per entry of the table: (instance, FMI function) for messages
        start = 0
        for batch in batches:
            instance = instances[batch.component]
            vrs = value_references(batch.variables, instance)
            n = len(batch.variables)
            if batch.kind == "get":
                buffer = addressof(self._store) + start * self.values.itemsize
                start += n
                table.append((False, instance.functions["fmi2GetReal"], instance.component, addressof(vrs), n,
                              buffer, 0, 0, 0))
                self._calls.append((instance, "fmi2GetReal"))
            else:
                feeds = [source[(batch.component, v)] for v in batch.variables]
                sources = (c_ssize_t * n)(*(self.index[".".join(c.start)] for c in feeds))
                buffer = (c_double * n)()
                owned += [sources, buffer]
                conversion = (0, 0)  # most connections convert nothing: no factor and offset to apply
                if any(c.factor != 1.0 or c.offset != 0.0 for c in feeds):
                    factor = (c_double * n)(*(c.factor for c in feeds))
                    offset = (c_double * n)(*(c.offset for c in feeds))
                    owned += [factor, offset]
                    conversion = (addressof(factor), addressof(offset))
                table.append((True, instance.functions["fmi2SetReal"], instance.component, addressof(vrs), n,
                              addressof(buffer), addressof(sources), *conversion))
                self._calls.append((instance, "fmi2SetReal"))
            owned.append(vrs)
        self._stepping = list(instances.values())
        steps = [(i.functions["fmi2DoStep"], i.component) for i in self._stepping]
        self.loop = StepLoop(table, steps, addressof(self._store), len(signals), (self._store, owned))

    def propagate(self, time):
        """Every get and set of one communication point, in the schedule's order."""
        failure = self.loop.propagate(time)
        if failure is not None:
            self.fail(*failure)

    def fail(self, kind, index, status, time, pending):
        """Raise the :class:`~hypersonic_cosim.master.errors.CoSimulationError` of a failure the loop handed back."""
        instance, what = self._calls[index] if kind == CALL else (self._stepping[index], "fmi2DoStep")
        if pending is not None:
            instance.refuse_pending(pending, status, what, time)
        instance.check(status, what, time)
