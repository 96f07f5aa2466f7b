"""XML documents from untrusted archives, parsed without entities, DTDs or network.

SSP and FMI documents never need a document type declaration; one that
declares entities is how an archive expands a few bytes into gigabytes
("billion laughs") or reads a local file into a value (an external entity).
The parser resolves none, loads no DTD, never reaches the network, and a
document with a DOCTYPE is refused, so both are named rather than survived.
"""
from lxml import etree

from .errors import SystemDescriptionError, one_line

_PARSER = etree.XMLParser(resolve_entities=False, load_dtd=False, no_network=True, huge_tree=False)


def parse(data, label):
    """The root element of the XML ``data``; ``label`` names the document in a refusal."""
    try:
        root = etree.fromstring(data, _PARSER)
    except etree.XMLSyntaxError as error:
        raise SystemDescriptionError(f"{label}: not well-formed XML: {one_line(error)}") from None
    if root.getroottree().docinfo.doctype:
        raise SystemDescriptionError(f"{label}: has a document type declaration (DOCTYPE): entities and DTDs are "
                                     f"not accepted in SSP or FMI documents")
    return root
