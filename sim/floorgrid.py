"""The true floor plan as an occupancy grid, and shortest paths on it.

Free space is the union of the regions minus everything within `clearance`
of a wall centre line, or within clearance less half a wall of a landmark
footprint (a wall's face is half a wall off its line); with the default clearance
(the chair's half width plus half a wall) a cell is free exactly when the
chair's centre can stand there without touching a wall sideways. Paths are
Dijkstra on the 8-connected free cells, then pulled taut by line-of-sight
shortcuts, so lengths are close to the Euclidean shortest path (within
about one cell per turn).
"""
from __future__ import annotations

import math
from dataclasses import dataclass
from functools import cached_property

import numpy as np
from scipy import ndimage
from scipy.sparse import coo_matrix
from scipy.sparse.csgraph import dijkstra

from procs.chairspec import load_chair_spec

from . import geometry as geo

DEFAULT_RESOLUTION = 0.05


@dataclass
class FloorGrid:
    origin: np.ndarray      # (2,) world x, y of cell (0, 0)'s centre
    resolution: float       # m per cell
    free: np.ndarray        # (H, W) bool, row = y index, column = x index
    inside: np.ndarray      # (H, W) bool, within some region
    dist: np.ndarray        # (H, W) m from each cell centre to the nearest wall line or outside, or to a
                            # landmark's footprint plus half a wall (so both faces are at half a wall)

    def distance_at(self, pts: np.ndarray) -> np.ndarray:
        """dist bilinearly interpolated at (N, 2) world points (0 off the grid)."""
        f = (np.asarray(pts, float) - self.origin) / self.resolution
        cr = np.floor(f).astype(np.intp)
        fx, fy = (f - cr).T
        H, W = self.dist.shape
        ok = (cr[:, 0] >= 0) & (cr[:, 1] >= 0) & (cr[:, 0] < W - 1) & (cr[:, 1] < H - 1)
        # the four neighbours of every point in one gather from the flat grid
        flat = np.where(ok, cr[:, 1] * W + cr[:, 0], 0)[:, None] + (0, 1, W, W + 1)
        d = self.dist.take(flat)
        out = (1 - fy) * ((1 - fx) * d[:, 0] + fx * d[:, 1]) + fy * ((1 - fx) * d[:, 2] + fx * d[:, 3])
        return np.where(ok, out, 0.0)

    @cached_property
    def _origin_xy(self) -> tuple[float, float]:
        """origin as floats: numpy scalars cost 3x in distance_at_xy's arithmetic."""
        return tuple(self.origin.tolist())

    def distance_at_xy(self, x: float, y: float) -> float:
        """distance_at for one point, without arrays (the kinematic chair asks every step)."""
        ox, oy = self._origin_xy
        fx, fy = (x - ox) / self.resolution, (y - oy) / self.resolution
        c, r = math.floor(fx), math.floor(fy)
        H, W = self.dist.shape
        if not (0 <= c < W - 1 and 0 <= r < H - 1):
            return 0.0
        fx, fy, d = fx - c, fy - r, self.dist.item
        return float((1 - fy) * ((1 - fx) * d(r, c) + fx * d(r, c + 1))
                     + fy * ((1 - fx) * d(r + 1, c) + fx * d(r + 1, c + 1)))

    def cell(self, xy) -> tuple[int, int]:
        ij = np.round((np.asarray(xy, float) - self.origin) / self.resolution).astype(int)
        return int(ij[1]), int(ij[0])

    def xy(self, rows, cols) -> np.ndarray:
        return self.origin + self.resolution * np.stack([np.asarray(cols), np.asarray(rows)], axis=-1)

    def line_free(self, a, b) -> bool:
        n = int(np.ceil(np.linalg.norm(np.subtract(b, a)) / (0.5 * self.resolution))) + 1
        pts = np.linspace(a, b, n)
        ij = np.round((pts - self.origin) / self.resolution).astype(int)
        return bool(np.all(self.free[ij[:, 1], ij[:, 0]]))


def default_clearance(world) -> float:
    return 0.5 * float(load_chair_spec()["base"]["width"]) + 0.5 * world.wall_thickness


def landmark_corners(lm) -> np.ndarray:
    """(4, 2) footprint corners of a landmark box, CCW."""
    hx, hy = 0.5 * lm.size[0], 0.5 * lm.size[1]
    c, s = np.cos(lm.yaw), np.sin(lm.yaw)
    local = np.array([[-hx, -hy], [hx, -hy], [hx, hy], [-hx, hy]])
    return lm.at + local @ np.array([[c, s], [-s, c]])


def box_signed_distance(pts: np.ndarray, center, yaw: float, size) -> np.ndarray:
    """Signed distance (m) of points (..., 2) to the box of the given centre,
    yaw and size (length, width): positive outside, negative inside."""
    c, s = np.cos(yaw), np.sin(yaw)
    d = pts - np.asarray(center, float)[:2]
    q = np.abs(np.stack([d[..., 0] * c + d[..., 1] * s, -d[..., 0] * s + d[..., 1] * c], axis=-1)) \
        - 0.5 * np.asarray(size, float)[:2]
    return np.linalg.norm(np.maximum(q, 0.0), axis=-1) + np.minimum(q.max(-1), 0.0)


def build_grid(world, clearance: float | None = None, resolution: float = DEFAULT_RESOLUTION) -> FloorGrid:
    """Rasterise the plan (cached on the world per clearance and resolution)."""
    clearance = default_clearance(world) if clearance is None else float(clearance)
    key = ("grid", round(clearance, 6), resolution)
    if key in world._cache:
        return world._cache[key]
    lo, hi = world.bounds()
    lo, hi = lo - 2 * resolution, hi + 2 * resolution
    W = int(np.ceil((hi[0] - lo[0]) / resolution)) + 1
    H = int(np.ceil((hi[1] - lo[1]) / resolution)) + 1
    inside = np.zeros((H, W), bool)
    blocked = np.zeros((H, W), bool)

    def window(pmin, pmax):
        """Cell index ranges covering a bounding box, and the centres of those cells."""
        c0, r0 = np.maximum(np.floor((pmin - lo) / resolution).astype(int) - 1, 0)
        c1, r1 = np.minimum(np.ceil((pmax - lo) / resolution).astype(int) + 2, [W, H])
        cc, rr = np.meshgrid(np.arange(c0, c1), np.arange(r0, r1))
        return (slice(r0, r1), slice(c0, c1)), lo + resolution * np.stack([cc.ravel(), rr.ravel()], axis=1)

    for r in world.regions:
        win, pts = window(r.polygon.min(0), r.polygon.max(0))
        inside[win] |= geo.points_in_polygon(pts, r.polygon).reshape(inside[win].shape)

    def mark(pts):
        ij = np.round((pts - lo) / resolution).astype(int)
        ok = (ij[:, 0] >= 0) & (ij[:, 0] < W) & (ij[:, 1] >= 0) & (ij[:, 1] < H)
        blocked[ij[ok, 1], ij[ok, 0]] = True

    for a, b in world.wall_segments():
        n = int(np.ceil(np.linalg.norm(b - a) / (0.5 * resolution))) + 1
        mark(np.linspace(a, b, n))
    blocked |= ~inside
    dist = ndimage.distance_transform_edt(~blocked) * resolution
    _exact_near_walls(dist, inside, world.wall_segments(), 0.5 * world.wall_thickness, lo, resolution)
    if world.landmarks:
        # Distances are to wall centre lines, whose faces stand half a wall
        # off them; a landmark's footprint is its face. So a landmark counts
        # its exact signed distance plus half a wall, and "half a wall from
        # the nearest thing" is touching either. (Measured to the footprint
        # like a wall line, the kinematic chair was held 5 cm short of a desk
        # that the LIDAR and the planner's 2 cm margin let it approach, and
        # pushed against nothing for minutes.) The exact distance keeps the
        # field 1-Lipschitz, which the kinematic chair's bounded checks rely on.
        cells = lo + resolution * np.stack(np.meshgrid(np.arange(W), np.arange(H)), axis=-1)
        to_landmark = np.min([box_signed_distance(cells, lm.at, lm.yaw, lm.size) for lm in world.landmarks], axis=0)
        dist = np.minimum(dist, np.maximum(to_landmark + 0.5 * world.wall_thickness, 0.0))
    grid = FloorGrid(lo, resolution, (dist > clearance) & inside, inside, dist)
    world._cache[key] = grid
    return grid


def _exact_near_walls(dist, inside, walls, half: float, lo, resolution: float, reach: float = 1.0) -> None:
    """Within reach of a wall, dist becomes half a wall plus the exact signed
    distance to the wall boxes (the field's offset: its faces at half a
    wall, the centre line at 0 away from the ends), in place. A wall's box ends flat at its centre line's end points, as the
    LIDAR and physics have it (raycast2d.box_outline, the pybullet boxes);
    the distance transform of the centre line rounds each end off half a
    wall past it, and so narrowed every door by a wall's thickness: the
    kinematic chair stood 5 cm short of a door jamb that the LIDAR and the
    planner's 2 cm margin let it approach, and turned against nothing for
    minutes. Exact within reach of every wall, not only by the doors, so
    the field near walls stays free of the transform's raster steps (the
    kinematic chair's bounded checks need its slope bound); beyond, a value
    above reach is a wall's farther than some other one, and the
    transform's stays."""
    walls = np.asarray(walls, float).reshape(-1, 2, 2)
    H, W = dist.shape
    exact = np.full(dist.shape, np.inf)
    for a, b in walls:
        c0, r0 = np.maximum(np.floor((np.minimum(a, b) - reach - lo) / resolution).astype(int), 0)
        c1, r1 = np.minimum(np.ceil((np.maximum(a, b) + reach - lo) / resolution).astype(int) + 1, [W, H])
        cc, rr = np.meshgrid(np.arange(c0, c1), np.arange(r0, r1))
        cells = lo + resolution * np.stack([cc, rr], axis=-1)
        # half a wall plus the signed distance to the box (inside, less than half
        # a wall: 0 on the centre line): 1-Lipschitz, as the bounded checks need
        box = half + box_signed_distance(cells, 0.5 * (a + b), float(np.arctan2(*(b - a)[::-1])),
                                         (float(np.linalg.norm(b - a)), 2 * half))
        np.minimum(exact[r0:r1, c0:c1], box, out=exact[r0:r1, c0:c1])
    near = inside & (exact <= reach + half)
    dist[near] = exact[near]


def _graph(grid: FloorGrid):
    """Sparse 8-connected graph of the free cells, edge weights in metres."""
    H, W = grid.free.shape
    idx = np.arange(H * W).reshape(H, W)
    rows, cols, wts = [], [], []
    for dr, dc in ((0, 1), (1, 0), (1, 1), (1, -1)):
        ca = slice(0, W - dc) if dc >= 0 else slice(-dc, W)
        cb = slice(dc, W) if dc >= 0 else slice(0, W + dc)
        both = grid.free[:H - dr, ca] & grid.free[dr:, cb]
        rows.append(idx[:H - dr, ca][both])
        cols.append(idx[dr:, cb][both])
        wts.append(np.full(int(both.sum()), np.hypot(dr, dc) * grid.resolution))
    r, c, w = np.concatenate(rows), np.concatenate(cols), np.concatenate(wts)
    return coo_matrix((w, (r, c)), shape=(H * W, H * W)).tocsr()


def _nearest_free(grid: FloorGrid, xy) -> tuple[int, int] | None:
    r, c = grid.cell(xy)
    H, W = grid.free.shape
    if 0 <= r < H and 0 <= c < W and grid.free[r, c]:
        return r, c
    fr, fc = np.nonzero(grid.free)
    if len(fr) == 0:
        return None
    d2 = (fr - r) ** 2 + (fc - c) ** 2
    k = int(np.argmin(d2))
    # only snap from a start that is itself in the plan and near free space
    if d2[k] * grid.resolution ** 2 > 1.0:
        return None
    return int(fr[k]), int(fc[k])


def goal_mask(world, grid: FloorGrid, goal, radius: float) -> np.ndarray:
    """Cells that count as arriving at goal (see world.shortest_path_length)."""
    H, W = grid.free.shape
    rows, cols = np.mgrid[0:H, 0:W]
    centres = grid.xy(rows.ravel(), cols.ravel())
    if isinstance(goal, str):
        goal = {"region": goal}
    if isinstance(goal, dict) and "region" in goal:
        poly = world.region_by_id(goal["region"]).polygon
        mask = geo.points_in_polygon(centres, poly)
    else:
        if isinstance(goal, dict) and "landmark" in goal:
            target = next((l.at for l in world.landmarks if l.id == goal["landmark"]), None)
            if target is None:
                raise KeyError(f"{world.path}: no landmark {goal['landmark']!r}")
        else:
            target = np.asarray(goal["point"] if isinstance(goal, dict) else goal, float)
        mask = np.linalg.norm(centres - target, axis=1) <= radius
    return mask.reshape(H, W) & grid.free


def shortest_path(world, start_xy, goal, radius: float = 1.5, clearance: float | None = None,
                  resolution: float = DEFAULT_RESOLUTION) -> tuple[float, np.ndarray]:
    """(length m, (K, 2) waypoints) from start_xy to goal; (inf, empty) if none."""
    grid = build_grid(world, clearance, resolution)
    start = _nearest_free(grid, start_xy)
    target = goal_mask(world, grid, goal, radius)
    if start is None or not target.any():
        return float("inf"), np.zeros((0, 2))
    H, W = grid.free.shape
    s = start[0] * W + start[1]
    if target[start]:
        return 0.0, np.asarray([start_xy], float)
    key = ("graph", id(grid))
    if key not in world._cache:
        world._cache[key] = _graph(grid)
    dist, pred = dijkstra(world._cache[key], directed=False, indices=s, return_predecessors=True)
    flat = np.where(target.ravel(), dist, np.inf)
    g = int(np.argmin(flat))
    if not np.isfinite(flat[g]):
        return float("inf"), np.zeros((0, 2))
    cells = [g]
    while cells[-1] != s:
        cells.append(int(pred[cells[-1]]))
    cells.reverse()
    pts = grid.xy(np.array(cells) // W, np.array(cells) % W)
    pts[0] = np.asarray(start_xy, float) if grid.line_free(start_xy, pts[1] if len(pts) > 1 else pts[0]) else pts[0]
    taut = [pts[0]]
    i = 0
    while i < len(pts) - 1:
        j = len(pts) - 1
        while j > i + 1 and not grid.line_free(pts[i], pts[j]):
            j -= 1
        taut.append(pts[j])
        i = j
    taut = np.array(taut)
    return float(np.sum(np.linalg.norm(np.diff(taut, axis=0), axis=1))), taut
