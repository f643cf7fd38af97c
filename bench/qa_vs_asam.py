"""hdgis qa beside the ASAM Quality Checker for OpenDRIVE, on the defect maps and ../shared.

    PYTHONPATH=$PWD .venv/bin/python bench/qa_vs_asam.py --asam /path/to/qc_opendrive

The ASAM checker (PyPI ``asam-qc-opendrive``, not a dependency of hdgis) is run as its own
executable with a config naming one file; its .xqar result lists issues per rule. Prints,
per map, hdgis' error/warning counts per check id and ASAM's issue counts per rule (rules
it skipped, e.g. for OpenDRIVE < 1.7, are marked "skip"). The defect maps are written with
revMinor=7 so that ASAM runs every rule on them.
"""

from __future__ import annotations

import argparse
import shutil
import subprocess
import sys
import tempfile
import warnings
from collections import Counter
from pathlib import Path

from lxml import etree

REPO = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(REPO))

from hdgis.errors import XodrWarning  # noqa: E402
from hdgis.qa import check_map  # noqa: E402
from hdgis.qa.testmaps import DEFECTS, make_map  # noqa: E402

_CONFIG = """<?xml version="1.0" encoding="UTF-8"?>
<Config><Param name="InputFile" value="{input}"/>
<CheckerBundle application="xodrBundle"><Param name="resultFile" value="{result}"/></CheckerBundle></Config>
"""


def asam(exe: str, path: Path, work: Path) -> dict[str, str | int]:
    """ASAM's issue count per rule (short rule name), or "skip" for skipped rules."""
    config, result = work / "config.xml", work / "result.xqar"
    result.unlink(missing_ok=True)
    config.write_text(_CONFIG.format(input=path.resolve(), result=result))
    subprocess.run([exe, "-c", str(config)], check=True, capture_output=True, cwd=work)
    out: dict[str, str | int] = {}
    for checker in etree.parse(str(result)).getroot().iter("Checker"):
        rule = checker.find("AddressedRule")
        name = rule.get("ruleUID").split(":")[-1] if rule is not None else checker.get("checkerId")
        out[name] = "skip" if checker.get("status") == "skipped" else len(checker.findall("Issue"))
    return out


def ours(path: Path) -> Counter:
    with warnings.catch_warnings():
        warnings.simplefilter("ignore", XodrWarning)
        return Counter(check_map(path).counts())


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    parser.add_argument("--asam", default=shutil.which("qc_opendrive"), help="the qc_opendrive executable")
    parser.add_argument("--as-1.7", dest="as17", action="store_true",
                        help="give ASAM a copy whose header says revMinor=7, so that it runs the rules it "
                             "skips for older files (the content is not changed otherwise)")
    parser.add_argument("maps", nargs="*", type=Path, help="maps (default: defect maps, sample town, ../shared)")
    args = parser.parse_args()
    work = Path(tempfile.mkdtemp())
    maps = list(args.maps)
    if not maps:
        for i, (name, (change, *_)) in enumerate(sorted(DEFECTS.items())):
            p = work / f"defect{i}.xodr"
            p.write_text(make_map(minor=7, **change))
            maps.append((name, p))
        clean = work / "clean.xodr"
        clean.write_text(make_map(minor=7))
        maps.append(("clean two-road map", clean))
        maps.append(("sample_data/town.xodr", REPO / "sample_data/town.xodr"))
        maps += [(p.stem, p) for p in sorted((REPO.parent / "shared/data/xodr").glob("*.xodr"))]
    else:
        maps = [(p.name, p) for p in maps]
    for name, path in maps:
        mine = ours(path)
        if args.as17:
            tree = etree.parse(str(path))
            header = tree.getroot().find("header")
            if header is not None and header.get("revMinor") not in (None, "7", "8"):
                header.set("revMinor", "7")
                path = work / f"as17_{Path(path).name}"
                tree.write(str(path))
        theirs = asam(args.asam, path, work) if args.asam else {}
        found = {k: v for k, v in theirs.items() if v not in (0, "skip")}
        skipped = sum(v == "skip" for v in theirs.values())
        print(f"| {name} | {', '.join(f'{k} {v}' for k, v in sorted(mine.items())) or '-'} | "
              f"{', '.join(f'{k} {v}' for k, v in sorted(found.items())) or '-'} | {skipped} skipped |")


if __name__ == "__main__":
    main()
