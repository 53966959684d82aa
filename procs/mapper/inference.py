"""The particle filter's pure steps: DP grounding, constraint sampling, the
region-appearance likelihood and resampling. Explicit parameters, a numpy
rng passed in, arrays over particles (leading axis P) so 100 or 1000
particles cost a few numpy calls, not a Python loop.
"""
import numpy as np

from .geometry import overlap_share, rotate, signed_distance
from .relations import RelationModel, relation_features


def effective_sample_size(weights: np.ndarray) -> float:
    """1 / sum w^2 of normalised weights."""
    w = weights / weights.sum()
    return float(1.0 / np.sum(w * w))


def systematic_resample(weights: np.ndarray, rng: np.random.Generator) -> np.ndarray:
    """Indexes of the particles to keep (low variance resampling); the caller copies."""
    n = len(weights)
    c = np.cumsum(weights / weights.sum())
    c[-1] = 1.0
    return np.searchsorted(c, (rng.random() + np.arange(n)) / n)


def sample_rows(probs: np.ndarray, rng: np.random.Generator) -> np.ndarray:
    """One categorical draw per row of probs (P, K) (rows need not be normalised)."""
    c = np.cumsum(probs, axis=1)
    u = rng.random(len(probs)) * c[:, -1]
    return np.minimum((c < u[:, None]).sum(axis=1), probs.shape[1] - 1)


def dp_grounding(compat: np.ndarray, alpha: float, base: float):
    """Dirichlet-process grounding of one observation or annotation slot.

    compat (P, K) >= 0: how well each existing candidate (a region of the
    right type, or 0 where there is none) explains it; base: the same for a
    region never seen before (the DP's base measure). A candidate
    gets prior mass 1 / (n + alpha), a new region alpha / (n + alpha), with n
    the number of valid candidates. Returns (choice probabilities (P, K+1),
    the last column meaning "new", and the evidence (P,): the predictive
    likelihood relative to a particle with no candidate, which multiplies
    the particle's weight)."""
    n = (compat > 0).sum(axis=1, keepdims=True)
    scores = np.concatenate([compat / base, np.full((len(compat), 1), alpha)], axis=1)
    evidence = scores.sum(axis=1) / (n[:, 0] + alpha)
    return scores / scores.sum(axis=1, keepdims=True), evidence


def sample_constraint(model: RelationModel, relation: int, anchor, anchor_is_landmark: bool,
                      robot: np.ndarray, half: np.ndarray, region_type: int, obstacles, seen,
                      rng: np.random.Generator,
                      n_candidates: int, reach_m: float, sharpness: float):
    """Sample the metric constraint of a new region against an existing one.

    anchor = (center (P, 2), angle (P,), half (P, 2)) is the region the
    relation is asserted against (the landmark when anchor_is_landmark,
    else the figure); the new region has half extents `half` (2,). Each
    particle draws n_candidates placements around its anchor, scores them
    by the relation likelihood (the paper: candidate locations evaluated
    against the spatial relation) times free_space_prior (off the observed
    regions and the seen tags of other types), and keeps one with
    probability proportional to score^sharpness.
    Returns center (P, 2), angle (P,), likelihood (P,)."""
    ac, aa, ah = (np.asarray(x, float) for x in anchor)
    p = len(ac)
    span = ah + reach_m + half[0]
    off = rng.uniform(-1.0, 1.0, (p, n_candidates, 2)) * span[:, None, :]
    cen = ac[:, None, :] + rotate(off, aa[:, None])
    ang = aa[:, None] + rng.integers(0, 2, (p, n_candidates)) * (np.pi / 2)
    hal = np.broadcast_to(half, (p, n_candidates, 2))
    anc = (ac[:, None, :], aa[:, None], ah[:, None, :])
    cand = (cen, ang, hal)
    fig, lm = (cand, anc) if anchor_is_landmark else (anc, cand)
    lik = model.likelihood(relation, relation_features(*fig, *lm, robot))
    free = free_space_prior(cen, ang, half, region_type, obstacles, seen)
    score = (lik * free) ** sharpness
    pick = sample_rows(score, rng)
    rows = np.arange(p)
    return cen[rows, pick], ang[rows, pick], lik[rows, pick]


def free_space_prior(centers: np.ndarray, angles: np.ndarray, halves: np.ndarray, region_type: int,
                     obstacles, seen, inside_prior: float = 0.02) -> np.ndarray:
    """The prior of a new region's placement, boxes (centers (..., 2), angles
    (...), halves): 1 - (1 - inside_prior) x the largest share of it lying
    on an observed region (regions do not overlap: a kitchen placed on the
    back half of a room seen through its door is as wrong as one on its
    centre), and inside_prior where a seen tag of another type lies within
    its half-width of its centre. obstacles: observed boxes (centers (R, 2),
    angles (R,), halves (R, 2)); seen: tag points (M, 2) and their types (M,)."""
    prior = np.ones(centers.shape[:-1])
    oc, oa, oh = obstacles
    if len(oc):
        share = overlap_share(centers[..., None, :], np.asarray(angles)[..., None],
                              np.asarray(halves)[..., None, :], oc, oa, oh).max(axis=-1)
        prior = 1.0 - (1.0 - inside_prior) * share
    pts, types = seen
    if len(pts):
        other = pts[types != region_type]
        if len(other):
            dist = np.linalg.norm(centers[..., None, :] - other, axis=-1)
            radius = np.broadcast_to(halves, centers.shape)[..., 1:2]
            prior = np.where((dist < radius).any(axis=-1), inside_prior, prior)
    return prior


def sample_free_placement(robot_xy: np.ndarray, n: int, half: np.ndarray, region_type: int,
                          obstacles, seen, rng: np.random.Generator, min_m: float, max_m: float,
                          wall_axis: float | None = None, tries: int = 16):
    """The spatial prior of a region nothing anchors (language named it with no
    known landmark): within min_m..max_m of the chair, any direction, along
    the building's walls (wall_axis, rad, or its perpendicular; any
    orientation while it is not known), preferring places off the observed
    regions. (n, 2), (n,)."""
    r = rng.uniform(min_m, max_m, (n, tries))
    th = rng.uniform(-np.pi, np.pi, (n, tries))
    cen = robot_xy + np.stack([r * np.cos(th), r * np.sin(th)], axis=-1)
    if wall_axis is None:
        ang = rng.uniform(-np.pi, np.pi, (n, tries))
    else:
        ang = wall_axis + rng.integers(0, 2, (n, tries)) * (np.pi / 2)
    pick = sample_rows(free_space_prior(cen, ang, half, region_type, obstacles, seen) ** 4, rng)
    rows = np.arange(n)
    return cen[rows, pick], ang[rows, pick]


def appearance_likelihood(robot_xy: np.ndarray, observed_type: int, confidence: float,
                          alive: np.ndarray, types: np.ndarray, centers: np.ndarray,
                          angles: np.ndarray, halves: np.ndarray, edge_m: float,
                          v_max: float, epsilon: float) -> np.ndarray:
    """Eq. (10): p(z | S) = prod over unobserved regions R of
    sum_v p(z | v, R) p(v | R), for the region type z observed at robot_xy.

    p(v = 1 | R): the hypothesised region would be where the chair is, so
    that it is what the observation sees: v_max times a soft inside-test of
    the chair in R's box (a logistic of the signed distance, edge_m wide).
    The placement's own uncertainty is not added here: it is what the spread
    of the particles' placements represents, and a wide edge would make
    every node that passes a room beside the corridor count against it.
    Arrays (P, K) over particles and hypothesis slots; returns (P,)."""
    sd = signed_distance(robot_xy, centers, angles, halves)
    p_valid = v_max / (1.0 + np.exp(np.clip(sd / edge_m, -30, 30)))
    return _marginalise_validity(p_valid, observed_type, confidence, alive, types, epsilon)


def region_appearance_likelihood(box, observed_type: int, confidence: float,
                                 alive: np.ndarray, types: np.ndarray, centers: np.ndarray,
                                 angles: np.ndarray, halves: np.ndarray,
                                 v_max: float, epsilon: float) -> np.ndarray:
    """Eq. (10) for a region seen whole, box = (center (2,), angle, half (2,)):
    a room seen through its door, of type z. p(v = 1 | R) is v_max times the
    share of R's area inside that box: a hypothesis lying on a room seen to
    be of another type is "a sampled region of a particular type existing on
    top of a known region of a different type", which the paper's
    appearance factor down-weights, though the chair never stood in it.
    Arrays (P, K) as appearance_likelihood; returns (P,)."""
    c, a, h = box
    share = overlap_share(centers, angles, halves, np.asarray(c, float), float(a), np.asarray(h, float))
    return _marginalise_validity(v_max * share, observed_type, confidence, alive, types, epsilon)


def _marginalise_validity(p_valid: np.ndarray, observed_type: int, confidence: float,
                          alive: np.ndarray, types: np.ndarray, epsilon: float) -> np.ndarray:
    """Eq. (10)'s sum over v for each live hypothesis, multiplied over them.
    p(z | v = 1, R) = 1 when R has the observed type, else
    1 - confidence * (1 - epsilon). p(z | v = 0, R) = 1: an invalid
    observation is explained by the observed map alone, so that every
    factor is relative to the map without R and particles with more
    hypotheses are not penalised for that alone."""
    p_match = np.where(types == observed_type, 1.0, 1.0 - confidence * (1.0 - epsilon))
    factor = p_valid * p_match + (1.0 - p_valid)
    return np.prod(np.where(alive, factor, 1.0), axis=1)
