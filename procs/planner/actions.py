"""The action set A_t (paper, "Reasoning and Learning in Belief Space").

Paths from the chair to: the topology nodes it has visited (backtracking),
the frontiers of explored space (exploring), places in seen free space that
no region of the map covers yet, and the regions any map sample holds, observed or
hypothesized from language; plus the separate stop action. Places are
there for rooms seen whole through their door: such a room has no
frontier, and it becomes a region of the map only once the chair is
inside (the observer reports the region the chair is in), so without them
no action leads through the door. Every path comes from one distance field over the planning grid, so
building the set costs one Dijkstra.
"""
from dataclasses import dataclass

import numpy as np

from .belief import Belief
from .geometry import path_shapes, points_in_polygons, resample_paths, stack_polygons
from .gridplan import DistanceField

KINDS = ("stop", "node", "frontier", "place", "region")


@dataclass
class Action:
    kind: str                  # one of KINDS
    label: str                 # "stop", "node(12)", "frontier(3)", "place(5)", "region(r7)"
    end: np.ndarray            # (2,) m
    path: np.ndarray           # (P, 2) m, from the chair
    length: float              # m along path
    turn: float                # rad, cumulative change of heading
    unknown_frac: float        # share of the path through unknown cells
    region_id: int | None = None


@dataclass
class ActionParams:
    node_spacing_m: float = 2.0     # keep visited nodes at least this far apart
    min_travel_m: float = 1.0       # drop node and frontier actions that end this close to the chair
    min_region_travel_m: float = 0.5  # ... actions into a region (their end lies inside it); twice the
                                     # controller's goal tolerance: an action it finishes at once held
                                     # the chair still, chosen again at every decision (po-01, 30 s)
    max_nodes: int = 24
    snap_m: float = 1.5             # move an end onto the nearest reachable cell within this
    region_inset_m: float = 1.5     # a region action ends this far inside the region
    place_spacing_m: float = 1.5    # places lie on a lattice of this spacing in seen free space
    place_clearance_m: float = 0.6  # ... at least this far from unknown space and obstacles
    max_places: int = 16            # the nearest (by path) places not near a visited node


def snap_cells(field: DistanceField, xys, snap_m: float) -> list:
    """For each point, the reachable cell nearest to it within snap_m, or None."""
    g = field.grid
    xys = np.asarray(xys, float).reshape(-1, 2)
    if not len(xys):
        return []
    k = int(np.ceil(snap_m / g.resolution))
    h, w = g.shape
    r, c = g.cell_of(xys)
    rr = r[:, None] + np.arange(-k, k + 1)                 # (Q, window side)
    cc = c[:, None] + np.arange(-k, k + 1)
    # A cell's centre as xy_of computes it, row and column apart.
    dx = g.origin[0] + (cc + 0.5) * g.resolution - xys[:, :1]
    dy = g.origin[1] + (rr + 0.5) * g.resolution - xys[:, 1:]
    flat = np.clip(rr, 0, h - 1)[:, :, None] * w + np.clip(cc, 0, w - 1)[:, None, :]   # (Q, side, side)
    ok = (((rr >= 0) & (rr < h))[:, :, None] & ((cc >= 0) & (cc < w))[:, None, :]
          & np.isfinite(field.dist[flat]))
    # Outside the grid or unreachable: never nearest. The first of equals wins,
    # in the window's row order, as it would in a window clipped to the grid.
    d2 = np.where(ok, (dx * dx)[:, None, :] + (dy * dy)[:, :, None], np.inf)
    flat, ok, d2 = (a.reshape(len(xys), -1) for a in (flat, ok, d2))
    return [int(f[b]) if o.any() else None for f, o, b in zip(flat, ok, np.argmin(d2, axis=1).tolist())]


def region_entry_cell(field: DistanceField, extent: np.ndarray, params: ActionParams) -> int | None:
    """The nearest reachable cell well inside a region (where the shortest
    path enters it; as deep as the region's reachable part allows, up to
    region_inset_m), or None for a region the grid cannot reach (a
    hypothesis in unknown space, or behind a wall)."""
    for inset in (params.region_inset_m, 0.6 * params.region_inset_m, 0.3 * params.region_inset_m, 0.0):
        cells = field.grid.cells_in_polygon(extent, inset)
        if len(cells):
            d = field.dist[cells]
            if np.isfinite(d).any():
                return int(cells[np.argmin(d)])
    return None


def nearest_reachable_cell(field: DistanceField, xy) -> int | None:
    """The reachable cell nearest to xy (for a region no path enters: the
    action heads that way and is decided again as the map grows)."""
    reachable = field.reachable()
    if not len(reachable):
        return None
    gap = ((field.grid.xy_of(reachable) - np.asarray(xy, float)) ** 2).sum(-1)
    return int(reachable[np.argmin(gap)])


def _actions_to(field: DistanceField, chosen) -> list:
    """The actions along the paths to the chosen (kind, label, cell, region id),
    every path reconstructed and measured at once."""
    flat, sizes = field.path_cells([cell for _, _, cell, _ in chosen])
    g = field.grid
    xy, ends = g.xy_of(flat), np.cumsum(sizes).tolist()
    paths = [xy[a:b] for a, b in zip([0] + ends[:-1], ends)]
    unknown = np.add.reduceat(g.unknown.ravel()[flat], np.cumsum(sizes) - sizes, dtype=int) / sizes
    lengths, turns = path_shapes(paths)
    return [Action(kind, label, path[-1].copy(), path, length, turn, frac, rid)
            for (kind, label, _, rid), path, length, turn, frac
            in zip(chosen, paths, lengths.tolist(), turns.tolist(), unknown.tolist())]


def stop_action(chair_xy) -> Action:
    xy = np.asarray(chair_xy, float)
    return Action("stop", "stop", xy.copy(), xy[None].copy(), 0.0, 0.0, 0.0)


def thin_nodes(node_ids, node_xy, spacing_m: float, max_nodes: int) -> list:
    """Newest first, nodes at least spacing_m from every node kept."""
    ids = np.asarray(node_ids).tolist()
    xy = np.asarray(node_xy, float).reshape(-1, 2)
    kept, far = [], []         # far[k][i]: node i is spacing_m from the k-th kept node
    for i in sorted(range(len(ids)), key=lambda i: -ids[i]):
        if all(f[i] for f in far):
            kept.append(i)
            if len(kept) >= max_nodes:
                break
            far.append((np.hypot(xy[:, 0] - xy[i, 0], xy[:, 1] - xy[i, 1]) >= spacing_m).tolist())
    return [(int(ids[i]), xy[i]) for i in kept]


def places(field: DistanceField, chair_xy, visited_xy, covered, params: ActionParams) -> list:
    """Cells of a place_spacing_m lattice in seen free space, reachable,
    place_clearance_m clear of unknown and blocked cells, outside the
    polygons `covered` (the map's observed regions), farther than
    node_spacing_m from every visited node and min_travel_m from the chair:
    the max_places nearest by path length."""
    g = field.grid
    step = max(1, int(round(params.place_spacing_m / g.resolution)))
    clear = max(1, int(round(params.place_clearance_m / g.resolution)))
    flat = g.seen_free_lattice(step, clear)
    flat = flat[np.isfinite(field.dist[flat])]
    if not len(flat):
        return []
    xy = g.xy_of(flat)
    keep = np.hypot(*(xy - np.asarray(chair_xy, float)).T) >= params.min_travel_m
    if len(covered):
        keep &= ~points_in_polygons(xy, stack_polygons(covered)).any(0)
    visited = np.asarray(visited_xy, float).reshape(-1, 2)
    if len(visited):
        gap = np.sqrt(((xy[:, None] - visited[None]) ** 2).sum(-1)).min(1)
        keep &= gap >= params.node_spacing_m
    flat = flat[keep]
    return [int(c) for c in flat[np.argsort(field.dist[flat], kind="stable")[:params.max_places]]]


def action_set(belief: Belief, field: DistanceField, chair_xy, frontiers,
               params: ActionParams = ActionParams()) -> list:
    """A_t: stop first, then nodes, frontiers, places and regions reachable on the grid."""
    chair_xy = np.asarray(chair_xy, float)
    actions = [stop_action(chair_xy)]
    nodes = thin_nodes(belief.node_ids, belief.node_xy, params.node_spacing_m, params.max_nodes)
    frontiers = np.asarray(frontiers, float).reshape(-1, 2)
    cells = snap_cells(field, [xy for _, xy in nodes] + list(frontiers), params.snap_m)
    candidates = [("node", f"node({nid})", cell, None, False) for (nid, _), cell in zip(nodes, cells)]
    candidates += [("frontier", f"frontier({i})", cell, None, False) for i, cell in enumerate(cells[len(nodes):])]
    ml = belief.samples[int(np.argmax(belief.weights))] if belief.samples else None
    covered = [r.extent for r in ml.regions.values() if r.observed and len(r.extent) >= 3] if ml else []
    for i, cell in enumerate(places(field, chair_xy, belief.node_xy, covered, params)):
        candidates.append(("place", f"place({i})", cell, None, False))
    for rid in belief.region_ids():
        region = (ml.regions.get(rid) if ml else None) or next(
            s.regions[rid] for s in belief.samples if rid in s.regions)
        cell = region_entry_cell(field, region.extent, params)
        inside = cell is not None
        if not inside:
            cell = nearest_reachable_cell(field, belief.mean_region_center(rid))
        candidates.append(("region", f"region(r{rid})", cell, rid, inside))
    ends = field.grid.xy_of([cell for _, _, cell, _, _ in candidates if cell is not None]).reshape(-1, 2)
    travel = iter(np.hypot(ends[:, 0] - chair_xy[0], ends[:, 1] - chair_xy[1]).tolist())
    seen_cells, chosen = set(), []
    for kind, label, cell, rid, inside in candidates:
        if cell is None:
            continue
        # An action into a region may end just past its edge; one towards a
        # region it cannot reach must move the chair, or choosing it again
        # from where it ended would hold the chair still.
        near = params.min_region_travel_m if inside else params.min_travel_m
        gap = next(travel)
        if (cell in seen_cells and kind != "region") or gap < near or not np.isfinite(field.dist[cell]):
            continue
        seen_cells.add(cell)
        chosen.append((kind, label, cell, rid))
    return actions + (_actions_to(field, chosen) if chosen else [])


def path_points(actions, n: int) -> np.ndarray:
    """(A, n, 2): every action's path resampled to n points."""
    return resample_paths([a.path for a in actions], np.full(len(actions), n)).reshape(len(actions), n, 2)
