"""Which region the chair is in, from the region tags it has seen.

Tags name region types (deploy/tags.yaml); the observer never sees the
world file, so it must decide from geometry it measures itself which tags
belong to the region the chair is in and which to regions it only sees.

Walls from the LIDAR (wall_features, once per scan). Consecutive returns
close together are one surface; each run of them is simplified into
straight wall segments (Ramer-Douglas-Peucker, `simplify_tol`). A *jamb* is
where a wall ends as the scan sees it: the nearer return of a jump in range
(an edge), or a convex corner pointing at the sensor (a vertex of the
simplified wall that lies on the sensor's side of the chord of its two
neighbours: a wall that turns away, as the lobby's wall does where a
hallway leaves it). A *doorway* is two jambs of one scan between
`min_gap` and 2 * half_gap apart, beyond each of which the wall goes on along
the line through them (`jamb_beyond`, `jamb_offset`): the two ends of one wall.
Two jambs facing each other across a hallway (the doors of two rooms) have
rooms beyond them, not the wall, so they are no doorway; a hallway that
ends at a lobby is one seen from the lobby (the lobby's wall goes on either
side of the mouth), not from inside the hallway (the lobby's wall faces
away). The *barriers* of a scan are its wall segments and its doorways.

The rule (separated_by_wall): a tag is in another region than the chair
when the straight line from the chair to the tag crosses a barrier between
the chair (along-line distance > start_margin) and the tag's own wall
(< L - end_margin). A wall beside the line of sight is never crossed, the
tag's own wall only at the tag. The test flips as the chair's origin passes
a doorway's line: tags ahead become the chair's region, those behind become
regions seen. Barriers are those of the scans of the last second
(WallMemory: a LIDAR cannot see the wall beside it as the chair's front
enters a door). A passage wider than 2 * half_gap, or a hallway's mouth
seen from inside the hallway, is no barrier: there the vote below decides.

The chair's place for all of this is boundary_point: its origin moved
wall_half (0.05 m, half an interior wall) along its way since the last
frame set, since regions meet in a wall's middle while the LIDAR sees its
faces; without it the new region would be entered only past the far face.

With that rule the tracker
  1. remembers every region tag's world position per id and place, for
     `memory_s` seconds after it was last seen, so tags behind the chair
     still count (both LIDARs together see all round). The world frame is
     odometry, which drifts: a remembered position follows the newest
     sightings (an exponential average with weight `follow` on the new one),
     so it stays consistent with the pose the LIDAR scans are placed with;
  2. splits remembered tags within `max_range` into those in the chair's
     space (not separated) and those beyond a barrier;
  3. votes for the current region type with weights 1 / max(d, d_min)^2 over
     the tags in the chair's space, remembered ones too (close tags dominate,
     so in a hallway that opens into a lobby the hallway's tags just behind
     the chair outvote the lobby's ahead until the chair is through). A tag
     whose face the chair is clearly behind (`in_front`) never votes: a tag
     faces into its own region. With no tag in its space the
     region is unknown (""): the honest answer before any tag of it is seen;
  4. adopts a new type at once when the current type has no tag left in the
     chair's space (it went through a barrier, or nothing was known yet);
     otherwise, and for unknown, after the new answer wins `confirm_sets`
     frame sets in a row, which removes one-set flicker of the vote where no
     wall decides. In a doorway (in_doorway: between its jambs, within
     door_depth of their line) the tags of both sides are beyond a barrier,
     the old region's behind the near face and the new one's past the far
     face: there the current type is kept, not dropped to unknown, until the
     new region's tags are in the chair's space;
  5. reports a transition when the adopted type changes, or when the tags
     that supported it all went beyond a barrier and new ones took over
     (two adjacent offices); every remembered tag not supporting the current
     region is a region seen but not entered.

Without LIDAR returns nothing separates, and the vote decides alone.
"""
from dataclasses import dataclass, field

import numpy as np


@dataclass(frozen=True)
class RegionParams:
    half_gap: float = 1.6        # m: doorways and passages up to 3.2 m wide separate regions
    min_gap: float = 0.6         # m: jambs closer than this are one wall's end, not a doorway
    jamb_beyond: float = 0.15    # m: a doorway's wall goes on at least this far past each jamb,
    jamb_in_line: float = 0.25   #    turning from the line through the jambs by at most asin(0.25) = 14 deg
    link_min: float = 0.1        # m: neighbouring returns closer than
    link_beams: float = 15.0     #    link_min + link_beams * range * radstep are one surface
    simplify_tol: float = 0.05   # m: wall segments stay this close to their returns
    corner_cos: float = 0.8      # a vertex turning by more than acos(0.8) = 37 deg is a corner
    end_margin: float = 0.35     # m: returns this close to the tag's distance are its own wall
    start_margin: float = 0.0    # m: returns behind the chair's origin never separate
    behind_margin: float = 0.2   # m: a chair this far behind a tag's face is not in its region,
    normal_error: float = 0.17   #    plus this times its distance (sin 10 deg: the face's error)
    max_range: float = 12.0      # m: farther remembered tags are ignored
    memory_s: float = 30.0       # s: forget a tag this long after it was last seen
    follow: float = 0.5          # weight of a new sighting in a remembered position
    merge_radius: float = 1.0    # m: sightings of one id this close are one tag
    min_distance: float = 0.5    # m: floor of the vote's distance weight
    confirm_sets: int = 2        # frame sets a new type must win in a row (where no wall decides)
    wall_half: float = 0.05      # m: regions meet mid-wall, this far beyond the face the LIDAR sees
    min_step: float = 0.01       # m: a chair moving less than this between frame sets has no heading
    door_depth: float = 0.2      # m: within this of a doorway's line, between its jambs, is in it


@dataclass(eq=False)  # identity: two tags may share an id in different places
class RememberedTag:
    id: int
    type: str
    pos: np.ndarray               # m, world position (x, y, z), following the newest sightings
    count: int
    last_utime: int
    normal: np.ndarray | None = None   # unit xy of the tag's face, None when not known


@dataclass(frozen=True)
class WallFeatures:
    """What separated_by_wall needs of one or more LIDAR scans, in the world frame."""
    walls: np.ndarray      # (M, 2, 2) simplified wall segments
    doorways: np.ndarray   # (D, 2, 2) jamb to jamb across each doorway
    jambs: np.ndarray      # (K, 2) where the walls end (edges and convex corners)

    @classmethod
    def empty(cls) -> "WallFeatures":
        return cls(np.zeros((0, 2, 2)), np.zeros((0, 2, 2)), np.zeros((0, 2)))

    @classmethod
    def merge(cls, parts) -> "WallFeatures":
        parts = list(parts) or [cls.empty()]
        return cls(*(np.concatenate([getattr(p, f) for p in parts]) for f in ("walls", "doorways", "jambs")))

    @property
    def barriers(self) -> np.ndarray:
        return np.concatenate([self.walls, self.doorways])


def simplify(pts: np.ndarray, tol: float, first=(0,), last=None) -> np.ndarray:
    """Ramer-Douglas-Peucker on the polylines pts[first[k]] .. pts[last[k]]
    (inclusive; default the whole of pts): sorted indexes of the vertices of
    polylines that stay within tol of every point, each run's ends always
    kept. All runs are split together, one level of the recursion per pass,
    so the cost is a few numpy calls per level rather than per vertex."""
    lo = np.asarray(first, int)
    hi = np.asarray([len(pts) - 1] if last is None else last, int)
    kept = [lo, hi]
    x, y = pts[:, 0], pts[:, 1]
    while True:
        inner = hi - lo > 1
        lo, hi = lo[inner], hi[inner]
        if not len(lo):
            break
        n = hi - lo - 1
        offsets = np.cumsum(n) - n
        seg = np.repeat(np.arange(len(n)), n)
        k = np.arange(n.sum()) + np.repeat(lo + 1 - offsets, n)        # interior points, interval by interval
        ax, ay = x[lo][seg], y[lo][seg]
        dx, dy = x[hi][seg] - ax, y[hi][seg] - ay
        # distance to the chord (to the end point where the chord has no length)
        dist = np.abs(dx * (y[k] - ay) - dy * (x[k] - ax)) / np.maximum(np.hypot(dx, dy), 1e-9)
        worst = np.lexsort((-dist, seg))[offsets]                        # each interval's farthest point
        split = dist[worst] > tol
        mid = k[worst[split]]
        kept.append(mid)
        lo, hi = np.concatenate([lo[split], mid]), np.concatenate([mid, hi[split]])
    return np.unique(np.concatenate(kept))


def wall_features(points: np.ndarray, valid: np.ndarray, origin, radstep: float,
                  params: RegionParams) -> WallFeatures:
    """Wall segments, jambs and doorways of one scan: points (N, 2) in beam
    order, valid (N,) marks beams with a return, origin the sensor's xy. The
    link threshold grows with range, as the spacing of returns on a wall
    seen at a grazing angle does."""
    idx = np.flatnonzero(valid)
    pts = points[idx]
    if len(pts) < 2:
        return WallFeatures.empty()
    origin = np.asarray(origin, float)
    rng = np.hypot(*(pts - origin).T)
    step = np.hypot(*(pts[1:] - pts[:-1]).T)
    adjacent = idx[1:] - idx[:-1] == 1
    link_max = params.link_min + params.link_beams * abs(radstep) * np.minimum(rng[1:], rng[:-1])
    linked = adjacent & (step < link_max)
    broken = np.flatnonzero(~linked)        # between i and i + 1
    nearer_first = rng[broken] <= rng[broken + 1]
    edge = np.zeros(len(pts), bool)
    edge[broken[nearer_first]] = True       # the nearer return of each break
    edge[broken[~nearer_first] + 1] = True  # (the ends of the field of view are not edges)

    # the vertices of every run of linked returns, each with its neighbours along
    # the wall (itself at the run's ends)
    starts = np.r_[0, broken + 1]
    ends = np.r_[broken, len(pts) - 1]
    long = ends > starts
    if not long.any():
        return WallFeatures.empty()
    starts, ends = starts[long], ends[long]
    v = simplify(pts, params.simplify_tol, starts, ends)
    first, last = np.isin(v, starts), np.isin(v, ends)
    prev, nxt = np.roll(v, 1), np.roll(v, -1)
    prev[first], nxt[last] = v[first], v[last]
    V, A, B = pts[v], pts[prev], pts[nxt]
    inner = ~first & ~last
    walls = np.stack([V[~last], B[~last]], axis=1)
    jamb = (first | last) & edge[v]
    jamb[inner] = _convex_toward(A[inner], V[inner], B[inner], origin, params.corner_cos)
    legs = np.stack([A[jamb] - V[jamb], B[jamb] - V[jamb]], axis=1)   # (K, 2, 2) along the wall(s) from it
    return WallFeatures(walls, doorways(V[jamb], legs, params), V[jamb])


def _convex_toward(a: np.ndarray, m: np.ndarray, b: np.ndarray, origin: np.ndarray,
                   corner_cos: float) -> np.ndarray:
    """Which vertices m (n, 2) of a simplified wall, between their neighbours a
    and b, are corners pointing at the sensor: a sharp turn, with the vertex on
    the sensor's side of the chord a-b."""
    d1, d2 = m - a, b - m
    cos = np.einsum("ij,ij->i", d1, d2) / (np.hypot(*d1.T) * np.hypot(*d2.T))
    chord = b - a

    def side(p):
        rel = p - a
        return chord[:, 0] * rel[:, 1] - chord[:, 1] * rel[:, 0]

    return (cos < corner_cos) & (side(m) * side(origin[None, :]) > 0)


def doorways(jambs: np.ndarray, legs: np.ndarray, params: RegionParams) -> np.ndarray:
    """(D, 2, 2) jamb pairs min_gap .. 2 * half_gap apart beyond each of which
    the wall goes on in line: one of the jamb's legs (legs (K, 2, 2): the wall
    segments from it, zero where it ends the wall) points away from the other
    jamb within asin(jamb_in_line) of the line through them, and is at least
    jamb_beyond long."""
    if len(jambs) < 2:
        return np.zeros((0, 2, 2))
    i, j = np.triu_indices(len(jambs), 1)
    gap = np.hypot(*(jambs[i] - jambs[j]).T)
    ok = (gap >= params.min_gap) & (gap <= 2 * params.half_gap)
    i, j, gap = i[ok], j[ok], gap[ok]
    if len(i) == 0:
        return np.zeros((0, 2, 2))
    g = (jambs[i] - jambs[j]) / gap[:, None]          # from jamb j to jamb i
    length = np.hypot(legs[..., 0], legs[..., 1])     # (K, 2)
    cos_in_line = np.sqrt(1.0 - params.jamb_in_line ** 2)

    def goes_on(k, direction):
        along = np.einsum("pek,pk->pe", legs[k], direction)
        return np.any((length[k] >= params.jamb_beyond) & (along > cos_in_line * length[k]), axis=1)

    both = goes_on(i, g) & goes_on(j, -g)
    return np.stack([jambs[i][both], jambs[j][both]], axis=1)


class WallMemory:
    """The walls of the last `span_s` seconds of scans, one scan kept per
    `every_s`: a LIDAR cannot see the wall right beside it, so as the chair's
    front enters a doorway the faces either side of the door are seen only
    from farther back. Over a second odometry drift is negligible. The
    merged features are built once per change, not per question."""

    def __init__(self, span_s: float = 1.0, every_s: float = 0.25):
        self.span_us, self.every_us = int(span_s * 1e6), int(every_s * 1e6)
        self.kept: dict[str, list[tuple[int, WallFeatures]]] = {}
        self.latest: dict[str, tuple[int, WallFeatures]] = {}
        self._merged: WallFeatures | None = None

    def add(self, source: str, utime: int, features: WallFeatures) -> None:
        self.latest[source] = (utime, features)
        kept = self.kept.setdefault(source, [])
        if not kept or utime - kept[-1][0] >= self.every_us:
            kept.append((utime, features))
        while utime - kept[0][0] > self.span_us:
            kept.pop(0)
        self._merged = None

    def features(self) -> WallFeatures | None:
        if self._merged is None and self.latest:
            parts = [f for src, kept in self.kept.items() for u, f in kept if u != self.latest[src][0]]
            self._merged = WallFeatures.merge(parts + [f for _, f in self.latest.values()])
        return self._merged


def separated_by_wall(chair_xy, tags_xy, walls: WallFeatures | None, params: RegionParams) -> np.ndarray:
    """(T,) bool: for each tag xy of tags_xy (T, 2), whether a barrier lies
    between the chair and it (see the module doc). Vectorised over tags and barriers."""
    tags_xy = np.asarray(tags_xy, float).reshape(-1, 2)
    out = np.zeros(len(tags_xy), bool)
    if walls is None or len(tags_xy) == 0:
        return out
    seg = walls.barriers
    if len(seg) == 0:
        return out
    chair_xy = np.asarray(chair_xy, float)
    v = tags_xy - chair_xy
    L = np.hypot(*v.T)
    ok = L > 1e-6
    u = v[ok] / L[ok, None]                                   # (T, 2)
    rel = seg - chair_xy                                      # (M, 2, 2)
    along = np.einsum("mek,tk->tme", rel, u)                  # (T, M, 2)
    across = u[:, None, None, 0] * rel[None, ..., 1] - u[:, None, None, 1] * rel[None, ..., 0]
    da, db = across[..., 0], across[..., 1]
    with np.errstate(divide="ignore", invalid="ignore"):
        cross = along[..., 0] + (along[..., 1] - along[..., 0]) * da / (da - db)
    hi = (L[ok] - params.end_margin)[:, None]
    out[ok] = np.any((np.sign(da) != np.sign(db)) & (cross > params.start_margin) & (cross < hi), axis=1)
    return out


def in_doorway(point, walls: WallFeatures | None, params: RegionParams) -> bool:
    """Whether point is in a doorway: between its jambs and within door_depth
    of the line through them (in the wall's thickness, give or take the
    scatter of the jambs seen from either side)."""
    if walls is None or len(walls.doorways) == 0:
        return False
    a, b = walls.doorways[:, 0], walls.doorways[:, 1]
    ab, ap = b - a, np.asarray(point, float) - a
    f = np.einsum("ij,ij->i", ap, ab) / np.einsum("ij,ij->i", ab, ab)
    off = np.abs(ab[:, 0] * ap[:, 1] - ab[:, 1] * ap[:, 0]) / np.hypot(*ab.T)
    return bool(np.any((f > 0) & (f < 1) & (off < params.door_depth)))


def vote(chair_xy, tags: list[RememberedTag], params: RegionParams) -> dict[str, float]:
    """Region type -> summed weight 1 / max(d, d_min)^2 of the given tags."""
    scores: dict[str, float] = {}
    for t in tags:
        d = max(float(np.hypot(*(t.pos[:2] - chair_xy))), params.min_distance)
        scores[t.type] = scores.get(t.type, 0.0) + 1.0 / d ** 2
    return scores


def in_front(chair_xy, tag: RememberedTag, params: RegionParams) -> bool:
    """Whether the chair may be on the side a tag faces (tags face into their
    region): not clearly behind the plane of its face, allowing for the
    error of a face normal estimated from a small, far or oblique tag."""
    if tag.normal is None:
        return True
    rel = chair_xy - tag.pos[:2]
    return float(rel @ tag.normal) > -(params.behind_margin + params.normal_error * float(np.hypot(*rel)))


def boundary_point(chair_xy, previous_xy, params: RegionParams) -> np.ndarray:
    """Where to judge the chair's region from: its origin moved wall_half
    along its way since the previous frame set. The LIDAR sees a wall's
    faces, but regions meet in the wall's middle, so the origin alone would
    leave the old region at the near face and enter the new one only past
    the far face."""
    if previous_xy is None:
        return chair_xy
    step = chair_xy - previous_xy
    length = float(np.hypot(*step))
    return chair_xy + step * (params.wall_half / length) if length >= params.min_step else chair_xy


@dataclass
class RegionEstimate:
    region_type: str              # "" when no tag supports any region
    transition: bool
    confidence: float             # share of the vote the adopted type holds now
    support: list[int]            # tag ids of the adopted type in the chair's space
    seen: list[RememberedTag]     # remembered region tags not supporting it


@dataclass
class RegionTracker:
    """The stateful wrapper: memory of tags and the adopted region type."""
    params: RegionParams = field(default_factory=RegionParams)
    tags: list[RememberedTag] = field(default_factory=list)
    current: str = ""
    support: set = field(default_factory=set)
    _candidate: str = ""
    _candidate_runs: int = 0
    _known: str = ""                                  # last non-empty adopted type
    _known_support: set = field(default_factory=set)  # and the tags that supported it
    _last_xy: np.ndarray | None = None                # the chair at the previous frame set

    def remember(self, utime: int, tag_id: int, tag_type: str, pos, normal=None) -> None:
        pos = np.asarray(pos, float)
        normal = None if normal is None else np.asarray(normal, float)
        for t in self.tags:
            if t.id == tag_id and np.hypot(*(t.pos[:2] - pos[:2])) < self.params.merge_radius:
                t.count += 1
                t.pos += (pos - t.pos) * max(self.params.follow, 1.0 / t.count)
                t.last_utime = max(t.last_utime, utime)
                if normal is not None:
                    t.normal = normal
                return
        self.tags.append(RememberedTag(tag_id, tag_type, pos.copy(), 1, utime, normal))

    def update(self, utime: int, chair_xy, sightings, walls: WallFeatures | None) -> RegionEstimate:
        """One frame set: sightings are (id, region type, world pos[, face normal xy])
        of region tags seen now; walls are the recent LIDAR scans' wall_features."""
        for s in sightings:
            self.remember(utime, *s[:3], *s[3:4])
        p = self.params
        self.tags = [t for t in self.tags if utime - t.last_utime <= p.memory_s * 1e6]
        chair_xy = np.asarray(chair_xy, float)
        chair_xy, self._last_xy = boundary_point(chair_xy, self._last_xy, p), chair_xy
        near = [t for t in self.tags if np.hypot(*(t.pos[:2] - chair_xy)) <= p.max_range]
        apart = separated_by_wall(chair_xy, [t.pos[:2] for t in near], walls, p)
        here = [t for t, a in zip(near, apart) if not a]
        scores = vote(chair_xy, [t for t in here if in_front(chair_xy, t, p)], p)
        best = max(scores, key=scores.get) if scores else ""
        total = sum(scores.values())

        if not best and self.current and in_doorway(chair_xy, walls, p):
            # in a doorway's thickness both sides are beyond a barrier: the chair has left
            # the old region only once the new one's tags are in its space
            best = self.current
        if best == self._candidate:
            self._candidate_runs += 1
        else:
            self._candidate, self._candidate_runs = best, 1
        # the current type gone from the chair's space and another one in it: a wall
        # decided, no need to wait (but the chair on a doorway's line may see neither side)
        left = self.current not in scores and bool(best)
        if best != self.current and (left or self._candidate_runs >= p.confirm_sets):
            self.current = best
        here_ids = {t.id for t in here}
        self.support = {t.id for t in here if t.type == self.current}
        transition = False
        if self.current and self.support:
            # against the last region known, so hallway -> (no tags) -> kitchen is one transition
            changed_type = bool(self._known) and self.current != self._known
            # same type on both sides of a wall: the old support is all behind it now
            changed_space = (self.current == self._known and bool(self._known_support)
                             and not (self._known_support & here_ids))
            transition = changed_type or changed_space
            self._known, self._known_support = self.current, set(self.support)
        support = sorted(self.support)
        seen = [t for t in near if not (t.type == self.current and t in here)]
        return RegionEstimate(self.current, transition,
                              scores.get(self.current, 0.0) / total if total else 0.0, support, seen)
