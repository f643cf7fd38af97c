"""Load an OpenDRIVE file as an lxml tree, safely and with located errors.

OpenDRIVE maps come from many tools and people; the parser therefore treats
them as untrusted input:

* entity declarations in a DOCTYPE (the vehicle of XXE and "billion laughs"
  attacks) are refused before libxml2 ever sees them, and the parser itself is
  configured never to resolve entities, load a DTD or touch the network;
* anything that is not well-formed XML is refused with ``FILE:LINE:COLUMN`` as
  libxml2 reports it -- GDAL's driver reads corrupt files partly without a word,
  which is exactly what the spec asks us not to do;
* the root must be ``<OpenDRIVE>``, with or without the ASAM namespace
  (``{http://code.asam.net/simulation/standard/opendrive_schema}OpenDRIVE``).

Namespaces are stripped from element tags (and attribute names), so the engine
matches plain names (``road``, ``planView``) whatever the file declared.
Comments and processing instructions are dropped, so iterating an element's
children yields elements only. Every element keeps its ``.sourceline``.

>>> root = load_xml(b'<OpenDRIVE><header revMajor="1" revMinor="6"/></OpenDRIVE>')
>>> root.tag, root[0].get("revMinor"), root[0].sourceline
('OpenDRIVE', '6', 1)
"""

from __future__ import annotations

import re
from pathlib import Path

from lxml import etree

from hdgis.errors import XodrError, refuse_special_file

__all__ = ["load_xml", "ASAM_NAMESPACE"]

#: Namespace of the ASAM OpenDRIVE 1.6+ schema (files may or may not declare it).
ASAM_NAMESPACE = "http://code.asam.net/simulation/standard/opendrive_schema"

# A DOCTYPE with an internal subset: everything between '[' and the matching ']>'.
_DOCTYPE = re.compile(rb"<!DOCTYPE\b")
_ENTITY = re.compile(rb"<!ENTITY\b")


def _parser() -> etree.XMLParser:
    # A fresh parser per call: lxml parsers are not thread-safe to share.
    return etree.XMLParser(
        resolve_entities=False,  # never expand an entity, internal or external
        no_network=True,         # never fetch a DTD/entity over the network
        load_dtd=False,          # never read an external DTD from disk either
        dtd_validation=False,
        attribute_defaults=False,
        huge_tree=False,         # keep libxml2's depth/text-size safety limits
        remove_comments=True,
        remove_pis=True,
        recover=False,           # a corrupt file is an error, not half a map
    )


def load_xml(source: str | Path | bytes, *, name: str | None = None) -> etree._Element:
    """The ``<OpenDRIVE>`` root element of a file (or of raw bytes).

    Parameters
    ----------
    source
        Path of an ``.xodr`` file, or the document itself as ``bytes``.
    name
        What to call the document in error messages when ``source`` is bytes
        (default ``"<bytes>"``); ignored for paths.

    Returns
    -------
    lxml.etree._Element
        The root, tag ``"OpenDRIVE"``, with namespaces stripped from all tags
        and attribute names. ``element.sourceline`` gives the line in the file.

    Raises
    ------
    hdgis.errors.XodrError
        Missing/unreadable file, not XML, truncated XML, not UTF-8 (without an
        encoding declaration saying otherwise), a DOCTYPE declaring entities,
        or a root other than ``OpenDRIVE``; located ``FILE:LINE:COLUMN`` where
        a position is known.
    """
    if isinstance(source, (bytes, bytearray, memoryview)):
        data = bytes(source)
        label = name or "<bytes>"
    else:
        path = Path(source)
        label = str(path)
        data = _read(path)
    if not data.strip():
        raise XodrError("empty file; expected an OpenDRIVE XML document", label, 1, 1)
    _refuse_entity_declarations(data, label)
    try:
        root = etree.fromstring(data, _parser())
    except etree.XMLSyntaxError as error:
        raise _located(error, label) from None
    _refuse_entities_in_tree(root, label)
    return _check_root(root, label)


def _read(path: Path) -> bytes:
    if not path.exists():
        raise XodrError("no such file", path)
    if path.is_dir():
        raise XodrError("is a directory, expected an OpenDRIVE (.xodr) file", path)
    refuse_special_file(path)
    try:
        return path.read_bytes()
    except OSError as error:
        raise XodrError(f"cannot read: {error.strerror or error}", path) from None


def _line_column(data: bytes, offset: int) -> tuple[int, int]:
    """1-based line and column of a byte offset (column counted in bytes, like libxml2)."""
    line = data.count(b"\n", 0, offset) + 1
    column = offset - (data.rfind(b"\n", 0, offset) + 1) + 1
    return line, column


def _refuse_entity_declarations(data: bytes, label: str) -> None:
    """Refuse ``<!ENTITY`` inside a DOCTYPE before parsing, so nothing is ever expanded.

    Only the prolog is searched (a DOCTYPE must precede the root element), so
    the text ``<!ENTITY`` inside a CDATA section further down is harmless.
    """
    doctype = _DOCTYPE.search(data)
    if doctype is None:
        return
    entity = _ENTITY.search(data, doctype.end())
    # The internal subset ends at the first "]>" after the DOCTYPE; an entity
    # beyond it is not a declaration. (No "]>" at all: the parser will complain.)
    end = data.find(b"]>", doctype.end())
    if entity is not None and (end < 0 or entity.start() < end):
        line, column = _line_column(data, entity.start())
        raise XodrError("DOCTYPE declares an entity; entity declarations are refused "
                        "(they enable external-entity and entity-expansion attacks)",
                        label, line, column)


def _refuse_entities_in_tree(root: etree._Element, label: str) -> None:
    """Second line of defence: entity declarations or references libxml2 kept."""
    docinfo = root.getroottree().docinfo
    for dtd in (docinfo.internalDTD, docinfo.externalDTD):
        if dtd is not None and any(True for _ in dtd.iterentities()):
            raise XodrError("DOCTYPE declares an entity; entity declarations are refused",
                            label, 1, 1)
    for entity in root.iter(etree.Entity):
        raise XodrError(f"entity reference {entity.text} refused (entities are never expanded)",
                        label, entity.sourceline)


def _located(error: etree.XMLSyntaxError, label: str) -> XodrError:
    line, column = error.position if error.position else (None, None)
    # libxml2's messages end with "(<string>, line N)"; we give the place ourselves.
    message = re.sub(r",? ?\(<string>, line \d+\)$", "", error.msg or str(error)).strip()
    message = re.sub(r", line \d+, column \d+$", "", message)
    lowered = message.lower()
    if "utf-8" in lowered or "character encoding" in lowered or "encoding error" in lowered:
        what = "not valid UTF-8 text (declare the encoding in <?xml ...?> if it is another)"
    elif "premature end" in lowered or "end of data" in lowered or "couldn't find end" in lowered:
        what = "truncated or unterminated XML"
    elif "document is empty" in lowered or "start tag expected" in lowered:
        what = "not XML (expected an OpenDRIVE document)"
    else:
        what = "malformed XML"
    return XodrError(f"{what}: {message}", label, line, column or None)


def _check_root(root: etree._Element, label: str) -> etree._Element:
    tag = root.tag if isinstance(root.tag, str) else ""
    namespace, local = _split(tag)
    if local != "OpenDRIVE":
        shown = f"{{{namespace}}}{local}" if namespace else local
        raise XodrError(f"root element is <{shown}>, expected <OpenDRIVE>",
                        label, root.sourceline, 1)
    if namespace or root.nsmap:
        _strip_namespaces(root)
    return root


def _split(tag: str) -> tuple[str, str]:
    if tag.startswith("{"):
        namespace, _, local = tag[1:].partition("}")
        return namespace, local
    return "", tag


def _strip_namespaces(root: etree._Element) -> None:
    """Replace ``{ns}name`` by ``name`` on every element and attribute (in place)."""
    for element in root.iter(tag=etree.Element):
        tag = element.tag
        if tag.startswith("{"):
            element.tag = tag.rpartition("}")[2]
        namespaced = [key for key in element.attrib if key.startswith("{")]
        for key in namespaced:
            value = element.attrib.pop(key)
            local = key.rpartition("}")[2]
            # xsi:noNamespaceSchemaLocation and friends: keep, under the local name,
            # unless that would shadow a real attribute.
            if local not in element.attrib:
                element.attrib[local] = value
    etree.cleanup_namespaces(root)
