"""The mapper's state as LCM messages (SEMANTIC_MAP, OCCUPANCY_GRID), and
the few fields it reads from its inputs. The only module of the mapper,
beside process.py, that knows LCM types."""
import numpy as np

from chairlcm import grid_map_t, map_particle_t, region_edge_t, region_t, semantic_map_t

from ..vocab import RELATIONS
from .filter import SemanticMapFilter
from .geometry import box_corners
from .occupancy import OccupancyGrid


def _region(rid, rtype, observed, center, corners, sigma, node_ids) -> region_t:
    r = region_t()
    r.id = int(rid)
    r.region_type = rtype
    r.observed = bool(observed)
    r.center = [float(center[0]), float(center[1])]
    r.covariance = [float(sigma) ** 2, 0.0, 0.0, float(sigma) ** 2]
    r.extent = corners
    r.npoints = len(r.extent)
    r.node_ids = [int(n) for n in node_ids]
    r.nnodes = len(r.node_ids)
    return r


def _edge(a, b, relation) -> region_edge_t:
    e = region_edge_t()
    e.from_id, e.to_id, e.relation = int(a), int(b), relation
    return e


def distinct_particles(f: SemanticMapFilter) -> tuple[np.ndarray, np.ndarray]:
    """Indexes of the first of each set of identical particles (copies made
    by resampling, or the whole set before any command) and the summed
    weight of each set."""
    if not f.slots:
        return np.array([0]), np.array([1.0])
    rows = np.concatenate([f.ref, f.alive, f.hc.reshape(f.n, -1), f.ha, f.hh.reshape(f.n, -1), f.hs,
                           f.grounded_to], axis=1).astype(float)
    _, first, inverse = np.unique(rows, axis=0, return_index=True, return_inverse=True)
    weight = np.bincount(inverse.ravel(), weights=f.weights(), minlength=len(first))
    order = np.argsort(first)
    return first[order], weight[order]


def semantic_map_message(f: SemanticMapFilter, utime: int) -> semantic_map_t:
    """The map distribution: each distinct particle once (distinct_particles;
    its id is the index of its first copy, its weight the sum over its
    copies, so expectations over the message equal those over the filter),
    with its regions (the observed ones, shared, plus its live hypotheses),
    edges (transitions, and the relation of every relational symbol it
    holds, figure -> landmark) and groundings."""
    topo = f.topo
    msg = semantic_map_t()
    msg.utime = int(utime)
    msg.node_ids = list(topo.node_ids)
    msg.nnodes = len(msg.node_ids)
    msg.node_xy = [list(xy) for xy in topo.node_xy]
    msg.current_node = msg.node_ids[-1] if msg.node_ids else -1
    sigma = topo.center_sigma_m()
    observed = [_region(r.id, r.type, True, r.center, box_corners(r.center, r.angle, r.half).tolist(), sigma,
                        r.node_ids) for r in (topo.regions[k] for k in sorted(topo.regions))]
    transitions = [_edge(a, b, "transition") for a, b in topo.transitions]
    particles = []
    first, weights = distinct_particles(f)
    # every slot's box of every particle sent, in one call: a few boxes each, many particles
    corners = box_corners(f.hc[first], f.ha[first], f.hh[first]).tolist()
    for n, (i, weight) in enumerate(zip(first, weights)):
        p = map_particle_t()
        p.id, p.weight = int(i), float(weight)
        hyps = [_region(s.hyp_id, s.type, False, f.hc[i, k], corners[n][k], f.hs[i, k], [])
                for k, s in enumerate(f.slots) if f.alive[i, k]]
        p.regions = observed + hyps
        p.nregions = len(p.regions)
        rel = [_edge(f.ref[i, e.figure], f.ref[i, e.landmark], RELATIONS[e.relation])
               for e in f.edges if f.ref[i, e.figure] >= 0 and f.ref[i, e.landmark] >= 0]
        p.edges = transitions + rel
        p.nedges = len(p.edges)
        g = [(f.slots[k].hyp_id, int(f.grounded_to[i, k])) for k in range(len(f.slots))
             if f.grounded_to[i, k] >= 0]
        p.grounded_from = [a for a, _ in g]
        p.grounded_to = [b for _, b in g]
        p.ngroundings = len(g)
        particles.append(p)
    msg.particles = particles
    msg.nparticles = len(particles)
    return msg


def grid_message(grid: OccupancyGrid, utime: int) -> grid_map_t:
    """The observed window of the grid (cropped, so the message stays small)
    with its frontier centroids."""
    r0, r1, c0, c1 = grid.bounds()
    msg = grid_map_t()
    msg.utime = int(utime)
    msg.resolution = grid.params.resolution_m
    msg.origin_x = float(grid.origin[0] + c0 * grid.params.resolution_m)
    msg.origin_y = float(grid.origin[1] + r0 * grid.params.resolution_m)
    msg.width, msg.height = int(c1 - c0), int(r1 - r0)
    msg.size = msg.width * msg.height
    msg.cells = grid.occupancy_percent(r0, r1, c0, c1).ravel().tolist() if msg.size else []
    fr = grid.frontiers()
    msg.frontiers = fr.tolist()
    msg.nfrontiers = len(fr)
    return msg
