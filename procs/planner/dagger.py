"""DAgger (Ross et al. 2011) for the belief-space policy.

Iteration i rolls out, on every training direction, the mixture that runs
the expert's action with probability beta_i = beta0 * decay^i and the
current policy's otherwise; the expert labels every state visited (all
decisions, whoever acted); the labelled states are aggregated with those of
the earlier iterations and the weights are retrained on the aggregate by
the max-margin subgradient method (learning.py, eqs. (16)-(20)).
Deterministic under a seed: episodes run on the simulated clock without
charging compute time, each with its own seed, so the result does not
depend on how many worker processes run them.
"""
from dataclasses import asdict, dataclass, field
from functools import partial

import numpy as np
from tqdm import tqdm

from ..tools.workers import in_workers
from .expert import Expert
from .features import D, feature_names
from .learning import LearnParams, agreement, mean_loss, mean_regret, train_max_margin
from .policy import BeliefPolicy


@dataclass
class DaggerParams:
    iterations: int = 4
    beta0: float = 1.0
    decay: float = 0.5
    K: int = 3
    fidelity: str = "kinematic"
    particles: int | None = None
    max_time_s: float = 240.0    # per episode: beyond it a stuck policy only repeats its states
    learn: LearnParams = field(default_factory=LearnParams)


@dataclass
class IterationStats:
    iteration: int
    beta: float
    episodes: int
    success_rate: float
    new_states: int
    misled_states: int         # visited but not labelled: the belief grounded the step wrongly (Expert.misled)
    states: int
    objective: float           # eq. (18) on the aggregate, after retraining
    agreement: float           # share of aggregate states where policy = expert
    regret_m: float            # mean regret of the policy's choice on the aggregate (m, each capped at 10)
    epoch_objective: list


_experts: dict = {}     # per worker process: building an expert costs a few distance fields


def _episode(run_episode, episode_kw, task) -> dict:
    """One DAgger rollout (a worker's task): the mixture policy acts, the expert labels."""
    world, direction, seed, W, beta, params = task
    key = (world.name, direction.id)
    if key not in _experts:
        _experts[key] = Expert(world, direction)
    return run_episode(world, direction, "language", seed=seed, fidelity=params.fidelity,
                       policy=BeliefPolicy(W, params.K), expert=_experts[key], beta=beta,
                       particles=params.particles, charge_compute=False, max_time_s=params.max_time_s,
                       **episode_kw)


def dagger(directions, worlds: dict, params: DaggerParams, seed: int, run_episode, progress: bool = True,
           workers: int = 1, demos=(), after_iteration=None, **episode_kw) -> tuple:
    """Train from scratch; returns (policy, [IterationStats], aggregate demos).
    episode_kw go to run_episode; workers > 1 runs an iteration's episodes
    in that many processes (run_episode must then be a module-level
    function). demos: states labelled before (a saved aggregate) to start
    the aggregate with; with iterations = 0 the weights are trained on them alone.
    after_iteration(stats, demos) is called after each retraining (to save
    the aggregate as it grows: a long training may be cut short)."""
    rng = np.random.default_rng(seed)
    W = np.zeros(params.K * D)
    t = 0
    demos, history = list(demos), []
    if demos and not params.iterations:
        W, curve, t = train_max_margin(demos, W, params.learn, rng, t, feature_names(params.K))
        history.append(_stats(0, 0.0, 0, 0.0, 0, 0, demos, W, params.learn, curve))
    episode = partial(_episode, run_episode, episode_kw)
    for it in range(params.iterations):
        beta = params.beta0 * params.decay ** it
        tasks = [(worlds[d.world], d, seed * 100003 + it * 1009 + k, W, beta, params)
                 for k, d in enumerate(directions)]
        runs = [None] * len(tasks)
        bar = tqdm(total=len(tasks), desc=f"DAgger {it + 1}/{params.iterations} beta={beta:.2f}",
                   disable=not progress, unit="dir")
        for k, run in in_workers(episode, tasks, workers):
            runs[k] = run
            bar.update(1)
            bar.set_postfix(success=f"{sum(r['success'] for r in runs if r)}/{bar.n}")
        bar.close()
        new = [demo for run in runs for demo in run["demos"]]     # in direction order, whatever finished first
        demos.extend(new)
        successes = sum(r["success"] for r in runs)
        W, curve, t = train_max_margin(demos, W, params.learn, rng, t, feature_names(params.K))
        history.append(_stats(it + 1, beta, len(directions), successes / max(len(directions), 1),
                              len(new), sum(r.get("misled_states", 0) for r in runs), demos, W, params.learn, curve))
        if after_iteration is not None:
            after_iteration(history[-1], demos)
    meta = {"seed": seed, "dagger": {k: v for k, v in asdict(params).items() if k != "learn"},
            "learn": asdict(params.learn), "states": len(demos),
            "history": [asdict(h) for h in history]}
    return BeliefPolicy(W, params.K, meta=meta), history, demos


def _stats(iteration, beta, episodes, success_rate, new, misled, demos, W, learn: LearnParams, curve) -> IterationStats:
    return IterationStats(iteration, beta, episodes, success_rate, new, misled, len(demos),
                          mean_loss(W, demos, learn.lam, learn.regret_scale_m), agreement(W, demos),
                          mean_regret(W, demos), curve)


def plot_learning_curve(history, path) -> None:
    import matplotlib
    matplotlib.use("Agg")
    import matplotlib.pyplot as plt
    fig, (a, b) = plt.subplots(1, 2, figsize=(10, 4))
    epochs = np.concatenate([h.epoch_objective for h in history]) if history else []
    a.plot(np.arange(1, len(epochs) + 1), epochs, color="tab:blue")
    n = len(history[0].epoch_objective) if history else 1
    for h in history[1:]:
        a.axvline((h.iteration - 1) * n + 0.5, color="0.8", lw=0.8)
    a.set_xlabel("epoch (grey lines: new DAgger iteration)")
    a.set_ylabel("max-margin objective, eq. (18)")
    a.set_yscale("log")
    its = [h.iteration for h in history]
    b.plot(its, [h.agreement for h in history], "o-", label="agreement with expert (aggregate)")
    b.plot(its, [h.success_rate for h in history], "s-", label="rollout success (mixture policy)")
    b.set_ylim(0, 1.05)
    b.set_xlabel("DAgger iteration")
    b.legend(loc="lower right")
    fig.suptitle("belief-space policy training")
    fig.tight_layout()
    fig.savefig(path, dpi=110)
    plt.close(fig)
