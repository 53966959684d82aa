"""DAgger end to end in composed simulation: the kinematic simulator, the
planner in `language` mode with the policy being learned, the expert
labelling every decision. The map the policy reasons over is the true map
(one sample) and the test itself publishes the behaviour the language
process would infer, so this exercises the learning loop alone."""
import numpy as np
import pytest

from procs import channels
from procs.planner.dagger import DaggerParams, dagger, plot_learning_curve
from procs.planner.directions import CORPUS_DIR, load_directions
from procs.planner.expert import Expert
from procs.planner.follower import FOLLOWING
from procs.planner.learning import LearnParams
from procs.planner.process import Planner
from procs.planner.rollout import DaggerHook, KnownMapSource, episode_result
from procs.planner.truemap import Frame
from procs.runtime import Composition
from sim.simulator import Simulator
from sim.world import load_world, shortest_path_length
from test_planner_process import behaviours


def true_map_episode(world, direction, method, seed, fidelity="kinematic", policy=None, expert=None,
                     beta=0.0, particles=None, charge_compute=False, max_time_s=150.0):
    start = direction.start_pose(world)
    frame = Frame.of(start)
    goal_type = world.region_by_id(direction.goal["region"]).type
    truth = []
    with Composition() as comp:
        sim = comp.add(Simulator, world, fidelity=fidelity, seed=seed, start_pose=start)
        hook = DaggerHook(expert, frame, beta, np.random.default_rng(seed), sim.true_pose) if expert else None
        comp.add(KnownMapSource, world, frame)
        planner = comp.add(Planner, method=method, policy=policy, on_decision=hook)
        probe = comp.bus("probe")
        probe.subscribe(channels.SIM_GROUND_TRUTH, lambda ch, m: truth.append((m.utime, m.pos[0], m.pos[1], 0.0)))
        comp.run_for(1.0)
        t0 = comp.clock.now()
        probe.publish(channels.BEHAVIORS, behaviours("d", [f"navigate(type:{goal_type})", "stop"]))
        comp.run_for(max_time_s, stop=lambda: planner.follower.state != FOLLOWING and planner.follower.command_id == "d")
        return episode_result(world, direction, method, seed, truth, planner.follower, "d",
                              comp.clock.now() - t0, shortest_path_length(world, start[:2], direction.goal),
                              sim.counts["collisions"], hook)


def test_dagger_learns_to_reach_the_goal_region(tmp_path):
    worlds = {}
    directions = [d for d in load_directions([CORPUS_DIR / "paper_office.yaml"], worlds) if d.id in ("po-01", "po-06")]
    assert len(directions) == 2
    params = DaggerParams(iterations=2, learn=LearnParams(epochs=20))
    policy, history, _ = dagger(directions, worlds, params, seed=0, run_episode=true_map_episode, progress=False)
    assert history[0].beta == 1.0 and history[1].beta == 0.5
    assert history[0].success_rate == 1.0                      # the expert alone reaches both goals
    assert history[1].states > history[0].states > 10          # aggregated over iterations
    assert history[-1].agreement >= 0.7
    assert history[-1].epoch_objective[-1] < history[0].epoch_objective[0]
    plot_learning_curve(history, tmp_path / "curve.png")
    assert (tmp_path / "curve.png").stat().st_size > 10_000
    # On its own states (beta = 0: the policy acts, the expert only labels),
    # the learned policy mostly takes the expert's action, and never touches a wall.
    w = worlds["paper_office"]
    run = true_map_episode(w, directions[1], "language", seed=5, policy=policy,
                           expert=Expert(w, directions[1]), beta=0.0)
    demos = run["demos"]
    own = np.mean([int(np.argmin(d.F @ policy.W)) == d.expert for d in demos])
    assert len(demos) >= 5 and own >= 0.6 and run["collisions"] == 0, (own, len(demos))
    one = DaggerParams(iterations=1, learn=LearnParams(epochs=5))
    w1, w2 = (dagger(directions[1:], worlds, one, seed=1, run_episode=true_map_episode, progress=False)[0].W
              for _ in range(2))
    assert np.array_equal(w1, w2) and np.abs(w1).sum() > 0    # deterministic under the seed


def test_expert_prefers_progress_to_a_short_step_back():
    """At the kitchen door, with the room still unknown to the mapper: a long
    action into the kitchen and a short one back along the hallway. The
    least length + cost-to-go alone is the step back (from whose end the
    step in is short again: the chair rocks in the doorway); the expert
    takes the one that brings it nearer."""
    from procs.planner.actions import Action
    from procs.planner.behaviour import behaviour_from_strings
    world = load_world("paper_office")
    direction = next(d for d in load_directions([CORPUS_DIR / "paper_office.yaml"]) if d.id == "po-01")
    expert = Expert(world, direction)
    chair = np.array([22.0, 1.4])
    def act(label, end, length):
        end = np.asarray(end, float)
        return Action("frontier", label, end, np.array([chair, end]), length, 0.0, 0.0)
    actions = [Action("stop", "stop", chair, chair[None], 0.0, 0.0, 0.0),
               act("back", [20.5, 1.2], 1.5), act("in", [22.0, 4.5], 6.0)]
    step = behaviour_from_strings(["navigate(type:kitchen)"]).steps[0]
    back, into = expert.cost_to_go([actions[1].end, actions[2].end])
    assert 1.5 + back < 6.0 + into                     # the bare criterion would step back
    assert expert.label(actions, chair, step, None, final=True) == 2
    assert Expert(world, direction, min_progress_m=np.inf).label(actions, chair, step, None, final=True) == 1
    # Regrets: stopping short fails; the ruled-out step back pays the
    # progress it does not make (its total alone is the lower); without the
    # rule, the step in costs the difference of the two totals.
    label, regret = expert.judge(actions, chair, step, None, final=True)
    assert label == 2 and regret[2] == 0.0 and np.isinf(regret[0]) and regret[1] == expert.min_progress_m
    _, regret = Expert(world, direction, min_progress_m=np.inf).judge(actions, chair, step, None, final=True)
    assert np.isinf(regret[0]) and regret[1] == 0.0
    assert regret[2] == pytest.approx(6.0 + into - 1.5 - back)
    # Once arrived, stop costs nothing and moving costs its way out and back.
    deep = np.array([21.0, 3.8])
    label, regret = expert.judge(actions, deep, step, None, final=True)
    assert label == 0 and regret[0] == 0.0 and (regret[1:] > 0).all()


def test_expert_cost_to_go_leads_where_it_counts_as_arrived():
    """Just inside the kitchen door the chair has not arrived (odometry
    drift would leave it in the doorway), so the cost-to-go is not 0 there:
    it is where arrival holds, arrive_inset_m in."""
    world = load_world("paper_office")
    d = next(d for d in load_directions([CORPUS_DIR / "paper_office.yaml"], {}) if d.id == "po-01")
    e = Expert(world, d)
    door, deep = np.array([22.0, 2.6]), np.array([21.0, 3.8])       # the kitchen spans y 2.4 to 7.4
    assert world.region_by_id("kitchen_1").contains(*door) and not e.arrived(door)
    assert e.cost_to_go(door)[0] == pytest.approx(e.inset - 0.2, abs=0.15)
    assert e.arrived(deep) and e.cost_to_go(deep)[0] == 0.0


def test_expert_sees_a_belief_grounded_to_the_wrong_room():
    """"go through the hallway to the office next to the kitchen", said in
    office_1: a belief whose step names office_1 (observed) misleads; one
    naming office_3, or a hypothesis anywhere, does not."""
    from procs.planner.behaviour import behaviour_from_strings
    from procs.planner.belief import Belief, Sample, box, make_region
    world = load_world("paper_office")
    direction = next(d for d in load_directions([CORPUS_DIR / "paper_office.yaml"]) if d.id == "po-16")
    expert = Expert(world, direction)
    step = behaviour_from_strings(["navigate(r5)"]).steps[0]
    start_office = make_region(5, "office", box(0.2, 2.6, 3.8, 7.2))
    office_3 = make_region(5, "office", box(16.5, 2.8, 19.5, 7.0))
    guess = make_region(5, "office", box(0.2, 2.6, 3.8, 7.2), observed=False)
    def belief(*regions_and_weights):
        samples = [Sample(w, {5: r}, [], i, {}) for i, (r, w) in enumerate(regions_and_weights)]
        return Belief(samples, np.zeros(0, int), np.zeros((0, 2)), -1, 0)
    same = lambda xy: np.asarray(xy, float)
    chair = np.array([2.0, 1.2])
    assert expert.misled(belief((start_office, 1.0)), step, chair, same, final=True) == 1.0
    assert expert.misled(belief((office_3, 1.0)), step, chair, same, final=True) == 0.0
    assert expert.misled(belief((guess, 1.0)), step, chair, same, final=True) == 0.0
    assert expert.misled(belief((start_office, 0.3), (office_3, 0.7)), step, chair, same,
                         final=True) == pytest.approx(0.3)
    # The odometry frame is moved into the world before judging.
    shifted = make_region(5, "office", box(10.5, 2.8, 13.5, 7.0))
    assert expert.misled(belief((shifted, 1.0)), step, chair, lambda xy: np.asarray(xy) + [6.0, 0.0],
                         final=True) == 0.0
