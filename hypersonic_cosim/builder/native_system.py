"""The SSP systems of native FMUs, generated from a system of pythonfmu FMUs (no hand copy of its wiring).

A native FMU has its pythonfmu twin's variables (names, value references, units: each native FMU's tests check
it), so a system of native FMUs is the pythonfmu system with each component's ``source``
(``resources/X.fmu``) pointing at the native FMU (``resources/XNative.fmu``) for the FMUs that have one;
the connections, the parameter bindings and the default experiment stay the source system's, and so do its
parameter sets (its ``resources/``). The system's own name becomes the new one.
"""
from pathlib import Path

from lxml import etree

SSD = "http://ssp-standard.org/SSP1/SystemStructureDescription"
#: the suffix of a native FMU's model name: X.fmu's native twin is XNative.fmu
NATIVE = "Native"


def native_ssd(source_ssd, name, natives):
    """The text (bytes) of the SystemStructure.ssd of the system ``name``: the SSD file ``source_ssd`` with each
    component whose FMU is the twin of one of the native FMUs ``natives`` (model names ``XNative``) running it.
    Refused (ValueError) if a native FMU replaces no component: the source system has no FMU ``X``."""
    tree = etree.parse(str(source_ssd))
    root = tree.getroot()
    sources = {f"resources/{model[:-len(NATIVE)]}.fmu": f"resources/{model}.fmu" for model in natives
               if model.endswith(NATIVE)}
    if len(sources) != len(natives):
        raise ValueError(f"{name}: a native FMU's model name ends with {NATIVE!r} (given: {', '.join(natives)})")
    replaced = set()
    for component in root.iter(f"{{{SSD}}}Component"):
        if component.get("source") in sources:
            replaced.add(component.get("source"))
            component.set("source", sources[component.get("source")])
    missing = sorted(set(sources) - replaced)
    if missing:
        raise ValueError(f"{name}: {source_ssd} has no component of {', '.join(missing)}")
    system = root.find(f"{{{SSD}}}System")
    root.set("name", name)
    system.set("name", name)
    system.set("description", f"{system.get('description')}; generated from {Path(source_ssd).parent.name} with the "
                              f"native FMUs {', '.join(natives)}")
    return etree.tostring(tree, xml_declaration=True, encoding="UTF-8")
