"""Bad input for every command: the real ``hdgis`` in a subprocess, bounded in time and memory.

Each case runs one command on a hostile input (a corrupt or lying LAS/LAZ header,
a size that input controls, an option out of range, markup in user text, a deep or
long pipeline, a singular transform, a CRS naming a remote grid) and asserts what
the README promises: the documented exit status (2 for bad input, 0 where the input
is legal), no traceback, one error line naming the file or option, and no output
left behind. The fixtures are small files made here, at test time.

Each case runs under RLIMIT_AS (:data:`MEMORY_LIMIT`) and a :data:`TIME_LIMIT`, two
at a time (the whole corpus takes about two minutes on two busy cores):
a command that hangs or allocates without bound fails its case instead of the machine.
"""

from __future__ import annotations

import json
import os
import struct
import subprocess
import sys
from collections import Counter
from concurrent.futures import ThreadPoolExecutor
from dataclasses import dataclass
from pathlib import Path

import numpy as np
import pytest

from hdgis.lasio import PointCloud, write_cloud

#: Address space a case may use (bytes): a command that allocates from hostile input
#: without a bound fails here instead of swapping the machine.
MEMORY_LIMIT = 3 * 2**30
#: Seconds a case may take; every refusal here comes before any real work.
TIME_LIMIT = 30
REPO = Path(__file__).resolve().parents[1]


# ----------------------------------------------------------------------------- fixtures

def _road(road_id: int, y: float, length: float) -> str:
    return f"""
  <road name="r{road_id}" length="{length}" id="{road_id}" junction="-1">
    <planView><geometry s="0" x="0" y="{y}" hdg="0" length="{length}"><line/></geometry></planView>
    <lanes><laneSection s="0">
      <left><lane id="1" type="driving" level="false"><width sOffset="0" a="3.5" b="0" c="0" d="0"/>
        </lane></left>
      <center><lane id="0" type="none" level="false"/></center>
      <right><lane id="-1" type="driving" level="false"><width sOffset="0" a="3.5" b="0" c="0" d="0"/>
        <roadMark sOffset="0" type="solid" weight="standard" color="white" width="0.15"/></lane></right>
    </laneSection></lanes>
  </road>"""


def _xodr(roads: int = 1, length: float = 100.0, geo: str | None = None) -> str:
    header = '<header revMajor="1" revMinor="6" name="hostile">'
    if geo is not None:
        header += f"<geoReference><![CDATA[{geo}]]></geoReference>"
    body = "".join(_road(i + 1, 30.0 * i, length) for i in range(roads))
    return f'<?xml version="1.0" encoding="UTF-8"?>\n<OpenDRIVE>\n  {header}</header>{body}\n</OpenDRIVE>\n'


def _patched(data: bytes, fmt: str, offset: int, value) -> bytes:
    out = bytearray(data)
    struct.pack_into(fmt, out, offset, value)
    return bytes(out)


@pytest.fixture(scope="module")
def inputs(tmp_path_factory) -> dict[str, Path]:
    """Every input of the corpus, by name (made once for the module)."""
    folder = tmp_path_factory.mktemp("hostile_inputs")
    rng = np.random.default_rng(0)
    n = 2000
    xyz = np.column_stack([rng.uniform(0, 50, n), rng.uniform(-5, 5, n), rng.normal(0, 0.01, n)])
    dims = {"class_id": rng.integers(10, 12, n).astype(np.int16),
            "truth": rng.integers(10, 12, n).astype(np.int16),
            "classification": np.full(n, 11, np.uint8),
            "intensity": rng.integers(0, 65535, n).astype(np.uint16)}
    paths = {name: folder / name for name in ("good.las", "good.laz", "big.las")}
    for path in paths.values():
        write_cloud(path, PointCloud(xyz, dims))
    # filters.normal's neighbourhoods of every point: 8000² neighbours do not fit in the limit
    write_cloud(paths["big.las"], PointCloud(rng.uniform(0, 50, (8000, 3))), overwrite=True)
    las = paths["good.las"].read_bytes()
    laz = paths["good.laz"].read_bytes()
    point_offset = struct.unpack_from("<I", las, 96)[0]
    laz_offset = struct.unpack_from("<I", laz, 96)[0]
    hostile = {
        # the 375-byte file: a header claiming 0xFFFFFFFF VLRs
        "vlr_count.las": _patched(las, "<I", 100, 0xFFFFFFFF)[:375],
        # the first VLR declares 65535 bytes, past the point data
        "vlr_size.las": _patched(las, "<H", 375 + 20, 65535),
        "junk.las": b"LASF" + rng.integers(0, 256, 4000, dtype=np.uint8).tobytes(),
        "truncated.las": las[:point_offset + (len(las) - point_offset) // 2],
        "nan_scale.las": _patched(las, "<d", 131, float("nan")),
        "zero_scale.las": _patched(las, "<d", 139, 0.0),
        "inf_offset.las": _patched(las, "<d", 163, float("inf")),
        # the compressed points overwritten with zeros after the chunk table offset
        "bad_chunk.laz": laz[:laz_offset + 16] + bytes(400) + laz[laz_offset + 416:],
        "chunk_table.laz": _patched(laz, "<q", laz_offset, 2**40),
        # a LAS 1.4 point count of 2^40 in a LAZ (whose size does not bound the count)
        "huge_count.laz": _patched(laz, "<Q", 247, 2**40),
    }
    for name, data in hostile.items():
        (folder / name).write_bytes(data)
        paths[name] = folder / name
    texts = {
        "road.xodr": _xodr(),
        # a valid OpenDRIVE file without a single road
        "no_roads.xodr": _xodr(roads=0),
        "many_roads.xodr": _xodr(roads=100, length=2000.0),
        "remote_grid.xodr": _xodr(geo="+proj=tmerc +lat_0=0 +nadgrids=@http://example.com/grid.tif +type=crs"),
        "init.xodr": _xodr(geo="+init=epsg:25832"),
        "deep.json": "[" * 100_000 + "]" * 100_000,
        "many.json": json.dumps([str(paths["big.las"])] + [{"type": "filters.decimation", "step": 1}]
                                * 10_000 + ["OUT/out.las"]),
        "normal.json": json.dumps([str(paths["big.las"]), {"type": "filters.normal", "knn": 10**9},
                                   "OUT/normals.las"]),
        "vote.json": json.dumps([str(paths["big.las"]), {"type": "filters.neighborclassifier", "k": 10**9,
                                                          "dimension": "Classification"}, "OUT/voted.las"]),
        "read_vlr.json": json.dumps([str(paths["vlr_count.las"]), "OUT/out.las"]),
        "read_chunk.json": json.dumps([str(paths["bad_chunk.laz"]), "OUT/out.las"]),
        # a step past 64 bits (PDAL's options are int64): once an IndexError from numpy
        "huge_step.json": json.dumps([str(paths["good.las"]), {"type": "filters.decimation", "step": 10**30},
                                      "OUT/out.las"]),
        "far.json": json.dumps({"matrix": [[1, 0, 0, 1e7], [0, 1, 0, 1e7], [0, 0, 1, 0], [0, 0, 0, 1]]}),
        "singular.json": json.dumps({"matrix": [[0, 0, 0, 1], [0, 0, 0, 2], [0, 0, 0, 3], [0, 0, 0, 1]]}),
    }
    shipped = (REPO / "hdgis" / "data" / "classes.toml").read_text()
    texts["huge_id.toml"] = shipped.replace("id = 0\n", "id = 100000000000\n", 1)
    texts["math.toml"] = shipped.replace('"roadmark"', '"road$\\\\frac{x$mark"')
    for name, text in texts.items():
        (folder / name).write_text(text)
        paths[name] = folder / name
    # a GeoPackage whose only Lane is one triangle 10^7 m across
    import geopandas as gpd
    import shapely

    giant = shapely.MultiPolygon([shapely.Polygon([(0, 0, 0), (1e7, 0, 0), (0, 1e7, 0)])])
    gpd.GeoDataFrame({"Type": ["driving"], "RoadID": ["1"], "LaneID": [-1]}, geometry=[giant],
                     crs="EPSG:25832").to_file(folder / "giant.gpkg", layer="Lane", driver="GPKG")
    paths["giant.gpkg"] = folder / "giant.gpkg"
    # checkpoints: plain text (torch's legacy unpickler once raised KeyError on it) and a
    # torch.save archive whose pickle calls os.system (weights_only must refuse it)
    (folder / "text.pt").write_text("not a model\n")
    import torch

    torch.save({"format": "hdgis.learn/1", "payload": _Evil()}, folder / "evil.pt")
    paths.update({name: folder / name for name in ("text.pt", "evil.pt")})
    # a FIFO with no writer: opening it to read blocks for ever
    for name in ("fifo.las", "fifo.xodr", "fifo.gpkg", "fifo.toml"):
        os.mkfifo(folder / name)
        paths[name] = folder / name
    # training configs with values outside [train]/[data]/[model] limits, and one whose only scan is empty
    write_cloud(folder / "empty.las", PointCloud(np.zeros((0, 3)), {"class_id": np.zeros(0, np.int16)}))
    for name, line in (("epochs", "epochs = -3"), ("lr", "lr = nan"), ("k", "k = 0"), ("batch", "batch = 0"),
                       ("seed", "seed = -1"), ("widths", "widths = [0, -1, 1000000000]"),
                       ("empty", "")):
        section = "model" if name == "widths" else "data" if name in ("k", "empty") else "train"
        scan = folder / ("empty.las" if name == "empty" else "good.las")
        text = f'[data]\ntrain = ["{scan}"]\nremap = "thesis9"\n'
        text += f"{line}\n" if section == "data" else f"[{section}]\n{line}\n"
        (folder / f"learn_{name}.toml").write_text(text)
        paths[f"learn_{name}.toml"] = folder / f"learn_{name}.toml"
    return paths


class _Evil:
    """Unpickling this runs a shell command: a checkpoint holding it must be refused."""

    def __reduce__(self):
        return (os.system, ("echo hostile-checkpoint-ran",))


# ----------------------------------------------------------------------------- the corpus

@dataclass(frozen=True)
class Case:
    """One command line (``{name}`` = an input, ``OUT`` = this case's output folder)."""

    command: str
    kind: str
    args: tuple[str, ...]
    names: str  # what the one error line must name (a file or an option)
    exit_code: int = 2


def _las_cases(command: str, template: tuple[str, ...], files: tuple[str, ...]) -> list[Case]:
    return [Case(command, f"corrupt LAS/LAZ {name}", tuple(a.replace("{las}", "{" + name + "}") for a in template),
                 name) for name in files]


ALL_LAS = ("vlr_count.las", "vlr_size.las", "junk.las", "truncated.las", "nan_scale.las", "zero_scale.las",
           "inf_offset.las", "bad_chunk.laz", "chunk_table.laz", "huge_count.laz")
SOME_LAS = ("vlr_count.las", "junk.las", "truncated.las", "nan_scale.las", "bad_chunk.laz", "huge_count.laz")

CASES: list[Case] = [
    *_las_cases("info", ("info", "{las}"), ALL_LAS),
    *_las_cases("render", ("render", "{las}", "-o", "OUT/pic.png"), SOME_LAS),
    *_las_cases("rasterize", ("rasterize", "{las}", "-o", "OUT/r.tif"), ("vlr_count.las", "junk.las", "nan_scale.las")),
    Case("rasterize", "size from input", ("rasterize", "{good.las}", "-o", "OUT/r.tif", "--cell", "1e-6"), "cells"),
    Case("rasterize", "option range", ("rasterize", "{good.las}", "-o", "OUT/r.tif", "--cell", "0"), "--cell"),
    Case("render", "markup in user text", ("render", "{good.las}", "-o", "OUT/pic.png", "--classes",
                                           "{math.toml}", "--title", r"$\foo^$ \bar"), "", exit_code=0),
    *_las_cases("register", ("register", "{good.las}", "{las}", "-o", "OUT/T.json"),
                ("vlr_count.las", "bad_chunk.laz", "nan_scale.las")),
    Case("register", "option range", ("register", "{good.las}", "{good.las}", "-o", "OUT/T.json",
                                      "--max-iterations", "-1"), "--max-iterations"),
    Case("register", "option range", ("register", "{good.las}", "{good.las}", "-o", "OUT/T.json",
                                      "--min-fitness", "nan"), "--min-fitness"),
    Case("register", "singular transform", ("register", "{good.las}", "{good.las}", "-o", "OUT/T.json",
                                            "--init", "{singular.json}"), "singular.json"),
    *_las_cases("transfer", ("transfer", "{las}", "{good.las}", "-o", "OUT/l.laz"),
                ("vlr_size.las", "truncated.las", "bad_chunk.laz")),
    Case("transfer", "option range", ("transfer", "{good.las}", "{good.las}", "-o", "OUT/l.laz", "--k", "0"),
         "--k"),
    Case("transfer", "far-off transform", ("transfer", "{good.las}", "{good.las}", "-o", "OUT/l.laz",
                                           "--transform", "{far.json}"), "do not overlap"),
    Case("transfer", "singular transform", ("transfer", "{good.las}", "{good.las}", "-o", "OUT/l.laz",
                                            "--transform", "{singular.json}"), "singular.json"),
    *_las_cases("evaluate", ("evaluate", "{las}", "--truth", "truth"), ("vlr_count.las", "nan_scale.las",
                                                                         "bad_chunk.laz")),
    Case("evaluate", "corrupt LAS/LAZ junk.las", ("evaluate", "{good.las}", "--truth", "{junk.las}"),
         "junk.las"),
    Case("evaluate", "list option", ("evaluate", "{good.las}", "--truth", "truth", "--ignore", "a,b"),
         "--ignore"),
    Case("annotate", "corrupt LAS/LAZ vlr_count.las", ("annotate", "{road.xodr}", "{vlr_count.las}", "-o",
                                                       "OUT/l.laz"), "vlr_count.las"),
    Case("annotate", "corrupt LAS/LAZ bad_chunk.laz", ("annotate", "{road.xodr}", "{bad_chunk.laz}", "-o",
                                                       "OUT/l.laz"), "bad_chunk.laz"),
    Case("annotate", "size from input", ("annotate", "{giant.gpkg}", "{good.las}", "-o", "OUT/l.laz"),
         "feature 0"),
    Case("annotate", "option range", ("annotate", "{road.xodr}", "{good.las}", "-o", "OUT/l.laz",
                                      "--density", "-1"), "--density"),
    Case("annotate", "remote grid", ("annotate", "{remote_grid.xodr}", "{good.las}", "-o", "OUT/l.laz"),
         "remote_grid.xodr"),
    Case("synth", "size from input", ("synth", "{road.xodr}", "-o", "OUT/s.laz", "--density", "1e9"),
         "density 1e+09"),
    Case("synth", "size from input", ("synth", "{giant.gpkg}", "-o", "OUT/s.laz"), "feature 0"),
    Case("synth", "size from input", ("synth", "{road.xodr}", "-o", "OUT/s.laz", "--classes",
                                      "{huge_id.toml}"), "huge_id.toml"),
    Case("synth", "option range", ("synth", "{road.xodr}", "-o", "OUT/s.laz", "--seed", "-1"), "--seed"),
    Case("synth", "option range", ("synth", "{road.xodr}", "-o", "OUT/s.laz", "--density", "nan"),
         "--density"),
    Case("synth", "remote grid", ("synth", "{remote_grid.xodr}", "-o", "OUT/s.laz"), "remote_grid.xodr"),
    *[Case("simulate", "size from input", ("simulate", "{road.xodr}", "-o", "OUT/scan.laz", option, value),
           text) for option, value, text in (("--beams", "100000", "100000 beams"),
                                             ("--speed", "1e-9", "speed 1e-09"),
                                             ("--h-res", "1e-6", "h-res 1e-06"),
                                             ("--clutter", "1e6", "clutter 1e+06"))],
    Case("simulate", "size from input", ("simulate", "{many_roads.xodr}", "-o", "OUT/scan.laz", "--lanes",
                                         "all"), "many_roads.xodr"),
    *[Case("simulate", "option range", ("simulate", "{road.xodr}", "-o", "OUT/scan.laz", option, value), option)
      for option, value in (("--rate", "0"), ("--seed", "-1"), ("--misregistration", "1e999,1"),
                            ("--fov", "10"), ("--intensity-bits", "4"))],
    Case("pipeline run", "deep JSON", ("pipeline", "run", "{deep.json}", "--engine", "native"), "deep.json"),
    Case("pipeline run", "10,000 stages", ("pipeline", "run", "{many.json}", "--engine", "native"), "many.json"),
    Case("pipeline run", "size from input", ("pipeline", "run", "{normal.json}", "--engine", "native"),
         "filters.normal"),
    Case("pipeline run", "size from input", ("pipeline", "run", "{vote.json}", "--engine", "native"),
         "filters.neighborclassifier"),
    Case("pipeline run", "corrupt LAS/LAZ vlr_count.las", ("pipeline", "run", "{read_vlr.json}", "--engine",
                                                           "native"), "vlr_count.las"),
    Case("pipeline run", "corrupt LAS/LAZ bad_chunk.laz", ("pipeline", "run", "{read_chunk.json}", "--engine",
                                                           "native"), "bad_chunk.laz"),
    Case("pipeline run", "option range", ("pipeline", "run", "{huge_step.json}", "--engine", "native"),
         "must fit in 64 bits"),
    Case("pipeline validate", "deep JSON", ("pipeline", "validate", "{deep.json}"), "deep.json"),
    Case("pipeline validate", "10,000 stages", ("pipeline", "validate", "{many.json}"), "many.json"),
    Case("xodr2gpkg", "remote grid", ("xodr2gpkg", "{remote_grid.xodr}", "-o", "OUT/m.gpkg"), "remote_grid.xodr"),
    Case("xodr2gpkg", "init file", ("xodr2gpkg", "{init.xodr}", "-o", "OUT/m.gpkg"), "init.xodr"),
    Case("info", "remote grid", ("info", "{remote_grid.xodr}"), "remote_grid.xodr"),
    Case("annotate", "map without roads", ("annotate", "{no_roads.xodr}", "{good.las}", "-o", "OUT/l.laz"),
         "no_roads.xodr"),
    Case("simulate", "size from input", ("simulate", "{road.xodr}", "-o", "OUT/scan.laz", "--spacing", "1e-9"),
         "spacing 1e-09"),
    Case("train", "binary config", ("train", "{good.las}", "-o", "OUT/m.pt"), "good.las: not a UTF-8"),
    Case("render", "list option", ("render", "{good.las}", "-o", "OUT/pic.png", "--views", ",,,"), "no view"),
    Case("render", "binary catalog", ("render", "{good.las}", "-o", "OUT/pic.png", "--classes", "{good.las}"),
         "good.las: not a UTF-8"),
    Case("predict", "checkpoint not a torch file", ("predict", "{good.las}", "-o", "OUT/p.laz", "--model",
                                                    "{text.pt}"), "text.pt"),
    Case("predict", "checkpoint with code", ("predict", "{good.las}", "-o", "OUT/p.laz", "--model",
                                             "{evil.pt}"), "evil.pt: refused"),
    *[Case(command, "FIFO input", args, name) for command, args, name in (
        ("info", ("info", "{fifo.las}"), "fifo.las"), ("info", ("info", "{fifo.xodr}"), "fifo.xodr"),
        ("evaluate", ("evaluate", "{fifo.las}", "--truth", "truth"), "fifo.las"),
        ("synth", ("synth", "{fifo.gpkg}", "-o", "OUT/s.laz"), "fifo.gpkg"),
        ("render", ("render", "{good.las}", "-o", "OUT/pic.png", "--classes", "{fifo.toml}"), "fifo.toml"),
        ("train", ("train", "{fifo.toml}", "-o", "OUT/m.pt"), "fifo.toml"))],
    *[Case("train", "config range", ("train", "{learn_" + name + ".toml}", "-o", "OUT/m.pt", "--no-progress"),
           text) for name, text in (("epochs", "epochs = -3"), ("lr", "lr = nan"), ("k", "k = 0"),
                                    ("batch", "batch = 0"), ("seed", "seed = -1"), ("widths", "widths = [0"),
                                    ("empty", "no training tile"))],
    *[Case("predict", "option range", ("predict", "{good.las}", "-o", "OUT/p.laz", "--device", device),
           f"device {device!r}") for device in ("bogus", "cuda:99", "meta")],
    Case("qa", "not a map", ("qa", "{good.las}"), "good.las"),
    *_las_cases("mapbuild", ("mapbuild", "{las}", "-o", "OUT/e.gpkg"), SOME_LAS),
    Case("mapdiff", "not an elements GeoPackage", ("mapdiff", "{good.las}", "{road.xodr}"), "good.las"),
    Case("mapdiff", "FIFO input", ("mapdiff", "{fifo.gpkg}", "{road.xodr}"), "fifo.gpkg"),
]


#: The child sets its own address-space limit, then runs the CLI as ``hdgis`` would
#: (no preexec_fn: the cases run from two threads, where preexec_fn is unsafe).
_LAUNCH = ("import resource, runpy, sys; "
           f"resource.setrlimit(resource.RLIMIT_AS, ({MEMORY_LIMIT}, {MEMORY_LIMIT})); "
           "sys.argv[0] = 'hdgis'; runpy.run_module('hdgis.cli.main', run_name='__main__')")


def _run(case: Case, inputs: dict[str, Path], out: Path) -> subprocess.CompletedProcess:
    args = []
    for arg in case.args:
        for name, path in inputs.items():
            arg = arg.replace("{" + name + "}", str(path))
        args.append(arg.replace("OUT/", f"{out}/"))
    pipeline = [a for a in args if a.endswith(".json") and "pipeline" in case.command]
    if pipeline:  # pipelines name their outputs as OUT/...: rewrite them into this case's folder
        text = Path(pipeline[0]).read_text()
        if "OUT/" in text:
            local = out.parent / f"{out.name}_{Path(pipeline[0]).name}"
            local.write_text(text.replace("OUT/", f"{out}/"))
            args[args.index(pipeline[0])] = str(local)
    env = {k: v for k, v in os.environ.items() if k != "HDGIS_MEMORY_BUDGET"}
    env["PYTHONPATH"] = str(Path(__import__("hdgis").__file__).parents[1])
    return subprocess.run([sys.executable, "-c", _LAUNCH, *args], capture_output=True, text=True,
                          timeout=TIME_LIMIT, env=env, cwd=out)


def _case_id(case: Case) -> str:
    return f"{case.command}:{case.kind}:{' '.join(a for a in case.args[1:] if not a.startswith('OUT'))}"[:90]


@pytest.fixture(scope="module")
def results(inputs: dict[str, Path], tmp_path_factory, request) -> dict[Case, tuple[Path, object]]:
    """Every selected case run once, two at a time (the commands mostly wait on their imports)."""
    root = tmp_path_factory.mktemp("hostile_runs")
    selected = [item.callspec.params["case"] for item in request.session.items
                if hasattr(item, "callspec") and isinstance(item.callspec.params.get("case"), Case)]

    def run(numbered: tuple[int, Case]) -> tuple[Case, tuple[Path, object]]:
        number, case = numbered
        out = root / f"case{number}"
        out.mkdir()
        try:
            return case, (out, _run(case, inputs, out))
        except subprocess.TimeoutExpired:
            return case, (out, None)

    with ThreadPoolExecutor(2) as pool:
        return dict(pool.map(run, enumerate(selected)))


@pytest.mark.parametrize("case", CASES, ids=[_case_id(c) for c in CASES])
def test_bad_input_is_one_line_and_exit_code(case: Case, results: dict) -> None:
    out, result = results[case]
    if result is None:
        pytest.fail(f"{case.command} ran past {TIME_LIMIT} s (a hang)")
    assert "Traceback" not in result.stderr, result.stderr[-2000:]
    assert "hostile-checkpoint-ran" not in result.stdout + result.stderr
    assert result.returncode == case.exit_code, result.stderr[-2000:]
    errors = [line for line in result.stderr.splitlines() if line.startswith(("hdgis: error:", "Error:"))]
    if case.exit_code == 0:
        assert errors == []
        assert list(out.iterdir()), "a command that succeeded wrote nothing"
        return
    assert len(errors) == 1, result.stderr
    assert case.names in errors[0], errors[0]
    assert list(out.iterdir()) == [], "a refused command left output behind"


def test_corpus_covers_every_command() -> None:
    """Every command of the CLI has cases; the counts are printed for the closing note."""
    from hdgis.cli.main import SUBCOMMANDS

    counts = Counter(case.command for case in CASES)
    commands = set(SUBCOMMANDS) - {"pipeline"} | {"pipeline run", "pipeline validate"}
    assert commands <= set(counts), commands - set(counts)
    print(", ".join(f"{command} {n}" for command, n in sorted(counts.items())), f"(total {len(CASES)})")


# ----------------------------------------------------------------------------- in-process checks

#: simulate's parameters that are not SimulationConfig fields of the same name.
_SIMULATE_NOT_SETTINGS = {"map_path", "output", "no_second_returns", "classes_path", "overwrite",
                          "intensity_model"}


def test_every_simulate_option_reaches_the_config() -> None:
    """An option the CLI offers must name a config field (``--rate`` once did not)."""
    from dataclasses import fields

    from hdgis.cli.simulate import simulate
    from hdgis.simulate.config import SimulationConfig
    from hdgis.simulate.intensity import IntensityModel

    # --config, -v and -q are handled by their callbacks and never reach the function;
    # the intensity options are settings of the config's IntensityModel
    settings = {f.name for f in fields(SimulationConfig)} | {f.name for f in fields(IntensityModel)}
    offered = {p.name for p in simulate.params if p.expose_value} - _SIMULATE_NOT_SETTINGS
    assert offered - settings == set()


def test_memory_budget_override(monkeypatch) -> None:
    from hdgis._budget import BUDGET_ENV, check_memory, memory_budget
    from hdgis.errors import InputError

    monkeypatch.setenv(BUDGET_ENV, "1M")
    assert memory_budget() == 2**20
    check_memory(2**20, "exactly the budget")
    with pytest.raises(InputError, match=r"density 5 would need 2\.0 MiB, more than the memory budget of 1\.0 MiB"):
        check_memory(2**21, "density 5")
    monkeypatch.setenv(BUDGET_ENV, "lots")
    with pytest.raises(InputError, match="HDGIS_MEMORY_BUDGET='LOTS'"):
        memory_budget()


def test_budget_default_follows_the_address_space_limit() -> None:
    """Under RLIMIT_AS the budget is a fraction of that limit, not of the machine's memory."""
    code = ("import resource; resource.setrlimit(resource.RLIMIT_AS, (2**31, 2**31)); "
            "from hdgis._budget import SAFETY, memory_budget; print(memory_budget() <= SAFETY * 2**31)")
    env = {k: v for k, v in os.environ.items() if k != "HDGIS_MEMORY_BUDGET"}
    result = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, env=env, check=True)
    assert result.stdout.strip() == "True"


def test_uniform_lattice_is_checked_before_it_is_allocated(monkeypatch) -> None:
    """The lattice's node count, not only the triangle's area, is held to the budget."""
    from hdgis._budget import BUDGET_ENV
    from hdgis.errors import InputError
    from hdgis.synth import surface

    tris = np.array([[[0.0, 0.0, 0.0], [1000.0, 0.0, 0.0], [500.0, 20.0, 0.0]]])
    monkeypatch.setenv(BUDGET_ENV, "1M")
    with pytest.raises(InputError, match=r"uniform lattice of 1e\+06 nodes .* up to 1e\+03 m long"):
        surface._uniform(tris, surface.areas(tris), 100.0, 1_000_000, np.random.default_rng(0))
