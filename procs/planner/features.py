"""Action features phi(x, a, S_i) and their belief-space moments F_a.

phi describes one action and one landmark (the behaviour step's target
region) in one map sample S_i (paper, after eq. (15); Duvallet et al. 2013):

- the action's shape: path length, cumulative change of heading, share of
  the path through unknown space, its kind (stop, node, frontier, place,
  region);
- the landmark's geometry: present in the sample, observed or hypothesized,
  area;
- their relation: distance to the landmark at the action's start and end,
  the difference, whether the path enters it, whether and how deep inside
  it ends; for stop, whether and how deep the chair is inside, how far it is;
  the end distance, its change and the depth again counting only samples
  where the landmark is observed (`obs_*`): a room the chair has seen is
  where to go, a hypothesis only where to look, and a linear cost over
  their mixture cannot weigh the two apart;
- the behaviour's constraint, e.g. `r3(down(r1))`: the share of the path
  inside the constraint's landmark r1 and the change of distance to it.

The moments over samples (eqs. (11)-(13)) are M_1 = sum_i p(S_i) phi_i and
M_k = sum_i p(S_i) (phi_i - M_1)^k, concatenated into F_a = [M_1; ...; M_K].
"""
from dataclasses import dataclass

import numpy as np

from .actions import KINDS, path_points
from .behaviour import Behaviour, ObjectRef, Step
from .belief import Belief
from .geometry import distance_to_boundaries, points_in_polygons, stack_polygons

FEATURE_NAMES = (
    "length", "turn", "unknown_frac", *(f"is_{k}" for k in KINDS),
    "present", "observed", "area",
    "d_start", "d_end", "d_delta", "enters", "end_inside", "end_depth",
    "stop_arrival", "stop_depth", "stop_dist", "stop_absent",
    "obs_d_end", "obs_d_delta", "obs_end_depth",
    "c_present", "c_inside_frac", "c_delta",
)
D = len(FEATURE_NAMES)
DIST_SCALE_M = 10.0      # distances enter the features in units of 10 m
AREA_SCALE_M2 = 50.0
DEPTH_CAP_M = 1.5        # depth inside a landmark counts up to this (m)
ARRIVE_DEPTH_M = 0.5     # the expert stops this deep inside its goal (m)
PATH_POINTS = 12         # points at which a path is tested against landmarks
_FAR = np.array([[1e6, 1e6], [1e6 + 1, 1e6], [1e6, 1e6 + 1]])  # stands in for an absent landmark


@dataclass
class LandmarkTable:
    """One landmark per sample; samples that share a region's geometry (most
    observed regions) share one polygon, so each is tested once."""
    present: np.ndarray    # (S,) bool
    observed: np.ndarray   # (S,) float
    area: np.ndarray       # (S,) m^2
    polys: np.ndarray      # (U, V, 2) the distinct polygons
    index: np.ndarray      # (S,) which polygon each sample's landmark is


def ground(sample, ref: ObjectRef, chair_xy):
    """The region of one sample that ref names (for a type: the nearest one), or None."""
    if ref is None:
        return None
    if ref.region_id is not None:
        return sample.region(ref.region_id)
    matches = [r for r in sample.regions.values() if r.type == ref.type]
    if not matches:
        return None
    return min(matches, key=lambda r: float(np.hypot(*(r.center - chair_xy))))


def grounded_share(belief: Belief, ref: ObjectRef | None, chair_xy, holds) -> float:
    """The weight of the map samples in which the region ref names (ground)
    exists and holds(region, sample) is true."""
    share = 0.0
    for s, p in zip(belief.samples, belief.weights):
        r = ground(s, ref, chair_xy)
        if r is not None and holds(r, s):
            share += p
    return float(share)


def placed(region, sample) -> bool:
    """Whether the map says where region is: it was observed, or it is a
    hypothesis that a relation of the direction places against an observed
    region ("the kitchen down the hallway", once a hallway is seen). A
    hypothesis with neither is language's "a kitchen exists" alone, drawn
    anywhere in the unknown space around where the command was given."""
    if region.observed:
        return True
    for a, b, relation in sample.edges:
        if relation != "transition" and region.id in (a, b):
            other = sample.region(b if a == region.id else a)
            if other is not None and other.observed:
                return True
    return False


def landmark_table(belief: Belief, ref: ObjectRef | None, chair_xy) -> LandmarkTable:
    polys, keys = [_FAR], {}
    known = {}                 # id(region) -> (observed, area, polygon): samples share Region objects
    found = []
    for i, s in enumerate(belief.samples):
        r = ground(s, ref, chair_xy)
        if r is None or len(r.extent) < 3:
            continue
        row = known.get(id(r))
        if row is None:
            key = r.extent.tobytes()
            if key not in keys:
                keys[key] = len(polys)
                polys.append(r.extent)
            row = known[id(r)] = (float(r.observed), r.area, keys[key])
        found.append((i, *row))
    S = len(belief.samples)
    present, observed, area, index = np.zeros(S, bool), np.zeros(S), np.zeros(S), np.zeros(S, int)
    if found:
        i, obs, ar, idx = (np.array(c) for c in zip(*found))
        present[i], observed[i], area[i], index[i] = True, obs, ar, idx
    return LandmarkTable(present, observed, area, stack_polygons(polys), index)


def _polygon_relation(pts, chair_xy, polys):
    """Per polygon: the distance to it (0 inside) of the chair and of each
    action's end (U, A + 1), their depth inside it (U, A + 1; 0 outside), and
    the (U, P, A) inside tests of the path points (the last point is the end)."""
    A, P = pts.shape[:2]
    chair = np.asarray(chair_xy, float)[None]
    to_edge = distance_to_boundaries(np.vstack([chair, pts[:, -1]]), polys)
    # Point-major, so that reductions over a path's points run along rows.
    tested = points_in_polygons(np.vstack([chair, pts.transpose(1, 0, 2).reshape(-1, 2)]), polys)
    inside = tested[:, 1:].reshape(-1, P, A)
    q_in = np.concatenate([tested[:, :1], inside[:, -1]], axis=1)
    return np.where(q_in, 0.0, to_edge), np.where(q_in, to_edge, 0.0), inside


def _relations(pts, chair_xy, tables) -> list:
    """For each table: the distances to its landmark (0 inside) at the start
    (S,) and end (S, A), the depth inside it (S, A + 1; 0 outside; the
    chair's first), and the (S, P, A) inside tests of the path points.
    Tables whose polygons have as many vertices share one pass; padding a
    polygon with repeated vertices could move a distance by an ulp."""
    out = [None] * len(tables)
    for V in {t.polys.shape[1] for t in tables}:
        group = [i for i, t in enumerate(tables) if t.polys.shape[1] == V]
        d, depth, inside = _polygon_relation(pts, chair_xy, np.concatenate([tables[i].polys for i in group]))
        offset = 0
        for i in group:
            index = tables[i].index + offset
            offset += len(tables[i].polys)
            out[i] = d[index, 0], d[index, 1:], depth[index], inside[index]
    return out


def action_features(actions, belief: Belief, step: Step, behaviour: Behaviour, chair_xy) -> np.ndarray:
    """phi (A, S, D) for every action and every map sample."""
    A, S = len(actions), len(belief.samples)
    pts = path_points(actions, PATH_POINTS)
    kinds = np.array([a.kind for a in actions])
    is_stop = (kinds == "stop").astype(float)
    phi = np.zeros((A, S, D))
    col = {n: i for i, n in enumerate(FEATURE_NAMES)}
    phi[:, :, col["length"]] = (np.array([a.length for a in actions]) / DIST_SCALE_M)[:, None]
    phi[:, :, col["turn"]] = (np.array([a.turn for a in actions]) / np.pi)[:, None]
    phi[:, :, col["unknown_frac"]] = np.array([a.unknown_frac for a in actions])[:, None]
    phi[:, :, [col["is_" + k] for k in KINDS]] = (kinds[:, None] == np.array(KINDS)).astype(float)[:, None, :]

    goal = landmark_table(belief, step.target, chair_xy)
    constraints = behaviour.constraints_on(step)
    tables = [goal] + [landmark_table(belief, c.landmark, chair_xy) for c in constraints[:1]]
    relations = _relations(pts, chair_xy, tables)
    present = goal.present.astype(float)[None, :]                      # (1, S)
    d0, d1, depth, inside = relations[0]                               # (S,), (S, A), (S, A + 1), (S, P, A)
    d0 = np.where(goal.present, d0, 0.0) / DIST_SCALE_M
    d1 = np.where(goal.present[:, None], d1, 0.0).T / DIST_SCALE_M     # (A, S)
    depth = np.where(goal.present[:, None], depth, 0.0).T              # (A + 1, S), m; row 0: the chair
    end_in = inside[:, -1].T.astype(float)
    phi[:, :, col["present"]] = present
    phi[:, :, col["observed"]] = goal.observed[None, :]
    phi[:, :, col["area"]] = goal.area[None, :] / AREA_SCALE_M2
    phi[:, :, col["d_start"]] = d0[None, :]
    phi[:, :, col["d_end"]] = d1
    phi[:, :, col["d_delta"]] = d1 - d0[None, :]
    phi[:, :, col["enters"]] = inside.any(1).T.astype(float)
    phi[:, :, col["end_inside"]] = end_in
    phi[:, :, col["end_depth"]] = np.minimum(depth[1:], DEPTH_CAP_M)
    phi[:, :, col["stop_arrival"]] = is_stop[:, None] * np.minimum(depth[1:] / ARRIVE_DEPTH_M, 1.0)
    phi[:, :, col["stop_depth"]] = is_stop[:, None] * np.minimum(depth[1:], DEPTH_CAP_M)
    phi[:, :, col["stop_dist"]] = is_stop[:, None] * d0[None, :]
    phi[:, :, col["stop_absent"]] = is_stop[:, None] * (1.0 - present)
    seen = goal.observed[None, :]
    phi[:, :, col["obs_d_end"]] = seen * phi[:, :, col["d_end"]]
    phi[:, :, col["obs_d_delta"]] = seen * phi[:, :, col["d_delta"]]
    phi[:, :, col["obs_end_depth"]] = seen * phi[:, :, col["end_depth"]]

    if constraints:
        lm = tables[1]
        c0, c1, _, c_in = relations[1]
        ok = lm.present[:, None]
        phi[:, :, col["c_present"]] = lm.present.astype(float)[None, :]
        phi[:, :, col["c_inside_frac"]] = np.where(ok, c_in.mean(1), 0.0).T
        phi[:, :, col["c_delta"]] = np.where(ok, c1 - c0[:, None], 0.0).T / DIST_SCALE_M
    return phi


def belief_moments(phi: np.ndarray, weights: np.ndarray, K: int = 3) -> np.ndarray:
    """F (A, K*D): the first K moments of phi (A, S, D) under p(S_i), eqs. (11)-(13)."""
    w = np.asarray(weights, float)
    w = w / w.sum()
    pt = phi.swapaxes(1, 2)                                # (A, D, S)
    m1 = pt @ w
    moments = [m1]
    if K > 1:
        dev = pt - m1[:, :, None]
        power = dev.copy()
        for k in range(2, K + 1):
            power *= dev
            moments.append(power @ w)
    return np.concatenate(moments, axis=1)


def feature_names(K: int) -> list:
    return [f"M{k}.{n}" for k in range(1, K + 1) for n in FEATURE_NAMES]
