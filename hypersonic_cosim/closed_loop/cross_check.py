"""Reference results of each FMU in the FMI cross-check layout (``python -m hypersonic_cosim.closed_loop.cross_check``).

For each FMU, ``tests/cross_check/<Model>/`` holds ``<Model>_ref.opt``
(StartTime, StopTime, StepSize, RelTol), ``<Model>_in.csv`` (the inputs, for
an FMU that has any) and ``<Model>_ref.csv`` (its outputs, every digit), the
files of the FMI cross-check and of the Modelica Reference-FMUs. Each run is
fmpy's ``simulate_fmu`` of the built FMU alone:

* the plant: 10 s open loop from the Mach 15 trim with a throttle step of
  +0.05 and an elevator step of +2e-5 rad (the unstable short period takes
  alpha from 1.8 to 5.8 deg), sampled every 50 ms;
* the controller: the inputs it sees during the first 0.3 s of the paper
  scenario (recorded from the direct loop), every 1 ms;
* the reference generator: 20 s, every 0.1 s.

A test simulates the freshly built FMUs the same way and compares: fmpy's
``validate_result`` (the cross-check's band criterion) and, stricter, every
value to 1e-12 of its signal's scale, so a changed constant shows up. After a
deliberate change of a model, regenerate them and say why in the commit.
"""
import argparse
import dataclasses
import sys
from pathlib import Path

import numpy as np
from fmpy import read_model_description, simulate_fmu
from fmpy.util import write_csv

ROOT = Path(__file__).resolve().parents[2]
REFERENCES = ROOT / "tests" / "cross_check"


@dataclasses.dataclass(frozen=True)
class Case:
    model: str
    stop_time: float
    step_size: float


CASES = (Case("HypersonicPlant", 10.0, 0.05), Case("AdaptiveSlidingController", 0.3, 1e-3),
         Case("ReferenceGenerator", 20.0, 0.1))


def inputs(model):
    """The structured input array of ``model``'s reference run, or None."""
    if model == "HypersonicPlant":
        from hypersonic_cosim.fmu_plant.configuration import PlantConfiguration
        beta, delta_e = PlantConfiguration().start()[0].inputs
        return np.array([(0.0, beta + 0.05, delta_e + 2e-5), (10.0, beta + 0.05, delta_e + 2e-5)],
                        dtype=[("time", float), ("beta_c", float), ("delta_e", float)])
    if model == "AdaptiveSlidingController":
        return _recorded_controller_inputs(round(0.3 / 1e-3))
    return None


def _recorded_controller_inputs(steps):
    from hypersonic_cosim.closed_loop.direct import controller_inputs, start
    from hypersonic_cosim.closed_loop.scenario import Scenario
    from hypersonic_cosim.fmu_controller.controller import AdaptiveSlidingController
    from hypersonic_cosim.fmu_controller.description import winged_cone
    from hypersonic_cosim.fmu_controller.variables import controller_table
    scenario = Scenario()
    layout = controller_table(winged_cone())
    names = [v.name for v in layout.table if v.causality == "input"]
    _, plant = scenario.plant.start()
    velocity, altitude = scenario.reference.commands()
    core = AdaptiveSlidingController(scenario.controller)
    start(core, plant)
    rows = []
    for k in range(steps + 1):
        t = k * scenario.step
        grouped = controller_inputs(plant, t, velocity, altitude)
        measured, references, network = grouped
        values = {}
        for group, names_of_group in ((measured, layout.measured), (references, layout.references)):
            for channel, channel_names in zip(group, names_of_group):
                values.update(zip(channel_names, channel))
        values.update(zip(layout.network, network))
        values.update((name, position) for name, position in zip(layout.positions, (plant.throttle, plant.elevator))
                      if name)
        rows.append((t, *(values[n] for n in names)))
        signals = core.evaluate(*grouped)
        plant.step(tuple(signals.u), scenario.step)
        core.advance(signals, scenario.step)
    return np.array(rows, dtype=[("time", float)] + [(n, float) for n in names])


def simulate(fmu, case):
    """fmpy's run of ``fmu`` for ``case``: a structured array of every output."""
    outputs = [v.name for v in read_model_description(str(fmu)).modelVariables if v.causality == "output"]
    return simulate_fmu(str(fmu), stop_time=case.stop_time, output_interval=case.step_size, input=inputs(case.model),
                        output=outputs)


def write(built, folder=REFERENCES):
    """Write every case's files from the built FMUs ``built`` ({file name: path})."""
    for case in CASES:
        target = Path(folder) / case.model
        target.mkdir(parents=True, exist_ok=True)
        (target / f"{case.model}_ref.opt").write_text(
            f"StartTime,0.0\nStopTime,{case.stop_time!r}\nStepSize,{case.step_size!r}\nRelTol,1e-12\n")
        signals = inputs(case.model)
        if signals is not None:
            write_csv(target / f"{case.model}_in.csv", signals)
        write_csv(target / f"{case.model}_ref.csv", simulate(built[f"{case.model}.fmu"], case))
        sys.stdout.write(f"wrote {target}\n")


def main(argv=None):
    import tempfile

    from ..builder.systems import build
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--out", type=Path, default=REFERENCES)
    args = parser.parse_args(argv)
    with tempfile.TemporaryDirectory() as work:
        write(build(work, log=None), args.out)


if __name__ == "__main__":
    main()
