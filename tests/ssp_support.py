"""Editing a copy of the HypersonicLoop system (its SSD, its FMUs) for the SSP and fault tests."""
import zipfile
from pathlib import Path

from lxml import etree

from hypersonic_cosim.master.ssd import NS

SYSTEM = Path(__file__).resolve().parents[1] / "ssp" / "HypersonicLoop"


def edit_ssd(folder, change):
    """Apply ``change(root)`` to ``folder``'s SystemStructure.ssd in place."""
    path = Path(folder) / "SystemStructure.ssd"
    tree = etree.parse(str(path))
    change(tree.getroot())
    tree.write(str(path), xml_declaration=True, encoding="UTF-8")
    return folder


def connection_to(root, end_element, end_connector):
    """The ssd:Connection element that ends at ``end_element.end_connector``."""
    return next(c for c in root.iterfind(".//ssd:Connection", NS)
                if (c.get("endElement"), c.get("endConnector")) == (end_element, end_connector))


def connector(root, component, name):
    """The ssd:Connector element ``component.name``."""
    return next(c for c in root.iterfind(f".//ssd:Component[@name='{component}']/ssd:Connectors/ssd:Connector", NS)
                if c.get("name") == name)


def rebuilt_fmu(source, change):
    """The bytes of the FMU ``source`` with its entries passed through ``change({name: bytes})``."""
    with zipfile.ZipFile(source) as z:
        entries = {i.filename: z.read(i) for i in z.infolist()}
    entries = change(entries)
    target = source.with_suffix(".rebuilt")
    with zipfile.ZipFile(target, "w", zipfile.ZIP_DEFLATED) as z:
        for name, data in entries.items():
            z.writestr(name, data)
    return target.read_bytes()
