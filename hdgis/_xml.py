"""XML attribute quoting without :mod:`xml.sax.saxutils`, whose import pulls in
``urllib.request``, ``http.client`` and ``email`` (tens of milliseconds of every
``hdgis xodr2gpkg`` run that writes styles)."""

from __future__ import annotations

_ESCAPES = (("&", "&amp;"), (">", "&gt;"), ("<", "&lt;"), ("\n", "&#10;"), ("\r", "&#13;"), ("\t", "&#9;"))


def quoteattr(data: str) -> str:
    """``data`` escaped and quoted as an XML attribute value, as ``xml.sax.saxutils.quoteattr`` does.

    >>> quoteattr('a<b & "c"'), quoteattr("it's"), quoteattr('''"it's"''')
    ('\\'a&lt;b &amp; "c"\\'', '"it\\'s"', '"&quot;it\\'s&quot;"')
    """
    for char, entity in _ESCAPES:
        data = data.replace(char, entity)
    if '"' in data:
        if "'" in data:
            return '"%s"' % data.replace('"', "&quot;")
        return "'%s'" % data
    return '"%s"' % data
