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
from .geometry import (bound_side, box_from_points, box_gap, cut_off, long_axis_first, overlap_share, rotate,
                       signed_distance, to_box_frame)

#: a sighted region's id is SIGHTED_ID_BASE + its order of sighting (0, 1, ...): above
#: any node id (a node every 0.75 m: 375 km of driving) and below the hypotheses' 10^6
SIGHTED_ID_BASE = 500_000


@dataclass
class ObservedRegion:
    id: int                  # the id of the node that started it, or a sighted id (SIGHTED_ID_BASE)
    type: str
    node_ids: list = field(default_factory=list)
    points: list = field(default_factory=list)   # node positions and its wall tags
    on_wall: list = field(default_factory=list)  # per point: a wall tag (else a node)
    tag_ids: set = field(default_factory=set)
    center: np.ndarray = None
    angle: float = 0.0
    half: np.ndarray = None
    axis: float | None = None    # the wall direction its box was fitted to (None: none known)
    reach: list = field(default_factory=list)    # the farthest points the LIDAR saw it free to
    walls: list = field(default_factory=list)    # per node of a corridor: (long axis, (2, 2) its walls across)
    entry: tuple | None = None   # (x, y, yaw) of the node where the chair first crossed into it

    def refit(self, pad: float, axis: float | None, keep_out=()) -> None:
        """Box of its samples: nodes reach pad metres past themselves, wall
        tags and the reach none; its sides along axis (the building's wall
        direction) when known. A corridor's box is then no wider than the
        walls seen across it (on each side of its centre line, the median
        over its nodes): a node in a doorway would pad it into the room,
        where a room seen through the door then has no space. Any other
        region's box is cut off the boxes keep_out (the corridors it adjoins,
        (center, angle, half) each): its first node, in the doorway, padded
        it into the corridor, where the chair, short of the door, stood
        inside the kitchen it was sent to and stopped (po-01). And every
        region's box ends where the chair first crossed into it (entry, on
        the side it came from; at least two pads deep): the observer calls
        the crossing at the wall, in the odometry the chair's pose is in,
        while a corridor's box is fitted along tens of metres of drifting
        odometry and need not lie on its wall at the far end."""
        self.axis = axis
        pts = self.points + self.reach
        pads = np.where(self.on_wall + [True] * len(self.reach), 0.05, pad)
        self.center, self.angle, self.half = box_from_points(np.array(pts), pads, axis)
        if self.walls:
            self._within_walls()
        else:
            for box in keep_out:
                self.center, self.angle, self.half = cut_off(self.center, self.angle, self.half, box)
        if self.entry is not None:
            x, y, yaw = self.entry
            self.center, self.angle, self.half = bound_side(
                self.center, self.angle, self.half, (x, y), (-np.cos(yaw), -np.sin(yaw)), min_depth=2.0 * pad)

    def _within_walls(self) -> None:
        """A corridor's box narrowed to the walls seen across it (refit)."""
        n = np.array([-np.sin(self.angle), np.cos(self.angle)])
        walls = [pts for angle, pts in self.walls if abs(np.sin(angle - self.angle)) < 0.2]   # across this box
        if not walls:
            return
        off = ((np.array(walls) - self.center) @ n).ravel()
        below, above = off[off < 0.0], off[off > 0.0]
        lo = max(-self.half[1], float(np.median(below))) if len(below) else -self.half[1]
        hi = min(self.half[1], float(np.median(above))) if len(above) else self.half[1]
        self.center = self.center + (lo + hi) / 2 * n
        self.half = np.array([self.half[0], (hi - lo) / 2])


@dataclass
class TopologyParams:
    node_spacing_m: float = 0.75     # a new node after this much travel
    node_turn_rad: float = 0.6       # ... or this much turning
    region_pad_m: float = 0.75       # a region's box reaches this far past its nodes (not its wall tags)
    revisit_margin_m: float = 0.5    # a transition into a visited region's box joins it
    tag_reach_m: float = 8.0         # wall tags farther than this from the chair are not used
    sighting_join_m: float = 1.5     # a sighted tag this close to a region of its type in front of it is of it
    sighting_join_share: float = 0.25  # ... or one whose box shares this much of either's area with its box
    sighting_clear_m: float = 0.3    # a sighted region's box stays this far from the chair
    sighting_min_scale: float = 0.25  # ... clipped at most to this fraction of its chair-side extent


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
        self.sighted_tags: set[int] = set()    # tags that made or joined a region by a sighting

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
            if r.node_ids and (r.id == self.current_region or (r.axis is None and axis is not None)):
                self._refit(r)
            elif not r.node_ids and r.axis is None and axis is not None:
                # a region only sighted has one tag, no nodes: its placed box turns about the
                # tag to the walls (the face's direction it was placed by is a noisy estimate)
                turns = (np.array([axis, axis + np.pi / 2]) - r.angle + np.pi / 4) % (np.pi / 2) - np.pi / 4
                turn = float(turns[0])     # the smallest turn (a box is the same every quarter turn)
                tag = np.asarray(r.points[0], float)
                r.center, r.angle, r.axis = tag + rotate(r.center - tag, turn), r.angle + turn, axis

    def _refit(self, region: ObservedRegion) -> None:
        """region.refit to the wall direction, cut off the corridors it has a
        transition with (their boxes stop at the walls the LIDAR saw)."""
        ends = [b for a, b in self.transitions if a == region.id] + \
            [a for a, b in self.transitions if b == region.id]
        corridors = [self.regions[k] for k in ends if self.regions[k].walls]
        region.refit(self.params.region_pad_m, self.wall_axis,
                     [(c.center, c.angle, c.half) for c in corridors])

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
        visited region of that type whose box contains it (or a sighted one
        holding a tag of tag_points), or starts a new region with the node's
        id. region_type "" means unknown (no observation, or the observer
        has seen no tag yet): the node belongs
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
            rid = self._visited_region_at(x, y, region_type, tag_points)
            if rid is None:
                rid, new = nid, True
                self.regions[rid] = ObservedRegion(rid, region_type)
            if cur is not None and rid != cur.id:
                edge = (min(cur.id, rid), max(cur.id, rid))
                if edge not in self.transitions:
                    self.transitions.append(edge)
                if self.regions[rid].entry is None:
                    self.regions[rid].entry = (float(x), float(y), float(yaw))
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
        self._refit(region)
        self.node_region.append(region.id)
        return nid, region.id, new

    def extend(self, rid: int, points, walls=None, angle: float | None = None) -> bool:
        """Points (N, 2) the LIDAR saw region rid, the one the chair is in,
        free to (its corridor seen along its length before the chair drives
        it): the region keeps the farthest one at each end of its long axis,
        and its box grows to them, along the walls as add_node refits it.
        walls (2, 2): the corridor's two walls across from the chair's node
        (ObservedRegion.refit). angle: the axis both were measured along
        (occupancy.corridor_axis; the box's long axis if None). Returns
        whether the box changed."""
        region = self.regions[rid]
        angle = region.angle if angle is None else float(angle)
        axis = np.array([np.cos(angle), np.sin(angle)])
        pts = np.asarray(region.reach + [tuple(q) for q in np.asarray(points, float)], float).reshape(-1, 2)
        along = (pts - region.center) @ axis
        old = (region.center.copy(), region.half.copy())
        region.reach = [tuple(pts[int(np.argmin(along))]), tuple(pts[int(np.argmax(along))])]
        if walls is not None:
            region.walls.append((angle, np.asarray(walls, float)))
        self._refit(region)
        return not (np.allclose(old[0], region.center) and np.allclose(old[1], region.half))

    def add_sighted(self, tag_id: int, region_type: str, tag_xy, chair_xy, half, facing=None) -> int | None:
        """A region seen but not entered, from one of its tags: a box of half
        extents half (long, short) in front of the tag (sighted_box: on the
        side facing looks to, or the chair's), unless the tag is of a region
        of its type already in the map: one of its tags, or a region in
        front of the tag (its centre on the side the tag faces: a tag on the
        far side of a room's wall, facing the next room of the same type, is
        not of it) within sighting_join_m of it, or sharing at least
        sighting_join_share of either's area with the box; then a region only
        sighted takes the tag as a wall sample for when it is entered.
        Returns the new region's id, or None (the tag made or joined one
        before, it is of a region known, or there is no room for the box:
        then it is tried again at its next sighting)."""
        if tag_id in self.sighted_tags:
            return None
        p = self.params
        tag = np.asarray(tag_xy, float)
        front = _front_of(tag, chair_xy, facing)
        if front is None:
            return None
        same = [r for r in (self.regions[k] for k in sorted(self.regions)) if r.type == region_type]
        ahead = [r for r in same if tag_id in r.tag_ids or float((r.center - tag) @ front) > 0.0]
        for r in ahead:
            if tag_id in r.tag_ids or signed_distance(tag, r.center, r.angle, r.half) <= p.sighting_join_m:
                self._take_tag(r, tag_id, tag)
                return None
        cur = self.regions.get(self.current_region)
        box = sighted_box(tag, chair_xy, half, self.wall_axis,
                          None if cur is None else (cur.center, cur.angle, cur.half),
                          p.sighting_clear_m, p.sighting_min_scale, facing=front)
        if box is None:
            return None
        for r in ahead:
            if max(overlap_share(*box, r.center, r.angle, r.half),
                   overlap_share(r.center, r.angle, r.half, *box)) >= p.sighting_join_share:
                self._take_tag(r, tag_id, tag)
                return None
        self.sighted_tags.add(tag_id)
        rid = SIGHTED_ID_BASE + sum(1 for k in self.regions if k >= SIGHTED_ID_BASE)
        self.regions[rid] = ObservedRegion(rid, region_type, points=[(float(tag[0]), float(tag[1]))],
                                           on_wall=[True], tag_ids={tag_id}, center=box[0],
                                           angle=box[1], half=box[2], axis=self.wall_axis)
        return rid

    def _take_tag(self, region: ObservedRegion, tag_id: int, tag: np.ndarray) -> None:
        self.sighted_tags.add(tag_id)
        if not region.node_ids and tag_id not in region.tag_ids:
            region.tag_ids.add(tag_id)
            region.points.append((float(tag[0]), float(tag[1])))
            region.on_wall.append(True)

    def _visited_region_at(self, x, y, region_type, tag_points):
        """The region of this type the chair entered again: its box contains
        the node, or (a region only sighted, whose box is a guess) it holds
        one of the tags supporting the chair's region now."""
        for r in self.regions.values():
            if r.type != region_type or r.id == self.current_region:
                continue
            inside = signed_distance(np.array([x, y]), r.center, r.angle, r.half) <= self.params.revisit_margin_m
            if inside or (not r.node_ids and not r.tag_ids.isdisjoint(tag_points)):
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


def sighted_box(tag_xy, chair_xy, half, axis: float | None, keep_out, clear_m: float,
                min_scale: float, steps: int = 16, facing=None):
    """The box of a room seen through its door from one of its tags. A tag is
    seen from its front, so the room lies on the side its face looks to
    (facing, a unit xy vector, from the detection's orientation; without
    it, the chair's side): the centre half a depth (the short half extent)
    from the tag that way, the long side across it, along the building's
    wall direction axis (or its perpendicular) when known. A tag on a room's
    side wall, seen at a slant through the door, has the room beside it, not
    between it and the chair. The box's extents on the chair's side of the
    tag, along each of its two axes, are then shrunk (each from 1 down to
    min_scale, in steps; the largest box that fits is kept) until it keeps
    clear_m from the chair and does not overlap keep_out (the region the
    chair is in: center, angle, half; or None). Each on its own: a side-wall
    tag's room reaches from the tag along the wall to the corridor, and
    only that extent meets the corridor. Returns (center, angle, half), or
    None if no scale fits."""
    tag, chair = np.asarray(tag_xy, float), np.asarray(chair_xy, float)
    u = _front_of(tag, chair, facing)
    if u is None:
        return None
    angle, (lo, hi) = _front_box(tag, u, half, axis)
    towards = to_box_frame(chair, tag, angle) > 0.0
    s = np.linspace(1.0, min_scale, steps)
    s = np.stack(np.meshgrid(s, s, indexing="ij"), axis=-1).reshape(-1, 2)   # (steps^2, 2): per axis
    lo_s, hi_s = np.where(towards, lo, lo * s), np.where(towards, hi * s, hi)
    centers = tag + rotate((lo_s + hi_s) / 2, angle)
    halves = (hi_s - lo_s) / 2
    ok = signed_distance(chair, centers, angle, halves) >= clear_m
    if keep_out is not None:
        kc, ka, kh = (np.asarray(x, float) for x in keep_out)
        ok &= np.minimum(box_gap(centers, angle, halves, kc, ka, kh),
                         box_gap(kc, ka, kh, centers, angle, halves)) >= 0.0
    if not ok.any():
        return None
    i = int(np.argmax(np.where(ok, halves.prod(axis=1), -1.0)))
    return long_axis_first(centers[i], angle, halves[i])


def _front_of(tag: np.ndarray, chair_xy, facing):
    """The unit xy direction a tag's room lies in: facing (the way its face
    looks), or without it the chair's side; None if the chair is on the tag."""
    v = np.asarray(chair_xy, float) - tag if facing is None else np.asarray(facing, float)
    n = float(np.hypot(*v))
    return None if n < 1e-6 else v / n


def _front_box(tag: np.ndarray, u: np.ndarray, half, axis: float | None):
    """The unshrunk box of sighted_box in the frame of angle, tag at the
    origin: (angle, (lo, hi)) with lo, hi the corners (2,)."""
    across = float(np.arctan2(u[1], u[0])) + np.pi / 2
    if axis is not None:
        options = np.array([axis, axis + np.pi / 2])
        angle = float(options[np.argmin(np.abs(np.sin(options - across)))])
    else:
        angle = across
    half = np.sort(np.asarray(half, float))[::-1]
    local = to_box_frame(tag + half[1] * u, tag, angle)
    return angle, (local - half, local + half)
