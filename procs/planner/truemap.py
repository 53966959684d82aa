"""The true map of a world (sim/world.py) in the planner's terms.

Used where the true map is allowed: the `known_map` method (the true
semantic map and occupancy grid are given) and the expert that labels DAgger
states. The floor plan raster is the simulator's (sim/floorgrid.py).

The stack works in the odometry frame `local`, whose origin is the chair's
start pose; a `Frame` moves the world's geometry into it and back.
"""
from dataclasses import dataclass

import numpy as np
from chairlcm import grid_map_t

from .belief import Belief, Region, Sample
from .gridplan import PlanningGrid, build_graph


@dataclass(frozen=True)
class Frame:
    """local = the frame of the start pose (x, y, yaw rad) in the world."""
    x: float = 0.0
    y: float = 0.0
    yaw: float = 0.0

    @classmethod
    def of(cls, start_pose) -> "Frame":
        return cls(float(start_pose[0]), float(start_pose[1]), float(start_pose[2]))

    @classmethod
    def relating(cls, local_pose, world_pose) -> "Frame":
        """The frame in which local_pose (x, y, yaw) is world_pose: where the
        odometry frame lies in the world, given one pose seen in both."""
        yaw = float(world_pose[2] - local_pose[2])
        c, s = np.cos(yaw), np.sin(yaw)
        x = world_pose[0] - (c * local_pose[0] - s * local_pose[1])
        y = world_pose[1] - (s * local_pose[0] + c * local_pose[1])
        return cls(float(x), float(y), yaw)

    def _rot(self):
        c, s = np.cos(self.yaw), np.sin(self.yaw)
        return np.array([[c, -s], [s, c]])

    def to_local(self, xy) -> np.ndarray:
        return (np.asarray(xy, float) - [self.x, self.y]) @ self._rot()

    def to_world(self, xy) -> np.ndarray:
        return np.asarray(xy, float) @ self._rot().T + [self.x, self.y]


def region_ids(world) -> dict:
    """World region id (e.g. "kitchen_1") -> the integer id of the true map (1, 2, ...)."""
    return {r.id: i + 1 for i, r in enumerate(world.regions)}


def true_belief(world, frame: Frame = Frame(), utime: int = 0) -> Belief:
    """One sample, weight 1, every region observed with its true polygon (in local)."""
    ids = region_ids(world)
    regions = {}
    for r in world.regions:
        poly = frame.to_local(r.polygon)     # a rotation keeps it counter-clockwise
        regions[ids[r.id]] = Region(ids[r.id], r.type, True, frame.to_local(r.centroid), poly,
                                    np.zeros((2, 2)))
    edges = [(ids[o.between[0]], ids[o.between[1]], "transition") for o in world.openings]
    return Belief([Sample(1.0, regions, edges, 0)], utime=utime)


def floor_grid(world, resolution: float, clearance: float | None = None):
    from sim.floorgrid import build_grid
    return build_grid(world, clearance=clearance, resolution=resolution)


def floor_planning_grid(world, resolution: float = 0.1) -> tuple:
    """(PlanningGrid, FloorGrid): the free space of the chair's centre on the
    true plan (the simulator's clearance already holds the footprint)."""
    fg = floor_grid(world, resolution)
    blocked = ~fg.free
    unknown = np.zeros_like(blocked)
    origin = np.asarray(fg.origin, float) - 0.5 * resolution   # cell corner, not centre
    return PlanningGrid(resolution, origin, blocked, unknown,
                        build_graph(blocked, unknown, resolution, 0.0)), fg


def wall_grid(world, resolution: float = 0.1):
    """The floor raster true_grid_msg resamples: free where the plan is, walls thin."""
    return floor_grid(world, resolution, clearance=0.5 * world.wall_thickness)


def true_grid_msg(world, frame: Frame = Frame(), resolution: float = 0.1, utime: int = 0, fg=None) -> grid_map_t:
    """OCCUPANCY_GRID of the whole true plan in local: walls and outside
    occupied, no frontiers (each local cell takes the world cell at its centre).
    fg: wall_grid(world, resolution), when the caller keeps it."""
    fg = fg if fg is not None else wall_grid(world, resolution)
    lo, hi = world.bounds()
    corners = frame.to_local(np.array([[lo[0], lo[1]], [hi[0], lo[1]], [hi[0], hi[1]], [lo[0], hi[1]]]))
    # cell centres on multiples of the resolution, as the world raster's (exact when local = world)
    origin = (np.floor(corners.min(0) / resolution) - 1.5) * resolution
    W, H = (np.ceil((corners.max(0) - origin) / resolution).astype(int) + 2)
    rows, cols = np.mgrid[0:H, 0:W]
    centres = origin + resolution * (np.stack([cols.ravel(), rows.ravel()], 1) + 0.5)
    ij = np.round((frame.to_world(centres) - fg.origin) / fg.resolution).astype(int)
    fh, fw = fg.free.shape
    ok = (ij[:, 0] >= 0) & (ij[:, 0] < fw) & (ij[:, 1] >= 0) & (ij[:, 1] < fh)
    free = np.zeros(len(centres), bool)
    free[ok] = fg.free[ij[ok, 1], ij[ok, 0]]
    cells = np.where(free.reshape(H, W), 0, 100).astype(np.int8)
    msg = grid_map_t()
    msg.utime = utime
    msg.resolution = resolution
    msg.origin_x, msg.origin_y = float(origin[0]), float(origin[1])
    msg.height, msg.width = cells.shape
    msg.size = cells.size
    msg.cells = cells.ravel().tolist()
    msg.nfrontiers = 0
    msg.frontiers = []
    return msg
