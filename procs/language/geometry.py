"""Map objects for behaviour inference and the spatial predicates that relate
them, as seen from the chair.

A MapObject is one region of the semantic map (the union over particles:
docs/protocol.md) or, when the map holds no region of a type the command
names, the placeholder `type:T` with no geometry. The predicates are simple
2-D tests on region centres and extents; they are grounding features (the
model learns how much each matters for each relation word) and the corpus
helper's test of which object a relation picks.
"""
import functools
import math
from dataclasses import dataclass, field

import numpy as np

from .. import vocab
from ..geometry import distance_to_boundary, points_in_polygon

_RELATION_INDEX = {r: i for i, r in enumerate(vocab.RELATIONS)}


@dataclass(frozen=True)
class MapObject:
    id: str                      # "r3", or "type:kitchen" for a placeholder
    type: str
    observed: bool = True
    center: tuple = (0.0, 0.0)   # m, in local
    polygon: tuple = ()          # ((x, y), ...) counter-clockwise; () for a placeholder
    p: float = 1.0               # weight of the particles that hold it

    @property
    def placeholder(self) -> bool:
        return self.id.startswith("type:")


@dataclass(frozen=True)
class MapContext:
    objects: tuple = ()              # MapObject, in id order
    chair: tuple = (0.0, 0.0, 0.0)   # x, y (m), yaw (rad)
    name: str = ""
    by_id: dict = field(default_factory=dict, compare=False, hash=False)

    def __post_init__(self):
        object.__setattr__(self, "by_id", {o.id: o for o in self.objects})

    def of_type(self, region_type: str) -> list[MapObject]:
        return [o for o in self.objects if o.type == region_type and not o.placeholder]


def placeholder(region_type: str) -> MapObject:
    return MapObject(f"type:{region_type}", region_type, observed=False, p=0.0)


def inside(p, poly) -> bool:
    return bool(points_in_polygon([p], poly)[0])


@functools.lru_cache(maxsize=4096)
def gap(a: MapObject, b: MapObject) -> float:
    """m between two regions' extents (0 when they touch or overlap).
    Cached: every relation word of a command asks it of the same pairs."""
    return float(gaps((a, b))[0, 1])


def gaps(objects) -> np.ndarray:
    """(n, n) gap of every pair of objects (inf where either has no extent),
    one polygon at a time against every object's vertices: n calls of each
    test instead of one per pair, the same arithmetic point by point."""
    n = len(objects)
    out = np.full((n, n), math.inf)
    have = [i for i, o in enumerate(objects) if o.polygon]
    if not have:
        return out
    sizes = [len(objects[i].polygon) for i in have]
    verts = np.concatenate([np.asarray(objects[i].polygon, float) for i in have])
    starts = np.concatenate([[0], np.cumsum(sizes[:-1])]).astype(np.int64)
    within = np.empty((len(have), len(have)), bool)     # [i, j]: a vertex of i lies in j
    dist = np.empty((len(have), len(have)))             # [i, j]: m from i's vertices to j's boundary
    for j, k in enumerate(have):
        within[:, j] = np.logical_or.reduceat(points_in_polygon(verts, objects[k].polygon), starts)
        dist[:, j] = np.minimum.reduceat(distance_to_boundary(verts, objects[k].polygon), starts)
    out[np.ix_(have, have)] = np.where(within | within.T, 0.0, np.minimum(dist, dist.T))
    return out


def distance_from_chair(o: MapObject, chair) -> float:
    if o.placeholder:
        return math.inf
    return math.hypot(o.center[0] - chair[0], o.center[1] - chair[1])


def _vec(o, chair):
    return np.array([o.center[0] - chair[0], o.center[1] - chair[1]])


def _angle(u, v, nu, nv) -> float:
    """Degrees between u and v, of norms nu and nv."""
    if nu < 1e-9 or nv < 1e-9:
        return 0.0
    return math.degrees(math.acos(max(-1.0, min(1.0, float(u @ v) / (nu * nv)))))


def _lateral(o: MapObject, chair) -> bool:
    """Is o on the chair's left (of the line along its heading)?"""
    u = _vec(o, chair)
    return math.cos(chair[2]) * u[1] - math.sin(chair[2]) * u[0] > 0


def far_extent(o: MapObject, chair) -> float:
    return max(math.hypot(x - chair[0], y - chair[1]) for x, y in o.polygon)


def relation_holds(rel: str, a: MapObject, b: MapObject, chair) -> bool:
    """Does `a rel b` hold (a down b, a past b, ...) seen from the chair?"""
    if rel not in _RELATION_INDEX:
        raise ValueError(f"unknown relation {rel!r}")
    return bool(relations_between((a, b), chair)[0, _RELATION_INDEX[rel], 1])


def relations_between(objects, chair) -> np.ndarray:
    """(n, R, n) bool: does objects[i] r objects[j] hold seen from the chair
    (r in vocab.RELATIONS' order; never of a placeholder, nor of an object
    and itself). What depends on one object (its distance and direction
    from the chair, its side) is computed once for all its pairs, by the
    same arithmetic as for one pair."""
    n = len(objects)
    out = np.zeros((n, len(vocab.RELATIONS), n), bool)
    real = [i for i, o in enumerate(objects) if not o.placeholder]
    if len(real) < 2:
        return out
    g = gaps(objects).tolist()
    d = {i: distance_from_chair(objects[i], chair) for i in real}
    u = {i: _vec(objects[i], chair) for i in real}
    norm = {i: np.linalg.norm(u[i]) for i in real}
    left = {i: _lateral(objects[i], chair) for i in real}
    for i in real:
        for j in real:
            a, b = objects[i], objects[j]
            if a.id == b.id:
                continue
            gap_, da, db = g[i][j], d[i], d[j]
            ahead = _angle(u[i], u[j], norm[i], norm[j]) < 60.0
            centre_d = float(np.linalg.norm(u[i] - u[j]))
            cross = float(u[j][0] * u[i][1] - u[j][1] * u[i][0])
            holds = {
                "down": gap_ < 1.0 and da > db, "through": gap_ < 1.0 and da > db,
                "past": ahead and da > db, "behind": ahead and da > db,
                "before": ahead and da < db, "in_front_of": ahead and da < db,
                "end_of": gap_ < 1.0 and da >= far_extent(b, chair) - 4.0,
                "next_to": gap_ < 1.0,
                "near": centre_d < 10.0,
                "across_from": 0.5 <= gap_ < 8.0 and left[i] != left[j],
                "left_of": centre_d < 12.0 and cross > 0, "right_of": centre_d < 12.0 and cross < 0,
            }
            out[i, :, j] = [holds[r] for r in vocab.RELATIONS]
    return out


def nearest_of_type(o: MapObject, ctx: MapContext) -> bool:
    same = ctx.of_type(o.type)
    if o.placeholder or not same:
        return o.placeholder
    return min(same, key=lambda x: distance_from_chair(x, ctx.chair)).id == o.id


def chair_inside(o: MapObject, chair) -> bool:
    return bool(o.polygon) and inside(chair[:2], o.polygon)
