"""Occupancy grid from planar LIDAR scans and the chair's pose, and its frontiers.

Log-odds per cell (Moravec and Elfes): a beam lowers the cells it crosses
(free) and raises the cell it ends in (a hit). Ray casting is vectorised:
each beam is sampled every `step` metres (slightly under the cell size, so
no crossed cell is skipped), all beams of a scan at once, and each cell is
updated at most once per scan however many beams cross it (numpy's
buffered fancy assignment).
Frontiers are free cells next to never-observed cells, clustered (8-connected);
the planner receives their centroids.
The occupied cells also give the building's dominant wall direction
(`dominant_orientation`), which the observed regions' boxes follow.
"""
from dataclasses import dataclass

import numpy as np
from scipy import ndimage


@dataclass
class GridParams:
    resolution_m: float = 0.1
    size_m: float = 80.0            # square grid centred on the first pose
    l_free: float = -0.4            # log-odds added to a crossed cell
    l_occ: float = 0.85             # log-odds added to a hit cell
    l_clamp: float = 4.0            # |log-odds| never exceeds this
    max_free_m: float = 12.0        # free space is marked no farther than this along a beam
    free_beam_stride: int = 2       # every k-th beam marks free space (0.25 deg beams are
                                    # 5 cm apart at 12 m: the cells are crossed anyway)
    free_threshold: float = -0.4    # log-odds below: free (for frontiers)
    min_frontier_cells: int = 6     # smaller frontier clusters are noise
    wall_logodds: float = 1.0       # log-odds above: a wall cell (for the wall orientation)
    orientation_min_cells: int = 300       # no wall orientation from fewer wall cells (30 m of wall)
    orientation_regrow: float = 0.25       # re-estimate it when the cells ever hit grew by this fraction
    orientation_min_confidence: float = 1.5  # below: no orientation (see dominant_orientation)


def scan_endpoints(ranges: np.ndarray, rad0: float, radstep: float, mount, pose, max_range: float):
    """Sensor origin (2,), beam angles in local (B,) and ranges (B,) of the
    beams with a return (0 < r <= max_range): the beam geometry of
    planar_lidar_t with the scanner's mount (x, y, yaw on the chair) and the
    chair's pose (x, y, yaw in local)."""
    r = np.asarray(ranges, dtype=float)
    i = np.flatnonzero(np.isfinite(r) & (r > 0.05) & (r <= max_range))
    px, py, pyaw = pose
    mx, my, myaw = mount
    c, s = np.cos(pyaw), np.sin(pyaw)
    origin = np.array([px + c * mx - s * my, py + s * mx + c * my])
    return origin, rad0 + i * radstep + myaw + pyaw, r[i]


def dominant_orientation(xy: np.ndarray, bin_m: float = 0.1, step_rad: float = np.radians(1.0),
                         max_points: int = 6000) -> tuple[float, float]:
    """The dominant wall direction of wall points xy (N, 2) in a rectilinear
    building, modulo 90 degrees: (angle rad in [0, pi/2), confidence).

    For each candidate angle the points are projected on that direction and
    its perpendicular and histogrammed at bin_m; walls along either axis
    pile their points into few bins, so the sum of squared bin counts peaks
    at the walls' direction (a projection method: no line extraction, and
    clutter only raises every angle's score alike). The peak is refined by
    a parabola through its neighbours. Confidence is the peak score over the
    median score of all angles: ~1 for points with no dominant direction,
    several for walls. At most max_points points (every k-th) are used."""
    pts = np.asarray(xy, np.float32).reshape(-1, 2)
    pts = pts[::max(1, -(-len(pts) // max_points))]
    if len(pts) < 2:
        return 0.0, 0.0
    # both projections of angle a are the projections on a and a + 90 deg
    k = int(round((np.pi / 2) / step_rad))
    step = (np.pi / 2) / k
    dirs = np.arange(2 * k) * step
    proj = np.cos(dirs)[:, None].astype(np.float32) * pts[:, 0] + \
        np.sin(dirs)[:, None].astype(np.float32) * pts[:, 1]
    # + 0.5: points on a lattice of bin_m (grid cells) fall in mid-bin, not on rounding edges
    idx = ((proj - proj.min(axis=1, keepdims=True)) / np.float32(bin_m) + np.float32(0.5)).astype(np.int64)
    nb = int(idx.max()) + 1
    counts = np.bincount((idx + np.arange(2 * k)[:, None] * nb).ravel(), minlength=2 * k * nb)
    sq = (counts.astype(np.float64) ** 2).reshape(2 * k, nb).sum(axis=1)
    score = sq[:k] + sq[k:]
    best = int(np.argmax(score))
    lo, mid, hi = score[best - 1], score[best], score[(best + 1) % k]
    curv = lo - 2 * mid + hi
    offset = 0.5 * (lo - hi) / curv if curv < 0 else 0.0
    angle = float(((best + offset) * step) % (np.pi / 2))
    return angle, float(mid / max(np.median(score), 1e-12))


class OccupancyGrid:
    def __init__(self, center_xy, params: GridParams | None = None):
        self.params = p = params or GridParams()
        self.n = int(round(p.size_m / p.resolution_m))
        self.origin = np.asarray(center_xy, float) - p.size_m / 2
        self.logodds = np.zeros((self.n, self.n), np.float32)
        self.known = np.zeros((self.n, self.n), bool)
        self._ever_hit = np.zeros(self.n * self.n, bool)
        self.step = 0.9 * p.resolution_m
        self._t = np.arange(0.0, p.max_free_m, self.step)
        self.scans = 0
        self.cells_hit = 0             # cells hit at least once: the grid's growth
        self._orientation: float | None = None
        self._orientation_at = 0       # cells_hit when it was last estimated

    def cell_of(self, xy: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """(row, col) of points (..., 2); may be out of the grid."""
        ij = np.floor((xy - self.origin) / self.params.resolution_m).astype(np.int64)
        return ij[..., 1], ij[..., 0]

    def _flat(self, xy: np.ndarray) -> np.ndarray:
        row, col = self.cell_of(xy)
        ok = (row >= 0) & (row < self.n) & (col >= 0) & (col < self.n)
        return row[ok] * self.n + col[ok]

    def integrate(self, origin: np.ndarray, angles: np.ndarray, ranges: np.ndarray,
                  hit_limit: float) -> None:
        """One scan: free along every free_beam_stride-th beam (up to
        max_free_m), a hit at the end of every beam whose return is closer
        than hit_limit (a return at the sensor's maximum range is no
        obstacle). Computed in cell units, float32."""
        p = self.params
        if len(ranges) == 0:
            return
        res, n = p.resolution_m, self.n
        o = ((np.asarray(origin) - self.origin) / res).astype(np.float32)
        fa, fr = angles[::p.free_beam_stride], ranges[::p.free_beam_stride]
        t = (self._t / res).astype(np.float32)
        dx, dy = np.cos(fa).astype(np.float32), np.sin(fa).astype(np.float32)
        ix = (o[0] + dx[:, None] * t).astype(np.int32)
        iy = (o[1] + dy[:, None] * t).astype(np.int32)
        ok = (t < ((np.minimum(fr, p.max_free_m) - res) / res).astype(np.float32)[:, None]) & \
            (ix >= 0) & (ix < n) & (iy >= 0) & (iy < n)
        free = iy[ok] * n + ix[ok]
        hx = np.floor(o[0] + np.cos(angles) * ranges / res).astype(np.int64)
        hy = np.floor(o[1] + np.sin(angles) * ranges / res).astype(np.int64)
        keep = (ranges < hit_limit) & (hx >= 0) & (hx < n) & (hy >= 0) & (hy < n)
        hit = hy[keep] * n + hx[keep]
        flat = self.logodds.reshape(-1)
        known = self.known.reshape(-1)
        flat[free] = np.maximum(flat[free] + p.l_free, -p.l_clamp)
        flat[hit] = np.minimum(flat[hit] + p.l_occ, p.l_clamp)
        fresh = hit[~self._ever_hit[hit]]
        if len(fresh):
            self.cells_hit += len(np.unique(fresh))
            self._ever_hit[fresh] = True
        known[free] = True
        known[hit] = True
        self.scans += 1

    def wall_orientation(self) -> float | None:
        """The dominant wall direction (rad in [0, pi/2), in local) of the
        wall cells, or None while there are too few or they show none with
        confidence. Re-estimated only when the cells ever hit grew by
        orientation_regrow since the last estimate (a few tens of times in a
        building; each costs milliseconds), so it can be asked every scan."""
        p = self.params
        if self.cells_hit < max(p.orientation_min_cells, (1 + p.orientation_regrow) * self._orientation_at):
            return self._orientation
        self._orientation_at = self.cells_hit
        r0, r1, c0, c1 = self.bounds(margin_cells=0)
        rows, cols = np.nonzero(self.logodds[r0:r1, c0:c1] > p.wall_logodds)
        if len(rows) < p.orientation_min_cells:
            return self._orientation
        xy = np.stack([cols + c0, rows + r0], axis=1) * p.resolution_m    # a direction: no origin needed
        angle, confidence = dominant_orientation(xy, bin_m=p.resolution_m)
        self._orientation = angle if confidence >= p.orientation_min_confidence else None
        return self._orientation

    def free_run(self, start, direction: float, max_m: float, open_side_m: float = 3.0,
                 open_run_m: float | None = 2.0) -> float:
        """How far (m) the grid is seen free from start along direction (rad):
        to the first cell not known free, or to where the space opens on both
        sides (no wall within open_side_m either side for more than open_run_m:
        a junction or a hall, not the doors of a corridor, which are narrower;
        open_run_m None: not checked, as across a corridor, whose own length
        is open on both sides)."""
        p = self.params
        res = p.resolution_m
        d = np.array([np.cos(direction), np.sin(direction)])
        n_side = np.array([-d[1], d[0]])
        along = np.arange(0.0, max_m, res)
        side = np.arange(res, open_side_m + 1e-9, res)
        line = np.asarray(start, float) + along[:, None] * d
        free = self._free_at(line)
        blocked = np.flatnonzero(~free)
        end = blocked[0] if len(blocked) else len(along)
        if open_run_m is None:
            return float(along[end - 1]) if end > 0 else 0.0
        offset = side[None, :, None] * n_side                      # (1, S, 2): across the run
        open_both = self._free_at(line[:end, None, :] + offset).all(axis=1) & \
            self._free_at(line[:end, None, :] - offset).all(axis=1)
        run, limit = 0, int(round(open_run_m / res))
        for i, is_open in enumerate(open_both.tolist()):
            run = run + 1 if is_open else 0
            if run > limit:
                end = i - run + 1
                break
        return float(along[end - 1]) if end > 0 else 0.0

    def _free_at(self, xy: np.ndarray) -> np.ndarray:
        """Cells at points (..., 2) observed free (outside the grid: not)."""
        row, col = self.cell_of(xy)
        inside = (row >= 0) & (row < self.n) & (col >= 0) & (col < self.n)
        r, c = np.clip(row, 0, self.n - 1), np.clip(col, 0, self.n - 1)
        return inside & self.known[r, c] & (self.logodds[r, c] < self.params.free_threshold)

    def bounds(self, margin_cells: int = 10) -> tuple[int, int, int, int]:
        """Row and column range (r0, r1, c0, c1) of the observed cells, with a margin."""
        rows, cols = np.flatnonzero(self.known.any(axis=1)), np.flatnonzero(self.known.any(axis=0))
        if len(rows) == 0:
            return 0, 0, 0, 0
        return (max(rows[0] - margin_cells, 0), min(rows[-1] + margin_cells + 1, self.n),
                max(cols[0] - margin_cells, 0), min(cols[-1] + margin_cells + 1, self.n))

    def occupancy_percent(self, r0, r1, c0, c1) -> np.ndarray:
        """int8 cells of the window: -1 unknown, else 0..100 occupancy percent."""
        lo = self.logodds[r0:r1, c0:c1]
        pct = np.rint(100.0 / (1.0 + np.exp(-lo))).astype(np.int8)
        return np.where(self.known[r0:r1, c0:c1], pct, np.int8(-1))

    def frontiers(self) -> np.ndarray:
        """Centroids (M, 2) in local of the clusters of free cells that touch
        a never-observed cell, largest first."""
        p = self.params
        r0, r1, c0, c1 = self.bounds(margin_cells=2)
        if r1 <= r0:
            return np.zeros((0, 2))
        free = self.logodds[r0:r1, c0:c1] < p.free_threshold
        unknown = np.pad(~self.known[r0:r1, c0:c1], 1, constant_values=True)
        touches = unknown[:-2, 1:-1] | unknown[2:, 1:-1] | unknown[1:-1, :-2] | unknown[1:-1, 2:]
        labels, n = ndimage.label(free & touches, structure=np.ones((3, 3), bool))
        if n == 0:
            return np.zeros((0, 2))
        sizes = ndimage.sum_labels(np.ones_like(labels), labels, index=np.arange(1, n + 1))
        keep = np.flatnonzero(sizes >= p.min_frontier_cells) + 1
        if len(keep) == 0:
            return np.zeros((0, 2))
        cents = np.array(ndimage.center_of_mass(np.ones_like(labels), labels, keep)).reshape(-1, 2)
        order = np.argsort(-sizes[keep - 1], kind="stable")
        xy = self.origin + (cents[order][:, ::-1] + [c0 + 0.5, r0 + 0.5]) * p.resolution_m
        return xy


#: region types that are corridors: seen along their length by the LIDAR, the
#: landmarks of "down" and "end of"
CORRIDOR_TYPES = ("hallway",)


def corridor_reach(grid: OccupancyGrid, xy, angle: float, max_m: float) -> np.ndarray:
    """(2, 2): the points grid.free_run reaches from xy both ways along a
    corridor's long axis (angle, rad)."""
    xy = np.asarray(xy, float)
    d = np.array([np.cos(angle), np.sin(angle)])
    return np.array([xy + sign * grid.free_run(xy, angle + (0.0 if sign > 0 else np.pi), max_m) * d
                     for sign in (1.0, -1.0)])


def corridor_walls(grid: OccupancyGrid, xy, angle: float, max_m: float = 3.0) -> np.ndarray:
    """(2, 2): the points grid.free_run reaches from xy both ways across a
    corridor whose long axis is angle (rad): its walls; NaN for a side where
    the run reaches max_m (a door or a junction there, no wall seen)."""
    xy = np.asarray(xy, float)
    n = np.array([-np.sin(angle), np.cos(angle)])
    out = np.full((2, 2), np.nan)
    for i, sign in enumerate((1.0, -1.0)):
        run = grid.free_run(xy, angle + sign * np.pi / 2, max_m, open_run_m=None)
        if run < max_m - 1.5 * grid.params.resolution_m:   # free_run's last step is max_m less a cell
            out[i] = xy + sign * run * n
    return out


def corridor_axis(grid: OccupancyGrid, xy, angle: float, probe_m: float = 0.5,
                  far_m: tuple = (1.0, 1.5, 2.0), min_width_m: float = 1.0, agree_m: float = 0.3,
                  min_agree: int = 4) -> tuple[float, np.ndarray] | None:
    """Which way a corridor runs at xy, of angle (rad) and its perpendicular:
    the one across which grid sees both walls (corridor_walls) at xy and
    probe_m either way along it, with the walls at xy; None if neither or
    both do. Its box cannot say: a chair entering a hallway from a side
    door has a square box there, and its reach measured along the wrong
    axis ran through the office behind it and the room across, which then
    held the box that way (po-01: the hallway from y = -4.9 to 7.3, "the
    kitchen down the hallway" in the rooms beside the start). Standing in a
    doorway, its jambs are walls on both sides of the way through it, for
    only a wall's thickness: hence the probes along.

    Where neither axis has its walls at xy (the chair between two doors
    facing each other across the corridor, where it stands right after
    entering from a side room), the points far_m either way along each
    axis are asked instead: a corridor's walls are the same two lines all
    along it, so the axis across which at least min_agree of them see two
    walls at least min_width_m apart (not the jambs of a doorway a probe
    stands in) at the same offsets across, within agree_m, when the other
    axis has fewer such points; the walls are those of the nearest. The
    rooms either side of a corridor are no such pair of lines: across
    paper_office's hallway the office and the bathroom are 3.8 and 1.9 m
    wide, their walls 1.6 m apart in line. Without this the hallway's box
    stayed the first node's 2 m square until the chair had driven past
    both doors, and "the kitchen down the hallway" was placed all around
    it: po-01 spent up to 40 s among the bathroom, the hallway's west end
    and the start office (traced, seed 2)."""
    xy = np.asarray(xy, float)
    found = []
    for a in (angle, angle + np.pi / 2):
        d = probe_m * np.array([np.cos(a), np.sin(a)])
        walls = [corridor_walls(grid, xy + k * d, a) for k in (0.0, -1.0, 1.0)]
        if all(np.isfinite(w).all() for w in walls):
            found.append((a, walls[0]))
    if found:
        return found[0] if len(found) == 1 else None
    agreeing = []
    for a in (angle, angle + np.pi / 2):
        u, n = np.array([np.cos(a), np.sin(a)]), np.array([-np.sin(a), np.cos(a)])
        walls = [w for w in (corridor_walls(grid, xy + k * u, a) for m in far_m for k in (m, -m))
                 if np.isfinite(w).all() and np.hypot(*(w[0] - w[1])) >= min_width_m]
        if not walls:
            agreeing.append((a, None, 0))
            continue
        off = np.array([(w - xy) @ n for w in walls])
        # for each probe, how many probes' two walls lie where its own do
        agree = (np.abs(off[:, None, :] - off[None, :, :]) <= agree_m).all(axis=2).sum(axis=1)
        best = int(np.argmax(agree))
        agreeing.append((a, walls[best], int(agree[best])))
    (a0, w0, n0), (a1, w1, n1) = agreeing
    if max(n0, n1) >= min_agree and n0 != n1:
        return (a0, w0) if n0 > n1 else (a1, w1)
    return None
