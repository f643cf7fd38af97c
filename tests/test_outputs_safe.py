"""Outputs are safe: no write redirected by another user, no input destroyed, no fault half-written.

Each output-is-input case is a command of the red-team run of issue 11 that destroyed
its input with ``--overwrite``; each is now refused with exit status 2 and the input
unchanged (checked by its SHA-256).
"""

from __future__ import annotations

import hashlib
import json
import os
import re
import shutil
import signal
import stat
import subprocess
import sys
import tempfile
import time
from pathlib import Path

import numpy as np
import pytest
from click.testing import CliRunner

from hdgis._atomic import TEMP_PREFIX, atomic_output
from hdgis.cli.main import cli
from hdgis.errors import InputError, OutputError
from hdgis.lasio import PointCloud, write_cloud

REPO = Path(__file__).resolve().parents[1]
TOWN = REPO / "sample_data" / "town.xodr"
NOBODY = 65534


def digest(path: Path) -> str:
    return hashlib.sha256(path.read_bytes()).hexdigest()


def small_cloud(n: int = 2000, seed: int = 0) -> PointCloud:
    rng = np.random.default_rng(seed)
    xyz = rng.uniform(0, 20, (n, 3))
    ids = rng.integers(0, 5, n).astype(np.int16)
    return PointCloud(xyz, {"class_id": ids, "truth": ids.copy(),
                            "intensity": rng.integers(0, 60000, n).astype(np.uint16)})


def run_cli(*args: str):
    return CliRunner().invoke(cli, [str(a) for a in args])


@pytest.fixture
def work(tmp_path: Path) -> Path:
    """scan.laz, scan2.laz, map.xodr, T.json and links to them, in one folder."""
    write_cloud(tmp_path / "scan.laz", small_cloud(seed=1))
    write_cloud(tmp_path / "scan2.laz", small_cloud(seed=2))
    shutil.copy(TOWN, tmp_path / "map.xodr")
    (tmp_path / "T.json").write_text(json.dumps({"matrix": np.eye(4).tolist()}))
    (tmp_path / "link.laz").symlink_to(tmp_path / "scan.laz")
    os.link(tmp_path / "scan.laz", tmp_path / "hard.laz")
    os.link(tmp_path / "map.xodr", tmp_path / "hard.gpkg")
    (tmp_path / "maplink.laz").symlink_to(tmp_path / "map.xodr")
    (tmp_path / "rep").mkdir()
    write_cloud(tmp_path / "rep" / "scan.laz", small_cloud(seed=3))
    os.link(tmp_path / "rep" / "scan.laz", tmp_path / "rep" / "labelled.png")
    (tmp_path / "pipe.json").write_text(json.dumps(
        [str(tmp_path / "scan.laz"), {"type": "writers.las", "filename": str(tmp_path / "link.laz")}]))
    (tmp_path / "pipe_out.json").write_text(json.dumps(
        [str(tmp_path / "scan.laz"), {"type": "writers.las", "filename": str(tmp_path / "out.las")}]))
    (tmp_path / "pipe_self.json").write_text(json.dumps(
        [str(tmp_path / "scan.laz"), {"type": "writers.las", "filename": str(tmp_path / "pipe_self.json")}]))
    return tmp_path


# (command line, the input it would have destroyed)
OUTPUT_IS_INPUT = {
    "render same path": (["render", "scan.laz", "-o", "scan.laz"], "scan.laz"),
    "render through a symlink": (["render", "scan.laz", "-o", "link.laz"], "scan.laz"),
    "render through a hard link": (["render", "scan.laz", "-o", "hard.laz"], "scan.laz"),
    "synth onto its map": (["synth", "map.xodr", "-o", "map.xodr"], "map.xodr"),
    "simulate onto its map (symlink)": (["simulate", "map.xodr", "-o", "maplink.laz"], "map.xodr"),
    "register --apply-to the scan": (["register", "scan.laz", "scan2.laz", "-o", "new.json",
                                      "--apply-to", "scan2.laz"], "scan2.laz"),
    "register -o the synthetic": (["register", "scan.laz", "scan2.laz", "-o", "scan.laz"], "scan.laz"),
    "register -o its --init": (["register", "scan.laz", "scan2.laz", "-o", "T.json",
                                "--init", "T.json"], "T.json"),
    "transfer -o the scan": (["transfer", "scan.laz", "scan2.laz", "-o", "hard.laz"], "scan.laz"),
    "transfer -o its transform": (["transfer", "scan.laz", "scan2.laz", "-o", "T.json",
                                   "--transform", "T.json"], "T.json"),
    "evaluate --json the cloud": (["evaluate", "scan.laz", "--truth", "truth", "--json", "scan.laz"],
                                  "scan.laz"),
    "evaluate --csv the truth file": (["evaluate", "scan.laz", "--truth", "scan2.laz", "--csv",
                                       "scan2.laz"], "scan2.laz"),
    "annotate -o the scan": (["annotate", "map.xodr", "scan.laz", "-o", "link.laz"], "scan.laz"),
    "annotate --transform the scan": (["annotate", "map.xodr", "scan.laz", "-o", "out.laz",
                                       "--transform", "scan.laz"], "scan.laz"),
    "annotate --report over the scan": (["annotate", "map.xodr", "rep/labelled.png", "-o", "out.laz",
                                         "--report", "rep"], "rep/scan.laz"),
    "xodr2gpkg onto its map (hard link)": (["xodr2gpkg", "map.xodr", "hard.gpkg"], "map.xodr"),
    "pipeline writer onto its reader": (["pipeline", "run", "pipe.json"], "scan.laz"),
    "pipeline --metadata onto its reader": (["pipeline", "run", "pipe_out.json", "--metadata",
                                             "scan.laz"], "scan.laz"),
    "pipeline --metadata onto the pipeline": (["pipeline", "run", "pipe_out.json", "--metadata",
                                               "pipe_out.json"], "pipe_out.json"),
    "pipeline writer onto the pipeline": (["pipeline", "run", "pipe_self.json"], "pipe_self.json"),
    "pipeline validate writer onto reader": (["pipeline", "validate", "pipe.json"], "scan.laz"),
}


@pytest.mark.parametrize("case", list(OUTPUT_IS_INPUT))
def test_an_output_that_is_an_input_is_refused(work, monkeypatch, case):
    args, victim = OUTPUT_IS_INPUT[case]
    monkeypatch.chdir(work)
    before = digest(work / victim)
    result = run_cli(*args, "--overwrite")
    assert result.exit_code == 2, result.output
    assert "is the input" in result.output and result.output.count("\n") == 1, result.output
    assert digest(work / victim) == before


def test_two_outputs_that_are_one_file_are_refused(work, monkeypatch):
    monkeypatch.chdir(work)
    result = run_cli("register", "scan.laz", "scan2.laz", "-o", "a.json", "--apply-to", "a.json")
    assert result.exit_code == 2 and "is also the output a.json" in result.output, result.output
    assert not (work / "a.json").exists()


# ---------------------------------------------------------------------------- the symlink race

def _new_names(folder: Path):
    """Names created in ``folder``, as inotify reports them (even ones unlinked at once)."""
    import ctypes
    import struct

    libc = ctypes.CDLL(None, use_errno=True)
    fd = libc.inotify_init()
    libc.inotify_add_watch(fd, str(folder).encode(), 0x100)  # IN_CREATE
    while True:
        data = os.read(fd, 65536)
        while data:
            _, _, _, size = struct.unpack_from("iIII", data)
            yield data[16:16 + size].rstrip(b"\0").decode()
            data = data[16 + size:]


def _attacker(folder: Path, victims: dict[str, Path]) -> None:
    """As ``nobody``: take over every name created in ``folder`` with a symlink to a victim.

    A file name is raced by spinning on symlink() until it is free (the old writer
    unlinked its mkstemp file and reopened the name); a folder (hdgis' private one)
    is renamed away and replaced by a symlink to the victims' folder.
    """
    os.setgid(NOBODY)
    os.setuid(NOBODY)
    for name in _new_names(folder):
        if name.endswith(".moved"):
            continue
        path = os.path.join(folder, name)
        if os.path.isdir(path) and not os.path.islink(path):
            try:
                os.rename(path, path + ".moved")
                os.symlink(victims[".png"].parent, path)
            except OSError:
                pass
            continue
        target = victims.get(Path(name).suffix, victims[".png"])
        spin_until = time.monotonic() + 0.5
        while time.monotonic() < spin_until:
            try:
                os.symlink(target, path)
                break
            except FileExistsError:
                continue
            except OSError:
                break


@pytest.mark.skipif(not hasattr(os, "geteuid") or os.geteuid() != 0,
                    reason="needs root, to race as another user (uid nobody) in a shared folder")
def test_an_unprivileged_user_cannot_redirect_a_write(tmp_path, monkeypatch):
    write_cloud(tmp_path / "scan.laz", small_cloud())
    victims_dir = tmp_path / "victims"
    victims_dir.mkdir()
    victims = {".png": victims_dir / "pic.png", ".json": victims_dir / "scores.json"}
    for path in victims.values():
        path.write_text("root's file\n")
    shared = Path(tempfile.mkdtemp(prefix="hdgis-race-", dir="/tmp"))
    try:
        shared.chmod(0o777)  # writable by all, no sticky bit: names can be taken over
        pid = os.fork()
        if pid == 0:  # pragma: no cover - the attacker
            try:
                _attacker(shared, victims)
            finally:
                os._exit(0)
        try:
            time.sleep(0.2)
            for i in range(4):
                result = run_cli("render", tmp_path / "scan.laz", "-o", shared / "pic.png",
                                 "--width", 200, "--overwrite")
                assert result.exit_code == 0, result.output
                result = run_cli("evaluate", tmp_path / "scan.laz", "--truth", "truth",
                                 "--json", shared / "scores.json", "--overwrite")
                assert result.exit_code == 0, result.output
        finally:
            os.kill(pid, signal.SIGKILL)
            os.waitpid(pid, 0)
        for path in victims.values():
            assert path.read_bytes() == b"root's file\n", f"{path} was overwritten through a symlink"
        # the attack did run: hdgis' private folders were renamed away and their names taken
        assert any(p.name.endswith(".moved") for p in shared.iterdir())
        assert (shared / "pic.png").read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"
        assert not (shared / "pic.png").is_symlink()
    finally:
        shutil.rmtree(shared)


# ---------------------------------------------------------------------------- interruptions

def test_leftovers_of_a_killed_run_are_removed_by_the_next(tmp_path):
    dead = subprocess.run([sys.executable, "-c", "import os; print(os.getpid())"],
                          capture_output=True, text=True, check=True)
    leftover = tmp_path / f"{TEMP_PREFIX}{int(dead.stdout)}-0123456789abcdef"
    leftover.mkdir(mode=0o700)
    (leftover / "out.laz").write_bytes(b"LASF header only")
    alive = tmp_path / f"{TEMP_PREFIX}{os.getpid()}-0123456789abcdef"  # a run still going
    alive.mkdir(mode=0o700)
    someone = tmp_path / ".out.laz.abc123.laz"  # not hdgis' name: not touched
    someone.write_text("x")
    with atomic_output(tmp_path / "out.txt") as tmp:
        tmp.write_text("new")
    assert sorted(p.name for p in tmp_path.iterdir()) == sorted(
        [alive.name, someone.name, "out.txt"])


def _spawn_writer(tmp_path: Path, code: str) -> subprocess.Popen:
    env = {**os.environ, "PYTHONPATH": str(REPO)}
    return subprocess.Popen([sys.executable, "-c", code], cwd=tmp_path, env=env,
                            stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True)


SLOW_WRITER = """
import sys, time
from hdgis._atomic import atomic_output, handle_interrupts
handle_interrupts()
with atomic_output("out.txt", overwrite=True) as tmp:
    tmp.write_text("half")
    print("writing", flush=True)
    time.sleep(30)
"""


@pytest.mark.parametrize("signum", [signal.SIGTERM, signal.SIGINT])
def test_a_signal_mid_write_keeps_the_old_output_and_leaves_no_temporary(tmp_path, signum):
    (tmp_path / "out.txt").write_text("old")
    proc = _spawn_writer(tmp_path, SLOW_WRITER)
    assert proc.stdout.readline() == "writing\n"
    assert any(p.name.startswith(TEMP_PREFIX) for p in tmp_path.iterdir())
    proc.send_signal(signum)
    proc.communicate(timeout=30)
    assert (tmp_path / "out.txt").read_text() == "old"
    assert [p.name for p in tmp_path.iterdir()] == ["out.txt"]


def test_a_run_killed_outright_is_cleaned_up_by_the_next(tmp_path):
    (tmp_path / "out.txt").write_text("old")
    proc = _spawn_writer(tmp_path, SLOW_WRITER)
    assert proc.stdout.readline() == "writing\n"
    proc.kill()
    proc.communicate(timeout=30)
    left = [p.name for p in tmp_path.iterdir() if p.name.startswith(TEMP_PREFIX)]
    assert left and left[0].startswith(f"{TEMP_PREFIX}{proc.pid}-")
    with atomic_output(tmp_path / "other.txt") as tmp:
        tmp.write_text("next run")
    assert sorted(p.name for p in tmp_path.iterdir()) == ["other.txt", "out.txt"]
    assert (tmp_path / "out.txt").read_text() == "old"


def test_ctrl_c_while_a_reader_wraps_it_is_still_an_interrupt(tmp_path):
    """lazrs makes a KeyboardInterrupt in its read callback a LazrsError (a LaspyException)."""
    write_cloud(tmp_path / "scan.laz", small_cloud())
    code = ("import os, signal, sys, time\n"
            "import laspy\n"
            "from hdgis.cli.main import cli\n"
            "def read(*a, **k):\n"
            "    try:\n"
            "        os.kill(os.getpid(), signal.SIGINT); time.sleep(5)\n"
            "    except KeyboardInterrupt:\n"
            "        raise laspy.errors.LaspyException('IoError: Failed to call read') from None\n"
            "laspy.read = read\n"
            "sys.argv = ['hdgis', 'render', 'scan.laz', '-o', 'pic.png']\n"
            "cli()\n")
    proc = _spawn_writer(tmp_path, code)
    out, err = proc.communicate(timeout=120)
    assert proc.returncode == 130 and err.strip() == "hdgis: interrupted", err


def test_ctrl_c_in_a_command_is_one_line_and_status_130(tmp_path):
    """Ctrl-C while lazrs compresses: not the LazrsError traceback it used to print."""
    write_cloud(tmp_path / "scan.laz", small_cloud(n=300_000))
    (tmp_path / "old.laz").write_bytes(b"old")
    code = ("import threading, os, signal, sys\n"
            "from hdgis.cli.main import cli\n"
            "import hdgis.lasio as lasio\n"
            "real = lasio.laspy.LasData.write\n"
            "def slow(self, *a, **k):\n"
            "    threading.Timer(0.05, os.kill, (os.getpid(), signal.SIGINT)).start()\n"
            "    for _ in range(50): real(self, *a, **k)\n"
            "lasio.laspy.LasData.write = slow\n"
            "sys.argv = ['hdgis', 'register', 'scan.laz', 'scan.laz', '-o', 'T.json', '--apply-to', "
            "'old.laz', '--overwrite', '--min-fitness', '0']\n"
            "cli()\n")
    proc = _spawn_writer(tmp_path, code)
    out, err = proc.communicate(timeout=300)
    assert proc.returncode == 130, err
    assert err.strip().splitlines()[-1] == "hdgis: interrupted" and "Traceback" not in err, err
    assert (tmp_path / "old.laz").read_bytes() == b"old"
    assert not any(p.name.startswith(TEMP_PREFIX) for p in tmp_path.iterdir())


# ---------------------------------------------------------------------------- faults

FSIZE_WRITER = """
import resource, signal, sys
signal.signal(signal.SIGXFSZ, signal.SIG_IGN)
resource.setrlimit(resource.RLIMIT_FSIZE, (4096, 4096))
from hdgis.cli.main import cli
sys.argv = ["hdgis"] + sys.argv[1:]
cli()
"""


@pytest.mark.parametrize("output", ["out.laz", "out.las", "out.gpkg", "out.png"])
def test_a_file_size_limit_is_one_line_and_keeps_the_old_output(tmp_path, output):
    write_cloud(tmp_path / "scan.laz", small_cloud(n=200_000))
    (tmp_path / output).write_bytes(b"old")
    args = {"out.laz": ["synth", str(TOWN), "-o", output, "--density", "20"],
            "out.las": ["transfer", "scan.laz", "scan.laz", "-o", output],
            "out.gpkg": ["xodr2gpkg", str(TOWN), output],
            "out.png": ["render", "scan.laz", "-o", output, "--width", "2000"]}[output]
    env = {**os.environ, "PYTHONPATH": str(REPO)}
    proc = subprocess.run([sys.executable, "-c", FSIZE_WRITER, *args, "--overwrite"], cwd=tmp_path,
                          env=env, capture_output=True, text=True, timeout=300)
    assert proc.returncode == 1, proc.stderr
    reason = "disk I/O error" if output.endswith(".gpkg") else "File too large"  # sqlite has no errno
    assert proc.stderr.strip().splitlines()[-1] == (f"hdgis: error: {output}: cannot write: "
                                                    f"{reason}"), proc.stderr
    assert "Traceback" not in proc.stderr
    assert (tmp_path / output).read_bytes() == b"old"
    assert sorted(p.name for p in tmp_path.iterdir()) == sorted(["scan.laz", output])


def test_a_full_disk_is_an_output_error(tmp_path, monkeypatch):
    """/dev/full stands in for the disk: the writer's ENOSPC becomes one OutputError."""
    (tmp_path / "out.txt").write_text("old")
    with pytest.raises(OutputError, match=r"out.txt: cannot write: No space left on device"):
        with atomic_output(tmp_path / "out.txt", overwrite=True) as tmp:
            tmp.write_text("x")
            with open("/dev/full", "w") as full:
                full.write("x" * 100_000)
                full.flush()
    assert (tmp_path / "out.txt").read_text() == "old"
    assert [p.name for p in tmp_path.iterdir()] == ["out.txt"]


def _unwritable_folder(tmp_path: Path) -> Path:
    if os.geteuid() == 0:  # root writes through mode bits; /proc refuses even root
        return Path("/proc/hdgis-report")
    folder = tmp_path / "ro"
    folder.mkdir()
    folder.chmod(stat.S_IRUSR | stat.S_IXUSR)
    return folder / "report"


@pytest.mark.parametrize("command", [["evaluate", "scan.laz", "--truth", "truth", "--json"],
                                     ["render", "scan.laz", "-o"], ["synth", str(TOWN), "-o"]])
def test_an_output_in_an_unwritable_folder_is_one_line(work, monkeypatch, command):
    monkeypatch.chdir(work)
    folder = _unwritable_folder(work).parent
    target = folder / ("out.json" if command[0] == "evaluate" else "out.png" if command[0] == "render"
                       else "out.laz")
    result = run_cli(*command, target)
    assert result.exit_code == 1, result.output
    assert result.output.strip().splitlines()[-1].startswith(f"hdgis: error: {target}: ")
    assert "Traceback" not in result.output


def test_a_report_folder_that_cannot_be_made_is_one_line(tmp_path):
    from hdgis.annotate import write_report

    folder = _unwritable_folder(tmp_path)
    with pytest.raises(OutputError, match=rf"^{folder}: cannot write: "):
        write_report(None, folder)  # refused before the result is looked at


# ---------------------------------------------------------------------------- numbers

def _pipeline(folder: Path, *stages: dict) -> Path:
    path = folder / "p.json"
    path.write_text(json.dumps([str(folder / "scan.laz"), *stages,
                                {"type": "writers.las", "filename": str(folder / "out.las")}]))
    return path


@pytest.mark.parametrize("stage, message", [
    ({"type": "filters.transformation", "matrix": "1 0 0 nan 0 1 0 0 0 0 1 0 0 0 0 1"},
     "option 'matrix': every value must be finite"),
    ({"type": "filters.transformation", "matrix": "1 0 0 0 0 1 0 0 0 0 inf 0 0 0 0 1"},
     "option 'matrix': every value must be finite"),
])
@pytest.mark.parametrize("command", ["validate", "run"])
def test_a_matrix_that_is_not_finite_is_refused(work, stage, message, command):
    result = run_cli("pipeline", command, _pipeline(work, stage))
    assert result.exit_code == 2 and message in result.output, result.output
    assert not (work / "out.las").exists()


@pytest.mark.parametrize("option, value", [("scale_x", "nan"), ("scale_y", 0), ("scale_z", -0.01),
                                           ("offset_x", "inf"), ("offset_y", "nan")])
@pytest.mark.parametrize("command", ["validate", "run"])
def test_scales_and_offsets_that_cannot_be_stored_are_refused(work, option, value, command):
    path = work / "p.json"
    path.write_text(json.dumps([str(work / "scan.laz"), {"type": "writers.las", option: value,
                                                         "filename": str(work / "out.las")}]))
    result = run_cli("pipeline", command, path)
    assert result.exit_code == 2 and f"option {option!r}: must be a finite number" in result.output
    assert not (work / "out.las").exists()


def test_coordinates_past_the_int32_range_are_refused(work):
    shift = {"type": "filters.transformation", "matrix": "1 0 0 1e9 0 1 0 0 0 0 1 0 0 0 0 1"}
    result = run_cli("pipeline", "run", _pipeline(work, shift))
    assert result.exit_code == 2, result.output
    assert "does not fit LAS' int32 at scale 0.01" in result.output and "X value 1e+09" in result.output
    assert not (work / "out.las").exists()


@pytest.mark.parametrize("value, message", [
    (np.nan, "X of point 7 is nan; 1 point(s) have no finite X"),
    (1e308, "X value 1e+308 does not fit LAS' int32 at scale 0.001, offset 0"),
])
def test_write_cloud_refuses_coordinates_it_cannot_store(tmp_path, value, message):
    cloud = small_cloud(n=20)
    cloud.xyz[7, 0] = value
    (tmp_path / "out.laz").write_bytes(b"old")
    with pytest.raises(InputError, match=re.escape(message)):
        write_cloud(tmp_path / "out.laz", cloud, overwrite=True)
    assert (tmp_path / "out.laz").read_bytes() == b"old"


def test_write_cloud_refuses_a_value_past_its_dimension_type(tmp_path):
    cloud = small_cloud(n=20)
    cloud.dims["classification"] = np.full(20, 300, np.uint16)  # LAS classification is uint8
    with pytest.raises(InputError, match=r"classification value 300 does not fit its type uint8 \(0\.\.255\)"):
        write_cloud(tmp_path / "out.laz", cloud)
    assert not (tmp_path / "out.laz").exists()


def test_writers_las_refuses_a_value_past_its_extra_dim_type(work):
    cloud = small_cloud(n=50)
    cloud.dims["class_id"][:] = 200
    write_cloud(work / "scan.laz", cloud, overwrite=True)
    path = work / "p.json"
    path.write_text(json.dumps([str(work / "scan.laz"), {"type": "writers.las", "extra_dims": "class_id=int8",
                                                         "filename": str(work / "out.las")}]))
    result = run_cli("pipeline", "run", path)
    assert result.exit_code == 2 and "class_id value 200 does not fit its type int8" in result.output
    assert not (work / "out.las").exists()


def test_a_class_id_past_int16_is_refused_by_the_catalog(tmp_path):
    shipped = (REPO / "hdgis" / "data" / "classes.toml").read_text()
    assert '\nid = 0\nname = "roadmark"' in shipped
    catalog = tmp_path / "classes.toml"  # the shipped catalog, road marks renumbered 40000
    catalog.write_text(shipped.replace('\nid = 0\nname = "roadmark"', '\nid = 40000\nname = "roadmark"'))
    result = run_cli("synth", TOWN, "-o", tmp_path / "out.laz", "--classes", catalog)
    assert result.exit_code == 2, result.output
    assert "id 40000 does not fit the int16 class_id dimension (-32768..32767)" in result.output
    assert not (tmp_path / "out.laz").exists()


def test_simulate_refuses_a_misregistration_that_collapses_the_scan(tmp_path):
    result = run_cli("simulate", TOWN, "-o", tmp_path / "scan.laz", "--misregistration", "1e308,1e308",
                     "--max-length", 10, "--clutter", 0)
    assert result.exit_code == 2, result.output
    assert "misregistration must be (metres in 0..10000, degrees in 0..180)" in result.output
    assert not (tmp_path / "scan.laz").exists()


def test_transfer_refuses_a_scan_off_the_map(work):
    (work / "far.json").write_text(json.dumps({"matrix": [[1, 0, 0, 5000], [0, 1, 0, 0], [0, 0, 1, 0],
                                                          [0, 0, 0, 1]]}))
    result = run_cli("transfer", work / "scan.laz", work / "scan2.laz", "-o", work / "out.laz",
                     "--transform", work / "far.json")
    assert result.exit_code == 2, result.output
    assert "the scan and the map do not overlap" in result.output
    assert not (work / "out.laz").exists()
