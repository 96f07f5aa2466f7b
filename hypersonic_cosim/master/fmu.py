"""One FMI 2.0 co-simulation FMU instance as the master drives it: unpacked, logged, called.

* **Files.** The archive is copied and unpacked under names derived from the
  component's index, never from its name: a name is data (``../x``, 300
  characters, non-ASCII), not a path.
* **Logging.** fmpy's logger proxy (``fmpy.logging.addLoggerProxy``) formats
  the FMU's printf-style message and then calls one Python logger per
  process, the last registered. Every instance here registers the same
  dispatcher and a componentEnvironment of its own, which FMI 2.0 hands back
  with every message, so each message reaches the instance that logged it,
  whichever FMU was instantiated last.
* **Hot path.** ``fmi2GetReal``, ``fmi2SetReal`` and ``fmi2DoStep`` are called
  by the master's compiled loop (:mod:`hypersonic_cosim.master.stepping`) at their addresses
  in the library (:attr:`FmuInstance.functions`), with the GIL held (a
  pythonfmu FMU's PyGILState_Ensure then takes it at once); the loop hands
  back a failed status and :meth:`FmuInstance.check` raises it.
* **Release.** pythonfmu 0.7.0 FMUs have a teardown fault at process exit:
  a library that is still mapped then (glibc never unmaps the first of several
  pythonfmu libraries in a process: the later ones bind its unique C++
  symbols) runs its ``__attribute__((destructor))``, which assigns to the
  static ``std::shared_ptr<PyState>`` that the C++ exit handlers already
  destroyed: a read, and sometimes a second free, of freed memory ("corrupted
  double-linked list", exit -6, after the results were written; valgrind
  shows the invalid read in ``finalizePythonInterpreter``). Calling the
  library's exported ``finalizePythonInterpreter`` after ``fmi2FreeInstance``
  empties that pointer while it is alive, so the exit path has nothing left
  to free.
"""
import itertools
import logging
import math
import os
import zipfile
from ctypes import byref, c_uint, c_void_p, cast
from pathlib import Path

from fmpy import calloc, extract, free, platform, read_model_description, sharedLibraryExtension
from fmpy.fmi1 import FMICallException
from fmpy.fmi2 import (
    FMU2Slave,
    fmi2CallbackAllocateMemoryTYPE,
    fmi2CallbackFreeMemoryTYPE,
    fmi2CallbackFunctions,
    fmi2CallbackLoggerTYPE,
)
from fmpy.logging import addLoggerProxy

from .documents import parse
from .errors import CoSimulationError, SystemDescriptionError, one_line
from .resources import ARCHIVE_ERRORS, check_entries, read_entry
from .units import BASE_UNITS, Unit

STATUS = ("ok", "warning", "discard", "error", "fatal", "pending")
WARNING, FATAL = 1, 4

#: the Python logger our FMUs also write their reasons to (standard error, unconfigured), for hosts whose FMI
#: logger drops them; a master that receives them through FMI silences it (:func:`quiet_fmu_reasons`)
FMU_REASONS = "hypersonic_cosim.fmu"


def quiet_fmu_reasons():
    """Keep this process's FMUs from writing their reasons to standard error: they reach the message already."""
    channel = logging.getLogger(FMU_REASONS)
    channel.propagate = False
    if not channel.handlers:
        channel.addHandler(logging.NullHandler())


#: componentEnvironment -> the message list of the instance that owns it
_LOGS = {}
_ENVIRONMENTS = itertools.count(1)


def _dispatch(environment, instance_name, status, category, message):
    log = _LOGS.get(environment)
    if log is not None:
        name = STATUS[status] if 0 <= status < len(STATUS) else str(status)
        log.append((name, message.decode("utf-8", "replace") if message else ""))


_LOGGER = fmi2CallbackLoggerTYPE(_dispatch)  # module-level: it must outlive every instance
#: the FMI functions of a communication step, called by address from the master's compiled loop
HOT_PATH = ("fmi2GetReal", "fmi2SetReal", "fmi2DoStep")


def _plain(path):
    """True where ``path`` becomes a file URI with no escape but %20 (what pythonfmu understands)."""
    return all(c == " " or (c.isascii() and c.isprintable() and c not in "%#?") for c in str(path))


def _unit(unit_definition, label):
    base = unit_definition.baseUnit
    if base is None:
        return Unit(unit_definition.name, (0,) * len(BASE_UNITS))
    factor, offset = float(base.factor), float(base.offset)
    if not (math.isfinite(factor) and math.isfinite(offset)) or factor == 0.0:
        raise SystemDescriptionError(f"{label}: unit {unit_definition.name!r} has BaseUnit factor {factor!r}, offset "
                                     f"{offset!r}: the factor must be finite and non-zero, the offset finite")
    return Unit(unit_definition.name, tuple(int(getattr(base, k, 0) or 0) for k in BASE_UNITS), factor, offset)


def _model_description(archive, label):
    """The model description of the FMU ``archive``, its archive checked first like the system's own."""
    try:
        with zipfile.ZipFile(archive) as fmu:
            check_entries(fmu, label)
            if "modelDescription.xml" not in fmu.namelist():
                raise SystemDescriptionError(f"{label}: not an FMU: no modelDescription.xml at its root")
            root = parse(read_entry(fmu, "modelDescription.xml", label), f"{label}: modelDescription.xml")
    except ARCHIVE_ERRORS as error:
        raise SystemDescriptionError(f"{label}: not an FMU (a zip archive): {one_line(error)}") from None
    version = root.get("fmiVersion")
    if version != "2.0":
        declared = "no fmiVersion" if version is None else f"fmiVersion {version!r}"
        raise SystemDescriptionError(f"{label}: the FMU declares {declared}, this master runs FMI 2.0")
    try:  # fmpy reads it again into its ModelDescription; ours above was the safe parse (fmpy's resolves entities)
        return read_model_description(str(archive))
    except Exception as error:  # fmpy raises Exception, its ValidationError, lxml's and zipfile's errors
        raise SystemDescriptionError(f"{label}: modelDescription.xml is not a valid FMI model description: "
                                     f"{one_line(error) or type(error).__name__}") from None


class FmuInstance:
    """The FMU of one SSP component: its model description, its instance, its log.

    Parameters
    ----------
    name : str
        The component's name (used in messages and as the FMI instance name).
    archive : path
        The .fmu file, already copied into the run's work folder.
    unzipdir : path
        The folder to unpack it into (inside the run's work folder).
    source : str, optional
        Where the FMU comes from (the SSD's ``source``), for messages.
    """

    def __init__(self, name, archive, unzipdir, source=None):
        self.name = name
        label = f"component {name!r} ({source or Path(archive).name})"
        self.model_description = md = _model_description(archive, label)
        if md.coSimulation is None:
            raise SystemDescriptionError(f"{label}: the FMU has no co-simulation interface")
        self.units = {u.name: _unit(u, label) for u in md.unitDefinitions}
        self.pythonfmu = (md.generationTool or "").startswith("PythonFMU")
        if self.pythonfmu and not _plain(Path(unzipdir).resolve()):
            # pythonfmu 0.7.0 decodes only %20 in the resource URI; any other escape makes it look in a
            # folder that does not exist and crash the host process. The folder is the run's temporary one.
            raise SystemDescriptionError(f"{label}: a pythonfmu FMU cannot run from {str(unzipdir)!r}, under the "
                                         f"temporary folder (only plain ASCII paths without % # ? work): set "
                                         f"TMPDIR to such a folder")
        self.label = label
        binaries = f"binaries/{platform}/"
        try:  # what running needs: no sources, documentation or other platforms' binaries (a source FMU's C
            # and its win64 DLL are most of its bytes)
            self.unzipdir = Path(extract(str(archive), unzipdir=str(unzipdir), include=lambda entry: (
                not entry.startswith(("sources/", "documentation/", "binaries/")) or entry.startswith(binaries))))
        except ARCHIVE_ERRORS as error:
            raise SystemDescriptionError(f"{label}: cannot be unpacked: {one_line(error)}") from None
        library = f"binaries/{platform}/{md.coSimulation.modelIdentifier}{sharedLibraryExtension}"
        if not (self.unzipdir / library).is_file():
            raise SystemDescriptionError(f"{label}: no binary for this platform: the FMU has no {library}")
        self.variables = {v.name: v for v in md.modelVariables}
        self.log = []            #: (status, message) as the FMU logged them
        self.fmu = None          #: the instantiated FMU (fmpy's FMU2Slave)
        self._library = None     #: the FMU2Slave whose library is loaded, before instantiation
        self.fatal = False
        self.initialized = False   #: out of initialization mode: fmi2Terminate is allowed
        self._environment = None

    def unit(self, name):
        """The :class:`~hypersonic_cosim.master.units.Unit` of the model description's unit ``name``."""
        return self.units[name]

    # -- life cycle ---------------------------------------------------------
    def load(self):
        """Load the FMU's library (no instance yet): a binary that does not load is refused here, before any
        FMU of the system is instantiated."""
        if self.fmu is not None or self._library is not None:
            return
        md = self.model_description
        cwd = os.getcwd()
        try:
            self._library = FMU2Slave(guid=md.guid, unzipDirectory=str(self.unzipdir),
                                      modelIdentifier=md.coSimulation.modelIdentifier, instanceName=self.name)
        except Exception as error:  # fmpy raises a bare Exception with the loader's reason
            raise SystemDescriptionError(f"{self.label}: its binary cannot be loaded: {one_line(error)}") from None
        finally:
            os.chdir(cwd)  # fmpy 0.3.32 loads from the binaries folder and, if loading fails, stays there

    def instantiate(self):
        self.load()
        self._environment = next(_ENVIRONMENTS)
        callbacks = fmi2CallbackFunctions()
        callbacks.logger = _LOGGER
        callbacks.allocateMemory = fmi2CallbackAllocateMemoryTYPE(calloc)
        callbacks.freeMemory = fmi2CallbackFreeMemoryTYPE(free)
        callbacks.componentEnvironment = self._environment
        addLoggerProxy(byref(callbacks))  # again per instance: some other code may have replaced the proxy's logger
        _LOGS[self._environment] = self.log
        self._callbacks = callbacks  # FMI 2.0: the struct must outlive the instance
        self.fmu, self._library = self._library, None
        try:
            # loggingOn: pythonfmu FMUs pass their reasons to the logger only with it
            self.fmu.instantiate(callbacks=callbacks, loggingOn=True)
        except Exception as error:  # fmpy raises a bare Exception when fmi2Instantiate returns NULL
            self.fmu.freeLibrary()
            self.fmu = None
            raise CoSimulationError(f"{self.name}: {error}: {self.reasons()}", component=self.name) from None
        # where the master's compiled loop (hypersonic_cosim.master.stepping) calls the hot path's functions
        dll = self.fmu.dll
        self.component = self.fmu.component  #: the fmi2Component, an address
        self.functions = {name: cast(getattr(dll, name), c_void_p).value for name in HOT_PATH}

    def call(self, time, function, *args):
        """``function(*args)`` of fmpy's FMU2Slave, its failure turned into a :class:`CoSimulationError`."""
        try:
            return function(*args)
        except FMICallException as error:
            self.fatal = error.status == FATAL
            raise CoSimulationError(f"{self.name} at t = {time!r} s: {error}: {self.reasons()}",
                                    time, self.name) from None

    def check(self, status, what, time):
        """Raise :class:`CoSimulationError` for a status of discard or worse returned by ``what``."""
        if status > WARNING:
            self.fatal = status == FATAL
            name = STATUS[status] if status < len(STATUS) else str(status)
            raise CoSimulationError(f"{self.name} at t = {time!r} s: {what} failed with status {status} ({name}): "
                                    f"{self.reasons()}", time, self.name)

    def refuse_pending(self, exception, status, what, time):
        """Raise :class:`CoSimulationError` for a ``what`` that returned ``status`` with ``exception`` left
        pending in this interpreter (a Python FMU that broke the C API: its result cannot be trusted)."""
        name = STATUS[status] if 0 <= status < len(STATUS) else str(status)
        raise CoSimulationError(f"{self.name} at t = {time!r} s: {what} returned status {status} ({name}) with "
                                f"a Python exception left pending: {type(exception).__name__}: "
                                f"{one_line(exception)}: {self.reasons()}", time, self.name) from exception

    def reasons(self):
        """The last messages the FMU logged above status ok, or "no message logged"."""
        logged = [f"[{status.upper()}] {text}" for status, text in self.log if status != "ok"]
        return "; ".join(logged[-5:]) or "no message logged"

    def reset(self):
        """fmi2Reset: the instance back to its state right after instantiation."""
        self.log.clear()
        self.call(None, self.fmu.reset)
        self.initialized = False

    def release(self):
        """Terminate (where allowed) and free the instance, unload its library. Idempotent."""
        if self._library is not None:  # loaded, never instantiated
            self._library.freeLibrary()
            self._library = None
        if self.fmu is None:
            return
        fmu, self.fmu = self.fmu, None
        try:
            if not self.fatal:  # after fmi2Fatal no further FMI call is allowed: the instance is left as it is
                if self.initialized:
                    try:
                        fmu.terminate()
                    except FMICallException:
                        pass  # an instance that failed may refuse to terminate; it is freed all the same
                fmu.fmi2FreeInstance(fmu.component)
            # not an FMI function: pythonfmu's own export, safe in any state (see the module docstring)
            finalize = getattr(fmu.dll, "finalizePythonInterpreter", None)
            if finalize is not None:
                finalize()
            if not self.fatal:
                fmu.freeLibrary()
        finally:
            _LOGS.pop(self._environment, None)


def value_references(names, instance):
    """A ctypes array of the value references of ``names`` in ``instance``."""
    return (c_uint * len(names))(*(instance.variables[n].valueReference for n in names))
