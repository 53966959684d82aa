"""Ray casting in the plane against the floor plan's solid outlines.

Walls stand from floor to wall_height and landmarks from the floor to their
height, so a horizontal ray at height z hits exactly the outlines (in the
plane) of the boxes taller than z: casting in 2D gives the same ranges as
casting against the pybullet bodies (tests/test_sim_sensors.py checks),
many times faster, which is what lets `fast` and `kinematic` outrun real
time. Back faces and edges out of range are skipped and each edge is tested
only against the beams inside its angular span from the sensor, so a scan
costs O(edges + beams x edges actually spanned); the loops are C
(raycast2d.c, built by sim/native.py), as numpy's per-call overhead alone
was several times that.
"""
from __future__ import annotations

import ctypes
import math
from functools import lru_cache
from pathlib import Path

import numpy as np

from .floorgrid import landmark_corners
from .native import load_library

_P = ctypes.c_void_p
_I64, _F64 = ctypes.c_int64, ctypes.c_double


SOURCE = Path(__file__).with_suffix(".c")


@lru_cache(maxsize=1)
def _native():
    lib = load_library(SOURCE)
    lib.cast_beams.restype = None
    lib.cast_beams.argtypes = [_P, _I64, _F64, _F64, _F64, _P, _F64, _P, _P]
    lib.noisy_scan.restype = None
    lib.noisy_scan.argtypes = [_P, _I64, _F64, _F64, _F64, _P, _F64, ctypes.c_float]
    lib.pseudo_angles.restype = None
    lib.pseudo_angles.argtypes = [_P, _P, _I64, _P]
    lib.fan_table.restype = None
    lib.fan_table.argtypes = [_P, _I64, _I64, _P]
    lib.sight_blocked.restype = None
    lib.sight_blocked.argtypes = [_P, _P, _P, _I64, _F64, _P]
    return lib


def box_outline(a, b, thickness: float) -> np.ndarray:
    """(4, 2, 2) edges of a wall box of the given thickness around centre line a-b."""
    d = (b - a) / np.linalg.norm(b - a)
    n = np.array([-d[1], d[0]]) * (0.5 * thickness)
    c = np.array([a - n, b - n, b + n, a + n])
    return np.stack([c, np.roll(c, -1, axis=0)], axis=1)


def solid_outlines(world, z: float) -> np.ndarray:
    """(M, 2, 2) edges of every box that a horizontal ray at height z meets."""
    segs = [box_outline(a, b, world.wall_thickness) for a, b in world.wall_segments()
            if world.wall_height > z]
    for lm in world.landmarks:
        if lm.size[2] > z:
            c = landmark_corners(lm)
            segs.append(np.stack([c, np.roll(c, -1, axis=0)], axis=1))
    return np.concatenate(segs) if segs else np.zeros((0, 2, 2))


class _SegGrid(ctypes.Structure):
    """raycast2d.c's struct seg_grid."""
    _fields_ = [("seg", _P), ("m", _I64), ("x0", _F64), ("y0", _F64), ("inv_cell", _F64), ("cols", _I64),
                ("rows", _I64), ("start", _P), ("items", _P)]


class _Grid:
    """The segments binned on square cells as raycast2d.c's struct seg_grid
    takes them: each listed in every cell its bounding box, grown by
    GRID_PAD, reaches into, in index order (the sight-line tests of a tag
    frame set tried all 500 segments of a building per line, most of a
    frame set's cost)."""

    CELL_M = 1.0        # a power of two: cell indices are exact in binary
    GRID_PAD = 1e-6     # raycast2d.c's

    def __init__(self, seg: np.ndarray):
        ends = seg.reshape(-1, 2) if len(seg) else np.zeros((1, 2))
        lo = (ends.min(0) - self.CELL_M).tolist()
        inv = 1.0 / self.CELL_M
        self.cols, self.rows = (math.floor((h - l) * inv) + 1 for h, l in zip((ends.max(0) + self.CELL_M).tolist(), lo))
        cells = [[] for _ in range(self.cols * self.rows)]
        for k, (ax, ay, bx, by) in enumerate(seg.tolist()):
            # the same arithmetic as raycast2d.c's grid_cell
            i0, i1 = (math.floor((v - lo[0]) * inv) for v in (min(ax, bx) - self.GRID_PAD, max(ax, bx) + self.GRID_PAD))
            j0, j1 = (math.floor((v - lo[1]) * inv) for v in (min(ay, by) - self.GRID_PAD, max(ay, by) + self.GRID_PAD))
            for j in range(j0, j1 + 1):
                for i in range(i0, i1 + 1):
                    cells[j * self.cols + i].append(k)
        self.start = np.cumsum([0] + [len(c) for c in cells], dtype=np.int32)
        self.items = np.array([k for c in cells for k in c], np.int32)
        self.seg = seg                  # the struct points into it
        self.struct = _SegGrid(seg.ctypes.data, len(seg), lo[0], lo[1], inv, self.cols, self.rows,
                               self.start.ctypes.data, self.items.ctypes.data)
        self.pointer = ctypes.addressof(self.struct)


class _Fan(ctypes.Structure):
    """raycast2d.c's struct fan."""
    _fields_ = [("n", _I64), ("cells", _I64), ("key", _P), ("cu", _P), ("su", _P), ("table", _P),
                ("range", _P), ("hit", _P), ("noise", _P), ("out", _P)]


class _Beams:
    """Beam directions relative to the first beam (rel ascending from 0, less
    than a full turn): their cos, sin and pseudo-angles, the table of the
    first beam at each pseudo-angle, as raycast2d.c takes them, and
    noisy_scan's buffers. The C calls take the one struct's address: ctypes
    converts each argument on every call, and the fifteen of a scan cost more
    than its lookups."""

    CELLS = 4096      # table cells over the pseudo-angles' [0, 4): narrower than 0.1 degree

    def __init__(self, rel: np.ndarray, lib):
        self.n = n = len(rel)
        self.cos, self.sin = np.cos(rel), np.sin(rel)
        self.key = np.empty(n)
        lib.pseudo_angles(self.cos.ctypes.data, self.sin.ctypes.data, n, self.key.ctypes.data)
        self.table = np.empty(self.CELLS + 1, np.int32)
        lib.fan_table(self.key.ctypes.data, n, self.CELLS, self.table.ctypes.data)
        self.range, self.hit = np.empty(n), np.empty(n, np.int32)
        self.noise, self.out = np.empty(n, np.float32), np.empty(n, np.float32)
        self.struct = _Fan(n, self.CELLS, *(a.ctypes.data for a in (self.key, self.cos, self.sin, self.table, self.range,
                                                                  self.hit, self.noise, self.out)))
        self.pointer = ctypes.addressof(self.struct)


class SegmentCaster:
    """Ranges along a fan of rays against fixed segments, and sight-line tests."""

    def __init__(self, segments: np.ndarray):
        segments = np.asarray(segments, float).reshape(-1, 2, 2)
        self._seg = np.ascontiguousarray(segments.reshape(-1, 4))      # rows ax, ay, bx, by
        self._seg_ptr = self._seg.ctypes.data
        self._grid = _Grid(self._seg)
        self.pointer = self._grid.pointer          # for other C loops' sight lines (tag_model.c)
        self._fans = {}                     # (radstep, n) -> the fan's beams (_Beams)
        self._lib = _native()

    def __len__(self) -> int:
        return len(self._seg)

    def cast(self, origin, rad0: float, radstep: float, n: int, max_range: float,
             return_index: bool = False):
        """Range of each beam i at world angle rad0 + i * radstep (radstep > 0);
        inf where nothing is hit within max_range. With return_index, also
        the index of the segment each beam hits (-1 for none)."""
        return self._cast(origin, rad0, self._fan(radstep, n), max_range, return_index)

    def noisy_scan(self, origin, rad0: float, radstep: float, n: int, max_range: float, rng: np.random.Generator,
                   noise_m: float) -> np.ndarray:
        """(n,) float32 ranges of cast() with rng.standard_normal(n, float32)
        times noise_m added, clamped to [0, max_range], and max_range + 1
        where nothing is hit: sim/lidar.py's scan in one C call."""
        fan = self._fan(radstep, n)
        rng.standard_normal(dtype=np.float32, out=fan.noise)
        self._lib.noisy_scan(self._seg_ptr, len(self._seg), origin[0], origin[1], rad0, fan.pointer, max_range, noise_m)
        return fan.out.copy()

    def _fan(self, radstep, n) -> _Beams:
        key = (float(radstep), int(n))
        fan = self._fans.get(key)
        if fan is None:
            fan = self._fans[key] = _Beams(radstep * np.arange(n), self._lib)
        return fan

    def cast_angles(self, origin, angles: np.ndarray, max_range: float, return_index: bool = False):
        """cast() for any ascending beam angles spanning less than a full turn."""
        angles = np.asarray(angles, float)
        if len(angles) == 0:
            return (np.full(0, np.inf), np.full(0, -1)) if return_index else np.full(0, np.inf)
        return self._cast(origin, angles[0], _Beams(angles - angles[0], self._lib), max_range, return_index)

    def _cast(self, origin, angle0, beams, max_range, return_index):
        out = np.empty(beams.n)
        hit = np.empty(beams.n, np.int32)
        self._lib.cast_beams(self._seg_ptr, len(self._seg), origin[0], origin[1], angle0, beams.pointer, max_range,
                             out.ctypes.data, hit.ctypes.data)
        return (out, hit.astype(np.intp)) if return_index else out

    def blocked(self, p: np.ndarray, q: np.ndarray, margin: float = 1e-3) -> np.ndarray:
        """(N,) bool: does the open segment p[i]-q[i] cross any segment,
        ignoring the last `margin` metres before q (the target's own wall)."""
        p = np.ascontiguousarray(np.atleast_2d(p), float)
        q = np.ascontiguousarray(np.atleast_2d(q), float)
        out = np.empty(len(p), np.uint8)
        self._lib.sight_blocked(self.pointer, p.ctypes.data, q.ctypes.data, len(p), float(margin), out.ctypes.data)
        return out.view(bool)
