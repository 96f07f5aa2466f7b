"""The compiled propagation: one communication point's gets and sets, ready to call.

``values`` holds every fetched output, laid out so that each get batch of
the schedule (:mod:`cosim.schedule`) fills one contiguous slice of it: the
FMU writes straight into it with no copy. A set batch gathers its sources
into the input buffer it hands the FMU, converting units (factor and offset)
only where a connection needs it. Everything is allocated once; the calls
take ctypes objects made in advance (the FMU's functions have no argtypes
to convert through).
"""
from ctypes import c_double, c_size_t
from operator import itemgetter

import numpy as np

from .fmu import value_references


def _gather(sources):
    """A function of the values array returning the values at ``sources`` as a sequence."""
    if len(sources) == 1:
        only = sources[0]
        return lambda store: (store[only],)
    if list(sources) == list(range(sources[0], sources[0] + len(sources))):
        start, stop = sources[0], sources[0] + len(sources)
        return lambda store: store[start:stop]
    return itemgetter(*sources)


def signal_names(batches):
    """``component.variable`` of every output the schedule's get batches read, in their order."""
    return tuple(f"{batch.component}.{name}" for batch in batches if batch.kind == "get" for name in batch.variables)


class Transfers:
    """Parameters: ``batches`` from :func:`cosim.schedule.plan`, ``instances`` {component: FmuInstance},
    ``connections`` with factor and offset known (one per connected input)."""

    def __init__(self, batches, instances, connections):
        signals = self.signals = signal_names(batches)  #: ``component.variable`` of every entry of ``values``
        slices, start = [], 0
        for batch in batches:
            if batch.kind == "get":
                slices.append((start, len(batch.variables)))
                start += len(batch.variables)
        self.index = {name: i for i, name in enumerate(signals)}
        self._store = (c_double * len(signals))()
        self.values = np.ctypeslib.as_array(self._store)  #: a numpy view of the same memory
        source = {c.end: c for c in connections}
        self._calls = []
        gets = iter(slices)
        for batch in batches:
            instance = instances[batch.component]
            vrs = value_references(batch.variables, instance)
            if batch.kind == "get":
                start, n = next(gets)
                buffer = (c_double * n).from_buffer(self._store, start * self.values.itemsize)
                self._calls.append(self._getter(instance, vrs, n, buffer))
            else:
                feeds = [source[(batch.component, v)] for v in batch.variables]
                self._calls.append(self._setter(instance, vrs, feeds))

    @staticmethod
    def _getter(instance, vrs, n, buffer):
        function, component, size = instance.get_real, instance.component, c_size_t(n)

        def get(time):
            status = function(component, vrs, size, buffer)
            if status:
                instance.check(status, "fmi2GetReal", time)
        return get

    def _setter(self, instance, vrs, feeds):
        store, n = self._store, len(feeds)
        gather = _gather([self.index[".".join(c.start)] for c in feeds])
        factor = [c.factor for c in feeds]
        offset = [c.offset for c in feeds]
        buffer = (c_double * n)()
        function, component, size = instance.set_real, instance.component, c_size_t(n)
        scaled = any(f != 1.0 for f in factor) or any(o != 0.0 for o in offset)  # most connections convert nothing

        def set_(time):
            values = gather(store)
            buffer[:] = [f * v + o for f, v, o in zip(factor, values, offset)] if scaled else values
            status = function(component, vrs, size, buffer)
            if status:
                instance.check(status, "fmi2SetReal", time)
        return set_

    def propagate(self, time):
        """Every get and set of one communication point, in the schedule's order."""
        for call in self._calls:
            call(time)
