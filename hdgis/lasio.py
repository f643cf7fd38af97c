"""Point clouds in memory and on disk (LAS 1.4 / LAZ through laspy).

:class:`PointCloud` is deliberately small: float64 coordinates, a dict of
per-point arrays named as laspy names them (``intensity``, ``classification``,
``gps_time``, ...) plus any extra dimensions (``class_id``, ``truth``,
``feature_id``, ``confidence``, ...), and a CRS. Files are written atomically.
"""

from __future__ import annotations

import io
from collections.abc import Iterator
import math
import struct
from contextlib import contextmanager
from dataclasses import dataclass, field
from pathlib import Path

import laspy
import lazrs
import numpy as np
import pyproj

from hdgis._atomic import atomic_output, refuse_copc
from hdgis._budget import check_memory
from hdgis.crs import with_epsg
from hdgis.errors import InputError, refuse_special_file

#: Dimensions of LAS point format 6 that map onto laspy's own names.
STANDARD_DIMS = {
    "intensity", "return_number", "number_of_returns", "synthetic", "key_point",
    "withheld", "overlap", "scanner_channel", "scan_direction_flag",
    "edge_of_flight_line", "classification", "user_data", "scan_angle",
    "point_source_id", "gps_time",
}

#: Descriptions written into the extra-bytes VLR for hdgis' own dimensions.
EXTRA_DIM_DESCRIPTIONS = {
    "class_id": "hdgis class id (catalog)",
    "feature_id": "source map feature index",
    "truth": "true hdgis class id",
    "confidence": "label confidence 0..1",
    "distance": "distance to label source m",
    "prediction": "predicted hdgis class id",
}


@dataclass
class PointCloud:
    """N points: ``xyz`` (N, 3) float64, per-point ``dims``, and a CRS (or None)."""

    xyz: np.ndarray
    dims: dict[str, np.ndarray] = field(default_factory=dict)
    crs: pyproj.CRS | None = None

    def __post_init__(self) -> None:
        self.xyz = np.ascontiguousarray(self.xyz, dtype=np.float64).reshape(-1, 3)
        for name, values in self.dims.items():
            if len(values) != len(self.xyz):
                raise ValueError(f"dimension {name!r} has {len(values)} values for {len(self.xyz)} points")

    def __len__(self) -> int:
        return len(self.xyz)

    def subset(self, index: np.ndarray) -> PointCloud:
        """The points selected by a boolean mask or an index array."""
        return PointCloud(self.xyz[index], {k: v[index] for k, v in self.dims.items()}, self.crs)


#: Smallest record length of each LAS point format (LAS 1.4 R15, tables 7-16).
MIN_POINT_SIZE = {0: 20, 1: 28, 2: 26, 3: 34, 4: 57, 5: 63, 6: 30, 7: 36, 8: 38, 9: 59, 10: 67}
#: Bytes a point costs in memory when read, besides its record: float64 x, y, z and
#: the copies laspy and :class:`PointCloud` make of the dimensions.
BYTES_PER_POINT_READ = 64
#: Sizes of a VLR header and an extended VLR header, bytes.
VLR_HEADER_SIZE, EVLR_HEADER_SIZE = 54, 60
#: The public header block up to the 1.2 fields, as ``struct`` reads it (little-endian).
_HEADER = struct.Struct("<4sHH16sBB32s32sHHHIIBHI5I3d3d6d")
_HEADER_14 = struct.Struct("<QQIQ")  # waveform start, first EVLR, EVLR count, point count


def check_las_header(path: str | Path) -> int:
    """Refuse a LAS/LAZ file whose header contradicts its size, before laspy reads it.

    laspy trusts the header: a VLR count of 0xFFFFFFFF, VLRs running past the
    point data, or a point count larger than the file makes it loop or allocate
    without bound. Here every count and offset is checked against the file's
    size, which bounds the work of reading to the size of the file; scales must be
    finite and > 0 and offsets finite, so that no coordinate reads as NaN or inf.
    Returns the bytes reading every point takes (see :data:`BYTES_PER_POINT_READ`).

    >>> import tempfile, os
    >>> with tempfile.NamedTemporaryFile(suffix=".las", delete=False) as f:
    ...     _ = f.write(b"LASF" + bytes(400))
    >>> try:
    ...     check_las_header(f.name)
    ... except InputError as error:
    ...     print(str(error).split(": ", 1)[1])
    not a readable LAS/LAZ file: version 0.0 (expected 1.0-1.4)
    >>> os.unlink(f.name)
    """
    path = Path(path)
    refuse_special_file(path)

    def bad(message: str) -> InputError:
        return InputError(f"{path}: not a readable LAS/LAZ file: {message}")

    size = path.stat().st_size
    with open(path, "rb") as handle:
        head = handle.read(_HEADER.size + _HEADER_14.size)
        if len(head) < _HEADER.size or head[:4] != b"LASF":
            raise bad(f"no LASF signature and {_HEADER.size}-byte header ({size} bytes)")
        (_, _, _, _, major, minor, _, _, _, _, header_size, point_offset, vlr_count, fmt, record,
         legacy_count, *rest) = _HEADER.unpack_from(head)
        scales, offsets = rest[5:8], rest[8:11]
        if major != 1 or minor > 4:
            raise bad(f"version {major}.{minor} (expected 1.0-1.4)")
        needed = 375 if minor >= 4 else 235 if minor == 3 else _HEADER.size
        if not needed <= header_size <= point_offset <= size:
            raise bad(f"header size {header_size} and offset to point data {point_offset} must satisfy "
                      f"{needed} <= header size <= offset <= file size {size}")
        if vlr_count * VLR_HEADER_SIZE > point_offset - header_size:
            raise bad(f"{vlr_count} VLRs do not fit in the {point_offset - header_size} bytes "
                      "before the point data")
        position = header_size
        for number in range(vlr_count):  # bounded: vlr_count * 54 fits before the points
            handle.seek(position + 2 + 16 + 2)  # reserved, user id, record id
            (length,) = struct.unpack("<H", handle.read(2))
            position += VLR_HEADER_SIZE + length
            if position > point_offset:
                raise bad(f"VLR {number} declares {length} bytes, past the start of the point data "
                          f"at {point_offset}")
        count = legacy_count
        if minor >= 4:
            _, evlr_start, evlr_count, count14 = _HEADER_14.unpack_from(head, _HEADER.size)
            count = count14 or legacy_count
            if evlr_count and not (point_offset <= evlr_start
                                   and evlr_start + evlr_count * EVLR_HEADER_SIZE <= size):
                raise bad(f"{evlr_count} extended VLRs at byte {evlr_start} do not fit in {size} bytes")
        compressed = bool(fmt & 0x80)
        fmt &= 0x3F
        if fmt not in MIN_POINT_SIZE or record < MIN_POINT_SIZE[fmt]:
            raise bad(f"point format {fmt} with {record}-byte records (formats 0-10, records of at "
                      f"least {MIN_POINT_SIZE.get(fmt, 20)} bytes)")
        if compressed:
            handle.seek(point_offset)
            table = handle.read(8)
            (chunk_table,) = struct.unpack("<q", table) if len(table) == 8 else (-2,)
            if chunk_table == -1:  # written while streaming: the offset is the file's last 8 bytes
                handle.seek(max(size - 8, 0))
                (chunk_table,) = struct.unpack("<q", handle.read(8).rjust(8, b"\0"))
            if not point_offset + 8 <= chunk_table <= size - 8:
                raise bad(f"LAZ chunk table at byte {chunk_table} lies outside the file ({size} bytes)")
        elif point_offset + count * record > size:
            raise bad(f"{count:,} points of {record} bytes need {point_offset + count * record:,} bytes, "
                      f"the file has {size:,} (truncated?)")
    for axis, scale, offset in zip("xyz", scales, offsets):
        # the largest stored integer times the scale plus the offset must stay finite
        if not (math.isfinite(scale) and scale > 0 and math.isfinite(offset)
                and math.isfinite(abs(offset) + scale * 2.0**31)):
            raise bad(f"{axis} scale {scale!r} and offset {offset!r} (scale finite and > 0, "
                      "offset finite)")
    return count * (record + BYTES_PER_POINT_READ)


@contextmanager
def las_errors(path: str | Path) -> Iterator[int]:
    """Check ``path``'s header, then turn laspy's failures into an :class:`InputError`.

    Shared by every LAS reader (:func:`read_cloud`, ``readers.las``, ``hdgis
    info``) so that a missing, corrupt or hostile file reads the same everywhere
    and in time bounded by its size (see :func:`check_las_header`). Yields the bytes
    reading all of its points would take, for readers to check against the budget.
    """
    try:
        yield check_las_header(path)
    except FileNotFoundError:
        raise InputError(f"{path}: no such file") from None
    except IsADirectoryError:
        raise InputError(f"{path}: is a directory") from None
    except (laspy.errors.LaspyException, lazrs.LazrsError, ValueError, OSError,
            struct.error, EOFError) as error:
        raise InputError(f"{path}: not a readable LAS/LAZ file: {_one_line(error)}") from None


def _one_line(error: BaseException) -> str:
    """The first line of an exception's message, shortened: errors stay one line."""
    text = str(error).strip().splitlines()
    return (text[0] if text else type(error).__name__)[:200]


def header_crs(header: laspy.LasHeader) -> pyproj.CRS | None:
    """The CRS of a LAS header, or None when it has none or it cannot be parsed.

    A malformed CRS VLR must not make the points unreadable, hence the broad catch.
    """
    try:
        return header.parse_crs()
    except Exception:
        return None


def read_cloud(path: str | Path) -> PointCloud:
    """Read a LAS/LAZ file: coordinates, every dimension, and the CRS."""
    path = Path(path)
    with las_errors(path) as needed:
        check_memory(needed, f"{path}: reading its points")  # LAZ: the header's count, unchecked
        las = laspy.read(path)
        xyz = np.column_stack([np.asarray(las.x), np.asarray(las.y), np.asarray(las.z)])
    dims: dict[str, np.ndarray] = {}
    for name in las.point_format.dimension_names:
        if name in ("X", "Y", "Z"):
            continue
        if name in STANDARD_DIMS or name in las.point_format.extra_dimension_names:
            dims[name] = np.asarray(las[name]).copy()
    return PointCloud(xyz, dims, header_crs(las.header))


_INT32 = np.iinfo(np.int32)


def check_coordinates(path: str | Path, xyz: np.ndarray, scales, offsets) -> None:
    """Refuse coordinates that LAS cannot store at ``scales``/``offsets``, before writing.

    LAS keeps X, Y, Z as int32 counts of the scale from the offset: a NaN or
    infinite coordinate, a scale that is not a finite number > 0, a value past the
    int32 range, or one so large that float64 cannot resolve the scale there
    (1e308 + 5 m is 1e308) would be written as garbage (-21474836.48, or every
    point the same). Raises :class:`InputError` naming the dimension and value.

    >>> check_coordinates("out.las", np.array([[0.0, 1.0, 3e7]]), [0.01] * 3, [0, 0, 0])
    Traceback (most recent call last):
    hdgis.errors.InputError: out.las: Z value 3e+07 does not fit LAS' int32 at scale 0.01, offset 0 (largest 2.14748e+07); choose another scale or offset
    """
    for axis, letter in enumerate("XYZ"):
        values = xyz[:, axis]
        bad = ~np.isfinite(values)
        if bad.any():  # first: a NaN coordinate also makes an 'auto' scale or offset NaN
            first = int(np.flatnonzero(bad)[0])
            raise InputError(f"{path}: {letter} of point {first} is {values[first]}; "
                             f"{int(bad.sum()):,} point(s) have no finite {letter}")
        scale, offset = float(scales[axis]), float(offsets[axis])
        if not (np.isfinite(scale) and scale > 0):
            raise InputError(f"{path}: {letter} scale {scale!r} is not a finite number > 0")
        if not np.isfinite(offset):
            raise InputError(f"{path}: {letter} offset {offset!r} is not a finite number")
        if not len(xyz):
            continue
        lo, hi = float(values.min()), float(values.max())
        for value in (lo, hi):
            if abs((value - offset) / scale) > _INT32.max + 0.5:  # rounds past int32 (inf too)
                raise InputError(f"{path}: {letter} value {value:g} does not fit LAS' int32 at scale "
                                 f"{scale:g}, offset {offset:g} (largest {offset + _INT32.max * scale:g}); "
                                 "choose another scale or offset")
            if np.spacing(max(abs(value), abs(offset))) > scale:
                raise InputError(f"{path}: {letter} value {value:g} cannot be stored at scale {scale:g}: "
                                 f"float64 resolves only {np.spacing(abs(value)):g} there")


def check_fits(path: str | Path, name: str, values: np.ndarray, dtype) -> None:
    """Refuse values of dimension ``name`` that its storage type ``dtype`` cannot hold.

    A class id of 40000 in an int16 dimension would be stored as -25536.

    >>> check_fits("out.las", "class_id", np.array([3, 40000]), np.int16)
    Traceback (most recent call last):
    hdgis.errors.InputError: out.las: class_id value 40000 does not fit its type int16 (-32768..32767)
    """
    dtype = np.dtype(dtype)
    if not len(values) or dtype.kind not in "iuf":
        return
    if values.dtype.kind == "f" and not np.isfinite(values).all() and dtype.kind != "f":
        first = values[~np.isfinite(values)][0]
        raise InputError(f"{path}: {name} value {first} does not fit its integer type {dtype}")
    info = np.iinfo(dtype) if dtype.kind in "iu" else np.finfo(dtype)
    finite = values[np.isfinite(values)] if values.dtype.kind == "f" else values
    if not len(finite):
        return
    for value in (finite.min(), finite.max()):
        if value < info.min or value > info.max:
            raise InputError(f"{path}: {name} value {value} does not fit its type {dtype} "
                             f"({info.min}..{info.max})")


def write_las_data(path: Path, las: laspy.LasData, overwrite: bool, compress: bool) -> None:
    """Write ``las`` atomically; LAZ is compressed in memory first.

    lazrs turns any exception of its write callback (disk full, a size limit,
    Ctrl-C) into an opaque ``LazrsError``; compressing into a buffer keeps the
    real OSError or KeyboardInterrupt, which :func:`hdgis._atomic.atomic_output`
    reports in one line.
    """
    with atomic_output(path, overwrite) as tmp:
        if compress:
            buffer = io.BytesIO()
            las.write(buffer, do_compress=True)
            tmp.write_bytes(buffer.getbuffer())
        else:
            las.write(tmp, do_compress=False)


def write_cloud(path: str | Path, cloud: PointCloud, overwrite: bool = False,
                class_table: dict[int, str] | None = None, scale: float = 0.001) -> Path:
    """Write ``cloud`` as LAS 1.4 point format 6 (LAZ when the name ends in .laz).

    Coordinates are stored at ``scale`` (1 mm by default) with an offset at the
    cloud's minimum, so projected coordinates of 10^6 m keep millimetres.
    ``class_table`` (ASPRS code -> name) goes into the classification lookup VLR.
    The CRS is written as WKT, as its EPSG definition where PROJ finds one
    (:func:`hdgis.crs.with_epsg`). COPC (``.copc.laz``) is refused: laspy and lazrs
    only read it.
    """
    path = Path(path)
    refuse_copc(path)
    header = laspy.LasHeader(point_format=6, version="1.4")
    extra = [n for n in cloud.dims if n not in STANDARD_DIMS]
    for name in extra:
        header.add_extra_dim(laspy.ExtraBytesParams(
            name=name, type=cloud.dims[name].dtype,
            description=EXTRA_DIM_DESCRIPTIONS.get(name, name)[:31]))
    if len(cloud):
        header.offsets = np.floor(cloud.xyz.min(axis=0))
    header.scales = np.array([scale, scale, scale])
    check_coordinates(path, cloud.xyz, header.scales, header.offsets)
    if cloud.crs is not None:
        header.add_crs(with_epsg(cloud.crs))
    header.global_encoding.wkt = True  # LAS 1.4 R15: required for point formats 6-10, CRS or not
    if class_table:
        lookup = laspy.vlrs.known.ClassificationLookupVlr()
        for code, name in sorted(class_table.items()):
            lookup[int(code)] = name[:15]
        header.vlrs.append(lookup)
    las = laspy.LasData(header)
    las.x, las.y, las.z = cloud.xyz[:, 0], cloud.xyz[:, 1], cloud.xyz[:, 2]
    for name, values in cloud.dims.items():
        check_fits(path, name, values, las[name].dtype)
        las[name] = values
    write_las_data(path, las, overwrite, path.suffix.lower() == ".laz")
    return path
