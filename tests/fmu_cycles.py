"""Run as ``python fmu_cycles.py FMU CYCLES``: print the resident memory growth [bytes] of CYCLES
instantiate / set up / initialize / step / terminate / free cycles of FMU in this one process, after
a first cycle that loads what stays loaded (the library, the interpreter's modules)."""
import sys

from fmi_support import Slave


def cycle(path):
    with Slave(path) as fmu:
        fmu.initialize()
        for k in range(10):
            fmu.fmu.doStep(currentCommunicationPoint=k * 1e-3, communicationStepSize=1e-3)


def resident():
    with open("/proc/self/status") as status:
        return next(int(line.split()[1]) * 1024 for line in status if line.startswith("VmRSS:"))


if __name__ == "__main__":
    path, cycles = sys.argv[1], int(sys.argv[2])
    for _ in range(5):
        cycle(path)
    start = resident()
    for _ in range(cycles):
        cycle(path)
    print(resident() - start)
