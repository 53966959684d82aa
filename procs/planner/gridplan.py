"""Global paths on the occupancy grid, inflated for the chair's footprint.

The grid (OCCUPANCY_GRID: -1 unknown, 0..100 occupancy) is pooled to the
planning resolution, padded with unknown space (hypothesized regions may lie
beyond what the LIDARs have seen), and its obstacles are grown by the
footprint's inscribed radius plus a margin. Unknown cells are traversable at
a higher cost (optimistic planning, so that frontiers and hypothesized rooms
can be reached). One Dijkstra from the chair (scipy's csgraph, in C) gives the
length of the path to every action end at once; the actions' paths are read
from its predecessors.
"""
import itertools
import math
from dataclasses import dataclass, field

import numpy as np
from scipy import ndimage
from scipy.sparse import csr_matrix
from scipy.sparse.csgraph import dijkstra

from .geometry import distance_to_boundaries, points_in_polygons

OCCUPIED = 50          # occupancy percent at and above which a cell is an obstacle
_NEIGHBOURS = [(-1, -1), (-1, 0), (-1, 1), (0, -1), (0, 1), (1, -1), (1, 0), (1, 1)]


@dataclass
class PlanningGrid:
    resolution: float          # m per cell
    origin: np.ndarray         # (2,) m, corner of cell (0, 0)
    blocked: np.ndarray        # (H, W) bool: obstacle or within the inflation radius
    unknown: np.ndarray        # (H, W) bool
    graph: csr_matrix          # 8-connected, edge length in m (x unknown cost)
    _polygon_cells: dict = field(default_factory=dict, repr=False)
    _seen_free_lattice: dict = field(default_factory=dict, repr=False)

    @property
    def shape(self):
        return self.blocked.shape

    def cell_of(self, xy) -> tuple:
        """(row, col) of the cell holding each point, clipped to the grid; arrays for (N, 2)."""
        xy = np.asarray(xy, float)
        c = np.floor((xy[..., 0] - self.origin[0]) / self.resolution).astype(int)
        r = np.floor((xy[..., 1] - self.origin[1]) / self.resolution).astype(int)
        h, w = self.shape
        return np.clip(r, 0, h - 1), np.clip(c, 0, w - 1)

    def xy_of(self, flat_idx) -> np.ndarray:
        r, c = np.divmod(np.asarray(flat_idx), self.shape[1])
        return np.stack([self.origin[0] + (c + 0.5) * self.resolution,
                         self.origin[1] + (r + 0.5) * self.resolution], axis=-1)

    def cells_in_polygon(self, poly: np.ndarray, inset_m: float = 0.0) -> np.ndarray:
        """Flat indexes of free cells whose centres lie in poly (shrunk by inset_m);
        cached per polygon, as the same regions come back at every decision."""
        poly = np.asarray(poly, float)
        if len(poly) < 3:
            return np.zeros(0, int)
        key = (poly.tobytes(), inset_m)
        if key not in self._polygon_cells:
            self._polygon_cells[key] = self._cells_in_polygon(poly, inset_m)
        return self._polygon_cells[key]

    def seen_free_lattice(self, step: int, clearance_cells: int) -> np.ndarray:
        """Flat indexes of the cells of every step-th row and column that lie
        at least clearance_cells from unknown and blocked cells; cached, as
        the grid stays the same over many decisions."""
        key = (step, clearance_cells)
        if key not in self._seen_free_lattice:
            free = ~ndimage.binary_dilation(self.unknown | self.blocked, iterations=clearance_cells)
            lattice = np.zeros(self.shape, bool)
            lattice[::step, ::step] = True
            self._seen_free_lattice[key] = np.flatnonzero((free & lattice).ravel())
        return self._seen_free_lattice[key]

    def _cells_in_polygon(self, poly: np.ndarray, inset_m: float) -> np.ndarray:
        lo, hi = poly.min(0), poly.max(0)
        r0, c0 = self.cell_of(lo)
        r1, c1 = self.cell_of(hi)
        rr, cc = np.mgrid[r0:r1 + 1, c0:c1 + 1]
        flat = (rr * self.shape[1] + cc).ravel()
        pts = self.xy_of(flat)
        inside = points_in_polygons(pts, poly[None])[0] & (distance_to_boundaries(pts, poly[None])[0] >= inset_m)
        flat = flat[inside]
        return flat[~self.blocked.ravel()[flat]]


def pool_cells(cells: np.ndarray, factor: int) -> tuple:
    """(occupied, unknown) boolean grids pooled by factor: a coarse cell is an
    obstacle if any fine cell is, unknown if most of its fine cells are."""
    h, w = cells.shape
    if factor <= 1:
        return cells >= OCCUPIED, cells < 0
    H, W = -(-h // factor), -(-w // factor)
    padded = np.full((H * factor, W * factor), -1, np.int16)
    padded[:h, :w] = cells
    blocks = padded.reshape(H, factor, W, factor).swapaxes(1, 2).reshape(H, W, -1)
    return (blocks >= OCCUPIED).any(-1), (blocks < 0).mean(-1) > 0.5


def build_graph(blocked: np.ndarray, unknown: np.ndarray, resolution: float,
                unknown_cost: float, proximity: np.ndarray | None = None) -> csr_matrix:
    """8-connected graph of the free cells; an edge costs its length times the
    mean of its cells' factors 1 + unknown_cost [unknown] + proximity."""
    h, w = blocked.shape
    # Built as CSR directly: a cell's neighbours in _NEIGHBOURS order are in increasing flat
    # index, so every cell's edges, cell after cell, are the rows of a canonical CSR matrix
    # (what building it from coordinates gave, after a sort that took 40 % of the time).
    free = np.pad(~blocked, 1, constant_values=False)
    step_cost = np.pad(1.0 + unknown_cost * unknown + (0.0 if proximity is None else proximity), 1)
    src = (slice(1, h + 1), slice(1, w + 1))
    ok, vals = np.empty((h, w, 8), bool), np.empty((h, w, 8))
    for k, (dr, dc) in enumerate(_NEIGHBOURS):
        dst = (slice(1 + dr, h + 1 + dr), slice(1 + dc, w + 1 + dc))
        ok[..., k] = free[src] & free[dst]
        length = resolution * (2 ** 0.5 if dr and dc else 1.0)
        vals[..., k] = length * 0.5 * (step_cost[src] + step_cost[dst])
    offsets = np.array([dr * w + dc for dr, dc in _NEIGHBOURS])
    cols = (np.arange(h * w).reshape(h, w, 1) + offsets)[ok]
    indptr = np.concatenate([[0], np.cumsum(ok.sum(-1).ravel())])
    n = h * w
    return csr_matrix((vals[ok], cols, indptr), shape=(n, n))


def planning_grid(cells: np.ndarray, resolution: float, origin, *, inflation_m: float,
                  plan_resolution: float = 0.1, pad_m: float = 0.0, unknown_cost: float = 0.5,
                  proximity_m: float = 0.9, proximity_cost: float = 2.0) -> PlanningGrid:
    """Build the planning grid from occupancy cells (H, W) int8 (-1 unknown, 0..100).

    Cells closer than proximity_m to an obstacle cost up to 1 + proximity_cost
    times their length (rising linearly from proximity_m to inflation_m), so
    paths keep to the middle of doors and corridors."""
    cells = np.asarray(cells)
    factor = max(1, int(round(plan_resolution / resolution)))
    occupied, unknown = pool_cells(cells, factor)
    res = resolution * factor
    pad = int(np.ceil(pad_m / res))
    if pad:
        occupied = np.pad(occupied, pad, constant_values=False)
        unknown = np.pad(unknown, pad, constant_values=True)
    origin = np.asarray(origin, float) - pad * res
    radius = int(np.ceil(inflation_m / res))
    yy, xx = np.mgrid[-radius:radius + 1, -radius:radius + 1]
    disk = (xx ** 2 + yy ** 2) * res ** 2 <= inflation_m ** 2
    if not occupied.any():
        return PlanningGrid(res, origin, occupied, unknown, build_graph(occupied, unknown, res, unknown_cost))
    blocked = ndimage.binary_dilation(occupied, structure=disk)
    clearance = ndimage.distance_transform_edt(~occupied) * res
    span = max(proximity_m - inflation_m, 1e-6)
    proximity = proximity_cost * np.clip((proximity_m - clearance) / span, 0.0, 1.0)
    return PlanningGrid(res, origin, blocked, unknown,
                        build_graph(blocked, unknown, res, unknown_cost, proximity))


def nearest_free_cell(grid: PlanningGrid, xy, max_m: float = 1.0) -> int | None:
    """The free cell nearest to xy within max_m (the chair may sit inside the
    inflation band after a tight turn; planning starts from the nearest free cell)."""
    r, c = grid.cell_of(xy)
    k = int(np.ceil(max_m / grid.resolution))
    h, w = grid.shape
    r0, r1, c0, c1 = max(0, r - k), min(h, r + k + 1), max(0, c - k), min(w, c + k + 1)
    window = ~grid.blocked[r0:r1, c0:c1]
    if not window.any():
        return None
    rr, cc = np.nonzero(window)
    d2 = (rr + r0 - r) ** 2 + (cc + c0 - c) ** 2
    i = int(np.argmin(d2))
    return int((rr[i] + r0) * w + cc[i] + c0)


@dataclass
class DistanceField:
    """Path lengths from one source cell (or the nearest of several) to every cell."""
    grid: PlanningGrid
    dist: np.ndarray           # (H*W,) m, inf where unreachable
    pred: np.ndarray | None    # predecessor of each cell (-9999 at the source / unreachable)

    def reachable(self) -> np.ndarray:
        """Flat indexes of the cells with a path from the source (cached)."""
        if getattr(self, "_reachable", None) is None:
            self._reachable = np.flatnonzero(np.isfinite(self.dist))
        return self._reachable

    def path_to(self, cell: int) -> np.ndarray:
        """The path (P, 2) from the source to cell, source first."""
        return self.grid.xy_of(self.path_cells([cell])[0])

    def path_cells(self, cells) -> tuple:
        """(flat, sizes): the cells of the path from the source to each of
        cells, source first, end to end; sizes[i] cells for cells[i] (0 when
        unreachable). The paths share their start: the walk up the
        predecessor tree stops where it meets a path already walked."""
        # Memoryviews read python numbers one at a time without converting all
        # H*W cells (tolist cost 4 ms a decision, numpy scalars 16).
        pred, dist = memoryview(self.pred), memoryview(self.dist)
        walked, chains = {}, []          # cell -> (which chain, its position there)
        for cell in cells:
            cell = int(cell)
            up = []
            if math.isfinite(dist[cell]):
                while cell >= 0 and cell not in walked:
                    up.append(cell)
                    cell = pred[cell]
            if cell >= 0 and cell in walked:
                j, k = walked[cell]
                chain = chains[j][:k + 1]
            else:
                chain = []
            up.reverse()
            walked.update(zip(up, zip(itertools.repeat(len(chains)), itertools.count(len(chain)))))
            chain += up
            chains.append(chain)
        sizes = np.array([len(c) for c in chains], int)
        return np.fromiter(itertools.chain.from_iterable(chains), int, int(sizes.sum())), sizes


def distances_from(grid: PlanningGrid, sources, limit_m: float = np.inf,
                   with_paths: bool = True) -> DistanceField:
    sources = np.atleast_1d(np.asarray(sources, int))
    if with_paths and len(sources) == 1:
        dist, pred = dijkstra(grid.graph, directed=True, indices=int(sources[0]),
                              return_predecessors=True, limit=limit_m)
        return DistanceField(grid, dist, pred)
    # Multi-source (the distance to a goal region): the graph is symmetric but
    # for the unknown cost, which only the chair's own field uses.
    dist = dijkstra(grid.graph, directed=False, indices=sources, min_only=True, limit=limit_m)
    return DistanceField(grid, dist, None)
