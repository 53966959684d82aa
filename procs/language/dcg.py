"""DCG and HDCG inference: bottom-up beam search over a parse tree.

DCG (paper, Natural Language Understanding): every phrase i has a
correspondence variable phi_ij for every symbol gamma_j of the space; the
factor f(phi_ij, gamma_j, lambda_i, children) is the log-linear model of
loglinear.py. A phrase's active set is the symbols with phi = 1.

HDCG (equations (1)-(3)): a first DCG over rules R (which types, relations,
action kinds and objectives matter) runs over the same tree; each phrase's
grounding space is then only the symbols those rules construct,
Gamma(R) (eq. 1). The integral over R in eq. (2)-(3) is approximated by
the union of the rules whose marginal exceeds rule_threshold: a symbol
enters Gamma(R) when every rule it needs is likely. Factor counts of both
are returned so the saving can be measured.
"""
import itertools
import math
from dataclasses import dataclass, field

import numpy as np

from .features import Space, language_features, phrase_meaning
from .loglinear import FactorModel, Row
from .tree import Tree


@dataclass
class Grounded:
    """One way to ground a whole tree: the symbols at every phrase."""
    logp: float
    groundings: dict = field(default_factory=dict)    # id(node) -> frozenset

    def tree(self, tree: Tree) -> Tree:
        """A copy of tree with these groundings at its phrases."""
        if tree.is_preterminal:
            return Tree(tree.label, list(tree.children))
        out = Tree(tree.label, [self.tree(c) if isinstance(c, Tree) else c for c in tree.children])
        out.groundings = tuple(sorted(self.groundings.get(id(tree), ())))
        return out


@dataclass
class Inference:
    ranked: list            # [(root symbols frozenset, probability, Grounded)], best first
    factors: int            # factors evaluated (rule factors included for HDCG)


def _top_sets(logits: np.ndarray, beam: int, flips: int = 4):
    """The beam best active sets of independent Bernoullis: the MAP set and
    the sets that flip one or two of the least certain variables.
    Returns [(indexes, log-odds cost relative to the MAP set)].

    Relative, not absolute: a phrase's absolute log probability sums over
    thousands of symbols and is lower whenever its children give it more to
    consider, so ranking by it would prefer children that ground nothing.
    Each phrase instead contributes only what deviating from its own best
    set costs (log p(MAP) - log p(set)), and the best tree is the MAP at
    every phrase given its children."""
    # array methods, not the np.* functions: the arrays are small, their
    # Python wrappers would cost more than the work
    base = 0.0
    margin = np.abs(logits)
    k = min(flips, len(logits))
    unsure = margin.argpartition(k - 1)[:k] if k else np.array([], dtype=np.int64)
    unsure = unsure[margin[unsure].argsort(kind="stable")].tolist()
    m = margin.tolist()
    costs = [((), base)]
    for n in (1, 2):
        for combo in itertools.combinations(unsure, n):
            cost = 0.0
            for j in combo:
                cost += m[j]
            costs.append((combo, base - cost))
    costs.sort(key=lambda x: -x[1])
    best = frozenset((logits > 0).nonzero()[0].tolist())
    return [(best ^ frozenset(combo), c) for combo, c in costs[:beam]]


def infer(tree: Tree, space: Space, model: FactorModel, resolve, beam: int = 3,
          rules: FactorModel | None = None, rule_space: Space | None = None,
          rule_threshold: float = 0.2) -> Inference:
    """Ground a (parsed) tree: DCG when rules is None, else HDCG."""
    beams = {}
    rule_sets = {}
    factors = 0
    for node in tree.phrases():
        lang = language_features(node, resolve)
        named = phrase_meaning(node, resolve)
        kids = node.phrase_children()
        subset = None
        if rules is not None:
            child_rules = frozenset().union(*[rule_sets[id(c)] for c in kids]) if kids else frozenset()
            rl = rules.scorer(rules.lang_vector(lang), rule_space, named=named)(child_rules)
            factors += len(rule_space)
            active = rl > math.log(rule_threshold / (1 - rule_threshold))
            rule_sets[id(node)] = frozenset(rule_space.symbols[i] for i in (rl > 0).nonzero()[0].tolist())
            subset = space.constructed(~active)
        logits_of = model.scorer(model.lang_vector(lang), space, subset, named)
        combos = [(0.0, ())]
        for c in kids:
            combos = sorted(((lp + g.logp, prev + (g,)) for lp, prev in combos for g in beams[id(c)]),
                            key=lambda x: -x[0])[:beam]
        candidates = []
        for lp, parts in combos:
            children = frozenset().union(*[p.groundings[id(c)] for p, c in zip(parts, kids)]) if kids else frozenset()
            logits = logits_of(children)
            factors += len(logits)
            candidates += [(lp + slp, idx, parts) for idx, slp in _top_sets(logits, beam)]
        # the beam best distinct sets; a set of indexes is one set of symbols
        candidates.sort(key=lambda e: -e[0])
        seen, kept = set(), []
        for logp, idx, parts in candidates:
            if idx in seen:
                continue
            seen.add(idx)
            ix = sorted(idx) if subset is None else sorted(subset[list(idx)].tolist())
            g = {}
            for p in parts:
                g.update(p.groundings)
            g[id(node)] = frozenset(space.symbols[i] for i in ix)
            kept.append(Grounded(logp, g))
            if len(kept) == beam:
                break
        beams[id(node)] = kept
    root = beams[id(tree)]
    z = np.logaddexp.reduce([e.logp for e in root])
    ranked = [(e.groundings[id(tree)], float(math.exp(e.logp - z)), e) for e in root]
    return Inference(ranked, factors)


def training_rows(tree: Tree, resolve, rule_of=None) -> list[Row]:
    """One Row per phrase of a labelled tree: its language features, its
    children's gold groundings and its own (rule_of maps a grounding set to
    the rules it needs: rows for the HDCG's rule level)."""
    rows = []
    conv = rule_of or (lambda syms: frozenset(syms))
    for node in tree.phrases():
        kids = node.phrase_children()
        children = frozenset().union(*[conv(c.groundings) for c in kids]) if kids else frozenset()
        rows.append(Row(language_features(node, resolve), children, conv(node.groundings),
                        phrase_meaning(node, resolve)))
    return rows
