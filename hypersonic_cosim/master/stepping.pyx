# cython: language_level=3, boundscheck=False, wraparound=False, initializedcheck=False
"""The master's communication loop in C: every fmi2DoStep, fmi2GetReal and fmi2SetReal of a run, called
through the FMUs' own function pointers.

The loop is the only hot code of the master. Written in Python it paid, at
each of the 8 FMI calls of a communication step of the paper scenario, a
ctypes call (about 0.7 us), a closure call and the gather of its arguments,
and per recorded row a recorder's call and two numpy assignments: the
paper scenario's step cost 64 to 87 us with it, 43.5 to 46.9 us without
(benchmarks/closed_loop_speed.py, five and six runs). Here a call is an
indirect C call on arguments laid out once
(:class:`hypersonic_cosim.master.transfers.Transfers` builds the table); the arithmetic
is the Python loop's, operation by operation (the time t0 + k h from the
step count; factor * value + offset where a connection converts units;
compiled without fused multiply-add), so a run gives the same bits.

Nothing here knows a model: it calls FMI functions in the schedule's order
(:mod:`hypersonic_cosim.master.schedule`) and copies doubles. A status above fmi2Warning, or
a Python exception a call left pending, stops the loop where it is and is
handed back, with the call and the time, for the Python side to raise with
the FMU's logged reason (after recording the rows already made).
"""
from cpython.exc cimport PyErr_Fetch, PyErr_NormalizeException, PyErr_Occurred
from cpython.ref cimport PyObject, Py_XDECREF
from libc.stdlib cimport free, malloc

# FMI 2.0 (fmi2FunctionTypes.h): fmi2GetReal/fmi2SetReal(c, vr[], nvr, value[]); fmi2DoStep(c, t, h, noSetPrior)
ctypedef int (*fmi2Transfer)(void*, const unsigned int*, size_t, double*) noexcept
ctypedef int (*fmi2DoStep)(void*, double, double, int) noexcept

cdef int WARNING = 1  # fmi2Warning: the call went through; anything above stops the loop

#: what a failure names: a transfer call of the table, or the doStep of an FMU
CALL, STEP = "call", "step"


cdef inline bint _stops(int status) noexcept:
    """A status above fmi2Warning, or a Python exception left pending by the call: a Python FMU in this
    process that broke the C API (pythonfmu 0.7.0 returns fmi2OK when a get_real's value is no number,
    with the TypeError still set). Left pending, it would surface later as some unrelated SystemError."""
    return status > WARNING or PyErr_Occurred() != NULL


cdef tuple _failure(str kind, Py_ssize_t index, int status, double time):
    """``(kind, index, status, time, exception)``: the exception a call left pending (taken, so the
    interpreter goes on cleanly), or None."""
    cdef PyObject* error_type = NULL
    cdef PyObject* error = NULL
    cdef PyObject* trace = NULL
    pending = None
    if PyErr_Occurred() != NULL:
        PyErr_Fetch(&error_type, &error, &trace)
        PyErr_NormalizeException(&error_type, &error, &trace)
        if error != NULL:
            pending = <object>error
        Py_XDECREF(error_type)
        Py_XDECREF(error)
        Py_XDECREF(trace)
    return kind, index, status, time, pending


cdef struct Transfer:
    bint is_set           # fmi2SetReal (gathering its values first) or fmi2GetReal (into the values array)
    fmi2Transfer function
    void* component
    const unsigned int* vrs
    size_t n
    double* buffer        # a get: its slice of the values array; a set: the buffer handed to the FMU
    const Py_ssize_t* sources   # a set: where in the values array each value comes from
    const double* factor        # a set that converts units: value = factor * source + offset
    const double* offset


cdef struct Step:
    fmi2DoStep function
    void* component


cdef class StepLoop:
    """The table of one system's FMI calls, run as propagations and steps.

    Parameters
    ----------
    transfers : sequence of tuples
        ``(is_set, function, component, vrs, n, buffer, sources, factor, offset)``, addresses as ints
        (``sources``, ``factor``, ``offset`` 0 where not used), in the schedule's order.
    steps : sequence of (function, component)
        Each FMU's fmi2DoStep and instance, in the order they step.
    values : int
        Address of the values array (``size`` doubles) the gets fill and the sets read.
    keep : object
        What owns the memory behind the addresses (kept alive as long as the loop).
    """
    cdef Transfer* transfers
    cdef Py_ssize_t n_transfers
    cdef Step* steps
    cdef Py_ssize_t n_steps
    cdef double* values
    cdef readonly Py_ssize_t size
    cdef object keep

    def __cinit__(self, transfers, steps, size_t values, Py_ssize_t size, keep):
        self.transfers = <Transfer*>malloc(max(1, len(transfers)) * sizeof(Transfer))
        self.steps = <Step*>malloc(max(1, len(steps)) * sizeof(Step))
        if self.transfers == NULL or self.steps == NULL:
            raise MemoryError()
        self.n_transfers, self.n_steps = len(transfers), len(steps)
        self.values, self.size, self.keep = <double*>values, size, keep
        cdef Py_ssize_t i
        cdef size_t function, component, vrs, buffer, sources, factor, offset
        for i, (is_set, function, component, vrs, n, buffer, sources, factor, offset) in enumerate(transfers):
            self.transfers[i] = Transfer(is_set, <fmi2Transfer>function, <void*>component, <unsigned int*>vrs, n,
                                         <double*>buffer, <Py_ssize_t*>sources, <double*>factor, <double*>offset)
        for i, (function, component) in enumerate(steps):
            self.steps[i] = Step(<fmi2DoStep>function, <void*>component)

    def __dealloc__(self):
        free(self.transfers)
        free(self.steps)

    cdef Py_ssize_t _propagate(self, int* status) noexcept:
        """Every transfer in order; the index of the first that failed (its status in ``status``), or -1."""
        cdef Py_ssize_t i
        cdef size_t j
        cdef Transfer* call
        cdef double* values = self.values
        for i in range(self.n_transfers):
            call = &self.transfers[i]
            if call.is_set:
                if call.factor == NULL:  # most connections convert nothing
                    for j in range(call.n):
                        call.buffer[j] = values[call.sources[j]]
                else:
                    for j in range(call.n):
                        call.buffer[j] = call.factor[j] * values[call.sources[j]] + call.offset[j]
            status[0] = call.function(call.component, call.vrs, call.n, call.buffer)
            if _stops(status[0]):
                return i
        return -1

    def propagate(self, double time):
        """One communication point's gets and sets (at ``time``): None, or the failure of the call that
        failed, as :meth:`advance` gives it."""
        cdef int status = 0
        cdef Py_ssize_t failed = self._propagate(&status)
        return None if failed < 0 else _failure(CALL, failed, status, time)

    def advance(self, long long k, long long done, long long n, long long count, double t0, double h,
                long long every, double[::1] times, double[:, ::1] rows):
        """Steps ``done + 1`` to ``done + n`` of a run of ``count``, from step count ``k`` (t_k = t0 + k h).

        After each step, at t_k+1, a propagation; the values are recorded into ``times`` and ``rows``
        after every ``every``-th step of the run and after its last. Returns ``(steps made, rows recorded,
        failure)``, failure None or ``(CALL or STEP, index, status, time, exception)`` (the exception a
        call left pending, or None): a failed doStep is not counted as made, a failed propagation is (the
        FMUs are at the new time).
        """
        if rows.shape[1] != self.size or rows.shape[0] < n // every + 1 or times.shape[0] < rows.shape[0]:
            raise ValueError(f"{n} steps recorded every {every} need at least {n // every + 1} rows of "
                             f"{self.size} values")
        cdef long long j
        cdef Py_ssize_t i, m, recorded = 0
        cdef Py_ssize_t failed
        cdef int status = 0
        cdef double t = t0 + k * h  # every time from the step count, never a running sum
        for j in range(done + 1, done + n + 1):
            for i in range(self.n_steps):
                status = self.steps[i].function(self.steps[i].component, t, h, 1)
                if _stops(status):
                    return j - 1 - done, recorded, _failure(STEP, i, status, t)
            k += 1
            t = t0 + k * h
            failed = self._propagate(&status)
            if failed >= 0:
                return j - done, recorded, _failure(CALL, failed, status, t)
            if j % every == 0 or j == count:
                times[recorded] = t
                for m in range(self.size):
                    rows[recorded, m] = self.values[m]
                recorded += 1
        return n, recorded, None
