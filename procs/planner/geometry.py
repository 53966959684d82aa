"""Vectorised plane geometry over many polygons at once (one per map sample).

Polygons of different vertex counts are stacked into one (S, V, 2) array by
repeating each polygon's last vertex: the repeated edges have zero length, so
they change neither the crossing test nor the distance.
"""
import numpy as np


def stack_polygons(polys) -> np.ndarray:
    """(S, V, 2) from a list of (V_i, 2) polygons (each with >= 1 vertex)."""
    sizes = np.array([len(p) for p in polys])
    flat = np.concatenate(polys, dtype=float)
    start = np.cumsum(sizes) - sizes
    return flat[start[:, None] + np.minimum(np.arange(sizes.max()), sizes[:, None] - 1)]


def _edges(polys: np.ndarray) -> tuple:
    """(ax, ay, bx, by), each (V, S): every polygon's edges a -> b. Vertices
    come first so that the reductions over them run along whole rows: numpy
    reduces a short last axis one element at a time."""
    a = polys.transpose(1, 0, 2)
    b = np.roll(a, -1, axis=0)
    return a[..., 0], a[..., 1], b[..., 0], b[..., 1]


def points_in_polygons(points: np.ndarray, polys: np.ndarray) -> np.ndarray:
    """(S, N) bool: point n lies inside polygon s (crossing number)."""
    points = np.asarray(points, float).reshape(-1, 2)
    edges = _edges(polys)
    # Most pairs are far apart (a path against a small hypothesized room), so
    # only those inside a polygon's bounding box get the crossing test. A
    # point above or below the box straddles no edge, one right of it crosses
    # none, one left of it crosses every straddling edge, an even number: all
    # outside, as the full test says. The margin covers the rounding of the
    # crossing's x, which can overshoot the box by a few ulps.
    margin = 1e-9 * (1.0 + np.abs(polys).max(initial=0.0))
    x0, y0 = edges[0].min(0) - margin, edges[1].min(0) - margin
    x1, y1 = edges[0].max(0) + margin, edges[1].max(0) + margin
    x, y = points[:, 0], points[:, 1]
    # The pairs within a box's x range, from the points sorted by x; then its y range.
    order = np.argsort(x)
    xs = x[order]
    first = np.searchsorted(xs, x0, "left")
    count = np.searchsorted(xs, x1, "right") - first
    s = np.repeat(np.arange(len(polys)), count)
    n = order[np.arange(count.sum()) + np.repeat(first - (np.cumsum(count) - count), count)]
    keep = (y[n] >= y0[s]) & (y[n] <= y1[s])
    s, n = s[keep], n[keep]
    ax, ay, bx, by = (e[:, s] for e in edges)      # (V, K)
    px, py = x[n], y[n]
    straddles = (ay > py) != (by > py)
    with np.errstate(divide="ignore", invalid="ignore"):
        x_cross = ax + (py - ay) * (bx - ax) / (by - ay)
    inside = np.zeros((len(polys), len(points)), bool)
    inside[s, n] = (straddles & (px < x_cross)).sum(0) % 2 == 1
    return inside


def distance_to_boundaries(points: np.ndarray, polys: np.ndarray) -> np.ndarray:
    """(S, N) distance from each point to each polygon's boundary, m."""
    ax, ay, bx, by = (e[..., None] for e in _edges(polys))   # (V, S, 1)
    dx, dy = bx - ax, by - ay
    apx, apy = points[:, 0] - ax, points[:, 1] - ay          # (V, S, N)
    dd = dx * dx + dy * dy
    t = np.clip(np.where(dd > 0, (apx * dx + apy * dy) / np.where(dd > 0, dd, 1.0), 0.0), 0.0, 1.0)
    gx, gy = apx - t * dx, apy - t * dy
    return np.sqrt(gx * gx + gy * gy).min(0)


def distance_to_polygons(points: np.ndarray, polys: np.ndarray) -> tuple:
    """(distance (S, N), inside (S, N)): distance to the region, 0 inside it."""
    inside = points_in_polygons(points, polys)
    return np.where(inside, 0.0, distance_to_boundaries(points, polys)), inside


def path_length(path: np.ndarray) -> float:
    return float(np.linalg.norm(np.diff(path, axis=0), axis=1).sum()) if len(path) > 1 else 0.0


def resample_path(path: np.ndarray, n: int) -> np.ndarray:
    """n points evenly spaced by arc length along path (the start repeated if it has one point)."""
    if len(path) < 2:
        return np.repeat(np.asarray(path, float).reshape(-1, 2)[:1], n, axis=0)
    seg = np.linalg.norm(np.diff(path, axis=0), axis=1)
    s = np.concatenate([[0.0], np.cumsum(seg)])
    t = np.linspace(0.0, s[-1], n)
    return np.stack([np.interp(t, s, path[:, 0]), np.interp(t, s, path[:, 1])], axis=1)


def heading_change(path: np.ndarray, spacing_m: float = 0.5) -> float:
    """Cumulative absolute change of heading along path, rad (grid stair-steps
    are smoothed by resampling at spacing_m first)."""
    length = path_length(path)
    if length < 2 * spacing_m:
        return 0.0
    pts = resample_path(path, int(length / spacing_m) + 1)
    d = np.diff(pts, axis=0)
    yaw = np.arctan2(d[:, 1], d[:, 0])
    turn = np.angle(np.exp(1j * np.diff(yaw)))
    return float(np.abs(turn).sum())


def _end_to_end(paths) -> tuple:
    """Paths (P_i, 2) end to end: (points (N, 2), the index of each path's first
    point, its number of points, the length of the segment from each point
    to the next (N - 1,): those joining one path to the next are never read)."""
    sizes = np.array([len(p) for p in paths], int)
    pts = np.concatenate(paths, dtype=float)
    d = np.diff(pts, axis=0)
    # The arithmetic of np.linalg.norm(axis=1), so each path's lengths come out
    # to the bit as path_length and resample_path compute them.
    return pts, np.cumsum(sizes) - sizes, sizes, np.sqrt(d[:, 0] * d[:, 0] + d[:, 1] * d[:, 1])


def _lengths_of(starts, sizes, seg) -> np.ndarray:
    # Each path's own (pairwise) sum of its own segments: a sum over all
    # paths at once would round differently, and heading_change's
    # resampling count steps with the length. The ufunc's own reduce, as
    # ndarray.sum's wrappers cost more than the sum of a short slice.
    return np.array([np.add.reduce(seg[i:i + m - 1]) if m > 1 else 0.0
                     for i, m in zip(starts.tolist(), sizes.tolist())])


def _resample(pts, starts, sizes, seg, counts) -> np.ndarray:
    counts = np.asarray(counts, int)
    out = np.empty((counts.sum(), 2))
    first = np.cumsum(counts) - counts
    s = np.zeros(len(pts))                        # arc length from each path's start
    ends = np.zeros(len(counts))
    for k, (i, m) in enumerate(zip(starts.tolist(), sizes.tolist())):
        if m > 1:
            np.add.accumulate(seg[i:i + m - 1], out=s[i + 1:i + m])
            ends[k] = s[i + m - 1]
    # np.linspace(0, end, n) for every path: k * (end / (n - 1)), the last the end itself.
    k = np.arange(len(out)) - np.repeat(first, counts)
    t = k * np.repeat(ends / np.maximum(counts - 1, 1), counts)
    last = first + counts - 1
    t[last[counts > 1]] = ends[counts > 1]
    for j, i, m, n in zip(first.tolist(), starts.tolist(), sizes.tolist(), counts.tolist()):
        if m < 2:
            out[j:j + n] = pts[i]
        else:
            out[j:j + n, 0] = np.interp(t[j:j + n], s[i:i + m], pts[i:i + m, 0])
            out[j:j + n, 1] = np.interp(t[j:j + n], s[i:i + m], pts[i:i + m, 1])
    return out


def resample_paths(paths, counts) -> np.ndarray:
    """resample_path(paths[i], counts[i]) for every path (each of at least
    one point), end to end: (sum(counts), 2), to the bit."""
    if not len(paths):
        return np.zeros((0, 2))
    return _resample(*_end_to_end(paths), counts)


def path_shapes(paths, spacing_m: float = 0.5) -> tuple:
    """(lengths (A,), turns (A,)): path_length and heading_change of every
    path, to the bit, in one pass over all of them."""
    if not len(paths):
        return np.zeros(0), np.zeros(0)
    pts, starts, sizes, seg = _end_to_end(paths)
    lengths = _lengths_of(starts, sizes, seg)
    turns = np.zeros(len(paths))
    bent = np.flatnonzero(lengths >= 2 * spacing_m)
    if not len(bent):
        return lengths, turns
    counts = (lengths[bent] / spacing_m).astype(int) + 1
    pts = _resample(pts, starts[bent], sizes[bent], seg, counts)
    # Rows joining one path to the next are junk; each path reads its own.
    d = np.diff(pts, axis=0)
    yaw = np.arctan2(d[:, 1], d[:, 0])
    turn = np.abs(np.angle(np.exp(1j * np.diff(yaw))))
    first = np.cumsum(counts) - counts
    turns[bent] = [np.add.reduce(turn[j:j + n - 2]) for j, n in zip(first.tolist(), counts.tolist())]
    return lengths, turns


def truncate_path(path: np.ndarray, max_m: float) -> np.ndarray:
    """The prefix of path no longer than max_m (the point at max_m included)."""
    if len(path) < 2:
        return path
    seg = np.linalg.norm(np.diff(path, axis=0), axis=1)
    s = np.concatenate([[0.0], np.cumsum(seg)])
    if s[-1] <= max_m:
        return path
    k = int(np.searchsorted(s, max_m))
    f = (max_m - s[k - 1]) / max(seg[k - 1], 1e-9)
    return np.vstack([path[:k], path[k - 1] + f * (path[k] - path[k - 1])])
