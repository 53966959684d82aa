"""Oriented boxes: the spatial extent of every region, observed or hypothesised.

A box is (center[..., 2], angle[...], half[..., 2]) with half[..., 0] the
half-length along the direction `angle` (rad) and half[..., 1] <= half[..., 0]
the half-width. All functions broadcast over leading dimensions, so one call
serves a single region, every particle, or every particle times every
candidate placement. Units are metres and radians throughout.
"""
import numpy as np


def box_from_points(points: np.ndarray, pad, axis: float | None = None) -> tuple[np.ndarray, float, np.ndarray]:
    """The smallest-area oriented box around points (N, 2), each point
    reaching pad metres (a scalar or one per point) past itself on every
    side: the chair's nodes are samples of a region's inside, its wall tags
    lie on its boundary. With axis (rad) the box's sides follow it or its
    perpendicular (the building's wall direction); without, orientations
    are tried every degree, and the principal axis of the points. A
    principal axis alone tilts with the sampling (nodes down the middle of a
    hallway, tags on either wall); the smallest area tilts with few nodes
    (a diagonal drive across a room gives a box along the diagonal)."""
    pts = np.asarray(points, dtype=float).reshape(-1, 2)
    pad = np.broadcast_to(np.asarray(pad, float), (len(pts),))[:, None]
    mean = pts.mean(axis=0)
    if axis is not None:
        angles = np.array([float(axis)])
    else:
        angles = np.radians(np.arange(0.0, 90.0, 1.0))
        if len(pts) >= 2:
            evals, evecs = np.linalg.eigh(np.cov((pts - mean).T))
            major = evecs[:, int(np.argmax(evals))]
            angles = np.append(angles, np.arctan2(major[1], major[0]))
    local = to_box_frame(pts[None], mean, angles[:, None])            # (A, N, 2)
    lo, hi = (local - pad).min(axis=1), (local + pad).max(axis=1)      # (A, 2)
    size = hi - lo
    best = int(np.argmin(size[:, 0] * size[:, 1] + 1e-9 * np.arange(len(angles))))
    return box_of_extents(mean, float(angles[best]), lo[best], hi[best])


def box_of_extents(origin, angle: float, lo, hi) -> tuple[np.ndarray, float, np.ndarray]:
    """The box spanning lo..hi (2,) along the axes of the frame at origin
    turned by angle, as (center, angle, half), long axis first."""
    return long_axis_first(np.asarray(origin, float) + rotate((lo + hi) / 2, angle), angle, (hi - lo) / 2)


def long_axis_first(center, angle: float, half) -> tuple[np.ndarray, float, np.ndarray]:
    """(center, angle, half) with half[0] >= half[1] (turned a quarter if
    need be) and the angle wrapped to (-pi, pi]."""
    if half[1] > half[0]:
        half, angle = half[::-1].copy(), float(angle) + np.pi / 2
    return center, float(np.arctan2(np.sin(angle), np.cos(angle))), half


def extents_across(rel, half) -> np.ndarray:
    """Half extents (..., 2) along the axes of a frame, of a box with half
    extents half (..., 2) turned by rel (rad) from it: exact when rel is a
    multiple of a quarter turn, the bounding box otherwise."""
    cos, sin = np.abs(np.cos(rel)), np.abs(np.sin(rel))
    half = np.asarray(half, float)
    return np.stack([cos * half[..., 0] + sin * half[..., 1], sin * half[..., 0] + cos * half[..., 1]], axis=-1)


def rotate(v: np.ndarray, angle) -> np.ndarray:
    c, s = np.cos(angle), np.sin(angle)
    return np.stack([c * v[..., 0] - s * v[..., 1], s * v[..., 0] + c * v[..., 1]], axis=-1)


def to_box_frame(p: np.ndarray, center: np.ndarray, angle) -> np.ndarray:
    """Points p (..., 2) in the frame of a box (x along its long axis)."""
    return rotate(np.asarray(p) - center, -np.asarray(angle))


def signed_distance(p: np.ndarray, center: np.ndarray, angle, half: np.ndarray) -> np.ndarray:
    """Distance (m) from points p to the box boundary: positive outside,
    negative inside."""
    q = np.abs(to_box_frame(p, center, angle)) - half
    outside = np.linalg.norm(np.maximum(q, 0.0), axis=-1)
    inside = np.minimum(np.max(q, axis=-1), 0.0)
    return outside + inside


def box_corners(center: np.ndarray, angle, half: np.ndarray) -> np.ndarray:
    """The 4 corners (..., 4, 2), counter-clockwise, of one box or of boxes
    (center, half (..., 2), angle (...))."""
    signs = np.array([[1, 1], [-1, 1], [-1, -1], [1, -1]], dtype=float)
    return np.asarray(center)[..., None, :] + rotate(signs * np.asarray(half)[..., None, :],
                                                     np.asarray(angle)[..., None])


def box_gap(c1, a1, h1, c2, a2, h2) -> np.ndarray:
    """Approximate distance (m) between two boxes' boundaries (0 when they
    touch, negative when they overlap): the signed distance of box 1's nearest
    sample point (corners, edge midpoints, centre) to box 2."""
    signs = np.array([[1, 1], [-1, 1], [-1, -1], [1, -1], [1, 0], [-1, 0], [0, 1], [0, -1], [0, 0]],
                     dtype=float)
    h1 = np.asarray(h1)[..., None, :]
    pts = np.asarray(c1)[..., None, :] + rotate(signs * h1, np.asarray(a1)[..., None])
    d = signed_distance(pts, np.asarray(c2)[..., None, :], np.asarray(a2)[..., None],
                        np.asarray(h2)[..., None, :])
    return d.min(axis=-1)


def overlap_share(c1, a1, h1, c2, a2, h2) -> np.ndarray:
    """Share (0..1) of box 1's area inside box 2, box 1 taken as its bounding
    box in box 2's frame: exact when their sides are parallel or
    perpendicular, as the placements and the rooms of a rectilinear building
    are (the mapper fits boxes to the wall direction); closed form, so every
    particle x candidate x room costs a few array operations."""
    d = to_box_frame(np.asarray(c1, float), np.asarray(c2, float), np.asarray(a2, float))
    e = extents_across(np.asarray(a1, float) - np.asarray(a2, float), h1)
    h2 = np.asarray(h2, float)
    lo, hi = np.maximum(d - e, -h2), np.minimum(d + e, h2)
    inter = np.prod(np.maximum(hi - lo, 0.0), axis=-1)
    return inter / np.maximum(np.prod(2.0 * e, axis=-1), 1e-12)


def cut_off(center, angle: float, half, other, min_half: float = 0.3):
    """Box (center, angle, half) moved back on one side so that it does not
    overlap box other (center, angle, half): of the four sides, the move
    that keeps the most of it, and keeps at least min_half of each half
    extent. The box unchanged when the two do not overlap, are not parallel
    or perpendicular (within about 3 degrees: the mapper fits both to the
    walls), or no move keeps enough. Returns (center, angle, half), long
    axis first."""
    center, half = np.asarray(center, float), np.asarray(half, float)
    oc, oa, oh = (np.asarray(x, float) for x in other)
    rel = float(oa) - float(angle)
    if abs(np.sin(2.0 * rel)) > 0.1:
        return center, float(angle), half
    d = to_box_frame(oc, center, angle)
    e = extents_across(rel, oh)
    lo, hi = -half, half.copy()
    if np.any(d + e <= lo) or np.any(d - e >= hi):
        return center, float(angle), half
    # per axis, the extent left when the low side moves up to other's far
    # edge, or the high side down to its near edge
    options = [(k, d[k] + e[k], hi[k]) for k in (0, 1)] + [(k, lo[k], d[k] - e[k]) for k in (0, 1)]
    options = [o for o in options if o[2] - o[1] >= 2.0 * min_half]
    if not options:
        return center, float(angle), half
    k, a, b = max(options, key=lambda o: (o[2] - o[1]) / (hi[o[0]] - lo[o[0]]))
    lo[k], hi[k] = a, b
    return box_of_extents(center, angle, lo, hi)


def bound_side(center, angle: float, half, point, toward, margin: float = 0.05,
               min_depth: float = 0.0, min_cos: float = 0.85):
    """Box (center, angle, half) whose side facing the unit direction toward
    (on the axis toward lies along, within acos(min_cos); else the box
    unchanged) is moved back to margin past point, if it reaches beyond
    it. The opposite side moves on, if need be, to keep the box at least
    min_depth deep along that axis. Returns (center, angle, half), long
    axis first."""
    center, half = np.asarray(center, float), np.asarray(half, float)
    axes = rotate(np.eye(2), angle)                   # rows: the box's unit axes
    along = axes @ np.asarray(toward, float)
    k = int(np.argmax(np.abs(along)))
    if abs(along[k]) < min_cos:
        return center, float(angle), half
    s = 1.0 if along[k] > 0 else -1.0                 # in s-flipped coordinates the side is the high one
    q = s * float(to_box_frame(np.asarray(point, float), center, angle)[k])
    near = min(half[k], q + margin)
    far = min(-half[k], near - min_depth)
    lo, hi = -half, half.copy()
    lo[k], hi[k] = sorted((s * near, s * far))
    return box_of_extents(center, angle, lo, hi)


def segment_hits_box(a: np.ndarray, b: np.ndarray, center, angle, half, samples: int = 16) -> np.ndarray:
    """Whether the segment a->b passes inside the box (sampled every 1/samples)."""
    t = np.linspace(0.0, 1.0, samples)[:, None]
    pts = np.asarray(a)[..., None, :] * (1 - t) + np.asarray(b)[..., None, :] * t
    d = signed_distance(pts, np.asarray(center)[..., None, :], np.asarray(angle)[..., None],
                        np.asarray(half)[..., None, :])
    return (d < 0).any(axis=-1)
