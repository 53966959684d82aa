"""`chair planner train`: learn the belief-space policy by DAgger in composed simulation.

    chair planner train --directions procs/planner/directions/*.yaml --iterations 4 --seed 0

writes the weights (default procs/planner/model/policy.json), the learning
curve beside them (learning_curve.png) and the per-iteration numbers
(training.json). The committed weights were built by the command in
procs/planner/model/README.md.
"""
import json
import shlex
import sys
from pathlib import Path

from .learning import TOWARD_TARGET, LearnParams
from .policy import DEFAULT_WEIGHTS


def add_arguments(parser):
    sub = parser.add_subparsers(dest="action", required=True, metavar="ACTION")
    t = sub.add_parser("train", help="DAgger with the max-margin loss on a direction corpus",
                       description=__doc__.split("\n")[0])
    t.add_argument("--directions", nargs="+", required=True, metavar="FILE",
                   help="directions files (FORMATS.md), e.g. procs/planner/directions/*.yaml")
    t.add_argument("--iterations", type=int, default=4, help="DAgger iterations (default 4; 0: only --demos)")
    t.add_argument("--seed", type=int, default=0, help="seed of episodes and SGD order (default 0)")
    t.add_argument("--out", default=str(DEFAULT_WEIGHTS), help="weights file (default %(default)s)")
    t.add_argument("--fidelity", choices=("kinematic", "fast"), default="kinematic",
                   help="simulator fidelity of the rollouts (default kinematic)")
    t.add_argument("--particles", type=int, default=None, help="mapper particles (default: the mapper's)")
    t.add_argument("--beta0", type=float, default=1.0, help="probability of the expert acting at iteration 1")
    t.add_argument("--decay", type=float, default=0.5, help="beta_i = beta0 * decay^i (default 0.5)")
    t.add_argument("--lam", type=float, default=1e-3, help="regulariser lambda, eq. (18)")
    t.add_argument("--alpha0", type=float, default=0.5, help="step size alpha0 (alpha_t = alpha0 / t^gamma)")
    t.add_argument("--gamma", type=float, default=0.5, help="step size decay exponent gamma")
    t.add_argument("--epochs", type=int, default=30, help="passes over the aggregate per iteration")
    t.add_argument("--regret-scale", type=float, default=LearnParams.regret_scale_m, metavar="M",
                   help="cost-sensitive margin min(1, regret / M) (learning.py); 0: the paper's 0/1 margin "
                        "(default %(default)s)")
    t.add_argument("--toward-target", action="store_true",
                   help="keep the weights of the distances to the step's target (learning.TOWARD_TARGET) >= 0, "
                        "so that no cost falls as an action ends farther from it (default: every weight free, "
                        "as the paper)")
    t.add_argument("--save-demos", metavar="FILE.npz",
                   help="also write the aggregate of labelled states after each iteration "
                        "(retrain from it with --demos)")
    t.add_argument("--demos", nargs="+", metavar="FILE.npz", default=[],
                   help="start the aggregate with these saved states; with --iterations 0, train on them alone")
    t.add_argument("--max-time", type=float, default=240.0, metavar="S",
                   help="give up an episode after S simulated seconds (default %(default)s)")
    t.add_argument("--workers", type=int, default=1, help="episodes run in this many processes (default 1)")
    t.add_argument("--only", nargs="*", metavar="ID", help="train on these direction ids only")
    t.add_argument("--true-map", action="store_true",
                   help="roll out on the true map (one sample) instead of the mapper's distribution: "
                        "much faster, but the policy never sees hypothesized regions")
    t.add_argument("--language-model", default=None, metavar="DIR",
                   help="language model directory (default: the committed one)")


def run(args) -> int:
    from .dagger import DaggerParams, dagger, plot_learning_curve
    from .directions import DirectionsError, load_directions
    from .learning import load_demos, save_demos
    from .rollout import run_episode
    worlds = {}
    try:
        directions = load_directions(args.directions, worlds)
    except DirectionsError as exc:
        print(f"chair planner train: invalid directions:\n{exc}", file=sys.stderr)
        return 2
    if args.only:
        directions = [d for d in directions if d.id in set(args.only)]
    try:
        demos = [d for path in args.demos for d in load_demos(path)]
    except ValueError as exc:
        print(f"chair planner train: {exc}", file=sys.stderr)
        return 2
    if not directions and not (demos and args.iterations == 0):
        print("chair planner train: no directions to train on", file=sys.stderr)
        return 2
    if args.iterations == 0 and not demos:
        print("chair planner train: --iterations 0 needs --demos", file=sys.stderr)
        return 2
    params = DaggerParams(iterations=args.iterations, beta0=args.beta0, decay=args.decay,
                          fidelity=args.fidelity, particles=args.particles, max_time_s=args.max_time,
                          learn=LearnParams(lam=args.lam, alpha0=args.alpha0, gamma=args.gamma, epochs=args.epochs,
                                            regret_scale_m=args.regret_scale,
                                            **({"nonneg": TOWARD_TARGET} if args.toward_target else {})))
    extra = {"language_model_dir": args.language_model} if args.language_model else {}
    if args.true_map:
        extra["true_map"] = True
    def saved(stats, aggregate):
        if args.save_demos:
            save_demos(args.save_demos, aggregate)
    policy, history, _ = dagger(directions, worlds, params, args.seed, run_episode, workers=args.workers,
                                demos=demos, after_iteration=saved, **extra)
    out = Path(args.out)
    out.parent.mkdir(parents=True, exist_ok=True)
    policy.meta["command"] = "chair " + shlex.join(sys.argv[1:])
    policy.meta["directions"] = sorted({d.source.split(":")[0] for d in directions})
    policy.save(out)
    plot_learning_curve(history, out.with_name("learning_curve.png"))
    (out.with_name("training.json")).write_text(json.dumps(policy.meta, indent=1) + "\n")
    for h in history:
        print(f"iteration {h.iteration}: beta {h.beta:.2f}, rollout success {h.success_rate:.2f}, "
              f"states {h.states} (+{h.new_states}, {h.misled_states} misled not labelled), "
              f"objective {h.objective:.4f}, agreement {h.agreement:.3f}, regret {h.regret_m:.2f} m")
    print(f"wrote {out}, {out.with_name('learning_curve.png')}, {out.with_name('training.json')}")
    return 0
