"""The paper's simulation experiment: "go to the kitchen that is down the
hallway" in paper_office, over several seeds, for the three methods, in
composed simulation (the whole stack: simulator, observer, mapper, language,
planner).

    .venv/bin/python benchmarks/planner_methods.py [--seeds 10] [--direction po-01] [--out DIR] [--workers 2]

Prints per method the success rate, distance (mean, std), time and SPL, the
ratio of the language method's mean distance to known_map's (target <=
1.15), writes DIR/results.json (FORMATS.md) and DIR/distances.png.
"""
import argparse
from functools import partial
from pathlib import Path

import numpy as np
from tqdm import tqdm

from procs.planner.directions import CORPUS_DIR, load_directions
from procs.planner.policy import DEFAULT_WEIGHTS, BeliefPolicy
from procs.planner.rollout import run_episode
from procs.tools.results import summarize, write_results
from procs.tools.workers import in_workers

METHODS = ("known_map", "language", "no_language")


def _episode(world, direction, fidelity, weights, extra, job) -> dict:
    method, seed = job
    policy = None if method == "known_map" else BeliefPolicy.load(weights)
    return run_episode(world, direction, method, seed, fidelity=fidelity, policy=policy, **extra)


def main(argv=None):
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("--seeds", type=int, default=10)
    ap.add_argument("--direction", default="po-01")
    ap.add_argument("--directions", default=str(CORPUS_DIR / "paper_office.yaml"))
    ap.add_argument("--weights", default=str(DEFAULT_WEIGHTS))
    ap.add_argument("--methods", nargs="+", default=list(METHODS), choices=METHODS)
    ap.add_argument("--fidelity", default="kinematic", choices=("kinematic", "fast"))
    ap.add_argument("--language-model", default=None, help="language model directory (default: committed)")
    ap.add_argument("--out", default="benchmarks/out/planner_methods")
    ap.add_argument("--workers", type=int, default=1, help="episodes run in this many processes")
    args = ap.parse_args(argv)
    worlds = {}
    direction = next(d for d in load_directions([args.directions], worlds) if d.id == args.direction)
    world = worlds[direction.world]
    extra = {"language_model_dir": args.language_model} if args.language_model else {}
    jobs = [(m, s) for m in args.methods for s in range(args.seeds)]
    episode = partial(_episode, world, direction, args.fidelity, args.weights, extra)
    runs = [None] * len(jobs)
    for i, run in tqdm(in_workers(episode, jobs, args.workers), total=len(jobs), desc="episodes", unit="run"):
        runs[i] = run
        tqdm.write(f"{run['method']:12s} seed {run['seed']}: success {run['success']}, {run['distance_m']:.1f} m, "
                   f"{run['time_s']:.1f} s, collisions {run['collisions']}")
    out = Path(args.out)
    fields = ("direction", "world", "method", "seed", "success", "stopped", "stop_pose", "distance_m",
              "time_s", "end_error_m", "shortest_m", "spl", "decision_ms_p50", "decision_ms_p99")
    write_results(out, args.fidelity, [{k: r[k] for k in fields} for r in runs])
    summary = summarize(runs)
    print(f"\n{direction.id} '{direction.text}' in {world.name}, {args.seeds} seeds, {args.fidelity}")
    print(f"{'method':12s} {'success':>8s} {'dist mean':>10s} {'dist std':>9s} {'time mean':>10s} {'spl':>6s} "
          f"{'collisions':>10s} {'decision p50/p99 ms':>20s}")
    for m in args.methods:
        s, rs = summary[m], [r for r in runs if r["method"] == m]
        print(f"{m:12s} {s['success_rate']:8.2f} {s['distance_m_mean']:10.2f} {s['distance_m_std']:9.2f} "
              f"{s['time_s_mean']:10.1f} {s['spl_mean']:6.2f} {sum(r['collisions'] for r in rs):10d} "
              f"{np.median([r['decision_ms_p50'] for r in rs]):9.1f}/{np.max([r['decision_ms_p99'] for r in rs]):.1f}")
    if "language" in summary and "known_map" in summary:
        print(f"language / known_map mean distance: "
              f"{summary['language']['distance_m_mean'] / summary['known_map']['distance_m_mean']:.3f} (target <= 1.15)")
    import matplotlib
    matplotlib.use("Agg")
    import matplotlib.pyplot as plt
    fig, ax = plt.subplots(figsize=(6, 3.5))
    ax.boxplot([[r["distance_m"] for r in runs if r["method"] == m] for m in args.methods])
    ax.set_xticks(range(1, len(args.methods) + 1), args.methods)     # boxplot's labels= is gone in matplotlib 3.11
    ax.axhline(runs[0]["shortest_m"], color="0.6", ls="--", lw=1, label="shortest path")
    ax.set_ylabel("distance driven (m)")
    ax.set_title(f"{direction.text} ({world.name}, {args.seeds} seeds)", fontsize=9)
    ax.legend(loc="upper left", fontsize=8)
    fig.tight_layout()
    fig.savefig(out / "distances.png", dpi=110)
    print(f"wrote {out / 'results.json'} and {out / 'distances.png'}")


if __name__ == "__main__":
    main()
