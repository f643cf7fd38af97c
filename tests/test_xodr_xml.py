"""Safe, located loading of OpenDRIVE XML (hdgis.xodr.xml.load_xml)."""

from __future__ import annotations

from pathlib import Path

import pytest
from lxml import etree

from hdgis.errors import HdgisError, InputError, XodrError
from hdgis.xodr.xml import ASAM_NAMESPACE, load_xml

from conftest import shared_xodr_files

MINIMAL = b"""<?xml version="1.0" encoding="UTF-8"?>
<OpenDRIVE>
  <header revMajor="1" revMinor="6"/>
  <road id="7" length="10" junction="-1">
    <planView><geometry s="0" x="0" y="0" hdg="0" length="10"><line/></geometry></planView>
  </road>
</OpenDRIVE>
"""


def _error(source, **kw) -> XodrError:
    with pytest.raises(XodrError) as info:
        load_xml(source, **kw)
    return info.value


def test_minimal_document_keeps_sourceline() -> None:
    root = load_xml(MINIMAL)
    assert root.tag == "OpenDRIVE"
    road = root.find("road")
    assert road.get("id") == "7"
    assert road.sourceline == 4
    assert root.find("road/planView/geometry/line").sourceline == 5


def test_path_and_str_are_accepted(tmp_path: Path) -> None:
    f = tmp_path / "m.xodr"
    f.write_bytes(MINIMAL)
    assert load_xml(f).find("road").get("id") == "7"
    assert load_xml(str(f)).find("header").get("revMinor") == "6"


def test_asam_namespace_is_stripped_from_tags_and_attributes() -> None:
    data = (f'<OpenDRIVE xmlns="{ASAM_NAMESPACE}" '
            'xmlns:xsi="http://www.w3.org/2001/XMLSchema-instance" '
            'xsi:noNamespaceSchemaLocation="x.xsd">\n'
            '<header revMajor="1" revMinor="7"/>\n<road id="1"><planView/></road></OpenDRIVE>').encode()
    root = load_xml(data)
    assert root.tag == "OpenDRIVE"
    assert [c.tag for c in root] == ["header", "road"]
    assert root.find("road/planView") is not None  # plain-name search works
    assert root.find("road").sourceline == 3
    assert all("{" not in key for el in root.iter() for key in el.attrib)
    assert root.get("noNamespaceSchemaLocation") == "x.xsd"
    assert b"xmlns" not in etree.tostring(root)


def test_comments_and_processing_instructions_are_dropped() -> None:
    root = load_xml(b"<OpenDRIVE><!-- note --><?pi x?><header/><!-- x --></OpenDRIVE>")
    assert [c.tag for c in root] == ["header"]


def test_bom_and_declared_latin1_are_read() -> None:
    assert load_xml(b"\xef\xbb\xbf" + MINIMAL).tag == "OpenDRIVE"
    latin = b'<?xml version="1.0" encoding="ISO-8859-1"?><OpenDRIVE><header name="M\xfcnchen"/></OpenDRIVE>'
    assert load_xml(latin).find("header").get("name") == "M\u00fcnchen"


def test_undeclared_non_utf8_is_refused_with_position() -> None:
    error = _error(b'<OpenDRIVE>\n<header name="M\xfcnchen"/></OpenDRIVE>', name="m.xodr")
    assert "UTF-8" in str(error)
    assert (error.path, error.line) == ("m.xodr", 2)
    assert str(error).startswith("m.xodr:2:")


def test_not_xml() -> None:
    error = _error(b"this is not XML at all\n", name="junk.xodr")
    assert str(error).startswith("junk.xodr:1:1:")
    assert "not XML" in str(error)


def test_truncated_xml_reports_libxml2_position() -> None:
    data = MINIMAL[: MINIMAL.index(b"<line/>")]
    error = _error(data, name="cut.xodr")
    assert "truncated" in str(error)
    lines = data.split(b"\n")
    assert error.line == len(lines)  # libxml2 reports the end of the data
    assert error.column is not None and error.column >= 1
    assert str(error).startswith(f"cut.xodr:{error.line}:{error.column}:")


def test_mismatched_tag_is_located() -> None:
    error = _error(b"<OpenDRIVE>\n<road>\n</raod>\n</OpenDRIVE>", name="m.xodr")
    assert error.line == 3
    assert "mismatch" in str(error)


def test_wrong_root_is_located() -> None:
    error = _error(b'<?xml version="1.0"?>\n\n<osm version="0.6"><node/></osm>', name="m.osm")
    assert str(error) == "m.osm:3:1: root element is <osm>, expected <OpenDRIVE>"


def test_namespaced_wrong_root_names_the_namespace() -> None:
    error = _error(b'<x:Foo xmlns:x="urn:y"/>')
    assert "{urn:y}Foo" in str(error)


@pytest.mark.parametrize("data", [b"", b"   \n\t"])
def test_empty_document(data: bytes) -> None:
    error = _error(data, name="e.xodr")
    assert str(error).startswith("e.xodr:1:1:") and "empty" in str(error)


def test_missing_file_and_directory(tmp_path: Path) -> None:
    missing = tmp_path / "nope.xodr"
    error = _error(missing)
    assert str(error) == f"{missing}: no such file"
    assert isinstance(error, InputError) and error.exit_code == 2
    assert "directory" in str(_error(tmp_path))


XXE = b"""<?xml version="1.0"?>
<!DOCTYPE OpenDRIVE [
  <!ENTITY xxe SYSTEM "file:///etc/passwd">
]>
<OpenDRIVE><header name="&xxe;"/></OpenDRIVE>
"""

BILLION_LAUGHS = (b'<?xml version="1.0"?>\n<!DOCTYPE lolz [\n <!ENTITY lol "lol">\n'
                  + b"".join(b' <!ENTITY lol%d "%s">\n' % (i, (b"&lol%d;" % (i - 1) if i > 1 else b"&lol;") * 10)
                             for i in range(1, 10))
                  + b"]>\n<OpenDRIVE><header name=\"&lol9;\"/></OpenDRIVE>\n")

PARAMETER_ENTITY = b"""<!DOCTYPE x [<!ENTITY % remote SYSTEM "http://127.0.0.1:9/x.dtd"> %remote;]>
<OpenDRIVE/>"""


@pytest.mark.parametrize("data, line", [(XXE, 3), (BILLION_LAUGHS, 3), (PARAMETER_ENTITY, 1)],
                         ids=["external-entity", "billion-laughs", "parameter-entity"])
def test_entity_declarations_are_refused_not_expanded(data: bytes, line: int) -> None:
    error = _error(data, name="evil.xodr")
    assert "entity" in str(error).lower() and "refused" in str(error)
    assert error.line == line
    assert "root:" not in str(error)  # nothing of /etc/passwd leaked into the message


def test_entities_are_refused_even_past_a_long_prolog() -> None:
    # The pre-scan covers the whole prolog, not just its first kilobytes.
    data = b'<?xml version="1.0"?>\n<!--' + b"x" * 200_000 + b"-->\n" + BILLION_LAUGHS.split(b"\n", 1)[1]
    error = _error(data)
    assert "entity" in str(error).lower()


def test_plain_doctype_without_entities_is_fine() -> None:
    data = b'<!DOCTYPE OpenDRIVE SYSTEM "http://127.0.0.1:9/od.dtd">\n<OpenDRIVE><header/></OpenDRIVE>'
    assert [c.tag for c in load_xml(data)] == ["header"]  # the DTD is never fetched


def test_undefined_entity_reference_is_an_error() -> None:
    error = _error(b"<OpenDRIVE>\n<header name='&nope;'/></OpenDRIVE>")
    assert error.line == 2 and "nope" in str(error)


def test_errors_are_hdgis_errors() -> None:
    assert issubclass(XodrError, HdgisError)
    assert _error(b"<a").exit_code == 2


@pytest.mark.parametrize("path", shared_xodr_files(), ids=lambda p: p.stem)
def test_public_files_load(path: Path) -> None:
    root = load_xml(path)
    assert root.tag == "OpenDRIVE"
    assert root.find("header") is not None
    assert root.find("road") is not None
    assert all(isinstance(el.tag, str) and "{" not in el.tag for el in root.iter())
