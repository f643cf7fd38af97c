"""Fuzzing the native OpenDRIVE engine with mutated real maps.

Property: whatever the bytes, :func:`hdgis.xodr.read_xodr` either returns the
layers or raises an :class:`hdgis.errors.XodrError` naming the place -- never a bare
``ValueError``, ``IndexError``, ``MemoryError``, a hang, or a crash.

Mutations of the small public files in ../shared/data/xodr: truncation, byte
flips, attributes (geometric ones more often) set to negative / NaN / huge / empty /
non-numbers, deleted elements and attributes, duplicated elements, children
in reversed order.

Run as a script to explore many more mutations and write the distinct
failures for the engine's author::

    .venv/bin/python tests/test_xodr_fuzz.py --examples 400 --out build/xodr_fuzz_findings.md
"""

from __future__ import annotations

import contextlib
import copy
import resource
import signal
import tempfile
import traceback
import warnings
from dataclasses import dataclass
from functools import lru_cache
from pathlib import Path

import pytest
from hypothesis import HealthCheck, given, note, settings
from hypothesis import strategies as st
from lxml import etree

from conftest import SHARED_XODR
from hdgis.errors import XodrError

#: Small files only, so that one conversion stays well under a second.
SMALL_FILES = ("esmini__crest-curve.xodr", "esmini__straight_500_superelevation_elevation_curve.xodr",
               "esmini__roadmarks.xodr", "commonroad-scenario-designer__poly3_and_border_record.xodr",
               "esmini__parking_demo.xodr", "esmini__fabriksgatan.xodr")
FILES = tuple(name for name in SMALL_FILES if (SHARED_XODR / name).exists())

BAD_VALUES = ("-1", "-5e3", "0", "nan", "NaN", "inf", "-inf", "1e308", "-1e308", "1e30", "1e-320",
              "", "abc", "1,5", "0x10", "99999999999999999999")
#: Attributes that drive geometry (sizes, positions, polynomial coefficients): mutated more often.
KEY_ATTRIBUTES = frozenset({"length", "s", "sOffset", "ds", "a", "b", "c", "d", "aU", "bU", "cU", "dU",
                            "aV", "bV", "cV", "dV", "curvature", "curvStart", "curvEnd", "width",
                            "height", "radius", "distance", "tOffset", "t", "zOffset", "x", "y",
                            "hdg", "space", "u", "v", "z", "widthStart", "widthEnd", "lengthStart",
                            "lengthEnd", "heightStart", "heightEnd", "tStart", "tEnd", "id"})
#: Seconds one conversion may take before it counts as a hang.
TIME_LIMIT_S = 20
#: Extra address space one conversion may claim before it counts as a memory blow-up.
MEMORY_HEADROOM = 2 << 30


@dataclass(frozen=True)
class Mutation:
    """One reproducible change to one file (``describe()`` says what, for the findings)."""

    file: str
    kind: str  # truncate | flip | attribute | key-attribute | drop-attribute | drop-element
    #          | duplicate | reverse-children
    index: int  # byte offset or element index (modulo the file's size/count)
    detail: str = ""  # the new attribute value (kinds "attribute", "key-attribute" only)

    def describe(self) -> str:
        value = f", {self.detail!r}" if self.kind.endswith("attribute") and self.kind[0] != "d" else ""
        return f"{self.kind}(index={self.index}{value})"


@lru_cache(maxsize=None)
def _original(name: str) -> tuple[bytes, etree._Element]:
    data = (SHARED_XODR / name).read_bytes()
    return data, etree.fromstring(data, etree.XMLParser(remove_comments=True, resolve_entities=False))


def apply(mutation: Mutation) -> tuple[bytes, str]:
    """The mutated document and a human description naming the element touched."""
    data, root = _original(mutation.file)
    if mutation.kind == "truncate":
        cut = mutation.index % len(data)
        return data[:cut], f"truncated at byte {cut} of {len(data)}"
    if mutation.kind == "flip":
        at = mutation.index % len(data)
        mask = (mutation.index // len(data)) % 255 + 1  # the rest of the index picks the bits
        out = bytearray(data)
        out[at] ^= mask
        return bytes(out), f"byte {at} ^= {mask:#04x} ({data[at:at + 1]!r} -> {bytes(out[at:at + 1])!r})"
    root = copy.deepcopy(root)
    elements = [el for el in root.iter() if isinstance(el.tag, str)]
    if mutation.kind in ("attribute", "key-attribute", "drop-attribute"):
        with_attrs = [(el, key) for el in elements for key in el.attrib
                      if mutation.kind != "key-attribute" or key in KEY_ATTRIBUTES]
        element, key = with_attrs[mutation.index % len(with_attrs)]
        where = f"<{element.tag} {key}> (line {element.sourceline})"
        if mutation.kind in ("attribute", "key-attribute"):
            old = element.get(key)
            element.set(key, mutation.detail)
            what = f"{where}: {old!r} -> {mutation.detail!r}"
        else:
            del element.attrib[key]
            what = f"{where} deleted"
    else:
        children = elements[1:]  # never the root itself
        element = children[mutation.index % len(children)]
        where = f"<{element.tag}> (line {element.sourceline})"
        parent = element.getparent()
        if mutation.kind == "drop-element":
            parent.remove(element)
            what = f"{where} deleted"
        elif mutation.kind == "reverse-children":
            element = parent  # e.g. geometries or lane sections out of s order
            where = f"<{element.tag}> (line {element.sourceline})"
            children = list(element)
            for child in children:
                element.remove(child)
            element.extend(reversed(children))
            what = f"children of {where} reversed"
        else:
            parent.insert(parent.index(element), copy.deepcopy(element))
            what = f"{where} duplicated"
    return etree.tostring(root, xml_declaration=True, encoding="UTF-8"), what


KINDS = ("truncate", "flip", "attribute", "key-attribute", "key-attribute", "key-attribute",
         "drop-attribute", "drop-element", "duplicate", "reverse-children")

mutations = st.builds(
    Mutation,
    file=st.sampled_from(FILES or ("none",)),
    kind=st.sampled_from(KINDS),
    index=st.integers(min_value=0, max_value=10**7),
    detail=st.sampled_from(BAD_VALUES),
)


class Hang(Exception):
    """A conversion ran past TIME_LIMIT_S."""


@contextlib.contextmanager
def bounded(seconds: int = TIME_LIMIT_S, headroom: int = MEMORY_HEADROOM):
    """Turn a hang into :class:`Hang` and a memory blow-up into MemoryError, for one call."""
    def on_alarm(signum, frame):
        raise Hang(f"still running after {seconds} s")

    soft, hard = resource.getrlimit(resource.RLIMIT_AS)
    current = _address_space()
    limit = current + headroom if current else resource.RLIM_INFINITY
    if hard != resource.RLIM_INFINITY:
        limit = min(limit, hard)
    previous = signal.signal(signal.SIGALRM, on_alarm)
    resource.setrlimit(resource.RLIMIT_AS, (limit, hard))
    signal.alarm(seconds)
    try:
        yield
    finally:
        signal.alarm(0)
        signal.signal(signal.SIGALRM, previous)
        resource.setrlimit(resource.RLIMIT_AS, (soft, hard))


def _address_space() -> int:
    try:
        for line in Path("/proc/self/status").read_text().splitlines():
            if line.startswith("VmSize:"):
                return int(line.split()[1]) * 1024
    except OSError:
        pass
    return 0


def run_one(mutation: Mutation) -> tuple[str, str, BaseException | None]:
    """Convert the mutated file: ``(outcome, what was mutated, unexpected exception or None)``."""
    from hdgis.xodr import read_xodr

    document, what = apply(mutation)
    with tempfile.TemporaryDirectory() as folder:
        path = Path(folder) / mutation.file
        path.write_bytes(document)
        with warnings.catch_warnings():
            warnings.simplefilter("ignore")
            try:
                with bounded():
                    read_xodr(path, engine="native")
            except XodrError:  # the only clean refusal: an engine bug is a failure
                return "refused", what, None
            except (Exception, Hang) as error:  # noqa: BLE001 - exactly what we are looking for
                return "failed", what, error
    return "read", what, None


@pytest.mark.skipif(not FILES, reason=f"{SHARED_XODR} absent")
# derandomize: CI draws the same 60 mutations every run, so a red run is this commit's doing;
# the script below explores new ones (``--seed``)
@settings(max_examples=60, deadline=None, suppress_health_check=[HealthCheck.too_slow],
          print_blob=True, derandomize=True)
@given(mutation=mutations)
def test_mutated_maps_are_read_or_refused_cleanly(mutation: Mutation) -> None:
    outcome, what, error = run_one(mutation)
    note(f"{mutation.file}: {mutation.describe()}: {what}")
    if error is not None:
        tail = "".join(traceback.format_exception(error)[-6:])
        pytest.fail(f"{mutation.file}: {what}: {type(error).__name__} instead of an XodrError\n{tail}")


# ----------------------------------------------------------------------------- findings report

def _signature(error: BaseException) -> tuple[str, str]:
    """Exception type and the innermost hdgis frame: one finding per distinct bug."""
    frames = traceback.extract_tb(error.__traceback__)
    ours = [f for f in frames if "/hdgis/" in f.filename] or frames
    where = f"{Path(ours[-1].filename).name}:{ours[-1].lineno} in {ours[-1].name}" if ours else "?"
    return type(error).__name__, where


def explore(examples: int, seed: int = 0, files: tuple[str, ...] = FILES) -> dict[tuple[str, str], list]:
    """Run ``examples`` random mutations of ``files``; the failures grouped by signature."""
    import random

    rng = random.Random(seed)
    outcomes: dict[str, int] = {}
    kinds = KINDS
    found: dict[tuple[str, str], list] = {}
    for _ in range(examples):
        mutation = Mutation(rng.choice(files), rng.choice(kinds), rng.randrange(10**7),
                            rng.choice(BAD_VALUES))
        outcome, what, error = run_one(mutation)
        outcomes[outcome] = outcomes.get(outcome, 0) + 1
        if error is not None:
            found.setdefault(_signature(error), []).append((mutation, what, error))
    print("outcomes:", ", ".join(f"{n} {k}" for k, n in sorted(outcomes.items())))
    return found


MARKER = "<!-- generated by tests/test_xodr_fuzz.py below; text above it is kept -->"


def write_findings(found: dict, out: Path, examples: int, seed: int, all_files: bool = False) -> None:
    """Write the findings; notes written by hand above :data:`MARKER` survive a rerun."""
    kept = ""
    if out.exists() and MARKER in out.read_text():
        kept = out.read_text().split(MARKER)[0]
    lines = [kept + MARKER, "", "# Fuzz findings for the native OpenDRIVE engine (hdgis.xodr.read_xodr)", "",
             f"Produced by `.venv/bin/python tests/test_xodr_fuzz.py --examples {examples} "
             f"--seed {seed}{' --all-files' if all_files else ''}` (mutations of "
             f"{'all' if all_files else 'the small'} files of ../shared/data/xodr).",
             "Each section is one distinct failure: an exception other than XodrError "
             "(or a hang / memory blow-up). Expected: read the map, or raise XodrError naming "
             "the road and element.", "",
             f"{len(found)} distinct failure(s) in {examples} mutations.", ""]
    for n, ((kind, where), cases) in enumerate(sorted(found.items(), key=lambda kv: -len(kv[1])), 1):
        mutation, what, error = cases[0]
        tail = "".join(traceback.format_exception(error)[-8:]).rstrip()
        lines += [f"## {n}. {kind} at {where} ({len(cases)} case(s))", "",
                  f"- file: `{mutation.file}`", f"- mutation: `{mutation.describe()}`: {what}",
                  f"- message: `{str(error)[:300]}`"]
        for other, other_what, _ in cases[1:4]:
            lines.append(f"- also: `{other.file}` {other.describe()}: {other_what}")
        lines += ["", "```", tail, "```", ""]
    out.parent.mkdir(parents=True, exist_ok=True)
    out.write_text("\n".join(lines))


if __name__ == "__main__":
    import argparse

    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--examples", type=int, default=300)
    parser.add_argument("--seed", type=int, default=0)
    parser.add_argument("--all-files", action="store_true",
                        help="every file of ../shared/data/xodr, not only the small ones")
    parser.add_argument("--out", type=Path, default=Path(__file__).resolve().parents[1]
                        / "build" / "xodr_fuzz_findings.md")
    arguments = parser.parse_args()
    if not FILES:
        raise SystemExit(f"{SHARED_XODR} absent: nothing to fuzz")
    chosen = tuple(sorted(p.name for p in SHARED_XODR.glob("*.xodr"))) if arguments.all_files else FILES
    results = explore(arguments.examples, arguments.seed, chosen)
    write_findings(results, arguments.out, arguments.examples, arguments.seed, arguments.all_files)
    print(f"{sum(len(v) for v in results.values())} failing mutations, {len(results)} distinct; "
          f"written to {arguments.out}")
