"""The floor of a one-step run: fmpy alone unpacks, loads and steps once the FMUs of an SSP system.

    .venv/bin/python benchmarks/fmpy_one_step.py build/HypersonicLoopAllNative.ssp

What ``hypersonic-cosim run SYSTEM --stop-time <one step>`` cannot do without (fmpy's import, its reading of
each model description, unpacking, loading the binary, instantiating, one doStep, a CSV row of every Real),
with nothing of ours: no SSD read, no parameters, no connections, no checks, no units. cli_startup.py times it
beside the command line's one-step run, so the master's own start-up cost is the difference.
"""
import sys
import tempfile
import zipfile
from pathlib import Path

import numpy as np
from fmpy import extract, read_model_description
from fmpy.fmi2 import FMU2Slave

STEP = 0.001  # [s]


def main(system):
    with tempfile.TemporaryDirectory() as work:
        with zipfile.ZipFile(system) as archive:
            fmus = [name for name in archive.namelist() if name.endswith(".fmu")]
            archive.extractall(work, fmus)
        values = []
        for name in fmus:
            path = str(Path(work) / name)
            description = read_model_description(path)
            slave = FMU2Slave(guid=description.guid, unzipDirectory=extract(path, Path(work) / Path(name).stem),
                              modelIdentifier=description.coSimulation.modelIdentifier, instanceName=Path(name).stem)
            slave.instantiate()
            slave.setupExperiment(startTime=0.0)
            slave.enterInitializationMode()
            slave.exitInitializationMode()
            slave.doStep(0.0, STEP)
            values += slave.getReal([v.valueReference for v in description.modelVariables if v.type == "Real"])
            slave.terminate()
            slave.freeInstance()
        np.savetxt(Path(work) / "results.csv", np.array([values]), delimiter=",")


if __name__ == "__main__":
    main(sys.argv[1])
