"""The paper's cross-validation of the belief-space policy (Results, the
Tukey box plot figure): per trial, train the policy by DAgger (the planner's
training API, procs.planner.dagger) on n_train directions sampled at random
from the direction corpus, then follow each of n_test other directions with
the learned weights twice: reasoning over the whole map distribution
(eqs. (11)-(15), "with") and over its most likely sample only ("without",
the prior approach). A trial's number is the mean ending distance error
over its test directions. Kinematic simulation, as the paper's simplified
map; one worker process runs whole trials.
"""
import time
from dataclasses import asdict, dataclass

import numpy as np
from tqdm import tqdm

from ..tools.workers import in_workers
from .catalog import load_catalog
from .experiments import shipped_direction_files
from .report import plot_boxes


@dataclass
class CrossValParams:
    trials: int = 200
    n_train: int = 28
    n_test: int = 27
    dagger_iterations: int = 2
    seed: int = 0
    particles: int | None = None
    fidelity: str = "kinematic"


def split(n: int, n_train: int, n_test: int, rng: np.random.Generator) -> tuple:
    """Indexes of n_train training and n_test other (test) items out of n."""
    perm = rng.permutation(n)
    return perm[:n_train], perm[n_train:n_train + n_test]


def run_trial(task) -> dict:
    from procs.planner.dagger import DaggerParams, dagger
    from procs.planner.policy import BeliefPolicy
    from procs.planner.rollout import run_episode
    trial, corpus, worlds, params, language_model_dir = task
    t0 = time.perf_counter()
    rng = np.random.default_rng([params.seed, trial])
    train_i, test_i = split(len(corpus), params.n_train, params.n_test, rng)
    train, test = [corpus[i] for i in train_i], [corpus[i] for i in test_i]
    kw = {"language_model_dir": language_model_dir} if language_model_dir else {}
    policy = dagger(train, worlds, DaggerParams(iterations=params.dagger_iterations, fidelity=params.fidelity,
                                                particles=params.particles),
                    params.seed * 100_003 + trial, run_episode, progress=False, **kw)[0]
    out = {"trial": trial, "train": [d.id for d in train], "test": [d.id for d in test]}
    for label, belief in (("with", True), ("without", False)):
        p = BeliefPolicy(policy.W, policy.K, belief_space=belief)
        runs = [run_episode(worlds[d.world], d, "language", seed=trial, fidelity=params.fidelity, policy=p,
                            particles=params.particles, charge_compute=False, **kw) for d in test]
        out[label] = float(np.mean([r["end_error_m"] for r in runs]))
        out[f"{label}_success"] = float(np.mean([r["success"] for r in runs]))
        out[f"{label}_errors"] = [r["end_error_m"] for r in runs]
    out["wall_s"] = round(time.perf_counter() - t0, 1)
    return out


def summarize_trials(trials: list) -> dict:
    w = np.array([t["with"] for t in trials])
    wo = np.array([t["without"] for t in trials])
    return {"trials": len(trials),
            "with_mean": float(w.mean()), "with_median": float(np.median(w)),
            "without_mean": float(wo.mean()), "without_median": float(np.median(wo)),
            "with_lower_share": float(np.mean(w < wo)), "ties_share": float(np.mean(w == wo)),
            "with_success": float(np.mean([t["with_success"] for t in trials])),
            "without_success": float(np.mean([t["without_success"] for t in trials]))}


def cross_validation(params: CrossValParams, world_dirs=(), workers: int = 1, language_model_dir=None,
                     progress: bool = True) -> dict:
    """Run the trials; returns a JSON-able dict (params, corpus, trials, summary)."""
    cat = load_catalog(shipped_direction_files(), world_dirs)
    corpus = cat.directions
    n_test = min(params.n_test, len(corpus) - params.n_train)
    if n_test < 1:
        raise ValueError(f"cross-validation needs more than {params.n_train} directions; "
                         f"the corpus has {len(corpus)}")
    params = CrossValParams(**{**asdict(params), "n_test": n_test})
    tasks = [(t, corpus, cat.worlds, params, language_model_dir) for t in range(params.trials)]
    t0 = time.perf_counter()
    bar = tqdm(total=len(tasks), desc="cross-validation", unit="trial", disable=not progress)
    trials = []
    for _, t in in_workers(run_trial, tasks, workers, tasks_per_worker=None):
        trials.append(t)
        bar.update(1)
    bar.close()
    trials.sort(key=lambda t: t["trial"])
    wall = time.perf_counter() - t0
    s = summarize_trials(trials)
    line = (f"{s['trials']} trials ({params.n_train} train / {n_test} test of {len(corpus)} directions): "
            f"mean ending error with belief-space reasoning {s['with_mean']:.2f} m, without "
            f"{s['without_mean']:.2f} m; with is lower in {s['with_lower_share']:.0%} of trials; "
            f"{wall / 60:.1f} min with {workers} worker(s)")
    return {"params": asdict(params), "corpus": [d.id for d in corpus], "skipped": cat.problems,
            "workers": workers, "wall_s": round(wall, 1), "trials": trials, "summary": s, "summary_line": line}


def crossval_section(cv: dict, out_dir) -> list:
    folder = out_dir / "cross_validation"
    folder.mkdir(parents=True, exist_ok=True)
    s, p = cv["summary"], cv["params"]
    plot_boxes({"without": [t["without"] for t in cv["trials"]], "with": [t["with"] for t in cv["trials"]]},
               folder / "boxplot.png", "mean ending distance error (m)",
               f"belief-space reasoning: {s['trials']} trials, {p['n_test']} test directions each")
    per_trial_s = cv["wall_s"] * cv["workers"] / max(s["trials"], 1)
    return ["## Cross-validation of the belief-space policy", "",
            cv["summary_line"] + ".", "",
            f"Each trial: DAgger ({p['dagger_iterations']} iterations) on {p['n_train']} random directions, then "
            f"{p['n_test']} held-out directions followed with the learned weights, over the whole map "
            f"distribution (with) and its most likely sample (without), `{p['fidelity']}` fidelity. "
            f"About {per_trial_s:.0f} s of one core per trial: 200 trials would take about "
            f"{200 * per_trial_s / 3600 / max(cv['workers'], 1):.1f} h with {cv['workers']} worker(s).", "",
            "| | mean | median | success |", "|---|---|---|---|",
            f"| with | {s['with_mean']:.2f} m | {s['with_median']:.2f} m | {s['with_success']:.0%} |",
            f"| without | {s['without_mean']:.2f} m | {s['without_median']:.2f} m | {s['without_success']:.0%} |",
            "", "![Tukey box plots](cross_validation/boxplot.png)", ""]
