"""The chair's cameras (deploy/chair.yaml `cameras`): pinhole intrinsics,
mounts as optical frames on the body, and where each one is in the world.

Optical frame: z forward, x right, y down (image_t's convention). With the
camera's yaw psi on the body (x forward, y left, z up),
R_body_optical = Rz(psi) @ [[0, 0, 1], [-1, 0, 0], [0, -1, 0]].
"""
from __future__ import annotations

import math
from dataclasses import dataclass
from functools import cached_property

import numpy as np

from procs.observer.transforms import RigidPose, matrix_to_quat

OPTICAL_TO_BODY_AXES = np.array([[0.0, 0.0, 1.0], [-1.0, 0.0, 0.0], [0.0, -1.0, 0.0]])


def rot_z(a: float) -> np.ndarray:
    c, s = math.cos(a), math.sin(a)     # of one scalar: numpy's cost five times math's
    return np.array([[c, -s, 0.0], [s, c, 0.0], [0.0, 0.0, 1.0]])


def body_to_world(pose_xyyaw) -> RigidPose:
    x, y, yaw = pose_xyyaw
    return RigidPose(rot_z(yaw), np.array([x, y, 0.0]))


@dataclass(frozen=True)
class Camera:
    channel: str
    width: int
    height: int
    hfov: float             # rad
    mount: RigidPose        # optical frame -> body
    rate: float             # Hz

    @cached_property          # asked for every tag a frame set finds
    def fx(self) -> float:
        return 0.5 * self.width / np.tan(0.5 * self.hfov)

    @property
    def K(self) -> tuple[float, float, float, float]:
        """fx, fy, cx, cy in pixels (square pixels, centred principal point)."""
        return self.fx, self.fx, 0.5 * self.width, 0.5 * self.height

    @property
    def vfov(self) -> float:
        return 2.0 * np.arctan(0.5 * self.height / self.fx)

    @property
    def mount_quat(self) -> np.ndarray:
        return matrix_to_quat(self.mount.R)

    def in_world(self, chair_pose) -> RigidPose:
        """Optical frame -> world for the chair at (x, y, yaw)."""
        return body_to_world(chair_pose).compose(self.mount)

    def project(self, p_cam: np.ndarray) -> np.ndarray:
        """(N, 2) pixel coordinates of (N, 3) points in the optical frame."""
        fx, fy, cx, cy = self.K
        return np.stack([fx * p_cam[:, 0] / p_cam[:, 2] + cx, fy * p_cam[:, 1] / p_cam[:, 2] + cy], axis=1)


def cameras_from_spec(spec: dict, size: tuple[int, int] | None = None) -> list[Camera]:
    """Cameras of the chair; size=(w, h) overrides every camera's resolution."""
    out = []
    for channel, c in spec["cameras"].items():
        w, h = size or (int(c["width"]), int(c["height"]))
        R = rot_z(np.radians(float(c["yaw"]))) @ OPTICAL_TO_BODY_AXES
        out.append(Camera(channel, int(w), int(h), np.radians(float(c["hfov"])),
                          RigidPose(R, np.array([float(c["x"]), float(c["y"]), float(c["z"])])),
                          float(c["rate"])))
    return out
