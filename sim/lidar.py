"""The chair's planar LIDARs (deploy/chair.yaml `lidars`): beam fans cast
in the plane (sim/raycast2d.py), with range noise.

Beam i of a scan points at rad0 + i * radstep in the sensor frame, rad0 =
-fov/2; ranges get Gaussian noise of sigma (m). A beam with no return
within max_range reads max_range + 1 (planar_lidar_t: more than the maximum
range means no return).
"""
from __future__ import annotations

import math
import struct
from dataclasses import dataclass
from functools import cached_property

import numpy as np

from chairlcm import planar_lidar_t

RANGE_NOISE_M = 0.01   # "centimetre noise" (issue 4); a typical 30 m scanner's 1-sigma


@dataclass(frozen=True)
class Lidar:
    channel: str
    x: float
    y: float
    z: float
    yaw: float          # rad, on the body
    fov: float          # rad
    step: float         # rad
    max_range: float    # m
    rate: float         # Hz

    @cached_property          # asked twice a scan
    def n(self) -> int:
        return int(round(self.fov / self.step)) + 1

    @property
    def rad0(self) -> float:
        return -0.5 * self.fov

    def origin(self, chair_pose) -> tuple[tuple[float, float], float]:
        """Sensor position (x, y) and heading in the world."""
        x, y, yaw = map(float, chair_pose)
        c, s = math.cos(yaw), math.sin(yaw)
        return (x + c * self.x - s * self.y, y + s * self.x + c * self.y), yaw + self.yaw


def lidars_from_spec(spec: dict) -> list[Lidar]:
    return [Lidar(ch, float(c["x"]), float(c["y"]), float(c["z"]), np.radians(float(c["yaw"])),
                  np.radians(float(c["fov"])), np.radians(float(c["step"])), float(c["max_range"]),
                  float(c["rate"])) for ch, c in spec["lidars"].items()]


def scan(lidar: Lidar, caster, chair_pose, rng: np.random.Generator,
         noise_m: float = RANGE_NOISE_M) -> np.ndarray:
    """(n,) float32 ranges of one scan from the chair at its true pose."""
    origin, heading = lidar.origin(chair_pose)
    # the noise and clamps in the caster's C call: as numpy ufuncs they took twice the cast
    return caster.noisy_scan(origin, heading + lidar.rad0, lidar.step, lidar.n, lidar.max_range, rng, noise_m)


_SCAN_HEAD = struct.Struct(">8sqi")
_SCAN_TAIL = struct.Struct(">iff3d")


def encode_scan(utime: int, ranges: np.ndarray, lidar: Lidar) -> bytes:
    """planar_lidar_t of a scan (no intensities, the lidar's rad0, radstep and
    mount), encoded byte for byte as lcm-gen's encode() does (test) but with
    the ranges packed by numpy: struct.pack of 1081 Python floats, after
    tolist(), cost more than the cast."""
    return b"".join((_SCAN_HEAD.pack(planar_lidar_t._get_packed_fingerprint(), utime, len(ranges)),
                     ranges.astype(">f4").tobytes(),
                     _SCAN_TAIL.pack(0, lidar.rad0, lidar.step, lidar.x, lidar.y, lidar.yaw)))
