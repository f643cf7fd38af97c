"""Structure and value-range checks on the XML itself (what the geometric model cannot see).

Not the full XSD (hdgis ships none): the rules a geometric reading depends on. Each
finding names the element and its source line.
"""

from __future__ import annotations

import math

from hdgis.qa.findings import CHECKS, Finding

__all__ = ["schema_findings"]


def _number(el, name: str, required: bool = True, low: float | None = None) -> str | None:
    """What is wrong with attribute ``name`` of ``el``, or None."""
    text = el.get(name)
    if text is None:
        return f"<{el.tag}> lacks {name}" if required else None
    try:
        value = float(text)
    except ValueError:
        return f"<{el.tag}> {name}={text!r} is not a number"
    if not math.isfinite(value):
        return f"<{el.tag}> {name}={text!r} is not finite"
    if low is not None and value < low:
        return f"<{el.tag}> {name}={text!r} is below {low:g}"
    return None


def _f(check: str, message: str, el, road: str | None = None) -> Finding:
    return Finding(check, CHECKS[check][0], f"{message} (line {el.sourceline})", road=road)


def schema_findings(root) -> list[Finding]:
    out = []
    header = root.find("header")
    if header is None:
        out.append(_f("schema.structure", "<OpenDRIVE> has no <header>", root))
    else:
        out += [_f("schema.value", m, header) for m in (_number(header, "revMajor"), _number(header, "revMinor")) if m]
    seen: set[str] = set()
    for road in root.iterfind("road"):
        rid = road.get("id") or ""
        if rid in seen:
            out.append(_f("schema.structure", f"road id {rid!r} used twice", road, rid))
        seen.add(rid)
        msg = _number(road, "length", low=0.0)
        if msg:
            out.append(_f("schema.value", f"road {rid}: {msg}", road, rid))
            continue
        length = float(road.get("length"))
        geoms = road.findall("planView/geometry")
        if not geoms:
            out.append(_f("schema.structure", f"road {rid}: no <planView><geometry>", road, rid))
        for g in geoms:
            for name, low in (("s", 0.0), ("x", None), ("y", None), ("hdg", None), ("length", 0.0)):
                if (m := _number(g, name, low=low)):
                    out.append(_f("schema.value", f"road {rid}: {m}", g, rid))
        out += _lanes(road, rid, length)
        for tag in ("objects/object", "signals/signal"):
            for el in road.iterfind(tag):
                for name, req in (("s", True), ("t", False)):
                    if (m := _number(el, name, required=req)):
                        out.append(_f("schema.value", f"road {rid}: {m}", el, rid))
                s = el.get("s")
                if s is not None and _number(el, "s") is None and not -0.01 <= float(s) <= length + 0.01:
                    out.append(_f("schema.value", f"road {rid}: <{el.tag} id={el.get('id')!r}> s={s} outside "
                                  f"the road [0, {length:g}]", el, rid))
    ids: set[str] = set()
    for junction in root.iterfind("junction"):
        jid = junction.get("id") or ""
        if jid in ids or jid in seen:
            out.append(_f("schema.structure", f"junction id {jid!r} used twice (or by a road)", junction))
        ids.add(jid)
    return out


def _lanes(road, rid: str, length: float) -> list[Finding]:
    out = []
    last = -math.inf
    sections = road.findall("lanes/laneSection")
    if not sections:
        out.append(_f("schema.structure", f"road {rid}: no <lanes><laneSection>", road, rid))
    for sec in sections:
        if (m := _number(sec, "s", low=0.0)):
            out.append(_f("schema.value", f"road {rid}: {m}", sec, rid))
            continue
        s0 = float(sec.get("s"))
        if s0 <= last or s0 > length + 0.01:
            out.append(_f("schema.value", f"road {rid}: <laneSection s={sec.get('s')}> not increasing or beyond "
                          f"the road's length {length:g}", sec, rid))
        last = s0
        centre = sec.findall("center/lane")
        if len(centre) != 1:
            out.append(_f("schema.structure", f"road {rid}: laneSection s={s0:g} has {len(centre)} centre lanes, "
                          "expected 1", sec, rid))
        for side, sign in (("left", 1), ("right", -1)):
            lanes = sec.findall(f"{side}/lane")
            try:
                got = sorted(int(el.get("id")) * sign for el in lanes)
            except (TypeError, ValueError):
                out.append(_f("schema.value", f"road {rid}: a {side} lane id is not an integer", sec, rid))
                continue
            if got != list(range(1, len(lanes) + 1)):
                out.append(_f("schema.structure", f"road {rid}: laneSection s={s0:g} {side} lane ids "
                              f"{sorted(g * sign for g in got)} are not {'1..n' if sign > 0 else '-1..-n'}", sec, rid))
            for el in lanes:
                records = el.findall("width") + el.findall("border")
                if not records:
                    out.append(_f("schema.structure", f"road {rid}: lane {el.get('id')} has no <width> or <border>",
                                  el, rid))
                for rec in records:
                    for name in ("sOffset", "a", "b", "c", "d"):
                        if (m := _number(rec, name, low=0.0 if name == "sOffset" else None)):
                            out.append(_f("schema.value", f"road {rid} lane {el.get('id')}: {m}", rec, rid))
    return out
