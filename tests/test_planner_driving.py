"""Driving: the inflated planning grid, global paths, the local controller,
and the follower's step logic on the true paper_office plan."""
import numpy as np
import pytest

from procs.chairspec import load_chair_spec
from procs.planner.behaviour import behaviour_from_strings
from procs.planner.controller import ControlParams, ObstacleMemory, lidar_points, obstacle_clearance, sweep_clear, track
from procs.planner.follower import ARRIVED, FAILED, FOLLOWING, Follower, FollowerParams
from procs.planner.geometry import path_length
from procs.planner.gridplan import distances_from, nearest_free_cell, planning_grid
from procs.planner.truemap import Frame, true_belief, true_grid_msg
from sim.world import load_world, shortest_path_length


@pytest.fixture(scope="module")
def world():
    return load_world("paper_office")


def _segment_distance(points, walls):
    """(N,) distance from each point to the nearest wall segment (M, 2, 2)."""
    a, b = walls[:, 0][None], walls[:, 1][None]
    p = points[:, None]
    d = b - a
    t = np.clip(((p - a) * d).sum(-1) / np.maximum((d * d).sum(-1), 1e-12), 0, 1)
    return np.linalg.norm(p - (a + t[..., None] * d), axis=-1).min(1)


def _footprint(pose, spec):
    """Points on the chair's footprint outline at pose."""
    base = spec["base"]
    cx, hl, hw = base["footprint_center_x"], 0.5 * base["length"], 0.5 * base["width"]
    u = np.linspace(-1, 1, 9)
    local = np.concatenate([np.stack([cx + hl * u, np.full(9, hw)], 1), np.stack([cx + hl * u, np.full(9, -hw)], 1),
                            np.stack([np.full(9, cx + hl), hw * u], 1), np.stack([np.full(9, cx - hl), hw * u], 1)])
    c, s = np.cos(pose[2]), np.sin(pose[2])
    return pose[:2] + local @ np.array([[c, s], [-s, c]])


def _grid(world, frame=Frame()):
    g = true_grid_msg(world, frame)
    cells = np.asarray(g.cells, np.int8).reshape(g.height, g.width)
    return cells, g.resolution, (g.origin_x, g.origin_y)


def test_inflation_keeps_the_chair_off_walls_and_unknown_is_passable():
    cells = np.zeros((60, 60), np.int8)
    cells[:, 30] = 100                    # a wall at x = 3.0 .. 3.1
    cells[25:35, 30] = -1                 # ... with an unknown gap of 1.0 m
    g = planning_grid(cells, 0.1, (0, 0), inflation_m=0.38, pad_m=0.0)
    r = 10
    assert g.blocked[r, 27] and g.blocked[r, 33] and not g.blocked[r, 26] and not g.blocked[r, 34]
    field = distances_from(g, nearest_free_cell(g, (1.0, 1.0)))
    goal = int(np.ravel_multi_index(g.cell_of((5.0, 1.0)), g.shape))
    path = field.path_to(goal)
    assert len(path) and np.all(np.abs(path[:, 0] - 3.05)[np.abs(path[:, 1] - 3.0) > 0.6] > 0.38)
    assert np.any(np.abs(path[:, 1] - 3.0) < 0.5)        # it went through the (unknown) gap
    cells[25:35, 30] = 100
    closed = planning_grid(cells, 0.1, (0, 0), inflation_m=0.38)
    field = distances_from(closed, nearest_free_cell(closed, (1.0, 1.0)))
    assert not np.isfinite(field.dist[goal])


def test_global_path_is_near_shortest_and_clear_of_walls(world):
    cells, res, origin = _grid(world)
    g = planning_grid(cells, res, origin, inflation_m=0.38)
    field = distances_from(g, nearest_free_cell(g, world.start[:2]))
    k = world.region_by_id("kitchen_1")
    goal = g.cells_in_polygon(k.polygon, 0.6)
    cell = goal[np.argmin(field.dist[goal])]
    path = field.path_to(cell)
    shortest = shortest_path_length(world, world.start[:2], {"point": g.xy_of(cell).tolist()}, radius=0.1)
    assert path_length(path) < 1.12 * shortest
    assert _segment_distance(path, world.wall_segments()).min() > 0.38


def test_lidar_points_and_clearance_in_the_body_frame():
    spec = load_chair_spec()
    p = ControlParams.from_chair_spec(spec)
    ranges = np.full(11, 5.0)
    ranges[5] = 1.5                       # straight ahead of a front scanner at x=0.55
    ranges[0] = -1                        # no return
    pts = lidar_points(ranges, -np.pi / 2, np.pi / 10, (0.55, 0.0, 0.0))
    assert len(pts) == 10
    assert obstacle_clearance(pts, p, p.body_margin_m) == pytest.approx(0.55 + 1.5 - p.front_m)
    path = np.array([[0.0, 0.0], [10.0, 0.0]])
    free = track((0, 0, 0), path, np.zeros((0, 2)), 1.0, p)
    near = track((0, 0, 0), path, pts, 1.0, p)
    close = track((0, 0, 0), path, np.array([[p.front_m + 0.1, 0.0]]), 1.0, p)
    assert free.v > near.v > 0 and close.v == 0 and close.blocked
    side = track((0, 0, 0), path, np.array([[1.5, 2.0]]), 1.0, p)   # beside the corridor: ignored
    assert side.v == pytest.approx(free.v)
    # A door jamb in the side margin, just outside the footprint: the chair
    # creeps past it instead of stopping in the doorway.
    jamb = np.array([[p.front_m + 0.1, p.half_width_m + 0.05]])
    creep = track((0, 0, 0), path, jamb, 1.0, p)
    assert not creep.blocked and 0 < creep.v <= p.creep_speed + 1e-9
    turn = track((0, 0, 0), np.array([[0.0, 0.0], [-5.0, 0.0]]), np.zeros((0, 2)), 0.0, p)
    assert turn.v == 0 and abs(turn.omega) == pytest.approx(p.max_yaw_rate)


def test_obstacle_memory_keeps_a_jamb_the_scanners_no_longer_see():
    """A jamb seen ahead at 1 m is beside the chair's middle after it drives
    1 m on (blind to both scanners): remembered, it still stops a turn
    towards it, also after the chair has stood there for a while; forgotten
    once the chair has moved keep_m, or after keep_s; moved with the
    chair's pose."""
    p = ControlParams.from_chair_spec(load_chair_spec())
    mem = ObstacleMemory(keep_m=3.0, keep_s=30.0)
    jamb = np.array([[1.0, p.half_width_m + 0.08]])       # body frame at the start pose
    mem.add(jamb, (0.0, 0.0, 0.0), 0.0)
    mem.add(np.zeros((0, 2)), (1.0, 0.0, 0.0), 1.0)          # 1 m on: the scan no longer holds it
    beside = mem.body_points((1.0, 0.0, 0.0))
    assert np.allclose(beside, [[0.0, p.half_width_m + 0.08]], atol=mem.cell_m)
    assert sweep_clear(np.zeros((0, 2)), 0.0, 1.0, p) and not sweep_clear(beside, 0.0, 1.0, p)
    for t in np.arange(1.5, 20.0, 0.5):                      # standing by it: still there
        mem.add(np.zeros((0, 2)), (1.0, 0.0, 0.0), t)
    assert len(mem.body_points((1.0, 0.0, 0.0))) == 1
    mem.add(np.zeros((0, 2)), (1.0, 0.0, 0.0), 31.0)         # keep_s after it was seen
    assert len(mem.xy) == 0
    mem.add(jamb, (0.0, 0.0, 0.0), 32.0)
    for k in range(1, 5):                                    # driving on and back, 1.5 m each way
        mem.add(np.zeros((0, 2)), (1.5 * (k % 2), 0.0, 0.0), 32.0 + k)
    assert len(mem.xy) == 0                                  # 3 m of travel: forgotten near where it was
    mem.add(np.repeat(jamb, 50, axis=0) + np.linspace(0, 0.01, 50)[:, None], (0.0, 0.0, 0.0), 40.0)
    assert len(mem.xy) == 1                                  # one point per lattice cell


def test_obstacle_memory_keeps_the_newest_point_of_each_cell_as_a_2d_unique_would():
    """The memory's one-key-per-cell unique against np.unique over the (x, y)
    cell pairs it replaced: the same points, in the same order, with
    negative cells (odometry is centred on the start) and repeated scans."""
    rng = np.random.default_rng(3)
    mem = ObstacleMemory(keep_m=100.0, radius_m=2.0, cell_m=0.05)   # forgets only by distance here
    ref = np.zeros((0, 2))
    for k in range(6):
        pose = (-0.3 * k, 0.2 * k, 0.4 * k)
        scan = rng.uniform(-1.5, 1.5, (400, 2))
        mem.add(scan, pose, float(k))
        c, s = np.cos(pose[2]), np.sin(pose[2])
        world = np.column_stack([pose[0] + c * scan[:, 0] - s * scan[:, 1], pose[1] + s * scan[:, 0] + c * scan[:, 1]])
        xy = np.concatenate([world[np.hypot(*scan.T) < 2.0], ref])
        xy = xy[np.hypot(xy[:, 0] - pose[0], xy[:, 1] - pose[1]) < 2.0]
        _, first = np.unique(np.floor(xy / 0.05).astype(np.int64), axis=0, return_index=True)
        ref = xy[first]
        assert np.array_equal(mem.xy, ref)
    assert len(ref) > 1000


def _drive(follower, pose, seconds, dt=0.05):
    """Integrate the unicycle the follower commands; returns the poses."""
    poses = [pose.copy()]
    t = 0.0
    while follower.state == FOLLOWING and t < seconds:
        if follower.due(t):
            follower.decide(t)
        v, w = follower.control(t)
        pose = pose + dt * np.array([v * np.cos(pose[2] + 0.5 * w * dt), v * np.sin(pose[2] + 0.5 * w * dt), w])
        follower.set_pose(*pose)
        poses.append(pose.copy())
        t += dt
    return np.array(poses), t


def test_known_map_drives_the_shortest_path_into_the_kitchen_without_touching_walls(world):
    # In the odometry frame `local` (origin at the start pose, facing -90 deg in the world).
    spec = load_chair_spec()
    frame = Frame.of(world.start)
    f = Follower("known_map", control=ControlParams.from_chair_spec(spec))
    f.set_grid(*_grid(world, frame))
    f.set_belief(true_belief(world, frame))
    f.set_pose(0.0, 0.0, 0.0)
    f.command("c1", behaviour_from_strings(["navigate(type:kitchen)"]), 0.0)
    local, t = _drive(f, np.zeros(3), 120.0)
    poses = np.column_stack([frame.to_world(local[:, :2]), local[:, 2] + frame.yaw])
    assert f.state == ARRIVED
    assert world.region_by_id("kitchen_1").contains(*poses[-1][:2])
    shortest = shortest_path_length(world, world.start[:2], "kitchen_1")
    assert f.distance_m < 1.15 * shortest           # it ends 1.4 m inside, the shortest path at the door
    # each action is executed (step_m of it) before the next decision, not cut short by a timer
    assert f.decisions <= f.distance_m / f.params.step_m + 3, (f.decisions, f.distance_m)
    walls = world.wall_segments()
    clear = min(_segment_distance(_footprint(p, spec), walls).min() for p in poses[::2])
    assert clear > 0.5 * world.wall_thickness


def test_multi_step_behaviour_runs_in_order_and_a_new_command_replaces_it(world):
    f = Follower("known_map", params=FollowerParams())
    f.set_grid(*_grid(world))
    f.set_belief(true_belief(world))
    pose = np.asarray(world.start, float)
    f.set_pose(*pose)
    steps = ["navigate(type:hallway)", "turn(left)", "navigate(type:lab)"]
    f.command("c1", behaviour_from_strings(steps), 0.0)
    seen_steps = []
    t = 0.0
    while f.state == FOLLOWING and t < 120:
        if f.due(t):
            f.decide(t)
        seen_steps.append(f.step)
        v, w = f.control(t)
        pose = pose + 0.05 * np.array([v * np.cos(pose[2]), v * np.sin(pose[2]), w])
        f.set_pose(*pose)
        t += 0.05
    assert f.state == ARRIVED and world.region_by_id("lab_1").contains(*pose[:2])
    assert sorted(set(seen_steps)) == [0, 1, 2, 3] and seen_steps == sorted(seen_steps)   # 3: the final stop
    f.command("c2", behaviour_from_strings(["navigate(type:kitchen)"]), t)
    assert f.state == FOLLOWING and f.step == 0 and f.command_id == "c2" and f.distance_m == 0


def test_an_end_the_chair_was_blocked_short_of_is_left_out_for_a_while():
    from procs.planner.actions import Action
    f = Follower("known_map", params=FollowerParams(avoid_blocked_s=30.0, avoid_blocked_m=0.5))
    def act(kind, end):
        return Action(kind, kind, np.asarray(end, float), np.zeros((1, 2)), 1.0, 0.0, 0.0)
    actions = [act("stop", [0, 0]), act("region", [2.0, 1.0]), act("frontier", [2.3, 1.2]), act("node", [5, 5])]
    f.blocked_ends = [(np.array([2.0, 1.0]), 30.0)]
    assert [a.end[0] for a in f._reachable(actions, 10.0)] == [0, 5]       # stop is always there
    assert len(f._reachable(actions, 31.0)) == 4 and f.blocked_ends == []


def test_a_behaviour_that_starts_with_a_turn_turns_and_goes_on_and_a_blocked_turn_is_given_up(world):
    f = Follower("known_map", params=FollowerParams())
    f.set_grid(*_grid(world))
    f.set_belief(true_belief(world))
    f.set_pose(*world.start)
    f.command("c1", behaviour_from_strings(["turn(left)", "navigate(type:lab)"]), 0.0)
    poses, t = _drive(f, np.asarray(world.start, float), 120.0)
    turned = np.flatnonzero(np.abs(np.angle(np.exp(1j * (poses[:, 2] - world.start[2] - np.pi / 2)))) < 0.1)
    assert len(turned) and np.hypot(*(poses[turned[0], :2] - world.start[:2])) < 0.05   # in place, first
    assert f.state == ARRIVED and world.region_by_id("lab_1").contains(*poses[-1][:2])
    # A wall beside the chair's front corner: turning left would sweep it into the wall.
    f.command("c2", behaviour_from_strings(["turn(left)", "stop"]), 0.0)
    f.set_obstacles("front", np.array([[0.62, 0.40], [0.58, 0.44], [0.54, 0.48]]), 0.0)
    t, moved = 0.0, False
    while f.state == FOLLOWING and t < 10.0:
        moved |= f.control(t)[1] != 0.0
        t += 0.05
    assert f.state == ARRIVED and not moved and t <= FollowerParams().blocked_s + 0.2


def test_exploring_never_takes_stop_for_want_of_a_frontier():
    """no_language with no sample holding the target: frontiers first, then
    nodes, then places; with nothing that moves the chair it fails, naming
    the target, rather than "arriving"."""
    from procs.planner.actions import Action
    from procs.planner.belief import Belief, Sample
    from procs.planner.follower import _explore

    def act(kind, length):
        return Action(kind, kind, np.zeros(2), np.zeros((1, 2)), length, 0.0, 0.0)
    stop = act("stop", 0.0)
    assert _explore([stop, act("node", 1.0), act("frontier", 4.0), act("frontier", 3.0)])[0] == 3
    assert _explore([stop, act("place", 1.0), act("node", 2.0)])[0] == 2
    assert _explore([stop, act("region", 5.0), act("place", 2.0)])[0] == 2
    assert _explore([stop]) is None

    # A closed 1.6 m box, all of it seen: no frontier, node, place or region.
    cells = np.full((26, 26), 100, np.int8)
    cells[5:21, 5:21] = 0
    f = Follower("no_language", policy=object())
    f.set_grid(cells, 0.1, (-1.3, -1.3))
    f.set_belief(Belief([Sample(1.0, {})]))
    f.set_pose(0.0, 0.0, 0.0)
    f.command("c1", behaviour_from_strings(["navigate(type:auditorium)"]), 0.0)
    assert f.decide(1.0) is None
    assert f.state == FAILED and "type:auditorium" in f.message

    # The box opened east onto unknown space: its one frontier is where the
    # chair was just blocked. With nothing else left, that end is tried again.
    cells[5:21, 21:] = -1
    f.set_grid(cells, 0.1, (-1.3, -1.3), frontiers=[(1.4, 0.0)])
    f.command("c2", behaviour_from_strings(["navigate(type:auditorium)"]), 2.0)
    f.blocked_ends = [(np.array([1.4, 0.0]), 60.0)]
    record = f.decide(3.0)
    assert f.state == FOLLOWING and record.actions[record.chosen].kind == "frontier"


def test_an_end_an_earlier_action_reached_is_not_chosen_again_so_a_policy_cannot_swing_between_two(world):
    """A memoryless policy that, in the office, prefers the hallway's action
    and, in the hallway, the office's would swing between their two ends for
    ever (po-01 seed 1 did so for 250 s). Each end is reached once; then the
    policy's third choice, the lab, is driven to. (A region's action ends
    where the chair would enter it, so the hallway's end moves with the chair.)"""
    from procs.planner.policy import BeliefPolicy, Decision
    from procs.planner.truemap import region_ids
    ids = region_ids(world)
    office, hall, lab = ids["office_1"], ids["hall_1"], ids["lab_1"]

    class Swinging(BeliefPolicy):
        def decide(self, actions, belief, step, behaviour, chair_xy):
            here = next(r for r in world.regions if r.contains(*chair_xy)).id
            swing = {office: 0.0 if here != "office_1" else 1.0, hall: 0.0 if here != "hall_1" else 1.0,
                     lab: 0.5}
            costs = np.array([2.0 if a.kind == "stop" else swing.get(a.region_id, 1.0) + a.length / 100
                              for a in actions])
            return Decision(int(np.argmin(costs)), costs, np.zeros((len(actions), 0)))

    f = Follower("language", Swinging(), params=FollowerParams())
    f.set_grid(*_grid(world))
    f.set_belief(true_belief(world))
    f.set_pose(*world.start)
    f.command("c1", behaviour_from_strings(["navigate(type:kitchen)"]), 0.0)
    chosen = []
    f.on_decision = lambda fol, rec: chosen.append(rec.actions[rec.chosen].region_id)
    _drive(f, np.asarray(world.start, float), 60.0)
    reached = [next(r.id for r in world.regions if r.contains(*xy)) for xy in f.reached_ends]
    assert sorted(reached[:2]) == ["hall_1", "office_1"] and "lab_1" in reached, reached
    # right after the two were reached, the lab; each of them chosen once before, or twice where
    # the first drive was cut at step_m
    assert chosen[:chosen.index(lab)].count(hall) <= 2 and chosen[:chosen.index(lab)].count(office) <= 2


def test_the_policy_stops_only_inside_an_observed_region_of_the_target(world):
    """A policy that always prefers stop, with the chair in the start office
    inside a hypothesized kitchen in most of the belief: a hypothesis is
    only where to look (the observer reports an office there), so the chair
    drives on. In the true kitchen, which every sample has observed, it stops."""
    import dataclasses

    from procs.planner.belief import Belief, box, make_region
    from procs.planner.follower import arrival_belief
    from procs.planner.policy import BeliefPolicy, Decision
    from procs.planner.truemap import region_ids

    class StopAlways(BeliefPolicy):
        def decide(self, actions, belief, step, behaviour, chair_xy):
            costs = np.array([0.0 if a.kind == "stop" else 1.0 + a.length / 100 for a in actions])
            return Decision(int(np.argmin(costs)), costs, np.zeros((len(actions), 0)))

    x, y = world.start[:2]
    observed = true_belief(world).samples[0]
    hypothesis = make_region(900000, "kitchen", box(x - 1, y - 1, x + 1, y + 1), observed=False)
    # placed ("the kitchen next to the hallway", the hallway seen), so the policy is asked
    hall = region_ids(world)["hall_1"]
    with_hyp = dataclasses.replace(observed, weight=0.7, regions={**observed.regions, 900000: hypothesis},
                                   edges=[*observed.edges, (900000, hall, "next_to")])
    belief = Belief([with_hyp, dataclasses.replace(observed, weight=0.3)])
    kitchen = next(r for r in world.regions if r.type == "kitchen")
    kitchen_xy = kitchen.centroid
    step = behaviour_from_strings(["navigate(type:kitchen)"]).steps[0]
    assert arrival_belief(belief, step.target, np.array([x, y])) == 0.0
    assert arrival_belief(belief, step.target, np.asarray(kitchen_xy)) == pytest.approx(1.0)

    f = Follower("language", StopAlways(), params=FollowerParams())
    f.set_grid(*_grid(world))
    f.set_belief(belief)
    f.set_pose(*world.start)
    f.command("c1", behaviour_from_strings(["navigate(type:kitchen)"]), 0.0)
    record = f.decide(1.0)
    assert f.state == FOLLOWING and record.actions[record.chosen].kind != "stop"
    assert record.costs[0] == 0.0          # the policy's own costs are what PLANNER_STATUS reports
    f.set_pose(kitchen_xy[0], kitchen_xy[1], 0.0)
    f.command("c2", behaviour_from_strings(["navigate(type:kitchen)"]), 2.0)
    f.decide(3.0)
    assert f.state == ARRIVED


def test_language_explores_until_a_relation_places_the_target_against_a_seen_region(world):
    """"Go to the kitchen" with no kitchen seen: the hypotheses are drawn
    anywhere around the chair, so the policy is not asked; the chair explores
    (the nearest frontier, as no_language does). When the hypothesis is
    related ("down") to the hallway the chair has seen, the policy chooses;
    a relation to a hypothesized hallway does not place it."""
    import dataclasses

    from procs.planner.belief import Belief, box, make_region
    from procs.planner.features import grounded_share, placed
    from procs.planner.policy import BeliefPolicy, Decision
    from procs.planner.truemap import region_ids

    class TowardHypothesis(BeliefPolicy):
        def decide(self, actions, belief, step, behaviour, chair_xy):
            costs = np.array([0.0 if a.region_id == 900000 else 1.0 + a.length / 100 for a in actions])
            return Decision(int(np.argmin(costs)), costs, np.zeros((len(actions), 0)))

    hall = region_ids(world)["hall_1"]
    observed = true_belief(world).samples[0]
    seen = {rid: r for rid, r in observed.regions.items() if r.type != "kitchen"}
    x, y = world.start[:2]
    kitchen = make_region(900000, "kitchen", box(x - 6, y - 2, x - 4, y + 2), observed=False)
    alone = dataclasses.replace(observed, regions={**seen, 900000: kitchen}, edges=[])
    related = dataclasses.replace(alone, edges=[(900000, hall, "down")])
    hall_hyp = make_region(900001, "hallway", box(x - 9, y - 1, x - 7, y + 1), observed=False)
    to_hypothesis = dataclasses.replace(alone, regions={**alone.regions, 900001: hall_hyp},
                                        edges=[(900000, 900001, "down")])
    step = behaviour_from_strings(["navigate(type:kitchen)"]).steps[0]
    share = {name: grounded_share(Belief([s]), step.target, np.array([x, y]), placed)
             for name, s in (("alone", alone), ("related", related), ("to_hypothesis", to_hypothesis))}
    assert share == {"alone": 0.0, "related": 1.0, "to_hypothesis": 0.0}

    frontiers = [(x + 1.5, y - 1.0), (x - 3.0, y + 3.0)]
    chosen = {}
    for name, sample in (("alone", alone), ("related", related)):
        f = Follower("language", TowardHypothesis(), params=FollowerParams())
        f.set_grid(*_grid(world), frontiers=frontiers)
        f.set_belief(Belief([sample]))
        f.set_pose(*world.start)
        f.command("c1", behaviour_from_strings(["navigate(type:kitchen)"]), 0.0)
        record = f.decide(1.0)
        chosen[name] = record.actions[record.chosen]
    assert chosen["alone"].kind == "frontier" and np.allclose(chosen["alone"].end, frontiers[0], atol=0.3)
    assert chosen["related"].region_id == 900000
