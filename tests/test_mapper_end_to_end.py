"""End to end, composed: the simulator at kinematic fidelity (LIDAR ray casts,
tag detections from geometry with noise and misses), the real observer in
detections mode, the real language process and the mapper, in paper_office.
The test says "go to the kitchen that is down the hallway" on NL_COMMAND and
drives the chair along the office -> hallway -> kitchen route with DRIVE_CMD
(steering on the simulator's ground truth: the test is the driver)."""
import numpy as np
import pytest

from chairlcm import drive_cmd_t, nl_command_t
from mapper_drive import PAPER_OFFICE_ROUTE, observe_drive, paper_office, rooms_met, sub_multiset
from procs import channels
from procs.geometry import wrap_angle, yaw_of
from procs.language.process import LanguageProcess
from procs.mapper.process import Mapper
from procs.mapper.symbols import hypothesis_id
from procs.observer.process import Observer
from procs.runtime import Composition
from sim.compose import add_simulated_chair

COMMAND = "po-01"
# The chair starts facing the office door, where its cameras see no office
# tag: it first turns to look into the office, as a person would.
ROUTE = [PAPER_OFFICE_ROUTE[0], (2.0, 5.6)] + PAPER_OFFICE_ROUTE[1:]


class RouteDriver:
    """Turn towards the next waypoint, then drive at it; True when done."""

    def __init__(self, waypoints, speed=0.8):
        self.waypoints, self.i, self.speed = list(waypoints[1:]), 0, speed

    def command(self, pose) -> tuple[float, float] | None:
        while self.i < len(self.waypoints):
            tx, ty = self.waypoints[self.i]
            dx, dy = tx - pose[0], ty - pose[1]
            if np.hypot(dx, dy) > 0.25:
                err = wrap_angle(np.arctan2(dy, dx) - pose[2])
                if abs(err) > 0.25:
                    return 0.0, float(np.clip(2.0 * err, -0.8, 0.8))
                return self.speed, float(2.0 * err)
            self.i += 1
        return None


@pytest.fixture(scope="module")
def run():
    world = paper_office()
    maps, truth = [], {}
    with Composition(start_us=0) as comp:
        add_simulated_chair(comp, world, fidelity="kinematic", seed=0)
        comp.add(Observer, mode="detections")
        comp.add(LanguageProcess)
        comp.add(Mapper, n_particles=100, seed=0)
        probe = comp.bus("probe")
        annotations = []
        probe.subscribe(channels.LANGUAGE_ANNOTATIONS, lambda ch, m: annotations.append(m))
        probe.subscribe(channels.SIM_GROUND_TRUTH, lambda ch, m: truth.update(
            pose=(m.pos[0], m.pos[1], yaw_of(m.orientation)), utime=m.utime))
        probe.subscribe(channels.SEMANTIC_MAP, lambda ch, m: maps.append((m, truth.get("pose"))))
        probe.subscribe(channels.POSE, lambda ch, m: truth.update(odometry_yaw=yaw_of(m.orientation)))
        driver = RouteDriver(ROUTE)
        comp.run_for(1.0)
        say = nl_command_t()
        say.utime, say.id, say.text, say.source = comp.clock.now_us(), COMMAND, \
            "go to the kitchen that is down the hallway", "test"
        probe.publish(channels.NL_COMMAND, say)
        kitchen_entry = None
        while comp.clock.now() < 90.0:
            cmd = driver.command(truth["pose"])
            if cmd is None:
                break
            msg = drive_cmd_t()
            msg.utime, (msg.v, msg.omega), msg.source = comp.clock.now_us(), cmd, "test"
            probe.publish(channels.DRIVE_CMD, msg)
            comp.run_for(0.05)
            if kitchen_entry is None and world.region_at(*truth["pose"][:2]).id == "kitchen_1":
                kitchen_entry = comp.clock.now()
        comp.run_for(2.0)
    # odometry's heading error at the end (the chair stands still): the
    # odometry frame's walls turn by this much along the drive
    drift = wrap_angle(truth["odometry_yaw"] - (truth["pose"][2] - world.start[2]))
    return world, maps, kitchen_entry, annotations, abs(float(drift))


def test_the_drive_reaches_the_kitchen_and_language_annotated_the_command(run):
    _, maps, kitchen_entry, annotations, _ = run
    assert kitchen_entry is not None and len(maps) > 40
    sets = [set(a.symbols) for m in annotations for a in m.sets]
    assert annotations[0].command_id == COMMAND and {"kitchen", "kitchen(down(hallway))"} in sets


def local_to_world(world, xy):
    """The odometry frame `local` is the chair's start pose (odometry drift aside)."""
    x0, y0, yaw0 = world.start
    c, s = np.cos(yaw0), np.sin(yaw0)
    return x0 + c * xy[0] - s * xy[1], y0 + s * xy[0] + c * xy[1]


def test_in_the_hallway_the_hypothesised_kitchen_lies_along_it(run):
    world, maps, _, _, _ = run
    kit = hypothesis_id(COMMAND, "kitchen(down(hallway))", "figure")
    fractions = []
    for m, pose in maps:
        if pose is None or world.region_at(*pose[:2]).id != "hall_1" or not 6.0 <= pose[0] <= 18.0:
            continue
        w_all = w_along = 0.0
        for p in m.particles:
            for r in p.regions:
                if r.id == kit:
                    w_all += p.weight
                    x, y = local_to_world(world, r.center)
                    w_along += p.weight * (-5 <= x <= 29 and -5 <= y <= 7.4)
        fractions.append(w_along / max(w_all, 1e-12))
    assert len(fractions) >= 10
    assert min(fractions) >= 0.8, fractions


def test_entering_the_kitchen_grounds_the_hypothesis(run):
    _, maps, kitchen_entry, _, _ = run
    after = [m for m, _ in maps if kitchen_entry <= m.utime * 1e-6 <= kitchen_entry + 2.0]
    assert after

    def grounded(m):
        kitchens = {r.id for r in m.particles[0].regions if r.observed and r.region_type == "kitchen"}
        return sum(p.weight for p in m.particles if kitchens & set(p.grounded_to))
    assert max(grounded(m) for m in after) >= 0.9
    # rooms seen through their doors from the hallway are in the map too, at most one per room met
    types = [r.region_type for r in maps[-1][0].particles[0].regions if r.observed]
    world = paper_office()
    assert sub_multiset(["bathroom", "hallway", "kitchen", "office"], types)
    assert sub_multiset(types, rooms_met(world, observe_drive(world, ROUTE)))


def test_the_observed_regions_boxes_follow_the_walls(run):
    """paper_office is rectilinear: the boxes of the regions visited and of
    those only seen through their doors lie along its walls (the grid's wall
    direction), to within odometry's heading drift, and each centre lies in a
    room of its type. (The smallest box of the office's few nodes and tags is
    56 degrees off.)"""
    world, maps, _, _, drift = run
    best = max(maps[-1][0].particles, key=lambda p: p.weight)
    boxes = [(r.region_type, np.array([local_to_world(world, c) for c in r.extent]))
             for r in best.regions if r.observed]
    assert sub_multiset(["bathroom", "hallway", "kitchen", "office"], [t for t, _ in boxes])
    for rtype, box in boxes:
        edge = box[1] - box[0]
        off = np.degrees(np.arctan2(edge[1], edge[0])) % 90.0
        assert min(off, 90.0 - off) < 1.0 + np.degrees(drift), (rtype, off, np.degrees(drift))
        room = world.region_at(*box.mean(axis=0))
        assert room is not None and room.type == rtype, (rtype, box.mean(axis=0))


def test_the_hallway_reaches_as_far_as_the_lidar_saw_it_free(run):
    """With the chair 2 to 4 m into the hallway, its nodes reach x ~ 5 and its
    wall tags (within 8 m) x ~ 12; the LIDAR sees it free some 12 m on, and
    its box reaches there, so "down the hallway" may be anywhere along it."""
    world, maps, _, _, _ = run
    ends = []
    for m, pose in maps:
        if pose is None or world.region_at(*pose[:2]).id != "hall_1" or not 4.0 <= pose[0] <= 6.0:
            continue
        hall = next(r for r in m.particles[0].regions if r.observed and r.region_type == "hallway")
        ends.append(max(local_to_world(world, c)[0] for c in hall.extent) - pose[0])
    assert ends and min(ends) >= 9.0, ends


def test_the_hallway_keeps_within_its_walls_across(run):
    """A node in the office's doorway would pad the hallway's box 0.75 m into
    the rooms; the walls the LIDAR sees across it bound it (within odometry's
    drift), so the rooms seen through their doors have space beside it."""
    world, maps, _, _, _ = run
    widths = []
    for m, pose in maps:
        if pose is None or world.region_at(*pose[:2]).id != "hall_1" or pose[0] < 4.0:
            continue
        hall = next(r for r in m.particles[0].regions if r.observed and r.region_type == "hallway")
        ys = [local_to_world(world, c)[1] for c in hall.extent]
        widths.append((min(ys), max(ys)))
    assert len(widths) > 20
    assert min(lo for lo, _ in widths) >= -0.25 and max(hi for _, hi in widths) <= 2.65, widths


def test_each_room_seen_lies_in_its_room(run):
    """Rooms seen from the hallway by a tag on their far wall or on a side wall
    beside the door: one region per room, each box mostly in its room."""
    world, maps, _, _, _ = run
    best = max(maps[-1][0].particles, key=lambda p: p.weight)
    rooms = []
    for r in best.regions:
        if not r.observed or r.region_type == "hallway":
            continue
        corners = np.array([local_to_world(world, c) for c in r.extent])
        u, v = np.meshgrid(np.linspace(0.05, 0.95, 10), np.linspace(0.05, 0.95, 10))
        pts = corners[0] + u.reshape(-1, 1) * (corners[1] - corners[0]) + v.reshape(-1, 1) * (corners[3] - corners[0])
        where = [world.region_at(*p) for p in pts]
        room = max({w.id for w in where if w is not None}, key=lambda i: sum(w is not None and w.id == i for w in where))
        share = sum(w is not None and w.id == room for w in where) / len(pts)
        assert world.region_by_id(room).type == r.region_type and share >= 0.6, (r.region_type, room, share)
        rooms.append(room)
    assert len(rooms) == len(set(rooms)) and len(rooms) >= 6, rooms
