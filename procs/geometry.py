"""Planar pose helpers shared by every part: headings of w, x, y, z
quaternions (pose_t.orientation, body to local) and angle wrapping.

Pure functions, radians. Scalars in, scalars out; wrap_angle also takes
numpy arrays.
"""
import math

import numpy as np


def yaw_of(q) -> float:
    """Heading (rad) of the body x axis in the local xy plane, from a
    w, x, y, z quaternion."""
    w, x, y, z = q
    return float(np.arctan2(2 * (w * z + x * y), 1 - 2 * (y * y + z * z)))


def quat_wxyz_from_yaw(yaw: float) -> tuple[float, float, float, float]:
    """quat_from_yaw as a tuple of floats, for packing a message: numpy's
    cos and sin of one scalar, and the array, cost ten times math's."""
    return math.cos(yaw / 2), 0.0, 0.0, math.sin(yaw / 2)


def quat_from_yaw(yaw: float) -> np.ndarray:
    """w, x, y, z of a rotation by yaw (rad) about z."""
    return np.array(quat_wxyz_from_yaw(yaw))


def wrap_angle(a):
    """a (rad) in [-pi, pi)."""
    return (a + np.pi) % (2.0 * np.pi) - np.pi


def points_in_polygon(pts, poly) -> np.ndarray:
    """(M,) bool: which of the points pts (M, 2) lie inside the polygon
    poly (V, 2), by the even-odd rule. Points exactly on the boundary may
    fall either way; callers that care test the boundary."""
    pts, poly = np.atleast_2d(np.asarray(pts, float)), np.asarray(poly, float)
    x, y = pts[:, 0:1], pts[:, 1:2]
    x0, y0 = poly[:, 0][None, :], poly[:, 1][None, :]
    x1, y1 = np.roll(poly[:, 0], -1)[None, :], np.roll(poly[:, 1], -1)[None, :]
    straddles = (y0 > y) != (y1 > y)
    with np.errstate(divide="ignore", invalid="ignore"):
        xc = x0 + (y - y0) * (x1 - x0) / (y1 - y0)
    return (np.count_nonzero(straddles & (x < xc), axis=1) % 2) == 1


def distance_to_boundary(pts, poly) -> np.ndarray:
    """(M,) distance (m) from each of the points pts (M, 2) to the nearest
    edge of the closed polygon poly (V, 2)."""
    pts, poly = np.atleast_2d(np.asarray(pts, float)), np.asarray(poly, float)
    a = poly[None, :, :]
    d = np.roll(poly, -1, axis=0)[None, :, :] - a
    ap = pts[:, None, :] - a
    dd = (d ** 2).sum(-1)
    t = np.clip(np.where(dd > 0, (ap * d).sum(-1) / np.where(dd > 0, dd, 1.0), 0.0), 0.0, 1.0)
    return np.sqrt(((ap - t[..., None] * d) ** 2).sum(-1)).min(-1)
