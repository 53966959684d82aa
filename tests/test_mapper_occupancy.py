"""The occupancy grid from both LIDARs along a drive in paper_office, with
scans ray cast against the world's walls by the simulator's caster; its
wall direction, and the estimate's on synthetic floors."""
import numpy as np
import pytest

from mapper_drive import PAPER_OFFICE_ROUTE, paper_office, route_poses
from procs.chairspec import load_chair_spec
from procs.mapper.geometry import signed_distance
from procs.mapper.messages import grid_message
from procs.mapper.occupancy import (GridParams, OccupancyGrid, corridor_axis, corridor_walls, dominant_orientation,
                                    scan_endpoints)
from procs.mapper.topology import ObservedTopology
from sim.raycast2d import SegmentCaster, solid_outlines

MAX_RANGE = 30.0


def lidar_mounts():
    spec = load_chair_spec()["lidars"]
    return [(np.radians(-l["fov"] / 2), np.radians(l["step"]), int(round(l["fov"] / l["step"])) + 1,
             (l["x"], l["y"], np.radians(l["yaw"]))) for l in spec.values()]


def scans_at(caster, pose):
    """(ranges, rad0, radstep, mount) of each LIDAR at a chair pose, as planar_lidar_t has them."""
    x, y, yaw = pose
    out = []
    for rad0, step, n, mount in lidar_mounts():
        c, s = np.cos(yaw), np.sin(yaw)
        origin = (x + c * mount[0] - s * mount[1], y + s * mount[0] + c * mount[1])
        r = caster.cast(origin, yaw + mount[2] + rad0, step, n, MAX_RANGE)
        out.append((np.where(np.isinf(r), 0.0, r), rad0, step, mount))
    return out


@pytest.fixture(scope="module")
def mapped():
    world = paper_office()
    caster = SegmentCaster(solid_outlines(world, 0.3))
    poses = route_poses(PAPER_OFFICE_ROUTE[:3], 0.5)
    poses = [p for p in poses if p[0] <= 6.0]   # office, door, the hallway's first metres
    grid = OccupancyGrid(poses[0][:2], GridParams())
    for pose in poses:
        for ranges, rad0, step, mount in scans_at(caster, pose):
            origin, ang, rng_ = scan_endpoints(ranges, rad0, step, mount, pose, MAX_RANGE - 0.1)
            grid.integrate(origin, ang, rng_, hit_limit=MAX_RANGE - 0.1)
    return world, grid, poses


def logodds_at(grid, xy):
    row, col = grid.cell_of(np.asarray(xy, float))
    return grid.logodds[row, col], grid.known[row, col]


def test_walls_are_occupied_and_driven_space_is_free(mapped):
    world, grid, poses = mapped
    for xy in [(1.0, 5.0), (2.0, 2.4), (6.0, 1.2), (10.0, 1.0)]:    # office, door, hallway
        l, known = logodds_at(grid, xy)
        assert known and l < -1.0, (xy, l)
    walls = world.wall_segments()
    hits = 0
    for a, b in walls:
        mid = (a + b) / 2
        if np.hypot(*(mid - (2.0, 3.0))) < 8.0:   # walls near the office door, surely scanned
            l, known = logodds_at(grid, mid)
            hits += bool(known and l > 1.0)
    assert hits >= 4


def test_unseen_space_stays_unknown(mapped):
    _, grid, _ = mapped
    for xy in [(22.0, 5.0), (21.0, -4.0)]:    # the kitchen and the storage room, behind walls
        _, known = logodds_at(grid, xy)
        assert not known, xy


def test_frontiers_lie_on_the_edge_of_the_known_space(mapped):
    _, grid, _ = mapped
    fr = grid.frontiers()
    assert len(fr) >= 1
    for xy in fr:
        row, col = grid.cell_of(xy)
        win = grid.known[row - 8:row + 9, col - 8:col + 9]
        assert win.any() and not win.all(), xy
    # free space is marked 12 m out: the hallway beyond x = 18 is unexplored, a frontier
    assert any(f[0] > 15.0 and 0.0 < f[1] < 2.4 for f in fr), fr


def test_grid_message_is_cropped_and_encodes(mapped):
    _, grid, _ = mapped
    msg = grid_message(grid, 123)
    assert msg.width < grid.n and msg.height < grid.n and msg.size == msg.width * msg.height
    cells = np.asarray(msg.cells).reshape(msg.height, msg.width)
    assert cells.min() == -1 and cells.max() > 50 and (cells == 0).sum() + (cells < 20).sum() > 100
    # the cell holding the office's middle is free in the message's own frame
    col = int((1.0 - msg.origin_x) / msg.resolution)
    row = int((5.0 - msg.origin_y) / msg.resolution)
    assert 0 <= cells[row, col] < 30
    decoded = type(msg).decode(msg.encode())
    assert decoded.nfrontiers == msg.nfrontiers and decoded.size == msg.size


def wall_cells(angle_deg, seed, noise_m=0.03, clutter=0.3, res=0.1):
    """Cell corners (M, 2) of a rasterised floor of rooms off a hallway
    (20 m x 10 m) turned by angle_deg, its wall points jittered by noise_m,
    plus clutter (uniform points, that fraction of the wall points)."""
    rng = np.random.default_rng(seed)
    segs = [((0, y), (20, y)) for y in (0, 2.5, 5, 10)]
    segs += [((x, y0), (x, y1)) for x in range(0, 21, 4) for y0, y1 in ((0, 2.5), (5, 10))]
    pts = np.concatenate([np.asarray(a, float) + (np.asarray(b, float) - a) * rng.uniform(0, 1, (400, 1))
                          for a, b in segs])
    th = np.radians(angle_deg)
    pts = pts @ np.array([[np.cos(th), np.sin(th)], [-np.sin(th), np.cos(th)]]) + rng.normal(0, noise_m, pts.shape)
    pts = np.concatenate([pts, rng.uniform(pts.min(0), pts.max(0), (int(clutter * len(pts)), 2))])
    return np.unique(np.floor(pts / res), axis=0) * res


def mod90_deg(a_rad, b_deg):
    d = (np.degrees(a_rad) - b_deg) % 90.0
    return min(d, 90.0 - d)


@pytest.mark.parametrize("angle_deg", [0.0, 17.0, 30.0, 45.0, 89.6])
def test_dominant_orientation_finds_the_walls_direction(angle_deg):
    for seed in range(3):
        angle, confidence = dominant_orientation(wall_cells(angle_deg, seed), bin_m=0.1)
        assert 0.0 <= angle < np.pi / 2
        assert mod90_deg(angle, angle_deg) < 0.3, (seed, np.degrees(angle))
        assert confidence > 1.7, (seed, confidence)


def test_dominant_orientation_has_no_confidence_without_walls():
    rng = np.random.default_rng(0)
    for pts in (rng.uniform(0, 20, (3000, 2)),                                   # clutter
                np.c_[np.cos(t := rng.uniform(0, 2 * np.pi, 3000)), np.sin(t)] * 6.0):   # a round room
        assert dominant_orientation(pts, bin_m=0.1)[1] < GridParams().orientation_min_confidence


def grid_in_frame(world, caster, poses, frame_deg):
    """The grid of scans ray cast at world poses, integrated at those poses
    in a frame turned by frame_deg (the odometry frame of a chair that
    started at that heading): the walls lie at -frame_deg in it."""
    th = np.radians(-frame_deg)
    c, s = np.cos(th), np.sin(th)
    grid = OccupancyGrid((0.0, 0.0), GridParams())
    answers = []
    for x, y, yaw in poses:
        local = (c * x - s * y, s * x + c * y, yaw + th)
        for ranges, rad0, step, mount in scans_at(caster, (x, y, yaw)):
            origin, ang, rng_ = scan_endpoints(ranges, rad0, step, mount, local, MAX_RANGE - 0.1)
            grid.integrate(origin, ang, rng_, hit_limit=MAX_RANGE - 0.1)
            answers.append(grid.wall_orientation())
    return grid, answers


@pytest.mark.parametrize("frame_deg", [0.0, 17.0, 30.0])
def test_the_grid_knows_the_wall_direction_of_its_frame(frame_deg):
    world = paper_office()
    caster = SegmentCaster(solid_outlines(world, 0.3))
    poses = [p for p in route_poses(PAPER_OFFICE_ROUTE[:3], 0.5) if p[0] <= 6.0]
    _, answers = grid_in_frame(world, caster, poses, frame_deg)
    assert answers[0] is None                   # one scan's walls are too few to trust
    known = [a for a in answers if a is not None]
    assert len(known) >= len(answers) // 2, answers
    assert all(mod90_deg(a, -frame_deg) < 0.5 for a in known), [np.degrees(a) for a in known]


@pytest.mark.parametrize("frame_deg", [0.0, 30.0])
def test_a_region_of_diagonal_nodes_follows_the_walls_the_grid_saw(frame_deg):
    """The chair crosses the office diagonally to its door: the smallest box of
    its nodes lies along the diagonal, 45 degrees off the walls; once the
    grid knows the wall direction the region's box follows the walls."""
    world = paper_office()
    caster = SegmentCaster(solid_outlines(world, 0.3))
    poses = route_poses([(0.8, 6.2), (3.0, 4.0), (2.0, 2.6)], 0.25)
    grid, _ = grid_in_frame(world, caster, poses, frame_deg)
    th = np.radians(-frame_deg)
    rot = np.array([[np.cos(th), -np.sin(th)], [np.sin(th), np.cos(th)]])
    topo = ObservedTopology()
    for x, y, yaw in route_poses([(0.8, 6.2), (3.0, 4.0)], 0.25):
        if topo.wants_node(x, y, yaw, "office", False):
            topo.add_node(*(rot @ (x, y)), yaw + th, "office", False, {})
    (office,) = topo.regions.values()
    assert mod90_deg(office.angle, 45.0 - frame_deg) < 5.0          # along the diagonal
    axis = grid.wall_orientation()
    assert axis is not None and mod90_deg(axis, -frame_deg) < 0.5
    topo.set_wall_axis(axis)
    assert mod90_deg(office.angle, -frame_deg) < 0.5
    nodes = np.array(topo.node_xy)
    assert (signed_distance(nodes, office.center, office.angle, office.half) <= -0.74).all()
    # a node joining later keeps the walls' direction
    topo.add_node(*(rot @ (2.0, 2.9)), th - np.pi / 2, "office", False, {})
    assert mod90_deg(office.angle, -frame_deg) < 0.5


def test_a_free_run_goes_down_the_hallway_past_its_doors_and_stops_at_walls(mapped):
    """The chair drove out of the office and 4 m along the hallway, to x = 6:
    the LIDAR marks free space up to 12 m along its beams, so from x = 2 the
    hallway is free east to about x = 18, past the doors on both sides; west,
    the end wall 2 m away; north, between two doors, the hallway's wall."""
    _, grid, _ = mapped
    east = grid.free_run((2.0, 1.2), 0.0, 30.0)
    assert 14.0 <= east <= 16.1, east
    west = grid.free_run((2.0, 1.2), np.pi, 30.0)
    assert 1.5 <= west <= 2.1, west
    assert grid.free_run((3.2, 1.2), np.pi / 2, 30.0) < 1.3


def test_a_corridor_s_walls_across_are_where_the_lidar_saw_them(mapped):
    """Between doors, the hallway's two walls (y = 0 and 2.4, less the LIDAR's
    wall thickness); at x = 2, between the office's and the bathroom's doors,
    no wall within 3 m either way."""
    _, grid, _ = mapped
    north, south = corridor_walls(grid, (3.2, 1.2), 0.0)
    assert north == pytest.approx((3.2, 2.35), abs=0.12) and south == pytest.approx((3.2, 0.05), abs=0.12)
    assert np.isnan(corridor_walls(grid, (2.0, 1.2), 0.0)).all()


def test_a_corridor_runs_the_way_across_which_both_its_walls_are_seen(mapped):
    """Between doors the hallway runs along x, whichever of the two axes the
    box proposes. Between the office's door and the bathroom's across from
    it no wall is seen across at the chair, and the office and the bathroom
    either side look like corridors across (walls within 3 m both ways): the
    points along each axis tell, the hallway's two walls being the same
    lines 1 to 2 m either way and the rooms' not (the square box of a first
    node there once sent the hallway through both rooms; then the box stayed
    square until the chair had passed both doors). In the office's doorway,
    whose jambs are walls on both sides of the way through it, it cannot be
    told."""
    _, grid, _ = mapped
    for xy in ((3.2, 1.2), (2.0, 1.2), (1.9, 0.9), (2.0, 1.6)):
        for proposed in (0.0, np.pi / 2):
            angle, walls = corridor_axis(grid, xy, proposed)
            assert abs(np.sin(angle)) < 1e-9, (xy, proposed)
            assert sorted(walls[:, 1]) == pytest.approx([0.05, 2.35], abs=0.12)
    assert corridor_axis(grid, (2.0, 2.45), 0.0) is None
    assert corridor_axis(grid, (2.0, 2.45), np.pi / 2) is None


def test_a_free_run_stops_where_the_space_opens_on_both_sides():
    """A 2.4 m corridor (walls at y = 0 and 2.4) opening into a 10 m hall at x = 10:
    the run along it ends at the hall, doors 1.2 m wide on both sides do not end it."""
    g = OccupancyGrid((10.0, 1.2), GridParams(size_m=40.0))
    ij = lambda x, y: g.cell_of(np.array([x, y], float))
    for x in np.arange(-5.0, 20.0, 0.05):
        for y in np.arange(-6.0, 8.0, 0.05):
            r, c = ij(x, y)
            in_corridor = 0.0 < y < 2.4 or (4.0 < x < 5.2)          # a door each side at x 4..5.2
            g.known[r, c] = True
            g.logodds[r, c] = -2.0 if (in_corridor and x > -1.0) or x > 10.0 else 2.0
    run = g.free_run((0.0, 1.2), 0.0, 30.0)
    assert 9.5 <= run <= 10.5, run
