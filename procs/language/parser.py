"""Probabilistic CKY parsing with a grammar estimated from the corpus trees.

Before counting, the trees are annotated as in Klein and Manning's
unlexicalised parser ("Accurate Unlexicalized Parsing", 2003): a noun
phrase carries its parent's label (NP^PP=rel), prepositions are split by word
by what they name (IN=rel "past", RB=rel "down", IN=of, RB=obj "quickly",
RB=dir "left"), and a PP or ADVP carries its head's split (PP=rel, ADVP=obj). So "the kitchen" after "past" learns that it takes no
modifier while after "to" it does, and "quickly" attaches to the verb while
"down the hall" may modify a noun: the plain PCFG cannot tell these apart
(PP attachment). Annotations are removed from the parses it returns. The
annotated grammar is sparser: a sentence it cannot parse whole is parsed by
the plain grammar of the same trees (back-off) before a partial parse.
Trees are then right-binarised (tree.binarize), the annotated ones with
the previous sibling in the intermediate labels; rule probabilities are relative
frequencies P(A -> B C | A), P(A -> B | A) with unary closure, and the
lexicon gives log P(word | tag). Viterbi over the chart gives the best tree
rooted at S. When no S spans the sentence, the best partial parse covers it
with the fewest, most probable constituents under a FRAG node, and names
the words that no phrase took.
"""
import math
from collections import Counter
from dataclasses import dataclass, field

import numpy as np

from .lexicon import Lexicon
from .tree import Tree, binarize, debinarize
from .words import DIRECTIONS, OBJECTIVE_WORDS, RELATION_PHRASES

NEG = -1e18
PIECE_PENALTY = 8.0      # log-prob cost of one more fragment in a partial parse


HEADED = ("PP", "ADVP")
_OF_PHRASES = [p.split() for ps in RELATION_PHRASES.values() for p in ps if p.endswith(" of")]
# words that begin a relation by themselves ("past", "down", "next" to),
# not the words of "the end of", "to the left of", "in front of"
RELATION_HEADS = frozenset(p.split()[0] for ps in RELATION_PHRASES.values() for p in ps
                           if not p.endswith(" of")) - {p[0] for p in _OF_PHRASES}
_OBJECTIVE_WORDS = frozenset(w for ws in OBJECTIVE_WORDS.values() for w in ws)


def split_tag(tag: str, word: str) -> str:
    """The annotated part of speech of a word (IN=rel, IN=of, RB=obj, NN)."""
    if tag in ("IN", "TO", "RB", "JJ"):
        if tag == "RB" and word in DIRECTIONS:
            return "RB=dir"
        if tag == "RB" and word in _OBJECTIVE_WORDS:
            return "RB=obj"
        if word in RELATION_HEADS:
            return f"{tag}=rel"
        if word == "of":
            return "IN=of"
    return tag


def annotate(tree: Tree, parent: str = "") -> Tree:
    """Parent-annotated, head-split labels (module docstring)."""
    if tree.is_preterminal:
        return Tree(split_tag(tree.label, tree.children[0]), list(tree.children))
    label = tree.label
    first = tree.children[0]
    if label in HEADED and first.is_preterminal:
        head = split_tag(first.label, first.children[0])
        if "=" in head:
            label += "=" + head.split("=", 1)[1]
    kids = [annotate(c, label) for c in tree.children]
    return Tree(label + ("^" + parent if parent and label == "NP" else ""), kids)


def strip_annotation(tree: Tree) -> Tree:
    label = tree.label.split("^", 1)[0].split("=", 1)[0]
    if tree.is_preterminal:
        return Tree(label, list(tree.children))
    return Tree(label, [strip_annotation(c) for c in tree.children])


@dataclass
class Parse:
    tree: Tree
    complete: bool                 # an S over the whole sentence
    unused_words: list = field(default_factory=list)
    logp: float = 0.0


class Grammar:
    def __init__(self, trees, annotated: bool = True):
        trees = list(trees)
        bin_counts, un_counts, lhs = Counter(), Counter(), Counter()
        tagged = []
        for t in trees:
            t = t.without_groundings()
            b = binarize(annotate(t), sibling=True) if annotated else binarize(t)
            self._count(b, bin_counts, un_counts, lhs, tagged)
        labels = sorted({a for a, *_ in bin_counts} | {x for r in bin_counts for x in r}
                        | {x for r in un_counts for x in r} | {t for _, t in tagged})
        self.labels = labels
        self.index = {l: i for i, l in enumerate(labels)}
        self.lexicon = Lexicon(tagged)
        ix = self.index
        # binary rules sorted by parent, as arrays
        rules = sorted(bin_counts.items())
        self.bA = np.array([ix[a] for (a, _, _), _ in rules], dtype=np.int64)
        self.bB = np.array([ix[b] for (_, b, _), _ in rules], dtype=np.int64)
        self.bC = np.array([ix[c] for (_, _, c), _ in rules], dtype=np.int64)
        self.bP = np.array([math.log(n / lhs[a]) for (a, _, _), n in rules])
        urules = sorted(un_counts.items())
        self.uA = np.array([ix[a] for (a, _), _ in urules], dtype=np.int64)
        self.uB = np.array([ix[b] for (_, b), _ in urules], dtype=np.int64)
        self.uP = np.array([math.log(n / lhs[a]) for (a, _), n in urules])
        # the same rules for the sparse chart: binary by left child, unary, in rule order
        self._by_left = {}
        for r, (a, b, c, lp) in enumerate(zip(self.bA.tolist(), self.bB.tolist(), self.bC.tolist(), self.bP.tolist())):
            self._by_left.setdefault(b, []).append((r, c, a, lp))
        self._unary_rules = list(enumerate(zip(self.uA.tolist(), self.uB.tolist(), self.uP.tolist())))
        self.is_phrase = np.array([not (l in self.lexicon.tag_count) and not l.startswith("@") for l in labels])
        self.root = ix.get("S", 0)
        self.backoff = Grammar(trees, annotated=False) if annotated else None

    def _count(self, t, bins, uns, lhs, tagged):
        if t.is_preterminal:
            tagged.append((t.children[0], t.label))
            return
        lhs[t.label] += 1
        if len(t.children) == 2:
            bins[(t.label, t.children[0].label, t.children[1].label)] += 1
        else:
            uns[(t.label, t.children[0].label)] += 1
        for c in t.children:
            self._count(c, bins, uns, lhs, tagged)

    # ------------------------------------------------------------ parsing
    def parse(self, words: list[str]) -> Parse:
        p = self._parse(words)
        if not p.complete and self.backoff is not None:
            plain = self.backoff.parse(words)
            if plain.complete:
                return plain
        p.tree = strip_annotation(p.tree)
        return p

    def _parse(self, words: list[str]) -> Parse:
        """Viterbi CKY over a sparse chart: a cell holds about one label, so
        cells are dicts label -> score, filled in Python with the dense
        chart's arithmetic ((left + right) + rule), its ties (of the rules
        of a parent the first best, of its splits the first) and its unary
        closure; the arrays the tree is read from are written at the end."""
        n, N = len(words), len(self.labels)
        chart, back = {}, {}          # (i, j) -> {label: score}, {label: [kind, rule, split]}
        for i, w in enumerate(words):
            cell, bp = chart[i, i + 1], back[i, i + 1] = {}, {}
            for tag, lp in self.lexicon.tag_scores(w).items():
                if tag in self.index:
                    cell[self.index[tag]] = lp
                    bp[self.index[tag]] = [1, 0, 0]
            self._unary(cell, bp)
        for length in range(2, n + 1):
            for i in range(0, n - length + 1):
                j = i + length
                best = {}                                     # parent -> (score, rule, split)
                for k in range(i + 1, j):
                    right = chart[k, j]
                    for b, lb in chart[i, k].items():
                        for r, c, a, lp in self._by_left.get(b, ()):
                            rc = right.get(c)
                            if rc is None:
                                continue
                            v = lb + rc + lp
                            cur = best.get(a)
                            if cur is None or v > cur[0] or (v == cur[0] and (r, k) < cur[1:]):
                                best[a] = (v, r, k)
                chart[i, j] = {a: v for a, (v, _, _) in best.items()}
                back[i, j] = {a: [2, r, k] for a, (_, r, k) in best.items()}
                self._unary(chart[i, j], back[i, j])
        # backpointers: kind 1 lexical, 2 binary (rule, split), 3 unary (rule)
        score = np.full((n + 1, n + 1, N), NEG)
        kind = np.zeros((n + 1, n + 1, N), dtype=np.int8)
        ptr = np.zeros((n + 1, n + 1, N), dtype=np.int64)
        split = np.zeros((n + 1, n + 1, N), dtype=np.int64)
        at = tuple(np.array([(i, j, a) for (i, j), cell in chart.items() for a in cell], dtype=np.int64).reshape(-1, 3).T)
        score[at] = [v for cell in chart.values() for v in cell.values()]
        kind[at], ptr[at], split[at] = np.array([x for (i, j), cell in chart.items() for x in
                                                 (back[i, j][a] for a in cell)], dtype=np.int64).reshape(-1, 3).T
        if n and self.root in chart[0, n]:
            tree = debinarize(self._build(words, kind, ptr, split, 0, n, self.root))
            return Parse(tree, True, [], float(score[0, n, self.root]))
        return self._partial(words, score, kind, ptr, split)

    def _unary(self, cell: dict, bp: dict):
        """Unary closure of one cell, two rounds; in a round the rules are
        scored on the cell as it was, then applied in order where they beat
        the label's score (an unscored child scores NEG: never better)."""
        for _ in range(2):
            better = [(r, a, cell[b] + lp) for r, (a, b, lp) in self._unary_rules
                      if b in cell and cell[b] + lp > cell.get(a, NEG) + 1e-12]
            if not better:
                return
            for r, a, v in better:
                if v > cell.get(a, NEG):
                    cell[a] = v
                    bp.setdefault(a, [0, 0, 0])[:2] = [3, r]

    def _build(self, words, kind, ptr, split, i, j, a, depth=0) -> Tree:
        label = self.labels[a]
        k = kind[i, j, a]
        if k == 1:
            return Tree(label, [words[i]])
        if k == 3 and depth < 50:
            return Tree(label, [self._build(words, kind, ptr, split, i, j, self.uB[ptr[i, j, a]], depth + 1)])
        r = ptr[i, j, a]
        m = split[i, j, a]
        return Tree(label, [self._build(words, kind, ptr, split, i, m, self.bB[r]),
                            self._build(words, kind, ptr, split, m, j, self.bC[r])])

    def _partial(self, words, score, kind, ptr, split) -> Parse:
        """Cover the words with the best constituents: DP over end positions."""
        n = len(words)
        if n == 0:
            return Parse(Tree("FRAG", []), False, [])
        best = np.full(n + 1, NEG)
        back = [None] * (n + 1)
        best[0] = 0.0
        phrase = self.is_phrase
        for j in range(1, n + 1):
            for i in range(j):
                s = score[i, j]
                cand_labels = np.where(phrase, s, NEG) if j - i > 1 else s
                a = int(np.argmax(cand_labels))
                v = cand_labels[a]
                if v <= NEG / 2:
                    if j - i == 1:           # a word no tag fits: keep it as an unknown noun
                        a, v = -1, -30.0
                    else:
                        continue
                total = best[i] + v - PIECE_PENALTY
                if total > best[j]:
                    best[j], back[j] = total, (i, a)
        pieces, j = [], n
        while j > 0:
            i, a = back[j]
            pieces.append((i, j, a))
            j = i
        pieces.reverse()
        kids, unused = [], []
        for i, j, a in pieces:
            if a < 0:
                kids.append(Tree("NN", [words[i]]))
                unused.append(words[i])
                continue
            node = debinarize(self._build(words, kind, ptr, split, i, j, a))
            if node.label.startswith("@"):
                node = Tree("FRAG", node.children)
            if node.is_preterminal:
                unused.append(words[i])
            kids.append(node)
        return Parse(Tree("FRAG", kids), False, unused, float(best[n]))
