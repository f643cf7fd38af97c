"""Embree scenes of whole triangle arrays, filled by numpy instead of embreex's element loop.

embreex's ``TriangleMesh`` copies a soup into Embree one coordinate at a time
through Python-object indexing (about 1.5 µs of CPU a triangle: 0.5 s for the sample
town's 350 k). Here the geometry is made with Embree's own C API (the library
embreex has loaded, through ctypes) and its buffers are filled by two numpy
assignments, in the same layout embreex uses (one float3 vertex per corner,
16-byte stride; triangle i is corners 3i..3i+2), then attached to an embreex
``EmbreeScene`` so that rays are still cast by embreex: the same library, scene
flags and buffers, hence the same hits bit for bit.

The scene handle is a private field of embreex's extension type, read at the
offset its layout puts it. That layout is checked on a probe scene (the public
``is_committed`` field must sit right after the handle, and Embree must name the
device it was given as the scene's own) before it is trusted, once per process;
where any check fails, scenes are built by ``TriangleMesh`` as before.

>>> import numpy as np
>>> tri = np.array([[[0, 0, 0], [1, 0, 0], [0, 1, 0]]], np.float32)
>>> hit = triangle_scene(tri).run(np.float32([[0.2, 0.2, 1]]), np.float32([[0, 0, -1]]), output=1)
>>> int(hit["primID"][0]), float(hit["tfar"][0])
(0, 1.0)
"""

from __future__ import annotations

import ctypes
import functools
import glob
import os

import numpy as np

_GEOMETRY_TYPE_TRIANGLE = 0   # RTC_GEOMETRY_TYPE_TRIANGLE
_BUFFER_TYPE_INDEX = 0        # RTC_BUFFER_TYPE_INDEX
_BUFFER_TYPE_VERTEX = 1       # RTC_BUFFER_TYPE_VERTEX
_FORMAT_UINT3 = 0x5003        # RTC_FORMAT_UINT3
_FORMAT_FLOAT3 = 0x9003       # RTC_FORMAT_FLOAT3
_VERTEX_STRIDE = 16           # bytes: embreex's 4 * sizeof(float)


class _Api:
    """The few Embree calls a triangle geometry needs, and the handle offsets of embreex's objects."""

    def __init__(self, lib: ctypes.CDLL) -> None:
        p, u = ctypes.c_void_p, ctypes.c_uint
        self.new_geometry = _fn(lib.rtcNewGeometry, p, [p, ctypes.c_int])
        self.new_buffer = _fn(lib.rtcSetNewGeometryBuffer, p,
                              [p, ctypes.c_int, u, ctypes.c_int, ctypes.c_size_t, ctypes.c_size_t])
        self.commit_geometry = _fn(lib.rtcCommitGeometry, None, [p])
        self.attach = _fn(lib.rtcAttachGeometry, u, [p, p])
        self.release_geometry = _fn(lib.rtcReleaseGeometry, None, [p])
        self.scene_device = _fn(lib.rtcGetSceneDevice, p, [p])
        self.release_device = _fn(lib.rtcReleaseDevice, None, [p])

    def add_triangles(self, scene_handle: int, device_handle: int, tri: np.ndarray) -> None:
        n = len(tri)
        geometry = self.new_geometry(device_handle, _GEOMETRY_TYPE_TRIANGLE)
        if not geometry:
            raise MemoryError("Embree could not create a triangle geometry")
        vertices = self.new_buffer(geometry, _BUFFER_TYPE_VERTEX, 0, _FORMAT_FLOAT3, _VERTEX_STRIDE, 3 * n)
        indices = self.new_buffer(geometry, _BUFFER_TYPE_INDEX, 0, _FORMAT_UINT3, 12, n)
        if not vertices or not indices:
            self.release_geometry(geometry)
            raise MemoryError(f"Embree could not allocate the buffers of {n} triangles")
        corners = np.ctypeslib.as_array(ctypes.cast(vertices, ctypes.POINTER(ctypes.c_float)), (3 * n, 4))
        corners[:, :3] = tri.reshape(-1, 3)
        np.ctypeslib.as_array(ctypes.cast(indices, ctypes.POINTER(ctypes.c_uint32)), (3 * n,))[:] = \
            np.arange(3 * n, dtype=np.uint32)
        self.commit_geometry(geometry)
        self.attach(scene_handle, geometry)
        self.release_geometry(geometry)  # the scene holds it now


def _fn(f, restype, argtypes):
    f.restype, f.argtypes = restype, argtypes
    return f


def _pointer_at(obj: object, offset: int) -> int:
    return ctypes.c_void_p.from_address(id(obj) + offset).value or 0


# embreex's layout: EmbreeScene {PyObject_HEAD; RTCScene scene_i; int is_committed; EmbreeDevice device},
# EmbreeDevice {PyObject_HEAD; RTCDevice device}.
_HANDLE_OFFSET = object.__basicsize__


@functools.cache
def _api() -> _Api | None:
    """The ctypes API where embreex's object layout is the one checked for, else None."""
    from embreex import rtcore, rtcore_scene

    if (rtcore_scene.EmbreeScene.__basicsize__ != _HANDLE_OFFSET + 24
            or rtcore.EmbreeDevice.__basicsize__ != _HANDLE_OFFSET + 8):
        return None
    libs = _loaded_embree()
    if len(libs) != 1:
        return None
    try:
        api = _Api(ctypes.CDLL(libs[0]))  # the library embreex loaded: dlopen returns the same one
    except (OSError, AttributeError):
        return None
    device = rtcore.EmbreeDevice()
    probe = rtcore_scene.EmbreeScene(device)
    handle = _pointer_at(probe, _HANDLE_OFFSET)
    probe.is_committed = 0x5A5A  # the public int must follow the handle
    follows = ctypes.c_int.from_address(id(probe) + _HANDLE_OFFSET + 8).value == 0x5A5A
    probe.is_committed = 0
    if not handle or not follows:
        return None
    owner = api.scene_device(handle)
    api.release_device(owner)  # rtcGetSceneDevice retains it
    return api if owner == _pointer_at(device, _HANDLE_OFFSET) else None


def _loaded_embree() -> list[str]:
    """Paths of the Embree 4 libraries mapped into this process (embreex imported), else those it ships."""
    from embreex import rtcore

    try:
        with open("/proc/self/maps", encoding="utf-8") as maps:
            found = {line.split(None, 5)[5].strip() for line in maps
                     if "libembree4" in line and len(line.split(None, 5)) == 6}
    except OSError:  # no procfs: the wheel's own copy
        found = set(glob.glob(os.path.join(os.path.dirname(os.path.dirname(rtcore.__file__)), "embreex.libs",
                                           "libembree4*")))
    return sorted(found)


def triangle_scene(tri: np.ndarray):
    """An embreex scene of the triangle soup ``tri`` (M, 3, 3): one geometry, triangle i is primitive i."""
    from embreex import mesh_construction, rtcore, rtcore_scene

    tri = np.ascontiguousarray(tri, dtype=np.float32)
    api = _api() if len(tri) else None
    if api is None:
        scene = rtcore_scene.EmbreeScene()
        if len(tri):
            mesh_construction.TriangleMesh(scene, tri)
        return scene
    device = rtcore.EmbreeDevice()
    scene = rtcore_scene.EmbreeScene(device)
    api.add_triangles(_pointer_at(scene, _HANDLE_OFFSET), _pointer_at(device, _HANDLE_OFFSET), tri)
    return scene
