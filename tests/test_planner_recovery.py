"""Recovery: a chair that turned inside paper_office's 1.2 m bathroom door
(at x 0.9 to 2.1 on the wall y = 0, the hallway north of it) and that the
sweep check holds still backs out the way it came, never into a LIDAR
point, and gives up after a bounded number of tries."""
import numpy as np
import pytest

from procs.chairspec import load_chair_spec
from procs.planner.behaviour import behaviour_from_strings
from procs.planner.controller import ControlParams, ObstacleMemory, backout_command, sweep_clear, track
from procs.planner.follower import ARRIVED, FAILED, FOLLOWING, Follower, FollowerParams
from procs.planner.truemap import true_belief, true_grid_msg
from sim.world import load_world

P = ControlParams.from_chair_spec(load_chair_spec())
DT = 0.05
# A fan of forward and turning commands, from creeping to full speed.
FORWARD_AND_TURNS = [(v, w) for v in (0.0, 0.1, 0.3, 1.0) for w in (-1.0, -0.5, -0.2, 0.0, 0.2, 0.5, 1.0)
                     if (v, w) != (0.0, 0.0)]


@pytest.fixture(scope="module")
def world():
    return load_world("paper_office")


def _wall_points(world, near=(1.5, 0.0), radius=3.0, step=0.02):
    """(N, 2) points 2 cm apart on both faces and the ends of every wall
    within radius of near: what the LIDARs see of it."""
    half = 0.5 * world.wall_thickness
    out = []
    for a, b in world.wall_segments():
        d = (b - a) / np.linalg.norm(b - a)
        n = np.array([-d[1], d[0]])
        along = a + np.arange(0.0, np.linalg.norm(b - a) + 1e-9, step)[:, None] * d
        across = np.linspace(-half, half, 6)[:, None] * n
        out += [along + half * n, along - half * n, a + across, b + across]
    pts = np.concatenate(out)
    return pts[np.hypot(*(pts - near).T) < radius]


def _in_body(points, pose):
    c, s = np.cos(pose[2]), np.sin(pose[2])
    d = points - pose[:2]
    return np.column_stack([c * d[:, 0] + s * d[:, 1], -s * d[:, 0] + c * d[:, 1]])


def _touches(points, pose, margin=0.0):
    """A point inside the footprint at pose (grown by margin)."""
    b = _in_body(points, pose)
    return bool(((b[:, 0] > P.rear_m - margin) & (b[:, 0] < P.front_m + margin) &
                 (np.abs(b[:, 1]) < P.half_width_m + margin)).any())


def _step(pose, v, w):
    return pose + DT * np.array([v * np.cos(pose[2] + 0.5 * w * DT), v * np.sin(pose[2] + 0.5 * w * DT), w])


def _wedged_follower(world, pose, params=None):
    """known_map to the lab (east along the hallway) for a chair that came
    south through the bathroom door and turned on the spot to pose's heading."""
    f = Follower("known_map", params=params or FollowerParams(), control=P)
    f.memory = ObstacleMemory(cell_m=0.01)         # the test's points are 2 cm apart: keep every one
    g = true_grid_msg(world)
    f.set_grid(np.asarray(g.cells, np.int8).reshape(g.height, g.width), g.resolution, (g.origin_x, g.origin_y))
    f.set_belief(true_belief(world))
    for y in np.arange(1.8, pose[1], -0.05):       # the way it came
        f.set_pose(pose[0], y, -np.pi / 2)
    f.set_pose(*pose)
    f.command("c1", behaviour_from_strings(["navigate(type:lab)"]), 0.0)
    return f


def _run(f, walls, pose, seconds):
    """Drive the follower's commands (unicycle) with the walls' points as its
    LIDAR scan every tick; returns the commands and the poses after each."""
    t, commands, poses = 0.0, [], []
    while f.state == FOLLOWING and t < seconds:
        f.set_obstacles("LIDAR_FRONT", _in_body(walls, pose), t)
        if f.due(t):
            f.decide(t)
        v, w = f.control(t)
        pose = _step(pose, v, w)
        f.set_pose(*pose)
        commands.append((t, v, w))
        poses.append(pose)
        t += DT
    return np.array(commands), np.array(poses)


WEDGED = np.array([1.5, -0.35, np.radians(20.0)])   # centre in the door, turned 110 degrees to the left


def test_a_chair_turned_inside_the_door_backs_out_and_drives_on(world):
    walls = _wall_points(world)
    body = _in_body(walls, WEDGED)
    assert not _touches(walls, WEDGED)
    assert not any(sweep_clear(body, v, w, P) for v, w in FORWARD_AND_TURNS)
    f = _wedged_follower(world, WEDGED)
    f.set_obstacles("LIDAR_FRONT", body, 0.0)
    f.decide(0.0)
    cmd = track(WEDGED, f.path, f.obstacles, 0.0, P)
    assert (cmd.v, cmd.omega, cmd.blocked) == (0.0, 0.0, True)
    # What the follower backs out with is clear of the jambs, the rear included, and reverses.
    v, w = backout_command(WEDGED, f.trail, body, f.params.backup_speed, P)
    assert v < 0 and sweep_clear(body, v, w, P, margin_m=P.backout_margin_m)

    commands, poses = _run(f, walls, WEDGED.copy(), 40.0)
    assert not any(_touches(walls, q) for q in poses)
    first_move = int(np.flatnonzero((commands[:, 1] != 0) | (commands[:, 2] != 0))[0])
    assert commands[first_move, 1] < 0                      # it reversed first, after standing blocked_s
    assert f.params.blocked_s <= commands[first_move, 0] <= f.params.blocked_s + 2 * DT
    # Each back-out came after blocked_s held still: that time and their count are reported.
    assert 1 <= f.recoveries < f.params.max_recoveries
    assert f.stalled_s == pytest.approx(f.recoveries * f.params.blocked_s, abs=f.recoveries * 2 * DT)
    assert f.last.recoveries == f.recoveries and f.last.stalled_s == pytest.approx(f.stalled_s, abs=2 * DT)
    # Then it drove on, out of the door and along the hallway into the lab.
    assert f.state == ARRIVED and world.region_by_id("lab_1").contains(*poses[-1][:2]), poses[-1]


def _back_out_into_the_hallway(walls, pose, trail):
    """Follow backout_command for up to 20 s: every command reverses or
    turns, none touches, and the chair ends through the door, in the hallway."""
    t = 0.0
    while pose[1] < 0.6 and t < 20.0:
        cmd = backout_command(pose, trail, _in_body(walls, pose), 0.15, P)
        assert cmd is not None and cmd[0] <= 0
        pose = _step(pose, *cmd)
        assert not _touches(walls, pose)
        t += DT
    assert pose[1] >= 0.6


def test_backing_out_retraces_the_way_in_where_straight_back_is_blocked(world):
    """The chair came south through the door and turned 43 degrees left on
    the spot until the sweep stopped it: straight back would swing its rear
    into the east jamb; turning back first (the way it came) lets it reverse
    out into the hallway."""
    walls = _wall_points(world)
    pose = np.array([1.45, -0.25, np.radians(-47.0)])
    trail = np.column_stack([np.full(30, 1.45), np.linspace(1.8, -0.25, 30)])
    assert not _touches(walls, pose)
    assert not sweep_clear(_in_body(walls, pose), -0.15, 0.0, P, margin_m=P.backout_margin_m)
    first = backout_command(pose, trail, _in_body(walls, pose), 0.15, P)
    assert first[0] == 0.0 and first[1] < 0                 # turning back right, as it had turned left
    _back_out_into_the_hallway(walls, pose, trail)


def test_a_chair_within_the_body_margin_of_the_jambs_still_backs_out(world):
    """Turned 105 degrees left, the chair stands closer than body_margin_m
    to the jambs, where the controller's sweep clears nothing it could do
    and no straight reversing: the back-out checks the footprint grown by
    backout_margin_m only, and reverses out without touching."""
    walls = _wall_points(world)
    pose = np.array([1.5, -0.325, np.radians(15.0)])
    trail = np.column_stack([np.full(30, 1.5), np.linspace(1.8, -0.325, 30)])
    body = _in_body(walls, pose)
    assert not _touches(walls, pose)
    assert not any(sweep_clear(body, v, w, P) for v, w in FORWARD_AND_TURNS + [(-0.15, 0.0)])
    _back_out_into_the_hallway(walls, pose, trail)


def test_backing_out_never_reverses_into_what_is_behind_and_gives_up(world):
    """Someone stands 5 cm behind the wedged chair: it may creep back, never
    closer to them than backout_margin_m, and after max_recoveries tries
    the command fails, saying so."""
    walls = _wall_points(world)
    c, s = np.cos(WEDGED[2]), np.sin(WEDGED[2])
    behind_body = np.column_stack([np.full(15, P.rear_m - 0.05), np.linspace(-0.35, 0.35, 15)])
    person = WEDGED[:2] + behind_body @ np.array([[c, s], [-s, c]])
    scene = np.concatenate([walls, person])
    assert not sweep_clear(_in_body(scene, WEDGED), -0.15, 0.0, P, margin_m=P.backout_margin_m)
    f = _wedged_follower(world, WEDGED, FollowerParams(max_recoveries=3))
    commands, poses = _run(f, scene, WEDGED.copy(), 60.0)
    assert not any(_touches(walls, q) for q in poses)
    assert not any(_touches(person, q, P.backout_margin_m) for q in poses)
    assert f.state == FAILED and f.recoveries == 3 and "blocked" in f.message, f.message
    assert f.stalled_s >= 3 * f.params.blocked_s


def test_backing_out_towards_a_wall_slows_and_stops_short_of_it():
    """Straight back towards a wall 0.3 m behind the rear: full speed while
    its sweep is clear, then half and a quarter (a shorter sweep), then
    nothing, between backout_margin_m and a full sweep from the wall."""
    wall = np.column_stack([np.full(41, P.rear_m - 0.3), np.linspace(-1.0, 1.0, 41)])
    pose, speeds = np.zeros(3), []
    while (cmd := backout_command(pose, np.zeros((0, 2)), _in_body(wall, pose), 0.15, P)) is not None \
            and len(speeds) < 400:
        assert cmd[1] == 0.0
        speeds.append(cmd[0])
        pose = _step(pose, *cmd)
    gap = pose[0] + P.rear_m - wall[0, 0]
    assert speeds[0] == -0.15 and sorted(set(speeds)) == [-0.15, -0.075, -0.0375]
    assert P.backout_margin_m < gap < 0.15 * P.horizon_s + P.backout_margin_m, gap


def test_a_back_out_that_frees_the_chair_starts_the_count_again():
    """The bound is on back-outs in a row: one after the chair drove free_m
    since the last starts a new series."""
    f = Follower("known_map", params=FollowerParams(max_recoveries=1, free_m=1.0), control=P)
    wall = np.column_stack([np.full(21, P.front_m + 0.1), np.linspace(-0.5, 0.5, 21)])   # inside stop_gap_m

    def blocked_until_backed_out(x, t):
        """Stand at x facing the wall until a back-out starts and (nothing
        moves the chair here) runs out of time; the time after."""
        f.set_pose(x, 0.0, 0.0)
        f.path = np.array([[x, 0.0], [x + 3.0, 0.0]])
        n = f.recoveries
        while f.state == FOLLOWING and f.recoveries == n and t < 100.0:
            f.set_obstacles("LIDAR_FRONT", wall, t)
            f.control(t)
            t += DT
        while f.state == FOLLOWING and f.backup_until_s is not None and t < 100.0:
            f.control(t)
            t += DT
        return t

    f.set_pose(0.0, 0.0, 0.0)
    f.command("c1", behaviour_from_strings(["navigate(type:lab)"]), 0.0)
    t = blocked_until_backed_out(0.0, 0.0)
    assert f.state == FOLLOWING and f.recoveries == 1
    t = blocked_until_backed_out(1.2, t)                    # it drove on 1.2 m before this one
    assert f.state == FOLLOWING and f.recoveries == 2
    blocked_until_backed_out(1.2, t)                        # and none before this one
    assert f.state == FAILED and f.recoveries == 2 and "1 back-outs in a row" in f.message


def test_a_chair_pressed_against_what_the_lidars_do_not_see_backs_out(world):
    """A low box on the hallway's floor, below the LIDARs' plane, across the
    way to the lab: the chair drives into it, and odometry shows no motion
    for all it commands. It backs out after stuck_s, tries again, and after
    max_recoveries gives up: it never pushes longer than stuck_s (it pushed
    for the whole 600 s before)."""
    walls = _wall_points(world, near=(4.0, 1.2), radius=4.0)
    box = np.array([[4.3, 0.3], [4.7, 2.1]])                 # x0, y0 / x1, y1: invisible
    f = _wedged_follower(world, np.array([3.0, 1.2, 0.0]))
    pose, t, pushed, longest, reversed_ = np.array([3.0, 1.2, 0.0]), 0.0, 0, 0, False
    while f.state == FOLLOWING and t < 200.0:
        f.set_obstacles("LIDAR_FRONT", _in_body(walls, pose), t)
        if f.due(t):
            f.decide(t)
        v, w = f.control(t)
        reversed_ |= v < 0
        new = _step(pose, v, w)
        corners = new[:2] + _in_body(np.array([[P.front_m, P.half_width_m], [P.front_m, -P.half_width_m]]),
                                     np.array([0.0, 0.0, -new[2]]))
        hits = ((corners >= box[0]) & (corners <= box[1])).all(axis=1).any()
        if hits and (v or w):
            pushed += 1
            longest = max(longest, pushed)
        else:
            pose, pushed = new, 0
        f.set_pose(*pose)
        t += DT
    assert reversed_ and 0 < longest * DT <= f.params.stuck_s + 3 * DT, longest * DT
    assert f.state == FAILED and "back-outs in a row" in f.message, f.message
