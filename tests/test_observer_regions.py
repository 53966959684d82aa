"""The region rule (which side of a wall a tag is on) and the tracker, on
walls ray cast by pybullet's LIDAR model."""
import numpy as np
import pytest

from procs.observer import regions
from procs.observer.regions import (RegionParams, RegionTracker, WallFeatures, WallMemory, simplify,
                                    wall_features)
from procs.observer.transforms import scan_in_world

from observer_scene import TagScene, chair_pose

P = RegionParams()
# hallway x 0..5, y -1.2..1.2; kitchen x 5..10, y -3..3; a 1 m door in x = 5 at y -0.5..0.5
WALLS = [((0, -1.2), (5, -1.2)), ((0, 1.2), (5, 1.2)), ((0, -1.2), (0, 1.2)),
         ((5, -3), (5, -0.5)), ((5, 0.5), (5, 3)),
         ((5, -3), (10, -3)), ((5, 3), (10, 3)), ((10, -3), (10, 3))]
HALL_TAG = (20, "hallway", np.array([2.0, 1.14, 1.2]))
HALL_TAG_2 = (21, "hallway", np.array([0.06, 0.0, 1.2]))
KITCHEN_TAG = (0, "kitchen", np.array([9.94, 0.8, 1.2]))
KITCHEN_TAG_2 = (1, "kitchen", np.array([7.0, 2.94, 1.2]))


@pytest.fixture(scope="module")
def scene():
    s = TagScene([], walls=WALLS)
    yield s
    s.close()


def separated_by_wall(chair_xy, tag_xy, walls, params) -> bool:
    """The rule for one tag (regions.separated_by_wall answers for many at once)."""
    return bool(regions.separated_by_wall(chair_xy, [tag_xy], walls, params)[0])


def walls_seen(scene, x, y, yaw, memory=None, utime=0):
    """Both LIDARs of deploy/chair.yaml, in the world frame (added to memory if given)."""
    body = chair_pose(x, y, yaw)
    parts = []
    for mount in ((0.55, 0.0, 0.0), (-0.45, 0.0, np.pi)):
        m = scene.lidar_msg(0, body, mount=mount)
        parts.append(wall_features(*scan_in_world(m.ranges, m.rad0, m.radstep, m.mount, body, 29.9),
                                   m.radstep, P))
        if memory is not None:
            memory.add(str(mount), utime, parts[-1])
    return WallFeatures.merge(parts) if memory is None else memory.features()


def test_a_tag_through_a_doorway_or_a_wall_is_separated(scene):
    pts = walls_seen(scene, 3.0, 0.0, 0.0)
    assert separated_by_wall([3, 0], KITCHEN_TAG[2][:2], pts, P)      # through the door
    assert separated_by_wall([3, 0], [9.94, 2.5], pts, P)             # through solid wall
    assert not separated_by_wall([3, 0], HALL_TAG[2][:2], pts, P)     # on a wall beside the chair
    assert not separated_by_wall([3, 0], HALL_TAG_2[2][:2], pts, P)   # behind the chair, same room


def test_walls_along_the_line_of_sight_do_not_separate(scene):
    # close to the hallway's south wall, looking down the hallway at its end wall
    pts = walls_seen(scene, 4.0, -0.8, np.pi)
    assert not separated_by_wall([4.0, -0.8], HALL_TAG_2[2][:2], pts, P)
    assert not separated_by_wall([4.0, -0.8], HALL_TAG[2][:2], pts, P)


# hallway y -1.2..1.2 with doors x 3..4 in both walls (their jambs 2.4 m apart),
# open through its whole width at x = 10 onto a lobby x 10..16, y -5..5
HALL_AND_LOBBY = [((0, 1.2), (3, 1.2)), ((4, 1.2), (10, 1.2)), ((0, -1.2), (3, -1.2)), ((4, -1.2), (10, -1.2)),
                  ((0, -1.2), (0, 1.2)), ((10, 1.2), (10, 5)), ((10, -1.2), (10, -5)),
                  ((10, 5), (16, 5)), ((10, -5), (16, -5)), ((16, -5), (16, 5))]


@pytest.fixture(scope="module")
def lobby():
    s = TagScene([], walls=HALL_AND_LOBBY)
    yield s
    s.close()


def test_doors_facing_across_a_hallway_do_not_separate(lobby):
    pts = walls_seen(lobby, 1.0, 0.0, 0.0)
    # beyond the facing jambs lie rooms, not walls: no doorway, nor between jambs diagonally across
    assert not separated_by_wall([1, 0], [8.0, 1.14], pts, P)
    assert not separated_by_wall([1, 0], [8.0, -1.14], pts, P)
    assert not separated_by_wall([3.5, 0], [6.0, 1.14], walls_seen(lobby, 3.5, 0.0, 0.0), P)
    # but a tag in the room beyond a door is behind that door's wall
    assert separated_by_wall([1, 0], [3.5, 3.0], pts, P)


def test_a_hallway_wide_passage_separates_from_the_lobby_side_only(lobby):
    # from inside the hallway the hallway's walls just end (the lobby's wall faces
    # away): no wall to see, the vote decides
    pts = walls_seen(lobby, 8.0, 0.0, 0.0)
    assert not separated_by_wall([8, 0], [15.94, 0.5], pts, P)
    # from inside the lobby its wall goes on either side of the mouth, whose
    # corners turn away from the chair: a 2.4 m doorway
    inside = walls_seen(lobby, 12.5, 0.0, 0.0)
    assert separated_by_wall([12.5, 0], [6.0, 1.14], inside, P)
    assert separated_by_wall([12.5, 0], [0.06, 0.0], inside, P)
    assert not separated_by_wall([12.5, 0], [15.94, 0.5], inside, P)
    corners = inside.jambs[np.hypot(*(inside.jambs - [10.0, 1.2]).T) < 0.15]
    assert len(corners) > 0
    # the rule flips on the lobby's wall line
    assert not separated_by_wall([9.8, 0], [6.0, 1.14], walls_seen(lobby, 9.8, 0.0, 0.0), P)


def test_separation_of_many_tags_at_once_is_that_of_each(lobby):
    pts = walls_seen(lobby, 12.5, 0.0, 0.0)
    tags = np.array([[6.0, 1.14], [15.94, 0.5], [0.06, 0.0], [12.0, 4.94], [3.5, 3.0], [12.5, 0.0]])
    together = regions.separated_by_wall([12.5, 0], tags, pts, P)
    assert together.tolist() == [separated_by_wall([12.5, 0], t, pts, P) for t in tags]
    assert together.tolist() == [True, False, True, False, True, False]


def test_simplify_keeps_the_corners_of_a_noisy_polyline():
    rng = np.random.default_rng(0)
    corner = np.r_[np.c_[np.linspace(0, 2, 41), np.zeros(41)], np.c_[np.full(40, 2.0), np.linspace(0.05, 2, 40)]]
    keep = simplify(corner + rng.normal(0, 0.01, corner.shape), 0.05)
    assert keep[0] == 0 and keep[-1] == len(corner) - 1
    assert len(keep) == 3 and abs(keep[1] - 40) <= 1


def test_wall_memory_merges_once_per_scan(scene):
    memory = WallMemory()
    first = walls_seen(scene, 3.0, 0.0, 0.0, memory, 0)
    assert memory.features() is first                     # cached until the next scan
    second = walls_seen(scene, 3.1, 0.0, 0.0, memory, 100_000)
    assert second is not first and len(second.walls) > len(first.walls)


def test_rule_flips_when_the_chair_crosses_the_doorway(scene):
    # the wall is 0.1 m thick, centred on x = 5
    before = walls_seen(scene, 4.8, 0.0, 0.0)
    after = walls_seen(scene, 5.2, 0.0, 0.0)
    assert separated_by_wall([4.8, 0], KITCHEN_TAG[2][:2], before, P)
    assert not separated_by_wall([5.2, 0], KITCHEN_TAG[2][:2], after, P)
    assert not separated_by_wall([4.8, 0], HALL_TAG_2[2][:2], before, P)
    assert separated_by_wall([5.2, 0], HALL_TAG_2[2][:2], after, P)


def test_tracker_drives_from_hallway_into_kitchen(scene):
    tracker, memory = RegionTracker(), WallMemory()
    out = []
    for k, x in enumerate(np.arange(1.0, 8.0, 0.1)):  # 1 m/s, a frame set every 0.1 s
        # the cameras look ahead: each tag is seen while it is in front of the chair
        seen = [t for t in (HALL_TAG, HALL_TAG_2, KITCHEN_TAG, KITCHEN_TAG_2) if t[2][0] > x + 0.5]
        est = tracker.update(k * 100_000, [x, 0.0], seen, walls_seen(scene, x, 0.0, 0.0, memory, k * 100_000))
        out.append((x, est))
    types = [(round(x, 1), e.region_type) for x, e in out]
    assert all(t == "hallway" for x, t in types if x < 5.0)
    assert all(t == "kitchen" for x, t in types if x >= 5.2)
    transitions = [round(x, 1) for x, e in out if e.transition]
    assert transitions == [5.1] or transitions == [5.2]
    x, est = out[20]  # at 3 m, in the hallway: the kitchen is seen, not entered
    assert {t.type for t in est.seen} == {"kitchen"} and est.support == [20, 21] or est.support == [20]
    x, est = out[-1]
    assert est.support == [0, 1]
    assert {t.type for t in est.seen} == {"hallway"}


def test_same_type_on_both_sides_of_a_wall_is_a_transition(scene):
    tracker = RegionTracker()
    a = (40, "office", np.array([0.06, 0.0, 1.2]))
    b = (41, "office", np.array([9.94, 0.8, 1.2]))
    flags = []
    for k, x in enumerate(np.arange(3.0, 7.0, 0.1)):
        est = tracker.update(k * 100_000, [x, 0.0], [a, b], walls_seen(scene, x, 0.0, 0.0))
        assert est.region_type == "office"
        flags.append((round(x, 1), est.transition, tuple(est.support)))
    assert [x for x, f, _ in flags if f] == [5.0] or [x for x, f, _ in flags if f] == [5.1]
    assert flags[0][2] == (40,) and flags[-1][2] == (41,)


def test_a_tag_the_chair_is_behind_does_not_vote():
    tracker = RegionTracker(RegionParams(confirm_sets=1))
    # an office tag 3 m ahead facing away from the chair (on the far side of its wall)
    est = tracker.update(0, [0.0, 0.0], [(40, "office", [3.0, 0.0, 1.2], np.array([1.0, 0.0])),
                                         (20, "hallway", [-4.0, 1.14, 1.2], np.array([0.0, -1.0]))], None)
    assert est.region_type == "hallway" and est.support == [20]
    # facing the chair it would win (nearer)
    est = RegionTracker(RegionParams(confirm_sets=1)).update(
        0, [0.0, 0.0], [(40, "office", [3.0, 0.0, 1.2], np.array([-1.0, 0.0])),
                        (20, "hallway", [-4.0, 1.14, 1.2], np.array([0.0, -1.0]))], None)
    assert est.region_type == "office"


def test_without_lidar_the_nearest_tags_win():
    tracker = RegionTracker(RegionParams(confirm_sets=1))
    est = tracker.update(0, [3.0, 0.0], [HALL_TAG, KITCHEN_TAG], None)
    assert est.region_type == "hallway" and est.support == [20]
    est = tracker.update(100_000, [8.0, 0.0], [], None)
    assert est.region_type == "kitchen" and est.transition


def test_forgets_old_tags_and_merges_repeated_sightings():
    tracker = RegionTracker(RegionParams(memory_s=5.0, confirm_sets=1))
    tracker.update(0, [0, 0], [(20, "hallway", [1.0, 0, 1.2])], None)
    tracker.update(100_000, [0, 0], [(20, "hallway", [1.2, 0, 1.2])], None)
    assert len(tracker.tags) == 1 and tracker.tags[0].pos[0] == pytest.approx(1.1)
    tracker.update(200_000, [0, 0], [(20, "hallway", [5.0, 0, 1.2])], None)  # same id elsewhere
    assert len(tracker.tags) == 2
    est = tracker.update(6_000_000, [0, 0], [], None)
    assert tracker.tags == [] and est.region_type == ""


def test_the_chair_is_judged_half_a_wall_ahead_of_its_origin():
    p = RegionParams(wall_half=0.05, min_step=0.02)  # explicit: the figures below depend on them
    assert regions.boundary_point(np.array([1.0, 2.0]), None, p).tolist() == [1.0, 2.0]
    ahead = regions.boundary_point(np.array([1.0, 2.0]), np.array([1.0, 1.9]), p)
    assert ahead == pytest.approx([1.0, 2.05])
    # turning on the spot (odometry jitter): no heading, the origin itself
    assert regions.boundary_point(np.array([1.0, 2.0]), np.array([1.01, 2.0]), p).tolist() == [1.0, 2.0]


def test_in_a_doorway_only_between_its_jambs_near_their_line(scene):
    walls = walls_seen(scene, 3.5, 0.0, 0.0)
    assert len(walls.doorways) > 0
    assert regions.in_doorway([4.95, 0.0], walls, P)
    assert regions.in_doorway([5.1, 0.3], walls, P)
    assert not regions.in_doorway([4.5, 0.0], walls, P)    # in the hallway, before the door
    assert not regions.in_doorway([4.95, 1.0], walls, P)   # beside the door, past a jamb
    assert not regions.in_doorway([4.95, 0.0], None, P)


def crossing(scene, params, step_m):
    """Drive from the hallway through the door into the kitchen, at step_m per
    frame set from 4.5 m on: [(x, region type, transition)]."""
    tracker, memory = RegionTracker(params), WallMemory()
    out = []
    for k, x in enumerate(np.r_[np.arange(1.0, 4.5, 0.25), np.arange(4.5, 5.6, step_m)]):
        u = k * 100_000
        seen = [t for t in (HALL_TAG, HALL_TAG_2, KITCHEN_TAG, KITCHEN_TAG_2) if t[2][0] > x + 0.5]
        est = tracker.update(u, [x, 0.0], seen, walls_seen(scene, x, 0.0, 0.0, memory, u))
        out.append((round(float(x), 3), est.region_type, est.transition))
    return out


def test_crossing_a_door_slowly_never_says_unknown(scene):
    # at 0.15 m/s the chair's origin is in the wall's thickness for several frame sets,
    # where both sides are beyond a barrier
    out = crossing(scene, P, 0.015)
    assert all(t for x, t, _ in out if x > 2.0), [(x, t) for x, t, _ in out if not t]
    assert all(t == "hallway" for x, t, _ in out if x < 4.9)
    assert all(t == "kitchen" for x, t, _ in out if x > 5.15)
    assert len([x for x, _, f in out if f]) == 1
    # without the doorway rule it drops to unknown in the wall
    assert any(not t for x, t, _ in crossing(scene, RegionParams(door_depth=0.0), 0.015) if x > 2.0)


def test_regions_change_in_the_walls_middle():
    # the door's wall as seen from both sides: faces at x = 4.95 and 5.05, a doorway in each
    faces = [4.95, 5.05]
    walls = WallFeatures(np.array([s for x in faces for s in ([[x, -3], [x, -0.5]], [[x, 0.5], [x, 3]])], float),
                         np.array([[[x, -0.5], [x, 0.5]] for x in faces], float),
                         np.array([[x, y] for x in faces for y in (-0.5, 0.5)], float))

    def switch(params):
        tracker = RegionTracker(params)
        for k, x in enumerate(np.arange(4.0, 6.0, 0.02)):
            if tracker.update(k * 100_000, [x, 0.0], [HALL_TAG, KITCHEN_TAG], walls).region_type == "kitchen":
                return x
    # judged from the origin, the kitchen begins past the far face; half a wall ahead, mid-wall
    assert switch(RegionParams(wall_half=0.0)) == pytest.approx(5.06)
    assert switch(P) == pytest.approx(5.02)
