"""The observed part of the semantic map: nodes, visited regions, transitions.

The observer segments space immediately (the paper: "we assume that we are
aware of the segmentation of the space immediately", from conflicting
region tags), and with odometry alone the pose graph has no loop closures,
so its Gaussian mean is the odometry chain itself. The observed topology is
therefore the same in every particle and is kept once here; particles
differ in what language added (hypotheses, groundings, their constraints),
which filter.py keeps per particle.
"""
from dataclasses import dataclass, field

import numpy as np

from ..geometry import wrap_angle
from .geometry import box_from_points, signed_distance


@dataclass
class ObservedRegion:
    id: int                  # the id of the node that started it
    type: str
    node_ids: list = field(default_factory=list)
    points: list = field(default_factory=list)   # node positions and its wall tags
    on_wall: list = field(default_factory=list)  # per point: a wall tag (else a node)
    tag_ids: set = field(default_factory=set)
    center: np.ndarray = None
    angle: float = 0.0
    half: np.ndarray = None
    axis: float | None = None    # the wall direction its box was fitted to (None: none known)

    def refit(self, pad: float, axis: float | None) -> None:
        """Box of its samples: nodes reach pad metres past themselves, wall
        tags none; its sides along axis (the building's wall direction) when known."""
        self.axis = axis
        self.center, self.angle, self.half = box_from_points(
            np.array(self.points), np.where(self.on_wall, 0.05, pad), axis)


@dataclass
class TopologyParams:
    node_spacing_m: float = 0.75     # a new node after this much travel
    node_turn_rad: float = 0.6       # ... or this much turning
    region_pad_m: float = 0.75       # a region's box reaches this far past its nodes (not its wall tags)
    revisit_margin_m: float = 0.5    # a transition into a visited region's box joins it
    tag_reach_m: float = 8.0         # wall tags farther than this from the chair are not used


class ObservedTopology:
    def __init__(self, params: TopologyParams | None = None):
        self.params = params or TopologyParams()
        self.node_ids: list[int] = []
        self.node_xy: list[tuple[float, float]] = []
        self.node_yaw: list[float] = []
        self.node_region: list[int] = []
        self.regions: dict[int, ObservedRegion] = {}
        self.transitions: list[tuple[int, int]] = []
        self.current_region: int = -1
        self.path_length_m = 0.0
        self.wall_axis: float | None = None    # the building's wall direction (rad), when known

    def set_wall_axis(self, axis: float | None) -> None:
        """The building's wall direction from the occupancy grid (None: not
        known). The current region and those fitted before any was known are
        refitted to it; a region the chair has left keeps the direction it
        was fitted to, which held in the odometry of its nodes (the estimate
        moves as odometry's heading drifts)."""
        if axis == self.wall_axis:
            return
        self.wall_axis = axis
        for r in self.regions.values():
            if r.id == self.current_region or (r.axis is None and axis is not None):
                r.refit(self.params.region_pad_m, axis)

    def current_type(self) -> str:
        """Type of the region the last node joined ("" if none)."""
        last = self.node_region[-1] if self.node_region else -1
        return self.regions[last].type if last >= 0 else ""

    def wants_node(self, x: float, y: float, yaw: float, region_type: str, transition: bool) -> bool:
        """Whether an observation at this pose makes a node: the chair moved or
        turned enough, or it entered a region, or the observed type is not
        that of the last node's region."""
        return transition or self.needs_node(x, y, yaw) or \
            (bool(region_type) and region_type != self.current_type())

    def needs_node(self, x: float, y: float, yaw: float) -> bool:
        if not self.node_xy:
            return True
        lx, ly = self.node_xy[-1]
        turn = abs(wrap_angle(yaw - self.node_yaw[-1]))
        return np.hypot(x - lx, y - ly) >= self.params.node_spacing_m or turn >= self.params.node_turn_rad

    def add_node(self, x: float, y: float, yaw: float, region_type: str, transition: bool,
                 tag_points: dict[int, tuple[float, float]]) -> tuple[int, int, bool]:
        """Add the motion node and place it in a region (eq. (5)'s proposal
        for observations): no transition, it joins and grows the current
        region; a transition (or a change of observed type), it joins a
        visited region of that type whose box contains it, or starts a new
        region with the node's id. region_type "" means unknown (no
        observation, or the observer has seen no tag yet): the node belongs
        to no region (region id -1) and grows none. Returns (node id, region
        id, whether the region is new)."""
        nid = len(self.node_ids)
        if self.node_xy:
            self.path_length_m += float(np.hypot(x - self.node_xy[-1][0], y - self.node_xy[-1][1]))
        self.node_ids.append(nid)
        self.node_xy.append((float(x), float(y)))
        self.node_yaw.append(float(yaw))
        cur = self.regions.get(self.current_region)
        changed = bool(region_type) and (cur is None or transition or cur.type != region_type)
        new = False
        if changed:
            rid = self._visited_region_at(x, y, region_type)
            if rid is None:
                rid, new = nid, True
                self.regions[rid] = ObservedRegion(rid, region_type)
            if cur is not None and rid != cur.id:
                edge = (min(cur.id, rid), max(cur.id, rid))
                if edge not in self.transitions:
                    self.transitions.append(edge)
            self.current_region = rid
        region = self.regions.get(self.current_region) if region_type else None
        if region is None:
            self.node_region.append(-1)
            return nid, -1, False
        region.node_ids.append(nid)
        region.points.append((float(x), float(y)))
        region.on_wall.append(False)
        for tid, (tx, ty) in sorted(tag_points.items()):
            if tid not in region.tag_ids and np.hypot(tx - x, ty - y) <= self.params.tag_reach_m:
                region.tag_ids.add(tid)
                region.points.append((float(tx), float(ty)))
                region.on_wall.append(True)
        region.refit(self.params.region_pad_m, self.wall_axis)
        self.node_region.append(region.id)
        return nid, region.id, new

    def _visited_region_at(self, x, y, region_type):
        for r in self.regions.values():
            if r.type == region_type and r.id != self.current_region and \
                    signed_distance(np.array([x, y]), r.center, r.angle, r.half) <= self.params.revisit_margin_m:
                return r.id
        return None

    def boxes(self):
        """Every observed region as arrays: ids (R,), types [R], centers (R, 2),
        angles (R,), halves (R, 2), in id order."""
        regs = [self.regions[k] for k in sorted(self.regions)]
        return (np.array([r.id for r in regs], dtype=np.int64), [r.type for r in regs],
                np.array([r.center for r in regs]).reshape(-1, 2),
                np.array([r.angle for r in regs], dtype=float),
                np.array([r.half for r in regs]).reshape(-1, 2))

    def center_sigma_m(self) -> float:
        """Std of an observed region's centre: odometry drift of ~1 % of the
        path driven, plus the spread of a region's samples."""
        return 0.2 + 0.01 * self.path_length_m
