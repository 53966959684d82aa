"""The planner's batched geometry and path reconstruction against the
one-at-a-time definitions they replace in a decision: equal to the bit."""
import numpy as np
import pytest

from procs.planner.geometry import (distance_to_boundaries, heading_change, path_length, path_shapes,
                                    points_in_polygons, resample_path, resample_paths, stack_polygons)
from procs.planner.actions import snap_cells, thin_nodes
from procs.planner.gridplan import distances_from, nearest_free_cell, planning_grid


def _grid_paths(rng, n):
    """Paths like the grid's: 8-connected steps of 0.1 m, straight runs and
    stair-steps, some of one or two points, some exactly 1.0 m long (the
    threshold of heading_change)."""
    steps = np.array([[1, 0], [1, 1], [0, 1], [-1, 1], [-1, 0], [-1, -1], [0, -1], [1, -1]]) * 0.1
    paths = [np.array([[0.05, 0.05]]), np.array([[0.05, 0.05], [0.15, 0.05]]),
             0.05 + np.column_stack([np.arange(11) * 0.1, np.zeros(11)])]
    for _ in range(n):
        m = int(rng.integers(2, 400))
        heading = rng.integers(0, 8, size=m - 1)
        runs = np.repeat(heading[::max(1, int(rng.integers(1, 30)))], 30)[:m - 1]
        start = rng.integers(-200, 200, size=2) * 0.1 + 0.05
        paths.append(start + np.vstack([[0, 0], np.cumsum(steps[runs], axis=0)]))
    return paths


def test_batched_path_geometry_equals_one_path_at_a_time():
    rng = np.random.default_rng(0)
    paths = _grid_paths(rng, 300) + [rng.normal(size=(int(rng.integers(2, 50)), 2)) * 5 for _ in range(50)]
    lengths, turns = path_shapes(paths)
    assert lengths.tolist() == [path_length(p) for p in paths]
    assert turns.tolist() == [heading_change(p) for p in paths]
    assert path_shapes(paths, 0.3)[1].tolist() == [heading_change(p, 0.3) for p in paths]
    counts = rng.integers(1, 40, size=len(paths))
    assert np.array_equal(resample_paths(paths, counts),
                          np.concatenate([resample_path(p, int(n)) for p, n in zip(paths, counts)]))
    assert [len(x) for x in path_shapes([])] == [0, 0]


def _crossing_number(points, polys):
    """The crossing test over every point and polygon, without the bounding-box filter."""
    a = polys[:, None, :, :]
    b = np.roll(polys, -1, axis=1)[:, None, :, :]
    p = points[None, :, None, :]
    ay, by, py = a[..., 1], b[..., 1], p[..., 1]
    straddles = (ay > py) != (by > py)
    with np.errstate(divide="ignore", invalid="ignore"):
        x_cross = a[..., 0] + (py - ay) * (b[..., 0] - a[..., 0]) / (by - ay)
    return (straddles & (p[..., 0] < x_cross)).sum(-1) % 2 == 1


def _segment_distances(points, polys):
    """The distance to every edge of every polygon, over the last axes."""
    a = polys[:, None, :, :]
    d = np.roll(polys, -1, axis=1)[:, None, :, :] - a
    ap = points[None, :, None, :] - a
    dd = (d ** 2).sum(-1)
    t = np.clip(np.where(dd > 0, (ap * d).sum(-1) / np.where(dd > 0, dd, 1.0), 0.0), 0.0, 1.0)
    return np.sqrt(((ap - t[..., None] * d) ** 2).sum(-1)).min(-1)


def test_polygon_tests_equal_their_plain_definitions():
    rng = np.random.default_rng(1)
    polys = []
    for _ in range(60):
        k = int(rng.integers(3, 9))
        angle = np.sort(rng.uniform(0, 2 * np.pi, k))
        r = rng.uniform(0.5, 3.0, k)
        polys.append(rng.uniform(-10, 10, 2) + np.column_stack([r * np.cos(angle), r * np.sin(angle)]))
    polys = np.stack([np.vstack([p, np.repeat(p[-1:], 8 - len(p), axis=0)]) for p in polys])
    polys[0] = [[1e6, 1e6], [1e6 + 1, 1e6], [1e6, 1e6 + 1]] + [[1e6, 1e6 + 1]] * 5
    # Points on vertices, on edges and at the boxes' extremes, where rounding decides.
    edge = polys + rng.uniform(0, 1, (len(polys), 1, 1)) * (np.roll(polys, -1, axis=1) - polys)
    points = np.vstack([rng.uniform(-14, 14, (3000, 2)), polys.reshape(-1, 2), edge.reshape(-1, 2),
                        polys.min(1), polys.max(1), np.column_stack([polys[:, :, 0].max(1), polys[:, 0, 1]])])
    inside = points_in_polygons(points, polys)
    assert inside.any() and np.array_equal(inside, _crossing_number(points, polys))
    assert np.array_equal(distance_to_boundaries(points, polys), _segment_distances(points, polys))


@pytest.mark.parametrize("pad_m", [0.0, 2.0])
def test_paths_to_many_cells_equal_each_path_walked_alone(pad_m):
    rng = np.random.default_rng(2)
    cells = np.where(rng.random((80, 120)) < 0.02, 100, 0).astype(np.int8)
    cells[40, 10:100] = 100
    cells[:20, 60] = -1
    grid = planning_grid(cells, 0.1, (0.0, 0.0), inflation_m=0.2, pad_m=pad_m)
    field = distances_from(grid, nearest_free_cell(grid, (1.0, 1.0)))
    targets = rng.integers(0, grid.shape[0] * grid.shape[1], size=200).tolist()
    targets += targets[:5] + [int(field.reachable()[0])]
    flat, sizes = field.path_cells(targets)
    paths = np.split(grid.xy_of(flat), np.cumsum(sizes)[:-1])
    assert (sizes == 0).any() and (sizes > 0).any()
    for cell, path in zip(targets, paths):
        chain = [cell] if np.isfinite(field.dist[cell]) else []
        while chain and field.pred[chain[-1]] >= 0:
            chain.append(int(field.pred[chain[-1]]))
        assert np.array_equal(path, grid.xy_of(np.array(chain[::-1], int)).reshape(-1, 2))
        assert np.array_equal(field.path_to(cell), path)


def _snap(field, xy, snap_m):
    """One point: the reachable cell nearest to it in the window clipped to the grid."""
    g = field.grid
    k = int(np.ceil(snap_m / g.resolution))
    r, c = g.cell_of(xy)
    h, w = g.shape
    rr, cc = np.mgrid[max(0, r - k):min(h, r + k + 1), max(0, c - k):min(w, c + k + 1)]
    flat = (rr * w + cc).ravel()
    flat = flat[np.isfinite(field.dist[flat])]
    if not len(flat):
        return None
    return int(flat[np.argmin(((g.xy_of(flat) - xy) ** 2).sum(-1))])


def test_snapping_many_points_equals_one_at_a_time():
    rng = np.random.default_rng(3)
    cells = np.where(rng.random((60, 90)) < 0.05, 100, 0).astype(np.int8)
    cells[30, :] = 100                                     # the north half unreachable
    grid = planning_grid(cells, 0.1, (0.0, 0.0), inflation_m=0.2)
    field = distances_from(grid, nearest_free_cell(grid, (1.0, 1.0)))
    # On cell centres and edges (ties), beyond the grid's edges, in the unreachable half.
    xys = np.vstack([rng.uniform(-2, 11, (300, 2)), rng.integers(-5, 95, (100, 2)) * 0.1,
                     rng.integers(-5, 95, (100, 2)) * 0.1 + 0.05])
    snapped = snap_cells(field, xys, 1.5)
    assert snapped == [_snap(field, xy, 1.5) for xy in xys]
    assert None in snapped and snap_cells(field, [], 1.5) == []


def test_stacked_polygons_repeat_their_last_vertex():
    polys = [np.array([[0.0, 0.0], [1.0, 0.0], [0.0, 1.0]]), np.array([[5.0, 5.0]]), [[2, 2], [3, 2], [3, 3], [2, 3]]]
    assert stack_polygons(polys).tolist() == [[[0, 0], [1, 0], [0, 1], [0, 1]], [[5, 5]] * 4,
                                              [[2, 2], [3, 2], [3, 3], [2, 3]]]


def test_thinning_nodes_equals_the_pairwise_greedy_pass():
    rng = np.random.default_rng(4)
    ids = rng.permutation(60)
    ids[:5] = 7                                            # equal ids keep their order
    xy = np.vstack([rng.uniform(0, 12, (50, 2)), np.round(rng.uniform(0, 6, (10, 2)))])   # some exactly 2 m apart
    kept = []
    for nid, p in sorted(zip(ids, xy), key=lambda t: -t[0]):
        if all(np.hypot(*(p - k[1])) >= 2.0 for k in kept):
            kept.append((int(nid), p))
            if len(kept) >= 24:
                break
    got = thin_nodes(ids, xy, 2.0, 24)
    assert [(n, p.tolist()) for n, p in got] == [(n, p.tolist()) for n, p in kept]
    assert thin_nodes(np.zeros(0, int), np.zeros((0, 2)), 2.0, 24) == []


def test_the_planner_plans_on_and_converts_only_the_latest_grid_and_map_as_they_were_sent():
    """The planner keeps the latest OCCUPANCY_GRID and SEMANTIC_MAP and makes
    the planning grid and the belief from them only when a decision reads
    them: what it then reads equals planning_grid and belief_from_msg of the
    last message of each, made on arrival."""
    from procs import channels
    from procs.planner.belief import belief_from_msg, belief_to_msg
    from procs.planner.process import Planner
    from procs.planner.truemap import Frame, true_belief, true_grid_msg
    from procs.runtime import Composition
    from sim.world import load_world

    world = load_world("paper_office")
    frame = Frame.of(world.start)
    grids, maps = [], []
    for k in range(3):
        g = true_grid_msg(world, frame)
        cells = np.asarray(g.cells, np.int8).reshape(g.height, g.width)
        cells[:, : 20 * (2 - k)] = -1                  # less unknown in each newer grid
        g.cells = cells.ravel().tolist()
        grids.append(g)
        b = true_belief(world, frame, utime=k)
        b.samples[0].weight = 0.5 + 0.1 * k
        maps.append(belief_to_msg(b))
    with Composition() as comp:
        planner = comp.add(Planner)
        probe = comp.bus("probe")
        for g, m in zip(grids, maps):
            probe.publish(channels.OCCUPANCY_GRID, g)
            probe.publish(channels.SEMANTIC_MAP, m)
            comp.drain()
        f = planner.follower
        last = grids[-1]
        cells = np.asarray(last.cells, np.int8).reshape(last.height, last.width)
        expected = planning_grid(cells, last.resolution, (last.origin_x, last.origin_y),
                                 inflation_m=f.params.inflation_m, plan_resolution=f.params.plan_resolution,
                                 pad_m=f.params.pad_m, unknown_cost=f.params.unknown_cost)
        grid = f.grid
        assert grid is f.grid                          # made once
        assert grid.resolution == expected.resolution and np.array_equal(grid.origin, expected.origin)
        assert np.array_equal(grid.blocked, expected.blocked) and np.array_equal(grid.unknown, expected.unknown)
        assert (grid.graph != expected.graph).nnz == 0
        sent = type(maps[-1]).decode(maps[-1].encode())
        assert f.belief is f.belief
        assert belief_to_msg(f.belief).encode() == belief_to_msg(belief_from_msg(sent)).encode()
        assert f.belief.samples[0].weight == 0.7


def test_episodes_share_one_language_model_that_understands_as_a_fresh_one(tmp_path):
    """The language model run_episode gives each episode's language process
    is loaded once per directory and files, and once used (its caches
    filled) understands and re-grounds as one just loaded does."""
    import shutil
    from procs.language.behaviors import context_from_semantic_map
    from procs.language.model import MODEL_DIR, LanguageModel
    from procs.planner.rollout import language_model
    from language_maps import office_wing, semantic_map

    shared = language_model()
    assert language_model(MODEL_DIR) is shared
    ctx = context_from_semantic_map(semantic_map([(1.0, office_wing())]))
    texts = ["go to the kitchen that is down the hall", "go to the lab", "go down the hallway to the kitchen"]
    for t in texts:
        shared.understand(t, ctx)
    fresh = LanguageModel.load()
    for t in texts:
        u, v = shared.understand(t, ctx), fresh.understand(t, ctx)
        assert (u.annotations, u.behaviours) == (v.annotations, v.behaviours)
    copy = tmp_path / "model"
    shutil.copytree(MODEL_DIR, copy)
    first = language_model(copy)
    assert first is not shared and language_model(copy) is first
    (copy / "model.json").write_text((copy / "model.json").read_text() + "\n")
    assert language_model(copy) is not first          # its files changed: loaded again


def _graph_from_coordinates(blocked, unknown, resolution, unknown_cost, proximity=None):
    """build_graph as it was: every direction's edges, then a CSR matrix from their coordinates."""
    from scipy.sparse import csr_matrix
    from procs.planner.gridplan import _NEIGHBOURS
    h, w = blocked.shape
    idx = np.arange(h * w).reshape(h, w)
    free = ~blocked
    step_cost = 1.0 + unknown_cost * unknown + (0.0 if proximity is None else proximity)
    rows, cols, vals = [], [], []
    for dr, dc in _NEIGHBOURS:
        src = (slice(max(0, -dr), h - max(0, dr)), slice(max(0, -dc), w - max(0, dc)))
        dst = (slice(max(0, dr), h - max(0, -dr)), slice(max(0, dc), w - max(0, -dc)))
        ok = free[src] & free[dst]
        length = resolution * (2 ** 0.5 if dr and dc else 1.0)
        rows.append(idx[src][ok])
        cols.append(idx[dst][ok])
        vals.append(length * 0.5 * (step_cost[src][ok] + step_cost[dst][ok]))
    return csr_matrix((np.concatenate(vals), (np.concatenate(rows), np.concatenate(cols))), shape=(h * w, h * w))


@pytest.mark.parametrize("shape", [(80, 120), (1, 7), (7, 1), (2, 2), (3, 2), (1, 1)])
def test_the_planning_graph_equals_the_one_built_from_coordinates(shape):
    from procs.planner.gridplan import build_graph
    rng = np.random.default_rng(5)
    for density in (0.0, 0.2, 1.0):
        blocked, unknown = rng.random(shape) < density, rng.random(shape) < 0.3
        for proximity in (None, rng.random(shape) * 2.0):
            got = build_graph(blocked, unknown, 0.1, 0.5, proximity)
            want = _graph_from_coordinates(blocked, unknown, 0.1, 0.5, proximity)
            assert got.shape == want.shape
            assert (got.indices.dtype, got.indptr.dtype) == (want.indices.dtype, want.indptr.dtype)
            for a, b in ((got.indptr, want.indptr), (got.indices, want.indices), (got.data, want.data)):
                assert np.array_equal(a, b)
