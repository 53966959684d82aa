"""Time one planner decision: all actions, all particles, K = 3 moments.

The scene is paper_office's true plan as the occupancy grid, the chair in
the hallway, 20 visited nodes, 4 frontiers, and N particles each holding the
seen regions and a hypothesized kitchen at a different place (the mapper's
state early in "go to the kitchen down the hallway").

    .venv/bin/python benchmarks/planner_decision.py [--particles 100] [--repeats 50]

Prints the median and 99th percentile of the policy's part (features over
every action and particle, moments, costs, argmin) and of the whole decision
(adding the Dijkstra over the planning grid and building A_t), in wall time
and in the CPU time of the deciding thread (steadier on a shared machine:
other jobs stretch the wall time), and the load average before and after.
"""
import argparse
import os
import time

import numpy as np

from procs.planner.actions import action_set
from procs.planner.behaviour import behaviour_from_strings
from procs.planner.features import D
from procs.planner.gridplan import distances_from, nearest_free_cell, planning_grid
from procs.planner.policy import BeliefPolicy
from procs.planner.scenes import hypothesis_belief, random_hypotheses
from procs.planner.truemap import true_grid_msg
from sim.world import load_world


def main(argv=None):
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("--particles", type=int, default=100)
    ap.add_argument("--repeats", type=int, default=50)
    ap.add_argument("--seed", type=int, default=0)
    args = ap.parse_args(argv)
    rng = np.random.default_rng(args.seed)
    world = load_world("paper_office")
    g = true_grid_msg(world)
    grid = planning_grid(np.asarray(g.cells, np.int8).reshape(g.height, g.width), g.resolution,
                         (g.origin_x, g.origin_y), inflation_m=0.38, pad_m=4.0)
    centers, w = random_hypotheses(rng, args.particles, (8, 3), (24, 7))
    belief = hypothesis_belief(world, ["office_1", "hall_1", "office_2", "lab_1"], "kitchen", centers, w)
    belief.node_ids = np.arange(20)
    belief.node_xy = np.column_stack([np.linspace(1, 8, 20), np.full(20, 1.2)])
    frontiers = [[9.5, 1.2], [9.0, 4.0], [10.0, -2.0], [12.0, 1.0]]
    chair = np.array([8.0, 1.2])
    beh = behaviour_from_strings(["navigate(r100)"], ["r100(down(r2))"])
    policy = BeliefPolicy(rng.normal(size=3 * D), K=3)
    wall = {"whole": [], "part": []}
    cpu = {"whole": [], "part": []}
    load = os.getloadavg()[0]
    for _ in range(args.repeats):
        t0, c0 = time.perf_counter(), time.thread_time()
        field = distances_from(grid, nearest_free_cell(grid, chair))
        actions = action_set(belief, field, chair, frontiers)
        t1, c1 = time.perf_counter(), time.thread_time()
        policy.decide(actions, belief, beh.steps[0], beh, chair)
        t2, c2 = time.perf_counter(), time.thread_time()
        wall["whole"].append((t2 - t0) * 1e3)
        wall["part"].append((t2 - t1) * 1e3)
        cpu["whole"].append((c2 - c0) * 1e3)
        cpu["part"].append((c2 - c1) * 1e3)
    print(f"particles {args.particles}, actions {len(actions)}, K 3, features {3 * D}, "
          f"grid {grid.shape[1]}x{grid.shape[0]} cells of {grid.resolution} m, "
          f"load {load:.2f} before, {os.getloadavg()[0]:.2f} after")
    for key, what in (("part", "policy decision (features, moments, argmin)"),
                      ("whole", "whole decision (+ Dijkstra and A_t)        ")):
        print(f"{what}: median {np.median(wall[key]):.2f} ms, p99 {np.percentile(wall[key], 99):.2f} ms wall; "
              f"median {np.median(cpu[key]):.2f} ms, p99 {np.percentile(cpu[key], 99):.2f} ms CPU")

if __name__ == "__main__":
    main()
