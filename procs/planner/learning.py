"""Max-margin imitation learning of the policy weights W (eqs. (16)-(20)).

A demonstration is one state: the feature moments F (A, K*D) of every action
and the index of the expert's action a*. The loss (eq. (18)) is

    l(W) = lambda/2 |W|^2 + W^T F_a* - min_a [W^T F_a - l_xa],

l_xa = 0 for a = a* and 1 otherwise; its subgradient (eq. (19)) is
lambda W + F_a* - F_a' with a' the loss-augmented action (eq. (20)), and the
step is W <- W - alpha_t g with alpha_t = alpha0 / t^gamma.

A demonstration may carry every action's regret (how many metres more than
a* it costs on the true map). The margin is then cost-sensitive, as in
Ratliff et al.'s maximum margin planning that the paper builds on:
l_xa = min(1, regret_a / regret_scale_m). An action nearly as good as a*
(two places 1.5 m apart on the way) then needs almost no margin, where the
0/1 margin demands that the policy separate them by 1 like any bad action;
regret_scale_m = 0 is the paper's 0/1 margin.

With LearnParams.nonneg = TOWARD_TARGET (`chair planner train
--toward-target`) the step is projected, W <- max(W, 0) on those weights:
the cost of an action may then not fall as its end lies farther from the
step's target in expectation (the first moment of d_end and d_delta) or
less certainly (their second moment: risk aversion). Left free, the
learner fits negative weights there from paper_office's directions, whose
hypotheses sit nearer than the true kitchen, and the policy prefers to
drive away from where the belief puts the target (traced in stata_lobby,
README). Projected subgradient descent keeps the objective convex (the
feasible set is a convex cone), the way maximum margin planning can be
held to positive costs. Weights trained so did no better over the corpus: not the
committed ones (README, "Weights that never reward driving away").
"""
from dataclasses import dataclass

import numpy as np

from .features import FEATURE_NAMES

# the weights that must not be negative (LearnParams.nonneg): the first two
# moments of the distances from the action's end to the step's target
TOWARD_TARGET = tuple(f"M{k}.{n}" for k in (1, 2) for n in ("d_end", "d_delta", "obs_d_end", "obs_d_delta"))


@dataclass
class Demo:
    F: np.ndarray          # (A, K*D)
    expert: int            # index of a*
    regret: np.ndarray | None = None   # (A,) m more than a* costs on the true map (inf: fails)


@dataclass
class LearnParams:
    lam: float = 1e-3      # regulariser lambda
    alpha0: float = 0.5    # step size at t = 1
    gamma: float = 0.5     # alpha_t = alpha0 / t^gamma
    epochs: int = 30
    regret_scale_m: float = 2.0   # cost-sensitive margin min(1, regret / scale); 0: the 0/1 margin
    nonneg: tuple = ()            # weights kept >= 0 ("M1.d_end", ...; TOWARD_TARGET); (): every weight free


def nonneg_mask(names, nonneg) -> np.ndarray:
    """Which of the weights (named as feature_names(K) names them) nonneg keeps
    >= 0; a moment beyond K is simply absent. ValueError on a name that is
    no moment of a feature."""
    for n in nonneg:
        moment, _, base = n.partition(".")
        if not (moment[:1] == "M" and moment[1:].isdigit() and base in FEATURE_NAMES):
            raise ValueError(f"nonneg weight {n!r} is not a moment of a feature (e.g. 'M1.d_end')")
    return np.isin(np.asarray(names), list(nonneg))


def margins(demo: Demo, regret_scale_m: float = 0.0) -> np.ndarray:
    """l_xa for every action: 0 for a*, else 1, or min(1, regret / scale)."""
    if demo.regret is None or regret_scale_m <= 0:
        margin = np.ones(len(demo.F))
    else:
        margin = np.minimum(1.0, np.asarray(demo.regret, float) / regret_scale_m)
    margin[demo.expert] = 0.0
    return margin


def loss_augmented_action(W: np.ndarray, demo: Demo, regret_scale_m: float = 0.0) -> int:
    """a' = argmin_a [W^T F_a - l_xa] (eq. (20))."""
    return int(np.argmin(demo.F @ W - margins(demo, regret_scale_m)))


def hinge_loss(W: np.ndarray, demo: Demo, regret_scale_m: float = 0.0) -> float:
    """W^T F_a* - min_a [W^T F_a - l_xa] (eq. (17)), >= 0; 0 when a* wins by the margin."""
    c = demo.F @ W
    return float(c[demo.expert] - np.min(c - margins(demo, regret_scale_m)))


def subgradient(W: np.ndarray, demo: Demo, lam: float, regret_scale_m: float = 0.0) -> np.ndarray:
    """dl/dW = lambda W + F_a* - F_a' (eq. (19))."""
    a = loss_augmented_action(W, demo, regret_scale_m)
    return lam * W + demo.F[demo.expert] - demo.F[a]


def mean_loss(W: np.ndarray, demos, lam: float, regret_scale_m: float = 0.0) -> float:
    """The objective of eq. (18) averaged over the demonstrations."""
    if not demos:
        return 0.0
    return 0.5 * lam * float(W @ W) + float(np.mean([hinge_loss(W, d, regret_scale_m) for d in demos]))


def agreement(W: np.ndarray, demos) -> float:
    """Share of states where the policy's argmin is the expert's action."""
    if not demos:
        return 0.0
    return float(np.mean([int(np.argmin(d.F @ W)) == d.expert for d in demos]))


def mean_regret(W: np.ndarray, demos, cap_m: float = 10.0) -> float:
    """Mean regret (m) of the policy's choice over the demonstrations that
    carry regrets, each capped at cap_m (a stop short of the goal is inf)."""
    r = [min(cap_m, float(d.regret[int(np.argmin(d.F @ W))])) for d in demos if d.regret is not None]
    return float(np.mean(r)) if r else float("nan")


def save_demos(path, demos) -> None:
    """The labelled states as one .npz (for retraining without rollouts)."""
    sizes = np.array([len(d.F) for d in demos], int)
    regret = [d.regret if d.regret is not None else np.full(len(d.F), np.nan) for d in demos]
    np.savez_compressed(path, F=np.concatenate([d.F for d in demos]), sizes=sizes,
                        expert=np.array([d.expert for d in demos], int), regret=np.concatenate(regret))


def load_demos(path) -> list:
    try:
        z = np.load(path)
        F, sizes, expert, regret = z["F"], z["sizes"], z["expert"], z["regret"]
    except (OSError, ValueError, KeyError) as exc:
        raise ValueError(f"{path}: not a demonstrations file (F, sizes, expert, regret): {exc}") from None
    if sizes.sum() != len(F) or len(regret) != len(F) or len(expert) != len(sizes) or \
            np.any((expert < 0) | (expert >= np.maximum(sizes, 1))):
        raise ValueError(f"{path}: its arrays do not fit together ({len(sizes)} states, {len(F)} actions)")
    cut = np.cumsum(sizes)[:-1]
    return [Demo(f, int(e), None if np.isnan(r).all() else r)
            for f, e, r in zip(np.split(F, cut), expert, np.split(regret, cut))]


def train_max_margin(demos, W0: np.ndarray, params: LearnParams, rng: np.random.Generator,
                     t0: int = 0, names=None) -> tuple:
    """Stochastic subgradient descent over the demonstrations in rng's order,
    projected onto W >= 0 on the weights params.nonneg names (names: the
    weights' names, feature_names(K); needed when params.nonneg is not empty).

    Returns (W, per-epoch objective, t): the step counter t carries on across
    DAgger iterations so the step size keeps shrinking."""
    W = np.asarray(W0, float).copy()
    if params.nonneg and names is None:
        raise ValueError("train_max_margin: params.nonneg names weights, so the weights' names are needed")
    keep = nonneg_mask(names, params.nonneg) if params.nonneg else None
    if keep is not None:
        if len(keep) != len(W):
            raise ValueError(f"train_max_margin: {len(keep)} weight names for {len(W)} weights")
        W[keep] = np.maximum(W[keep], 0.0)
    t = t0
    curve = []
    for _ in range(params.epochs):
        for i in rng.permutation(len(demos)):
            t += 1
            W -= params.alpha0 / t ** params.gamma * subgradient(W, demos[i], params.lam, params.regret_scale_m)
            if keep is not None:
                W[keep] = np.maximum(W[keep], 0.0)
        curve.append(mean_loss(W, demos, params.lam, params.regret_scale_m))
    return W, curve, t
