"""The semantic map particle filter, by behaviour, in the paper's office world:
"go to the kitchen that is down the hallway" said in the office, then a
scripted drive out of the office, down the hallway and into the kitchen,
with the observer's reports computed from the world geometry."""
import numpy as np
import pytest

from mapper_drive import PAPER_OFFICE_ROUTE, feed, observe_drive, paper_office, rooms_met
from procs.mapper.filter import FilterParams, SemanticMapFilter
from procs.mapper.geometry import box_from_points, box_gap
from procs.mapper.inference import (appearance_likelihood, dp_grounding, effective_sample_size,
                                    region_appearance_likelihood,
                                    systematic_resample)
from procs.mapper.messages import semantic_map_message
from procs.mapper.relations import relation_likelihood
from procs.mapper.symbols import HYPOTHESIS_ID_BASE, hypothesis_id, parse_symbol
from procs.mapper.topology import SIGHTED_ID_BASE
from procs.vocab import REGION_TYPES, RELATIONS

COMMAND = "po-01"
ANNOTATIONS = [(0.7, ["kitchen", "down(hallway)", "kitchen(down(hallway))"]),
               (0.2, ["kitchen", "kitchen(down(hallway))"]),
               (0.1, ["kitchen"])]
ROOM_DEPTH = 5.0
HALL = (0.0, 24.0, 0.0, 2.4)       # the true hallway of paper_office: x0, x1, y0, y1


@pytest.fixture(scope="module")
def drive():
    return observe_drive(paper_office(), PAPER_OFFICE_ROUTE)


def along_hallway(xy) -> np.ndarray:
    """Within the hallway's footprint extended along its axis by a room depth
    at each end and by a room depth on either side; behind the office (y >
    7.4) or past its west wall is outside."""
    x0, x1, y0, y1 = HALL
    xy = np.asarray(xy).reshape(-1, 2)
    return (xy[:, 0] >= x0 - ROOM_DEPTH) & (xy[:, 0] <= x1 + ROOM_DEPTH) & \
        (xy[:, 1] >= y0 - ROOM_DEPTH) & (xy[:, 1] <= y1 + ROOM_DEPTH)


def kitchen_hyp_ids():
    return {hypothesis_id(COMMAND, "kitchen(down(hallway))", "figure"),
            hypothesis_id(COMMAND, "kitchen", "figure")}


def run(model, drive, seed=0, n=100, annotate=True, stop=None, on_step=None):
    f = SemanticMapFilter(model, FilterParams(n_particles=n), seed=seed)
    for i, step in enumerate(drive):
        feed(f, step)
        if i == 0 and annotate:
            assert f.add_annotations(COMMAND, ANNOTATIONS, step.pose)
        if on_step:
            on_step(f, step)
        if stop and stop(step):
            break
    return f


def test_before_the_hallway_is_seen_particles_hypothesise_a_kitchen_down_a_hallway(model, drive):
    f = run(model, drive, stop=lambda s: True)   # the command, still in the office
    msg = semantic_map_message(f, 0)
    hall_id = hypothesis_id(COMMAND, "kitchen(down(hallway))", "landmark")
    kit_id = hypothesis_id(COMMAND, "kitchen(down(hallway))", "figure")
    w_with = 0.0
    for p in msg.particles:
        regions = {r.id: r for r in p.regions}
        assert [r.region_type for r in p.regions if r.observed] == ["office"]
        down = [(e.from_id, e.to_id) for e in p.edges if e.relation == "down"]
        if (kit_id, hall_id) in down:
            assert regions[hall_id].region_type == "hallway" and not regions[hall_id].observed
            assert regions[kit_id].region_type == "kitchen" and not regions[kit_id].observed
            w_with += p.weight
    # 90 % of the annotation mass carries the relation; the DP may ground
    # nothing else here (no hallway or kitchen is known yet)
    assert w_with >= 0.8


def test_in_the_hallway_the_kitchen_lies_along_it(model, drive):
    """Placed or grounded: a particle's kitchen is its hypothesis, or the
    observed region it was grounded to."""
    fractions = []

    def check(f, step):
        if step.region_id == "hall_1" and step.pose[0] >= 4.0:
            w = f.weights()
            k = next(i for i, s in enumerate(f.slots) if s.symbol == "kitchen(down(hallway))" and s.role == "figure")
            where = f.hc[:, k].copy()
            for i in np.flatnonzero(~f.alive[:, k] & (f.grounded_to[:, k] >= 0)):
                where[i] = f.topo.regions[int(f.grounded_to[i, k])].center
            placed = f.alive[:, k] | (f.grounded_to[:, k] >= 0)
            fractions.append(w[placed & along_hallway(where)].sum() / w[placed].sum())

    run(model, drive, on_step=check, stop=lambda s: s.region_id == "kitchen_1")
    assert len(fractions) > 40
    assert min(fractions) >= 0.8, f"worst fraction along the hallway {min(fractions):.2f}"


def test_entering_the_kitchen_grounds_the_hypothesis_within_two_seconds(model, drive):
    entered = next(s.t for s in drive if s.region_id == "kitchen_1")
    result = {}

    def check(f, step):
        if step.region_id == "kitchen_1" and step.t <= entered + 2.0:
            msg = semantic_map_message(f, int(step.t * 1e6))
            kitchen = [r.id for r in msg.particles[0].regions if r.observed and r.region_type == "kitchen"]
            assert len(kitchen) == 1
            grounded = sum(p.weight for p in msg.particles
                           if any(a in kitchen_hyp_ids() and b == kitchen[0]
                                  for a, b in zip(p.grounded_from, p.grounded_to)))
            result[step.t] = grounded
            # the real kitchen, seen through its door before it was entered, keeps
            # its sighted id in every particle
            assert kitchen[0] >= SIGHTED_ID_BASE and f.topo.regions[kitchen[0]].node_ids

    run(model, drive, on_step=check)
    assert result, "the drive never entered the kitchen"
    assert max(result.values()) >= 0.9, result


def test_a_kitchen_hypothesised_over_the_traversed_hallway_loses_weight(model, drive):
    params = FilterParams(n_particles=2, ess_fraction=0.0)   # keep both particles as they are
    f = SemanticMapFilter(model, params, seed=0)
    feed(f, drive[0])
    f.add_annotations(COMMAND, [(1.0, ["kitchen"])], drive[0].pose)
    k = 0
    assert f.alive[:, k].all()
    f.hc[0, k] = (8.0, 1.2)      # on the hallway the chair is about to drive
    f.hc[1, k] = (22.0, 5.0)     # where the kitchen really is, off the drive
    f.logw[:] = 0.0
    for step in drive:
        if step.region_id == "hall_1" and step.pose[0] > 12.0:
            break
        feed(f, step)
    w = f.weights()
    assert w[0] < 0.1 * w[1], w


def test_without_annotations_it_is_a_plain_semantic_mapper(model, drive):
    f = run(model, drive, annotate=False)
    assert np.allclose(f.weights(), 1 / 100) and f.resamples == 0
    msg = semantic_map_message(f, 0)
    # 100 identical particles travel as one, with all the weight
    assert msg.nparticles == 1 and msg.particles[0].weight == pytest.approx(1.0)
    for p in msg.particles:
        assert all(r.observed for r in p.regions)
        # the rooms seen through their doors from the hallway are in the map too, one region each
        assert [r.region_type for r in p.regions][:2] == ["office", "hallway"]
        assert sorted(r.region_type for r in p.regions) == rooms_met(paper_office(), drive)
        assert sorted(e.relation for e in p.edges) == ["transition", "transition"]
        assert p.ngroundings == 0
    ids = [r.id for r in msg.particles[0].regions]
    assert all(i < HYPOTHESIS_ID_BASE for i in ids)
    # the hallway's box covers the part of the hallway driven
    hall = next(r for r in msg.particles[0].regions if r.region_type == "hallway")
    ext = np.asarray(hall.extent)
    assert ext[:, 0].min() <= 2.0 and ext[:, 0].max() >= 22.0


def test_deterministic_given_a_seed(model, drive):
    a = semantic_map_message(run(model, drive, seed=3), 0).encode()
    b = semantic_map_message(run(model, drive, seed=3), 0).encode()
    c = semantic_map_message(run(model, drive, seed=4), 0).encode()
    assert a == b
    assert a != c


def test_hypothesis_ids_are_the_same_in_every_particle_and_survive_resampling(model, drive):
    f = run(model, drive, stop=lambda s: s.region_id == "hall_1" and s.pose[0] > 21)
    assert f.resamples >= 1
    msg = semantic_map_message(f, 0)
    expected = {hypothesis_id(COMMAND, s, r) for s, r in [("kitchen(down(hallway))", "figure"),
                                                            ("kitchen(down(hallway))", "landmark"),
                                                            ("down(hallway)", "landmark"),
                                                            ("kitchen", "figure")]}
    hyp_ids = {r.id for p in msg.particles for r in p.regions if not r.observed}
    assert hyp_ids and hyp_ids <= expected
    # the hallway was grounded: in nearly all the weight the hypothesis is gone
    # and "down" points at the real hallway
    real_hall = next(r.id for r in msg.particles[0].regions if r.region_type == "hallway")
    w_real = sum(p.weight for p in msg.particles
                 if {e.to_id for e in p.edges if e.relation == "down"} == {real_hall})
    assert w_real >= 0.95


# -- the pure pieces -------------------------------------------------------------

def test_symbols_parse_and_bad_ones_are_named():
    s = parse_symbol("kitchen(down(hallway))")
    assert (s.figure, s.relation, s.landmark) == ("kitchen", "down", "hallway")
    assert parse_symbol("down(hallway)").figure is None
    assert parse_symbol("kitchen").relation is None
    for bad, what in [("kitchn", "kitchn"), ("down(halway)", "halway"), ("kitchen(up(hallway))", "up"),
                      ("kitchen(", "expected")]:
        with pytest.raises(ValueError, match=what):
            parse_symbol(bad)


def test_hypothesis_ids_are_deterministic_and_distinct():
    a = hypothesis_id("c1", "kitchen(down(hallway))", "figure")
    assert a == hypothesis_id("c1", "kitchen(down(hallway))", "figure")
    assert a >= HYPOTHESIS_ID_BASE and a < 2 ** 31
    assert len({a, hypothesis_id("c1", "kitchen(down(hallway))", "landmark"),
                hypothesis_id("c2", "kitchen(down(hallway))", "figure")}) == 3


def test_dp_grounding_prefers_a_compatible_region_and_weighs_the_evidence():
    probs, evidence = dp_grounding(np.array([[1.0], [0.0], [0.001]]), alpha=0.05, base=0.1)
    assert probs[0, 0] > 0.99 and probs[1, 1] == 1.0 and probs[2, 1] > probs[2, 0]
    assert evidence[0] > 5 * evidence[2]
    assert evidence[1] == pytest.approx(1.0)


def test_systematic_resample_returns_indexes_in_proportion():
    rng = np.random.default_rng(0)
    w = np.array([0.5, 0.25, 0.25, 0.0])
    idx = systematic_resample(w, rng)
    assert sorted(np.bincount(idx, minlength=4).tolist()) == [0, 1, 1, 2]
    assert 3 not in idx
    assert effective_sample_size(np.ones(10)) == pytest.approx(10)


def test_appearance_likelihood_marginalises_validity():
    kitchen, hallway = REGION_TYPES.index("kitchen"), REGION_TYPES.index("hallway")
    args = dict(alive=np.array([[True], [True], [False]]), types=np.array([kitchen]),
                centers=np.array([[[0.0, 0.0]], [[30.0, 0.0]], [[0.0, 0.0]]]), angles=np.zeros((3, 1)),
                halves=np.full((3, 1, 2), 5.0), edge_m=0.3, v_max=0.9, epsilon=0.05)
    lik = appearance_likelihood(np.array([0.0, 0.0]), hallway, 1.0, **args)
    # the chair deep inside a kitchen hypothesis, seeing a hallway: 0.9 * 0.05 + 0.1
    assert lik[0] == pytest.approx(0.9 * 0.05 + 0.1, rel=1e-3)
    assert lik[1] == pytest.approx(1.0, abs=1e-6)     # far away: no evidence either way
    assert lik[2] == 1.0                              # no hypothesis
    same = appearance_likelihood(np.array([0.0, 0.0]), kitchen, 1.0, **args)
    assert same[0] == pytest.approx(1.0)


def test_a_room_seen_whole_weighs_the_hypotheses_by_how_much_of_them_lie_on_it():
    """eq. (10) for a sighted room (a lab box of 6 x 5 m): a kitchen hypothesis
    entirely on it pays the full factor, one half on it half the validity, one
    beside it nothing, and a lab hypothesis on it nothing (it may be that lab)."""
    kitchen, lab = REGION_TYPES.index("kitchen"), REGION_TYPES.index("lab")
    lab_box = (np.array([6.0, -2.5]), 0.0, np.array([3.0, 2.5]))
    centers = np.array([[[6.0, -2.5]], [[9.0, -2.5]], [[14.0, -2.5]], [[6.0, -2.5]]])
    args = dict(alive=np.ones((4, 1), bool), centers=centers, angles=np.full((4, 1), np.pi / 2),
                halves=np.full((4, 1, 2), 2.0), v_max=0.9, epsilon=0.05)
    lik = region_appearance_likelihood(lab_box, lab, 0.8, types=np.array([kitchen]), **args)
    full = 1.0 - 0.9 * 0.8 * 0.95
    assert lik[0] == pytest.approx(full)
    assert lik[1] == pytest.approx(1.0 - 0.5 * 0.9 * 0.8 * 0.95)     # half of it on the lab
    assert lik[2] == 1.0
    assert np.all(region_appearance_likelihood(lab_box, lab, 0.8, types=np.array([lab]), **args) == 1.0)
    dead = region_appearance_likelihood(lab_box, lab, 0.8, types=np.array([kitchen]),
                                        **{**args, "alive": np.zeros((4, 1), bool)})
    assert np.all(dead == 1.0)


def test_down_the_hallway_is_along_it_not_behind_the_office(model):
    world = paper_office()
    hall = box_from_points(world.region_by_id("hall_1").polygon, 0.0)
    kitchen = box_from_points(world.region_by_id("kitchen_1").polygon, 0.0)
    behind = (np.array([2.0, 10.0]), 0.0, np.array([2.0, 2.0]))
    robot = np.array([2.0, 5.0, -np.pi / 2])
    down = RELATIONS.index("down")
    l_kitchen = relation_likelihood(model, down, kitchen, hall, robot)
    l_behind = relation_likelihood(model, down, behind, hall, robot)
    assert l_kitchen > 0.7 and l_behind < 0.1


def test_bad_input_is_rejected_with_its_name_and_changes_nothing(model, drive):
    f = SemanticMapFilter(model, FilterParams(n_particles=10), seed=0)
    feed(f, drive[0])
    for sets, what in [([(0.7, ["kitchen"]), (0.6, ["hallway"])], "sum to 1.300"),
                       ([(0.0, ["kitchen"])], "probability > 0"),
                       ([(1.5, ["kitchen"])], "not in"),
                       ([(1.0, ["kitchen", "lab(beside(hallway))"])], "beside")]:
        with pytest.raises(ValueError, match=what):
            f.add_annotations("c9", sets, drive[0].pose)
    assert f.slots == [] and f.commands == []
    with pytest.raises(ValueError, match="garage"):
        f.add_node(1.0, 1.0, 0.0, "garage", True, 0.9, {})
    with pytest.raises(ValueError, match="tag 7"):
        f.add_sightings([(3, "lab", 0.0, 0.0), (7, "attic", 1.0, 1.0)], 0.9, (2.0, 5.0))
    assert f.seen == {}
    assert f.add_annotations("c9", [(1.0, ["kitchen"])], drive[0].pose)
    assert not f.add_annotations("c9", [(1.0, ["hallway"])], drive[0].pose)   # repeated: ignored
    assert [s.type for s in f.slots] == ["kitchen"]


def test_a_known_kitchen_anchors_the_hallway_it_is_down(model):
    """Said in the kitchen: the particles ground the figure to the visited
    kitchen and place the unseen hallway against it."""
    world = paper_office()
    kitchen = world.region_by_id("kitchen_1")
    f = SemanticMapFilter(model, FilterParams(n_particles=100), seed=0)
    tags = {t.id: tuple(t.at) for t in kitchen.tags}
    for y in (5.0, 4.0, 3.0):
        f.add_node(22.0, y, -np.pi / 2, "kitchen", y == 5.0, 0.9, tags)
    f.add_annotations(COMMAND, [(1.0, ["kitchen(down(hallway))"])], (22.0, 3.0, -np.pi / 2))
    lm = next(k for k, s in enumerate(f.slots) if s.role == "landmark")
    fig = next(k for k, s in enumerate(f.slots) if s.role == "figure")
    kid = next(iter(f.topo.regions))
    w = f.weights()
    on_kitchen = f.ref[:, fig] == kid
    assert w[on_kitchen].sum() >= 0.9
    # the hypothesised hallway touches the kitchen (within 3 m of its box)
    reg = f.topo.regions[kid]
    gap = box_gap(reg.center, reg.angle, reg.half, f.hc[:, lm], f.ha[:, lm], f.hh[:, lm])
    assert w[on_kitchen & (gap < 3.0)].sum() >= 0.8


@pytest.mark.parametrize("kitchen_xy, grounded_at_least, grounded_at_most", [
    ((22.0, 2.5), 0.9, 1.0),     # the kitchen at the hallway's far end, entered by its door: it is the one
    ((2.0, 10.0), 0.0, 0.2),     # a kitchen behind the office is not "down the hallway"
])
def test_a_visited_kitchen_is_grounded_only_if_it_fits_the_relation(model, drive, kitchen_xy,
                                                                    grounded_at_least, grounded_at_most):
    # every annotation set carries the relation (with a bare "kitchen" reading in
    # the distribution, a kitchen found near the chair rightly favours that reading)
    f = SemanticMapFilter(model, FilterParams(n_particles=100), seed=0)
    for i, step in enumerate(drive):
        # before the real kitchen is seen through its door (it would be in the map then)
        if (step.region_id == "hall_1" and step.pose[0] >= 22.0) or \
                any(t == "kitchen" for _, t, *_ in step.seen):
            break
        feed(f, step)
        if i == 0:
            f.add_annotations(COMMAND, [(1.0, ["kitchen", "kitchen(down(hallway))"])], step.pose)
    f.add_node(*kitchen_xy, np.pi / 2, "kitchen", True, 0.9, {})
    kid = f.topo.node_region[-1]
    assert f.topo.regions[kid].type == "kitchen"
    w = f.weights()
    # the relation's kitchen; a particle whose bare "kitchen" has a hypothesis of its own
    # (1 % of the mass before) may rightly ground that one to any kitchen
    fig = next(k for k, s in enumerate(f.slots) if s.symbol == "kitchen(down(hallway))" and s.role == "figure")
    grounded = w[f.grounded_to[:, fig] == kid].sum()
    assert grounded_at_least <= grounded <= grounded_at_most, grounded
