"""The belief-space policy on hand-built map samples: belief messages,
behaviours, features and moments (eqs. 11-13), the argmin policy (eq. 15),
max-margin learning (eqs. 16-20) and the most-likely-sample variant."""
import numpy as np
import pytest
from chairlcm import behavior_set_t, behavior_t, semantic_map_t

from procs.planner.actions import action_set
from procs.planner.behaviour import behaviour_from_msg, behaviour_from_strings, parse_constraint, parse_step
from procs.planner.belief import Belief, Region, Sample, belief_from_msg, belief_to_msg, box
from procs.planner.features import D, FEATURE_NAMES, action_features, belief_moments, feature_names
from procs.planner.gridplan import distances_from, nearest_free_cell, planning_grid
from procs.planner.learning import (TOWARD_TARGET, Demo, LearnParams, agreement, hinge_loss, load_demos,
                                    loss_augmented_action, margins, mean_loss, mean_regret, nonneg_mask,
                                    save_demos, subgradient, train_max_margin)
from procs.planner.policy import BeliefPolicy
from procs.planner.scenes import hypothesis_belief
from procs.planner.truemap import true_grid_msg
from sim.world import load_world


@pytest.fixture(scope="module")
def office():
    world = load_world("paper_office")
    g = true_grid_msg(world)
    cells = np.asarray(g.cells, np.int8).reshape(g.height, g.width)
    grid = planning_grid(cells, g.resolution, (g.origin_x, g.origin_y), inflation_m=0.38, pad_m=2.0)
    return world, grid


def _weights_on(name, value=1.0, K=3):
    W = np.zeros(K * D)
    W[FEATURE_NAMES.index(name)] = value
    return W


def test_belief_survives_lcm_encoding(office):
    world, _ = office
    b = hypothesis_belief(world, ["hall_1", "office_1"], "kitchen", [[22, 5], [10, -3]], [0.7, 0.3])
    b.node_ids, b.node_xy, b.current_node = np.array([0, 1]), np.array([[2.0, 5.0], [2.0, 1.2]]), 1
    b.samples[0].groundings = {77: 1}      # hypothesis 77 became the observed hallway
    back = belief_from_msg(semantic_map_t.decode(belief_to_msg(b).encode()))
    assert back.samples[0].region(77).type == "hallway" and back.samples[1].region(77) is None
    assert len(back.samples) == 2 and np.allclose(back.weights, [0.7, 0.3])
    k = back.samples[1].regions[100]
    assert k.type == "kitchen" and not k.observed and np.allclose(k.center, [10, -3])
    assert back.samples[0].regions[1].observed and back.samples[0].edges == [(100, 1, "down")]
    assert np.allclose(back.node_xy, b.node_xy) and back.current_node == 1
    assert back.most_likely().samples[0].regions[100].center.tolist() == [22, 5]


def test_behaviours_parse_and_bad_ones_are_named():
    b = behaviour_from_strings(["navigate(r3)"], ["r3(down(r1))"])
    assert [s.action for s in b.steps] == ["navigate", "stop"]
    assert b.constraints_on(b.steps[0])[0].relation == "down"
    sub = parse_step("navigate(down(r1))")
    assert (sub.target.region_id, sub.relation) == (1, "down")
    assert behaviour_from_strings(["navigate(down(r1))"]).constraints_on(sub)[0].landmark == sub.target
    assert parse_step("navigate(type:kitchen)").target.type == "kitchen"
    assert parse_step("turn(left)").direction == "left"
    for bad in ("fly(r3)", "navigate()", "navigate(kitchen)", "turn(up)", "navigate(under(r1))"):
        with pytest.raises(ValueError, match="step"):
            parse_step(bad)
    with pytest.raises(ValueError, match="relation"):
        parse_constraint("r3(under(r1))")
    msg = behavior_set_t()
    msg.command_id = "c9"
    good, bad = behavior_t(), behavior_t()
    bad.p, bad.steps, bad.nsteps = 0.9, ["jump(r1)"], 1
    good.p, good.steps, good.nsteps = 0.1, ["navigate(r2)", "stop"], 2
    msg.behaviors, msg.n = [bad, good], 2
    assert behaviour_from_msg(msg).steps[0].target.region_id == 2
    msg.behaviors, msg.n = [bad], 1
    with pytest.raises(ValueError, match="c9.*jump"):
        behaviour_from_msg(msg)


def test_moments_are_weighted_mean_and_central_moments():
    rng = np.random.default_rng(1)
    phi = rng.normal(size=(5, 7, D))
    w = rng.random(7)
    F = belief_moments(phi, w, K=3)
    p = w / w.sum()
    m1 = (phi * p[None, :, None]).sum(1)
    assert np.allclose(F[:, :D], m1)
    assert np.allclose(F[:, D:2 * D], (((phi - m1[:, None]) ** 2) * p[None, :, None]).sum(1))
    assert np.allclose(F[:, 2 * D:], (((phi - m1[:, None]) ** 3) * p[None, :, None]).sum(1))
    one = belief_moments(phi[:, :1], [1.0], K=3)
    assert np.allclose(one[:, D:], 0) and np.allclose(one[:, :D], phi[:, 0])


def _hallway_state(office, centers, weights):
    world, grid = office
    chair = np.array([12.0, 1.2])
    b = hypothesis_belief(world, ["hall_1"], "kitchen", centers, weights)
    field = distances_from(grid, nearest_free_cell(grid, chair))
    actions = action_set(b, field, chair, [[2.0, 1.2], [22.5, 1.2]])
    beh = behaviour_from_strings(["navigate(r100)"], ["r100(down(r1))"])
    return b, actions, beh, chair


def test_features_describe_action_and_landmark(office):
    b, actions, beh, chair = _hallway_state(office, [[22.0, 5.0]], [1.0])
    phi = action_features(actions, b, beh.steps[0], beh, chair)
    assert phi.shape == (len(actions), 1, D)
    col = FEATURE_NAMES.index
    east = next(i for i, a in enumerate(actions) if a.label == "frontier(1)")
    west = next(i for i, a in enumerate(actions) if a.label == "frontier(0)")
    to_k = next(i for i, a in enumerate(actions) if a.label == "region(r100)")
    assert phi[east, 0, col("d_delta")] < 0 < phi[west, 0, col("d_delta")]
    assert phi[to_k, 0, col("end_inside")] == 1 and phi[to_k, 0, col("enters")] == 1
    assert phi[east, 0, col("c_inside_frac")] > 0.9          # down the hallway, inside it
    assert phi[0, 0, col("is_stop")] == 1 and phi[0, 0, col("length")] == 0
    assert phi[0, 0, col("stop_arrival")] == 0 and phi[0, 0, col("stop_dist")] > 0
    assert phi[to_k, 0, col("length")] * 10 == pytest.approx(actions[to_k].length)
    assert actions[to_k].turn > 1.0                          # it turns north into the room


@pytest.mark.parametrize("depth_m, arrival", [(0.1, 0.2), (0.25, 0.5), (1.0, 1.0)])
def test_stop_counts_towards_arrival_with_the_depth_inside(office, depth_m, arrival):
    """Stop's arrival feature ramps from 0 at the landmark's edge to 1 at the
    depth where the expert stops: a 0/1 "inside" made stop as good just past
    a mapped kitchen's edge, where the chair crossed its door, as in it."""
    # the chair at (12, 1.2), a 3 m square kitchen whose south edge lies depth_m below it
    b, actions, beh, chair = _hallway_state(office, [[12.0, 1.2 - depth_m + 1.5]], [1.0])
    phi = action_features(actions, b, beh.steps[0], beh, chair)
    col = FEATURE_NAMES.index
    assert phi[0, 0, col("stop_arrival")] == pytest.approx(arrival)
    assert phi[0, 0, col("stop_depth")] == pytest.approx(depth_m)


def test_belief_space_reasoning_differs_from_most_likely_sample(office):
    # 60% of the mass says the kitchen is east (split over two samples), the
    # single most likely sample (40%) says west.
    b, actions, beh, chair = _hallway_state(office, [[21.0, 4.0], [22.5, 5.0], [3.0, -3.0]], [0.3, 0.3, 0.4])
    frontiers = [i for i, a in enumerate(actions) if a.kind == "frontier"]
    W = _weights_on("d_end")
    full = BeliefPolicy(W, belief_space=True)
    ml = BeliefPolicy(W, belief_space=False)
    c_full = full.costs(full.features(actions, b, beh.steps[0], beh, chair))[frontiers]
    c_ml = ml.costs(ml.features(actions, b, beh.steps[0], beh, chair))[frontiers]
    east = [actions[i].label for i in frontiers].index("frontier(1)")
    assert int(np.argmin(c_full)) == east and int(np.argmin(c_ml)) != east


def test_subgradient_matches_loss_and_learning_recovers_expert():
    rng = np.random.default_rng(3)
    W_true = rng.normal(size=3 * D)
    demos = []
    for _ in range(60):
        F = rng.normal(size=(int(rng.integers(4, 12)), 3 * D))
        demos.append(Demo(F, int(np.argmin(F @ W_true))))
    W = rng.normal(size=3 * D) * 0.1
    d = demos[0]
    a = loss_augmented_action(W, d)
    margin = np.ones(len(d.F))
    margin[d.expert] = 0
    assert a == int(np.argmin(d.F @ W - margin))
    # The hinge loss is linear in W near a point with a unique loss-augmented argmin.
    g = subgradient(W, d, lam=0.0)
    e = rng.normal(size=W.shape) * 1e-6
    assert hinge_loss(W + e, d) - hinge_loss(W, d) == pytest.approx(g @ e, rel=1e-3, abs=1e-12)
    params = LearnParams(lam=1e-4, alpha0=0.5, gamma=0.5, epochs=40)
    before = mean_loss(np.zeros(3 * D), demos, params.lam)
    W_fit, curve, t = train_max_margin(demos, np.zeros(3 * D), params, np.random.default_rng(0))
    assert t == 40 * len(demos)
    assert curve[-1] < 0.25 * before
    assert agreement(W_fit, demos) >= 0.9
    W_again, _, _ = train_max_margin(demos, np.zeros(3 * D), params, np.random.default_rng(0))
    assert np.array_equal(W_fit, W_again)                    # deterministic under a seed


def test_the_weights_of_the_distances_to_the_target_are_kept_nonnegative():
    # An expert that always takes the action ending farthest from the target
    # (as paper_office's did, its kitchen beyond the hypotheses) teaches the
    # free learner a negative weight on the expected end distance; the
    # projected one keeps it at 0 and still fits the rest (the length, which
    # the expert weighs twice as much).
    names = feature_names(3)
    col = {n: i for i, n in enumerate(names)}
    rng = np.random.default_rng(4)
    demos = []
    for _ in range(80):
        F = np.zeros((5, 3 * D))
        F[:, col["M1.d_end"]] = rng.uniform(0, 2, 5)
        F[:, col["M2.d_end"]] = rng.uniform(0, 1, 5)
        F[:, col["M1.length"]] = rng.uniform(0, 2, 5)
        score = 2 * F[:, col["M1.length"]] - F[:, col["M1.d_end"]] - F[:, col["M2.d_end"]]
        demos.append(Demo(F, int(np.argmin(score))))
    free, _, _ = train_max_margin(demos, np.zeros(3 * D), LearnParams(epochs=20), np.random.default_rng(0))
    kept, _, _ = train_max_margin(demos, np.zeros(3 * D), LearnParams(epochs=20, nonneg=TOWARD_TARGET),
                                  np.random.default_rng(0), names=names)
    assert free[col["M1.d_end"]] < -0.1 and free[col["M2.d_end"]] < -0.1
    mask = nonneg_mask(names, TOWARD_TARGET)
    assert mask.sum() == 8 and (kept[mask] >= 0).all()
    assert kept[col["M1.length"]] > 1.0                      # the free part is still learned
    assert agreement(kept, demos) > 0.5 > 1 / 5
    with pytest.raises(ValueError, match="names"):
        train_max_margin(demos, np.zeros(3 * D), LearnParams(epochs=1, nonneg=TOWARD_TARGET),
                         np.random.default_rng(0))
    with pytest.raises(ValueError, match="'M1.d_far'"):
        nonneg_mask(names, ("M1.d_far",))


def twin_demos(rng, n=200):
    """States like the chair's between two places 1.5 m apart on the way:
    two actions with the same features, the expert taking either (0.1 m
    apart on the true map), and bad actions (a wrong turn, 8 m worse)."""
    demos = []
    for _ in range(n):
        good = rng.normal(size=3 * D)
        bad = rng.normal(size=(3, 3 * D))
        bad[:, 0] = good[0] + 2.0            # longer: the feature that tells them apart
        F = np.vstack([good, good, bad])
        expert = int(rng.integers(2))
        regret = np.array([0.1, 0.1, 8.0, 8.0, 8.0])
        regret[expert] = 0.0
        demos.append(Demo(F, expert, regret))
    return demos


def test_cost_sensitive_margin_spares_near_equal_actions():
    d = Demo(np.zeros((4, 3 * D)), 1, np.array([np.inf, 0.0, 0.4, 7.0]))
    assert np.array_equal(margins(d), [1, 0, 1, 1])                 # the paper's 0/1 margin
    assert np.allclose(margins(d, 2.0), [1, 0, 0.2, 1])
    assert np.array_equal(margins(Demo(d.F, 1), 2.0), [1, 0, 1, 1])  # no regrets: 0/1
    # With the 0/1 margin no W can separate the expert's action from its
    # twin: every state costs at least 1, whatever it learns. The
    # cost-sensitive margin asks only for the 0.1 m it costs.
    demos = twin_demos(np.random.default_rng(5))
    for scale, floor in ((0.0, 1.0), (2.0, 0.05)):
        params = LearnParams(lam=1e-4, epochs=20, regret_scale_m=scale)
        W, curve, _ = train_max_margin(demos, np.zeros(3 * D), params, np.random.default_rng(0))
        assert curve[-1] >= floor - 1e-9
        if scale:
            assert curve[-1] < 2 * floor                      # the bad actions are ranked below
            assert mean_regret(W, demos) <= 0.1


def test_demos_round_trip_and_bad_files(tmp_path):
    rng = np.random.default_rng(1)
    demos = twin_demos(rng, n=5) + [Demo(rng.normal(size=(3, 3 * D)), 2)]
    save_demos(tmp_path / "d.npz", demos)
    back = load_demos(tmp_path / "d.npz")
    assert len(back) == 6 and back[-1].regret is None
    for a, b in zip(demos, back):
        assert np.array_equal(a.F, b.F) and a.expert == b.expert
    assert all(np.array_equal(a.regret, b.regret) for a, b in zip(demos[:5], back[:5]))
    (tmp_path / "junk.npz").write_bytes(b"not a zip")
    with pytest.raises(ValueError, match="junk.npz"):
        load_demos(tmp_path / "junk.npz")
    z = dict(np.load(tmp_path / "d.npz"))
    z["expert"][0] = 99
    np.savez(tmp_path / "bad.npz", **z)
    with pytest.raises(ValueError, match="bad.npz.*do not fit"):
        load_demos(tmp_path / "bad.npz")


def test_policy_weights_round_trip_and_bad_files(tmp_path):
    p = BeliefPolicy(np.arange(3 * D, dtype=float), meta={"seed": 0})
    path = tmp_path / "w.json"
    p.save(path)
    q = BeliefPolicy.load(path)
    assert np.array_equal(q.W, p.W) and q.meta == {"seed": 0}
    (tmp_path / "bad.json").write_text('{"K": 3, "features": ["x"], "weights": [1]}')
    with pytest.raises(ValueError, match="bad.json.*features"):
        BeliefPolicy.load(tmp_path / "bad.json")
    (tmp_path / "junk.json").write_text("not json")
    with pytest.raises(ValueError, match="junk.json"):
        BeliefPolicy.load(tmp_path / "junk.json")


def test_an_action_towards_an_unreachable_region_moves_the_chair():
    """A hypothesis inside a closed room: the action heads for the reachable
    cell nearest it; from where that ends, choosing it again must not be
    possible (a region action ending 0.65 m away would hold the chair still)."""
    cells = np.zeros((100, 100), np.int8)                 # 10 m x 10 m at 0.1 m, free
    cells[60, 60:91] = cells[90, 60:91] = cells[60:91, 60] = cells[60:91, 90] = 100   # closed room
    grid = planning_grid(cells, 0.1, (0.0, 0.0), inflation_m=0.38)
    room = Region(1, "office", True, np.array([7.5, 7.5]), box(7.0, 7.0, 8.0, 8.0), np.eye(2) * 0.01)
    around = Region(2, "hallway", True, np.array([5.0, 5.0]), box(0.0, 0.0, 10.0, 10.0))  # no places
    belief = Belief([Sample(1.0, {1: room, 2: around}, [], 0)])
    labels = lambda chair: [a.label for a in action_set(belief, distances_from(grid, nearest_free_cell(grid, chair)),
                                                        np.array(chair), [])]
    assert "region(r1)" in labels([2.0, 7.5])
    assert labels([7.5, 5.0]) == ["stop"]
    open_room = planning_grid(np.where(np.arange(100)[:, None] == 60, 0, cells).astype(np.int8), 0.1,
                              (0.0, 0.0), inflation_m=0.38)         # its south wall gone: enterable
    field = distances_from(open_room, nearest_free_cell(open_room, [7.5, 5.0]))
    assert [a.label for a in action_set(belief, field, np.array([7.5, 5.0]), [])] == ["stop", "region(r1)"]


def test_a_room_seen_whole_through_its_door_can_be_entered():
    """From a hallway, a room seen through its open door: no frontier (the
    LIDAR saw it all) and no region yet (the observer names the region the
    chair is in); a place inside it is an action, none lies in the hallway,
    which the map already covers, or behind a wall."""
    cells = np.full((100, 100), -1, np.int8)              # 10 m x 10 m at 0.1 m, unknown
    cells[0:31, :] = 0                                     # the hallway, y < 3 m
    cells[30, :] = 100
    cells[30, 40:50] = 0                                   # the door, x 4-5 m
    cells[31:70, 20:71] = 0                                # the room, x 2-7 m, y 3-7 m
    cells[70, 20:71] = cells[30:71, 20] = cells[30:71, 70] = 100
    grid = planning_grid(cells, 0.1, (0.0, 0.0), inflation_m=0.3)
    hallway = Region(1, "hallway", True, np.array([5.0, 1.5]), box(0.0, 0.0, 10.0, 3.0))
    belief = Belief([Sample(1.0, {1: hallway}, [], 0)], np.array([0]), np.array([[4.5, 1.5]]))
    chair = np.array([4.5, 1.5])
    actions = action_set(belief, distances_from(grid, nearest_free_cell(grid, chair)), chair, [])
    ends = np.array([a.end for a in actions if a.kind == "place"])
    assert len(ends) >= 2
    assert ((ends[:, 0] > 2.0) & (ends[:, 0] < 7.0) & (ends[:, 1] > 3.5) & (ends[:, 1] < 7.0)).all(), ends
    assert all(np.hypot(*(a.end - chair)) >= 1.0 for a in actions if a.kind != "stop")


def test_no_region_action_ends_where_the_controller_would_be_done_at_once():
    """Inside a region, 0.4 m from where its action would end (1.5 m in from
    the wall): no action, since the controller would finish it at once and
    the policy could choose it again and again; 1 m from it there is one."""
    grid = planning_grid(np.zeros((100, 100), np.int8), 0.1, (0.0, 0.0), inflation_m=0.38)
    room = Region(1, "office", True, np.array([5.0, 5.0]), box(2.0, 2.0, 8.0, 8.0))
    belief = Belief([Sample(1.0, {1: room}, [], 0)])
    def region_ends(chair):
        field = distances_from(grid, nearest_free_cell(grid, chair))
        return [a for a in action_set(belief, field, np.array(chair), []) if a.kind == "region"]
    assert region_ends([5.0, 3.1]) == []
    (a,) = region_ends([5.0, 2.5])
    assert a.end[1] == pytest.approx(3.5, abs=0.11) and a.length == pytest.approx(1.0, abs=0.15)
