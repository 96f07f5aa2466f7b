"""The all-native closed loop of ssp/HypersonicLoop for the C hosts of tests/native_host/: its FMUs and wiring."""
from pathlib import Path

import fmpy
from lxml import etree

from hypersonic_cosim.builder.native_system import native_ssd
from hypersonic_cosim.builder.systems import SSP

HOSTS = Path(__file__).resolve().parent / "native_host"
FMI_HEADERS = Path(fmpy.__file__).parent / "c-code"
NATIVES = ("HypersonicPlantNative", "ReferenceGeneratorNative", "AdaptiveSlidingControllerNative")


def wiring(models):
    """loop_host's wires ``TO:VR<FROM:VR`` of the all-native HypersonicLoop, restricted to the FMUs of ``models``
    ({model name: (binary, GUID, {variable: value reference})}, in the host's order)."""
    root = etree.fromstring(native_ssd(SSP / "HypersonicLoop" / "SystemStructure.ssd", "Loop", NATIVES))
    component = {c.get("name"): Path(c.get("source")).stem for c in root.iter("{*}Component")}
    index = {model: k for k, model in enumerate(models)}
    references = {model: vr for model, (_, _, vr) in models.items()}
    wires = []
    for c in root.iter("{*}Connection"):
        start, end = component[c.get("startElement")], component[c.get("endElement")]
        if start in index and end in index:
            wires.append(f"{index[end]}:{references[end][c.get('endConnector')]}<"
                         f"{index[start]}:{references[start][c.get('startConnector')]}")
    return wires
