"""Rigid transforms and the chair's pose at an image's time.

Quaternions are (w, x, y, z) as in pose_t and image_t. The camera optical
frame is z forward, x right, y down; the body frame x forward, y left, z up;
the world frame is the odometry frame `local`.
"""
import bisect
import math
from dataclasses import dataclass

import numpy as np



def quat_to_matrix(q) -> np.ndarray:
    w, x, y, z = np.asarray(q, float) / np.linalg.norm(q)
    return np.array([
        [1 - 2 * (y * y + z * z), 2 * (x * y - w * z), 2 * (x * z + w * y)],
        [2 * (x * y + w * z), 1 - 2 * (x * x + z * z), 2 * (y * z - w * x)],
        [2 * (x * z - w * y), 2 * (y * z + w * x), 1 - 2 * (x * x + y * y)],
    ])


def matrix_to_quat(R) -> np.ndarray:
    """Unit quaternion (w >= 0) of a rotation matrix (Shepperd's method)."""
    return np.array(quat_wxyz_of_matrix(R))


def quat_wxyz_of_matrix(R) -> tuple[float, float, float, float]:
    """matrix_to_quat as Python floats, in the same operations numpy did (np.trace
    adds the diagonal in order; np.sqrt and math.sqrt are both IEEE's): a tag
    detection's two quaternions in numpy took most of its message's cost."""
    m = np.asarray(R, float).tolist()
    tr = m[0][0] + m[1][1] + m[2][2]
    if tr > 0:
        s = 2.0 * math.sqrt(tr + 1.0)
        q = [0.25 * s, (m[2][1] - m[1][2]) / s, (m[0][2] - m[2][0]) / s, (m[1][0] - m[0][1]) / s]
    else:
        # the first largest diagonal entry, as np.argmax (a NaN on it makes every entry NaN whichever is taken)
        i = max(range(3), key=lambda a: m[a][a])
        j, k = (i + 1) % 3, (i + 2) % 3
        s = 2.0 * math.sqrt(1.0 + m[i][i] - m[j][j] - m[k][k])     # >= 2: m[i][i] is the largest, tr <= 0
        q = [0.0] * 4
        q[0] = (m[k][j] - m[j][k]) / s
        q[1 + i] = 0.25 * s
        q[1 + j] = (m[j][i] + m[i][j]) / s
        q[1 + k] = (m[k][i] + m[i][k]) / s
    return tuple(q) if q[0] >= 0 else tuple(-v for v in q)


def slerp(q0, q1, f: float) -> np.ndarray:
    q0, q1 = np.asarray(q0, float), np.asarray(q1, float)
    d = float(np.dot(q0, q1))
    if d < 0:
        q1, d = -q1, -d
    if d > 0.9995:
        q = q0 + f * (q1 - q0)
        return q / np.linalg.norm(q)
    th = np.arccos(d)
    return (np.sin((1 - f) * th) * q0 + np.sin(f * th) * q1) / np.sin(th)


@dataclass(frozen=True)
class RigidPose:
    """x_out = R @ x_in + t."""
    R: np.ndarray
    t: np.ndarray

    def apply(self, p) -> np.ndarray:
        return self.R @ np.asarray(p, float) + self.t

    def compose(self, inner: "RigidPose") -> "RigidPose":
        """self after inner: maps inner's input frame to self's output frame."""
        return RigidPose(self.R @ inner.R, self.R @ inner.t + self.t)

    @classmethod
    def from_quat(cls, pos, quat) -> "RigidPose":
        return cls(quat_to_matrix(quat), np.asarray(pos, float))


class PoseHistory:
    """The last few seconds of POSE, to find the chair's pose at the time an
    image or scan was taken (never the latest pose for an old image).

    at(utime) interpolates between the two poses around utime (linear in
    position, slerp in orientation); a utime past the newest pose is
    extrapolated at most max_extrapolate_us with the newest velocity, since a
    frame and the pose of the same instant may arrive in either order.
    """

    def __init__(self, horizon_s: float = 3.0, max_extrapolate_s: float = 0.1):
        self.horizon_us = int(horizon_s * 1e6)
        self.max_extrapolate_us = int(max_extrapolate_s * 1e6)
        self._t: list[int] = []
        self._pos: list[np.ndarray] = []
        self._quat: list[np.ndarray] = []
        self._vel: list[np.ndarray] = []

    def add(self, utime: int, pos, quat, vel=(0.0, 0.0, 0.0)) -> None:
        if self._t and utime <= self._t[-1]:
            if utime == self._t[-1]:
                return
            # out of order: rare; keep the list sorted
            i = bisect.bisect_left(self._t, utime)
            for lst, v in ((self._t, utime), (self._pos, np.asarray(pos, float)),
                           (self._quat, np.asarray(quat, float)), (self._vel, np.asarray(vel, float))):
                lst.insert(i, v)
        else:
            self._t.append(int(utime))
            self._pos.append(np.asarray(pos, float))
            self._quat.append(np.asarray(quat, float))
            self._vel.append(np.asarray(vel, float))
        cut = bisect.bisect_left(self._t, self._t[-1] - self.horizon_us)
        if cut > 0:
            del self._t[:cut], self._pos[:cut], self._quat[:cut], self._vel[:cut]

    def __len__(self) -> int:
        return len(self._t)

    def at(self, utime: int) -> RigidPose | None:
        """Body-to-world pose at utime, or None when POSE does not cover it."""
        if not self._t or utime < self._t[0]:
            return None
        i = bisect.bisect_left(self._t, utime)
        if i == len(self._t):
            dt = utime - self._t[-1]
            if dt > self.max_extrapolate_us:
                return None
            return RigidPose.from_quat(self._pos[-1] + self._vel[-1] * dt * 1e-6, self._quat[-1])
        if self._t[i] == utime:
            return RigidPose.from_quat(self._pos[i], self._quat[i])
        t0, t1 = self._t[i - 1], self._t[i]
        f = (utime - t0) / (t1 - t0)
        return RigidPose.from_quat((1 - f) * self._pos[i - 1] + f * self._pos[i],
                                   slerp(self._quat[i - 1], self._quat[i], f))


def scan_in_world(ranges, rad0: float, radstep: float, mount, body_to_world: RigidPose,
                  max_range: float) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """A planar scan (planar_lidar_t: beam i at rad0 + i * radstep in the
    sensor frame; mount = x, y, yaw on the body) in the world frame: (N, 2)
    xy of every beam in order, which beams have a return, and the sensor's xy."""
    r = np.asarray(ranges, float)
    a = rad0 + radstep * np.arange(len(r)) + mount[2]
    valid = np.isfinite(r) & (r > 0.05) & (r < max_range)
    r = np.where(valid, r, 0.0)
    body = np.column_stack([mount[0] + r * np.cos(a), mount[1] + r * np.sin(a), np.zeros(len(r))])
    world = body @ body_to_world.R.T + body_to_world.t
    return world[:, :2], valid, body_to_world.apply([mount[0], mount[1], 0.0])[:2]
