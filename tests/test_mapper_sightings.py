"""Rooms seen through their doors but not entered become regions of the map
(sighted regions), in paper_office: a kitchen seen from the hallway is in
the map before the chair enters it, language's kitchen is grounded to it,
and entering it joins it."""
import numpy as np
import pytest

from mapper_drive import PAPER_OFFICE_ROUTE, feed, observe_drive, paper_office
from procs.mapper.filter import FilterParams, SemanticMapFilter
from procs.mapper.geometry import bound_side, box_gap, cut_off, overlap_share, signed_distance
from procs.mapper.messages import semantic_map_message
from procs.mapper.symbols import HYPOTHESIS_ID_BASE
from procs.mapper.topology import SIGHTED_ID_BASE, ObservedTopology, sighted_box

KITCHEN = (20.0, 24.0, 2.4, 7.4)     # the true kitchen of paper_office: x0, x1, y0, y1


@pytest.fixture(scope="module")
def world():
    return paper_office()


@pytest.fixture(scope="module")
def drive(world):
    return observe_drive(world, PAPER_OFFICE_ROUTE)


def in_hallway(model, world, chair_x, wall_axis=0.0):
    """A filter whose chair drove the hallway from x = 4 to chair_x (y = 1.2),
    its hallway tags supporting it, the grid's wall direction known."""
    f = SemanticMapFilter(model, FilterParams(n_particles=100), seed=0)
    f.topo.set_wall_axis(wall_axis)
    tags = {t.id: tuple(t.at) for t in world.region_by_id("hall_1").tags}
    for i, x in enumerate(np.arange(4.0, chair_x + 0.01, 0.75)):
        f.add_node(x, 1.2, 0.0, "hallway", i == 0, 0.9, tags)
    return f


def kitchen_tag(world, tag_id):
    tag = next(t for t in world.region_by_id("kitchen_1").tags if t.id == tag_id)
    return float(tag.at[0]), float(tag.at[1])


@pytest.mark.parametrize("tag_id", [0, 1])
@pytest.mark.parametrize("wall_axis", [0.0, None])
def test_a_kitchen_seen_from_the_hallway_is_a_region_in_front_of_its_tag(model, world, tag_id, wall_axis):
    placed = 0
    for chair_x in (14.0, 17.0, 20.0, 22.0):
        f = in_hallway(model, world, chair_x, wall_axis)
        chair = np.array([chair_x, 1.2])
        tag = np.array(kitchen_tag(world, tag_id))
        before = set(f.topo.regions)
        assert f.add_sightings([(tag_id, "kitchen", *tag)], 0.9, chair) == 1
        new = [f.topo.regions[k] for k in set(f.topo.regions) - before]
        if not new:
            continue
        placed += 1
        assert [r.type for r in new] == ["kitchen"]
        k = new[0]
        assert SIGHTED_ID_BASE <= k.id < HYPOTHESIS_ID_BASE and k.id not in f.topo.node_ids
        assert not k.node_ids and k.tag_ids == {tag_id}
        # on the chair's side of the tag, the tag on (or in) it, the chair outside it
        assert np.dot(k.center - tag, chair - tag) > 0.0
        assert signed_distance(tag, k.center, k.angle, k.half) <= 1e-6
        assert signed_distance(chair, k.center, k.angle, k.half) >= 0.3
        hall = f.topo.regions[f.topo.current_region]
        assert min(box_gap(k.center, k.angle, k.half, hall.center, hall.angle, hall.half),
                   box_gap(hall.center, hall.angle, hall.half, k.center, k.angle, k.half)) >= 0.0
        x0, x1, y0, y1 = KITCHEN
        if wall_axis is not None:
            # along the walls, its centre in the true kitchen
            assert abs(np.sin(2 * k.angle)) < 1e-9
            assert x0 <= k.center[0] <= x1 and y0 <= k.center[1] <= y1
        # published as an observed region, in every particle
        msg = semantic_map_message(f, 0)
        for p in msg.particles:
            assert [r.observed for r in p.regions if r.id == k.id] == [True]
    # across the line of sight without the walls' direction, an oblique view may
    # leave no room between the tag and the hallway (tried again at the next sighting)
    assert placed == 4 if wall_axis is not None else placed >= 3


def test_a_box_that_cannot_be_placed_is_not(model):
    # the chair against the tag: no box in front of it keeps clear of the chair
    assert sighted_box((0.0, 0.0), (0.1, 0.0), (2.25, 2.0), 0.0, None, 0.3, 0.25) is None
    # the region the chair is in fills the space in front of the tag
    hall = (np.array([0.0, -1.0]), 0.0, np.array([8.0, 1.9]))
    assert sighted_box((0.0, 0.0), (0.0, -1.0), (2.25, 2.0), 0.0, hall, 0.3, 0.25) is None
    box = sighted_box((0.0, 5.0), (0.0, -1.0), (2.25, 2.0), 0.0, hall, 0.3, 0.25)
    assert box is not None and box_gap(*box, *hall) >= 0.0


def test_a_sighting_of_the_chairs_region_or_a_tag_known_adds_nothing(model, world):
    f = in_hallway(model, world, 17.0)
    chair = (17.0, 1.2)
    regions = {k: (r.center.copy(), r.half.copy()) for k, r in f.topo.regions.items()}
    # a hallway tag on the hallway the chair is in (one it supported, and one it did not)
    assert f.add_sightings([(24, "hallway", 12.0, 2.35), (90, "hallway", 18.0, 0.1)], 0.9, chair) == 2
    assert set(f.topo.regions) == set(regions)
    # the kitchen's two tags are one kitchen; seen again, nothing
    f.add_sightings([(0, "kitchen", *kitchen_tag(world, 0))], 0.9, chair)
    kitchens = [k for k, r in f.topo.regions.items() if r.type == "kitchen"]
    assert len(kitchens) == 1
    f.add_sightings([(1, "kitchen", *kitchen_tag(world, 1))], 0.9, chair)
    assert f.add_sightings([(0, "kitchen", *kitchen_tag(world, 0))], 0.9, (20.0, 1.2)) == 0
    assert [k for k, r in f.topo.regions.items() if r.type == "kitchen"] == kitchens
    assert f.topo.regions[kitchens[0]].tag_ids == {0, 1}
    for k, (c, h) in regions.items():
        assert np.allclose(f.topo.regions[k].center, c) and np.allclose(f.topo.regions[k].half, h)


def test_language_kitchen_is_grounded_to_the_sighted_kitchen_and_entering_joins_it(model, drive):
    """"go to the kitchen" said in the office: its hypothesis lies 2-10 m
    from the chair, ~20 m from the real kitchen; once the kitchen is seen
    through its door most of the weight is on particles grounding it there;
    entering the kitchen joins the sighted region (one kitchen, its id kept)."""
    f = SemanticMapFilter(model, FilterParams(n_particles=100), seed=0)
    sighted = None
    for i, step in enumerate(drive):
        feed(f, step)
        if i == 0:
            f.add_annotations("c1", [(1.0, ["kitchen"])], step.pose)
            far = np.hypot(*(f.hc[:, 0] - (22.0, 4.9)).T)
            assert np.median(far) > 10.0
        kitchens = [k for k, r in f.topo.regions.items() if r.type == "kitchen"]
        if kitchens and sighted is None:
            assert step.region_id == "hall_1"
            sighted = kitchens[0]
            w = f.weights()
            assert w[f.grounded_to[:, 0] == sighted].sum() >= 0.6
    assert drive[-1].region_id == "kitchen_1"
    kitchens = [k for k, r in f.topo.regions.items() if r.type == "kitchen"]
    assert kitchens == [sighted] and f.topo.regions[sighted].node_ids
    assert f.topo.node_region[-1] == sighted
    # the box now that of its nodes and tags, in the true kitchen
    x0, x1, y0, y1 = KITCHEN
    c = f.topo.regions[sighted].center
    assert x0 <= c[0] <= x1 and y0 <= c[1] <= y1
    w = f.weights()
    assert w[f.grounded_to[:, 0] == sighted].sum() >= 0.6


def test_a_room_seen_through_its_door_takes_weight_from_the_hypotheses_on_it(model, world):
    """"go to the kitchen" said in the hallway puts kitchens 2-10 m around the
    chair; the lab's far-wall tag seen through its door makes a lab region,
    and the particles whose kitchen lies on it lose weight by eq. (10)."""
    f = in_hallway(model, world, 6.0)
    f.add_annotations("c1", [(1.0, ["kitchen"])], (6.0, 1.2, 0.0))
    tag = next(t for t in world.region_by_id("lab_1").tags)
    before, resamples = f.weights(), f.resamples
    f.add_sightings([(tag.id, "lab", float(tag.at[0]), float(tag.at[1]))], 0.9, np.array([6.0, 1.2]))
    lab = next(r for r in f.topo.regions.values() if r.type == "lab")
    assert f.resamples == resamples      # the same particles before and after
    share = overlap_share(f.hc[:, 0], f.ha[:, 0], f.hh[:, 0], lab.center, lab.angle, lab.half)
    assert (share > 0.1).sum() >= 3 and (share == 0).sum() >= 3
    # each particle's weight, relative to those with no kitchen on the lab, is eq. (10)'s factor
    change = f.weights() / before
    p = f.params
    assert np.allclose(change / change[share == 0].mean(), 1.0 - share * p.v_max * 0.9 * (1.0 - p.epsilon))


def test_a_side_wall_tag_s_room_reaches_from_the_tag_to_the_corridor():
    """A tag on a room's side wall, 1 m in from the corridor, seen at a slant
    through the door: the box keeps its whole depth in front of the tag and
    only its extent towards the corridor is cut, to the corridor's wall."""
    hall = (np.array([12.0, 1.2]), 0.0, np.array([12.0, 1.2]))       # y from 0 to 2.4
    center, angle, half = sighted_box((7.95, 3.4), (5.0, 1.2), (2.25, 2.0), 0.0, hall, 0.3, 0.25,
                                      facing=(-1.0, 0.0))
    ex, ey = _extent(angle, half)
    xs, ys = [center[0] - ex, center[0] + ex], [center[1] - ey, center[1] + ey]
    assert xs == pytest.approx([3.95, 7.95])                            # the whole depth, west of the tag
    assert ys[1] == pytest.approx(3.4 + 2.25) and 2.4 <= ys[0] <= 2.55  # from the corridor's wall up


def _extent(angle, half):
    """Half extents along x and y of a box along the axes."""
    return np.abs(np.cos(angle)) * half[0] + np.abs(np.sin(angle)) * half[1], \
        np.abs(np.sin(angle)) * half[0] + np.abs(np.cos(angle)) * half[1]


def test_a_tag_facing_away_from_a_room_of_its_type_is_another_room():
    """Two offices share a wall; a tag on the neighbour's side of it, 0.1 m
    from the visited office, faces away from it: a new office. A tag on the
    visited office's own wall facing into it is of it."""
    topo = ObservedTopology()
    topo.set_wall_axis(0.0)
    for i, y in enumerate((5.0, 4.25, 3.5)):
        topo.add_node(2.0, y, -np.pi / 2, "office", i == 0, {})
    office = topo.current_region
    new = topo.add_sighted(48, "office", (4.05, 3.4), (2.0, 3.5), (2.25, 2.0), facing=(1.0, 0.0))
    assert new is not None and new != office
    assert topo.regions[new].center[0] > 4.05
    assert topo.add_sighted(45, "office", (3.95, 3.4), (2.0, 3.5), (2.25, 2.0), facing=(-1.0, 0.0)) is None
    assert set(topo.regions) == {office, new}


@pytest.mark.parametrize("entry_y, edge_y", [(2.45, 2.40), (1.7, 1.95)])
def test_a_room_entered_from_a_corridor_ends_at_the_door_it_was_entered_by(entry_y, edge_y):
    """The kitchen's first node lies in its doorway, and a node's box reaches
    0.75 m past it: the kitchen reached into the hallway, where the chair,
    short of the door, stood inside it (po-01). Its box now ends where the
    chair crossed into it (the observer calls that at the wall; 0.05 m of
    margin), and never reaches into the hallway's box (its nodes' 0.75 m,
    within the walls): a crossing called early, 0.7 m short of the door,
    is cut there. The kitchen keeps its depth."""
    topo = ObservedTopology()
    topo.set_wall_axis(0.0)
    for i, x in enumerate((18.0, 19.0, 20.0, 21.0, 22.0)):
        topo.add_node(x, 1.2, 0.0, "hallway", i == 0, {})
        topo.extend(topo.current_region, [(0.0, 1.2), (24.0, 1.2)], [(x, 0.0), (x, 2.4)], 0.0)
    hall = topo.regions[topo.current_region]
    assert hall.center[1] + hall.half[1] == pytest.approx(1.95)
    for i, y in enumerate((entry_y, 3.2, 3.95, 4.7)):
        topo.add_node(22.0, y, np.pi / 2, "kitchen", i == 0, {})
    kitchen = topo.regions[topo.current_region]
    ex, ey = _extent(kitchen.angle, kitchen.half)
    assert kitchen.center[1] - ey == pytest.approx(edge_y)              # was entry_y - 0.75
    assert kitchen.center[1] + ey == pytest.approx(4.7 + 0.75)
    assert 2 * ex == pytest.approx(1.5)


def test_cut_off_keeps_the_most_of_a_box_and_leaves_apart_or_skew_boxes_alone():
    room = (np.array([22.0, 3.0]), 0.0, np.array([1.0, 1.5]))           # x 21..23, y 1.5..4.5
    hall = (np.array([12.0, 1.2]), 0.0, np.array([12.0, 1.2]))          # y 0..2.4
    c, a, h = cut_off(*room, hall)
    ex, ey = _extent(a, h)
    assert (c[1] - ey, c[1] + ey, c[0] - ex, c[0] + ex) == pytest.approx((2.4, 4.5, 21.0, 23.0))
    far = (np.array([12.0, -5.0]), 0.0, np.array([12.0, 1.2]))
    assert cut_off(*room, far)[0] == pytest.approx(room[0])
    skew = (np.array([12.0, 1.2]), 0.5, np.array([12.0, 1.2]))
    assert cut_off(*room, skew)[0] == pytest.approx(room[0])
    inside = (np.array([22.0, 3.0]), 0.0, np.array([5.0, 5.0]))         # nothing would be left
    assert cut_off(*room, inside)[2] == pytest.approx(room[2])


def test_bound_side_moves_the_side_facing_back_to_the_point():
    room = (np.array([22.0, 3.0]), 0.0, np.array([1.0, 1.5]))           # x 21..23, y 1.5..4.5
    c, a, h = bound_side(*room, (22.0, 2.4), (0.0, -1.0), margin=0.0)
    ex, ey = _extent(a, h)
    assert (c[1] - ey, c[1] + ey, c[0] - ex, c[0] + ex) == pytest.approx((2.4, 4.5, 21.0, 23.0))
    assert bound_side(*room, (22.0, 1.0), (0.0, -1.0))[0] == pytest.approx(room[0])      # not beyond it
    assert bound_side(*room, (22.0, 2.4), (0.7, -0.7))[0] == pytest.approx(room[0])      # crossed at a slant
    c, a, h = bound_side(*room, (22.0, 4.4), (0.0, -1.0), margin=0.0, min_depth=1.5)
    ex, ey = _extent(a, h)
    assert (c[1] - ey, c[1] + ey) == pytest.approx((4.4, 5.9))        # the far side moves on
