"""A user's closed loop as an SSP system: their own pythonfmu plant FMU (built by pythonfmu, as they would), the
exported controller and reference FMUs, the SSD written here with the annotation pythonfmu's missing
dependencies call for, run through the master; and the figures a run is judged by."""
import shutil
import subprocess
import sys
from pathlib import Path

import numpy as np
from lxml import etree

from hypersonic_cosim.fmu_runtime.units import parse
from hypersonic_cosim.master import simulate_ssp
from hypersonic_cosim.master.schedule import ANNOTATION, ANNOTATION_NAMESPACE
from hypersonic_cosim.master.ssd import NS

HERE = Path(__file__).resolve().parent
BIN = Path(sys.executable).parent


def pythonfmu_build(script, project_files, destination):
    """The plant FMU as pythonfmu 0.7.0 builds it from the user's script (no build step of ours)."""
    done = subprocess.run([str(BIN / "pythonfmu"), "build", "-f", str(HERE / script),
                           *[str(HERE / f) for f in project_files], "-d", str(destination)],
                          capture_output=True, text=True, timeout=300)
    assert done.returncode == 0, done.stdout + done.stderr
    return next(Path(destination).glob("*.fmu"))


def export(command, description, destination, *options):
    """``hypersonic-cosim export-controller|export-reference DESCRIPTION``: the FMU it writes."""
    done = subprocess.run([str(BIN / "hypersonic-cosim"), command, str(HERE / description), "--out",
                           str(destination), *options], capture_output=True, text=True, timeout=600)
    assert done.returncode == 0, done.stdout + done.stderr
    return Path(done.stdout.split(" (fmpy validate")[0].strip())


def _element(parent, tag, **attributes):
    prefix, _, name = tag.partition(":")
    return etree.SubElement(parent, f"{{{NS[prefix]}}}{name}", {k: str(v) for k, v in attributes.items()})


def write_system(folder, name, fmus, connections, step, stop, units, independent=("plant",)):
    """An SSP system folder: ``fmus`` {component: .fmu}, ``connections`` (component, output, component, input);
    ``units`` {component: {connector: unit}}: what the SSD declares for a unit-less (pythonfmu) FMU's connectors,
    each unit defined in ssd:Units; the components in ``independent`` annotated as declaring their outputs
    independent of their inputs."""
    folder = Path(folder)
    (folder / "resources").mkdir(parents=True, exist_ok=True)
    kinds = {c: {} for c in fmus}
    for start, output, end, input_ in connections:
        kinds[start][output] = "output"
        kinds[end][input_] = "input"
    root = etree.Element(f"{{{NS['ssd']}}}SystemStructureDescription", nsmap={k: NS[k] for k in ("ssd", "ssc", "osp")},
                         version="1.0", name=name)
    system = _element(root, "ssd:System", name=name)
    elements = _element(system, "ssd:Elements")
    for component, fmu in fmus.items():
        shutil.copy(fmu, folder / "resources" / Path(fmu).name)
        node = _element(elements, "ssd:Component", name=component, source=f"resources/{Path(fmu).name}")
        connectors = _element(node, "ssd:Connectors")
        for connector, kind in kinds[component].items():
            unit = units.get(component, {}).get(connector)
            _element(_element(connectors, "ssd:Connector", name=connector, kind=kind), "ssc:Real",
                     **({"unit": unit} if unit else {}))
        if component in independent:
            annotation = _element(_element(node, "ssd:Annotations"), "ssc:Annotation", type=ANNOTATION)
            etree.SubElement(annotation, f"{{{ANNOTATION_NAMESPACE}}}Dependencies", nsmap={"hc": ANNOTATION_NAMESPACE},
                             outputsDependOnInputs="false")
    links = _element(system, "ssd:Connections")
    for start, output, end, input_ in connections:
        _element(links, "ssd:Connection", startElement=start, startConnector=output, endElement=end,
                 endConnector=input_)
    definitions = _element(root, "ssd:Units")
    for unit in sorted({u for declared in units.values() for u in declared.values()}):
        base = parse(unit)
        _element(_element(definitions, "ssc:Unit", name=unit), "ssc:BaseUnit", **base.exponents,
                 factor=repr(base.factor), offset=repr(base.offset))
    experiment = _element(root, "ssd:DefaultExperiment", startTime=0.0, stopTime=stop)
    algorithm = _element(_element(_element(experiment, "ssd:Annotations"), "ssc:Annotation",
                                  type="com.opensimulationplatform"), "osp:Algorithm")
    _element(algorithm, "osp:FixedStepAlgorithm", baseStepSize=step)
    etree.ElementTree(root).write(str(folder / "SystemStructure.ssd"), xml_declaration=True, encoding="UTF-8",
                                  pretty_print=True)
    return folder


def run(folder, step, algorithm, parameters=None):
    return simulate_ssp(folder, step_size=step, algorithm=algorithm, parameters=parameters)


def judged(results, outputs, commands, after):
    """After ``after`` s: the largest |e_i| per output, the largest step-to-step change of each command (in its
    unit) and the share of the time an actuator limit changed the law's command."""
    late = results["time"] >= after
    errors = np.array([np.abs(results[f"controller.e_{o}"][late]).max() for o in outputs])
    changes = np.array([np.abs(np.diff(results[f"controller.{c}"][late])).max() for c in commands])
    return errors, changes, float(np.mean(results["controller.limited"][late]))


def user_system(work, name, plant, descriptions, references, measured, commands, units, stop):
    """The user's loop built and written: ``plant`` (script, project files) built by pythonfmu, the controller
    and reference ``descriptions`` (TOMLs) exported; the reference's channels ``references`` {output: r_i}
    feed the controller's inputs y_d .. y_d^(r_i), the plant's ``measured`` outputs its measured inputs and its
    ``commands`` the plant."""
    from hypersonic_cosim.fmu_controller.variables import derivative_name
    plant_fmu = pythonfmu_build(*plant, work / "plant")
    controller = export("export-controller", descriptions[0], work / "controller")
    reference = export("export-reference", descriptions[1], work / "reference")
    connections = [("reference", n, "controller", n) for y, r in references.items()
                   for n in (derivative_name(f"{y}_d", k) for k in range(r + 1))]
    connections += [("plant", n, "controller", n) for n in measured]
    connections += [("controller", n, "plant", n) for n in commands]
    return write_system(work / name, name, {"reference": reference, "controller": controller, "plant": plant_fmu},
                        connections, 0.001, stop, units)


def frozen(outputs):
    """The controller's parameters that switch its adaptation off (the weights stay at their start)."""
    return {**{f"controller.k_f_{o}": 1e-12 for o in outputs}, "controller.k_mu": 1e-12}


def check_run(system, run_case, outputs, commands, after, residual_set, label):
    """Run one case (step, order, adaptation, pinned errors, pinned command changes) of a user's loop: its
    figures pinned to 10 %, never on a limit, inside ``residual_set`` exactly when adapting; the measured
    errors returned."""
    step, order, adapt, errors, changes = run_case
    results = run(system, step, order, None if adapt else frozen(outputs))
    measured_errors, measured_changes, limited = judged(results, outputs, commands, after)
    print(f"{label}: |e| {measured_errors}, |du| per step {measured_changes}, on a limit {limited:.1%}")
    np.testing.assert_allclose(measured_errors, errors, rtol=0.1)
    np.testing.assert_allclose(measured_changes, changes, rtol=0.1)
    assert limited == 0.0
    assert (measured_errors < np.asarray(residual_set)).all() == adapt
    return measured_errors
