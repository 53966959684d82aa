"""The language model as one object: the PCKY parser, the annotation DCG and
HDCG and the behaviour DCG and HDCG, trained together, saved to and loaded
from procs/language/model/ (`chair language train` rebuilds it, seeded and
deterministic).
"""
import json
import time
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np

from .behaviors import behaviour_of, existence
from .dcg import infer, training_rows
from .features import (RULES_ANNOTATION, RULES_BEHAVIOUR, FeatureIndex, _rule_names, annotation_space,
                       behaviour_space, map_objects, rule_space)
from .geometry import MapContext
from .loglinear import FactorModel
from .symbols import parse_symbol
from .parser import Grammar, Parse
from .tree import parse_tree
from .words import tokenize

MODEL_DIR = Path(__file__).resolve().parent / "model"
MAX_WORDS = 40       # longer input is refused: parsing is cubic in length
FORMAT = 1


@dataclass
class Understanding:
    text: str
    words: list
    parse: Parse | None
    unknown_words: list
    annotations: list = field(default_factory=list)    # [(symbols tuple, p)]
    behaviours: list = field(default_factory=list)     # [(Behaviour, p)]
    factors: dict = field(default_factory=dict)        # "annotation"/"behaviour" -> count
    ms: float = 0.0
    refused: str = ""                                  # why nothing was parsed


def _rules_of(type_of):
    """Grounding set -> the HDCG rules it needs (training labels of the rule level)."""
    def conv(syms):
        out = set()
        for s in syms:
            out.update(_rule_names(parse_symbol(s), type_of))
        return frozenset(out)
    return conv


def _type_lookup(ctx: MapContext):
    types = {o.id: o.type for o in map_objects(ctx)}
    return lambda x: types[x]


class LanguageModel:
    def __init__(self, grammar_trees, ann, ann_rules, ann_g, ann_rg, beh, beh_rules, beh_g, beh_rg):
        self.grammar_trees = list(grammar_trees)
        self.grammar = Grammar([parse_tree(t) for t in self.grammar_trees])
        self.ann, self.ann_rules, self.beh, self.beh_rules = ann, ann_rules, beh, beh_rules
        self.ann_g, self.ann_rg, self.beh_g, self.beh_rg = ann_g, ann_rg, beh_g, beh_rg
        for g in (ann_g, ann_rg, beh_g, beh_rg):
            g.frozen = True
        self.ann_space = annotation_space(ann_g)
        self.ann_rule_space = rule_space(RULES_ANNOTATION, ann_rg)
        self.beh_rule_space = rule_space(RULES_BEHAVIOUR, beh_rg)
        self._beh_spaces = {}
        # build once now what every first sentence would otherwise wait for
        self.ann_space.feature_table(len(ann_g))
        self.behaviour_space(MapContext()).feature_table(len(beh_g))

    # ------------------------------------------------------------ training
    @classmethod
    def train(cls, ann_examples, beh_examples, maps: dict, max_iter: int = 200, l2: float = 0.05,
              progress: bool = False):
        trees = [e.tree for e in ann_examples] + [e.tree for e in beh_examples]
        grammar = Grammar(trees)
        resolve = lambda w: grammar.lexicon.resolve(w)[0]
        ann_g, ann_rg, beh_g, beh_rg = FeatureIndex(), FeatureIndex(), FeatureIndex(), FeatureIndex()
        aspace = annotation_space(ann_g)
        arspace = rule_space(RULES_ANNOTATION, ann_rg)
        a_rows = [r for e in ann_examples for r in training_rows(e.tree, resolve)]
        a_rule_rows = [r for e in ann_examples for r in training_rows(e.tree, resolve, _rules_of(lambda t: t))]
        brspace = rule_space(RULES_BEHAVIOUR, beh_rg)
        groups, rule_rows = [], []
        for name in sorted({e.map for e in beh_examples}):
            ctx = maps[name]
            space = behaviour_space(ctx, beh_g)
            exs = [e for e in beh_examples if e.map == name]
            groups.append((space, [r for e in exs for r in training_rows(e.tree, resolve)]))
            rule_rows += [r for e in exs for r in training_rows(e.tree, resolve, _rules_of(_type_lookup(ctx)))]
        tag = (lambda s: s) if progress else (lambda s: None)
        ann = FactorModel.train([(aspace, a_rows)], ann_g, l2, max_iter, tag("annotation DCG"))
        ann_rules = FactorModel.train([(arspace, a_rule_rows)], ann_rg, l2, max_iter, tag("annotation rules"))
        beh = FactorModel.train(groups, beh_g, l2, max_iter, tag("behaviour DCG"))
        beh_rules = FactorModel.train([(brspace, rule_rows)], beh_rg, l2, max_iter, tag("behaviour rules"))
        return cls([t.without_groundings().to_text() for t in trees], ann, ann_rules, ann_g, ann_rg,
                   beh, beh_rules, beh_g, beh_rg)

    # ------------------------------------------------------------ saving
    def save(self, directory: Path = MODEL_DIR) -> None:
        directory = Path(directory)
        directory.mkdir(parents=True, exist_ok=True)
        meta = {"format": FORMAT, "grammar_trees": self.grammar_trees}
        arrays = {}
        for name in ("ann", "ann_rules", "beh", "beh_rules"):
            m = getattr(self, name)
            meta[name] = {"language": m.lindex.names, "grounding": m.gindex.names}
            arrays[name] = m.W
        (directory / "model.json").write_text(json.dumps(meta, indent=0, sort_keys=True) + "\n")
        # np.savez writes zip timestamps: write raw arrays for byte-identical rebuilds
        with open(directory / "weights.bin", "wb") as f:
            for name in ("ann", "ann_rules", "beh", "beh_rules"):
                np.ascontiguousarray(arrays[name], dtype="<f8").tofile(f)

    @classmethod
    def load(cls, directory: Path = MODEL_DIR) -> "LanguageModel":
        directory = Path(directory)
        try:
            meta = json.loads((directory / "model.json").read_text())
            raw = np.fromfile(directory / "weights.bin", dtype="<f8")
        except (OSError, json.JSONDecodeError) as exc:
            raise ValueError(f"{directory}: cannot load the language model ({exc}); "
                             "run `chair language train`") from None
        if meta.get("format") != FORMAT:
            raise ValueError(f"{directory}/model.json: format {meta.get('format')} is not {FORMAT}")
        models, off = {}, 0
        for name in ("ann", "ann_rules", "beh", "beh_rules"):
            li, gi = FeatureIndex(meta[name]["language"]), FeatureIndex(meta[name]["grounding"])
            n = len(li) * len(gi)
            if off + n > len(raw):
                raise ValueError(f"{directory}/weights.bin: too short for {name}")
            models[name] = FactorModel(li, gi, raw[off:off + n].reshape(len(li), len(gi)))
            off += n
        a, ar, b, br = (models[k] for k in ("ann", "ann_rules", "beh", "beh_rules"))
        return cls(meta["grammar_trees"], a, ar, a.gindex, ar.gindex, b, br, b.gindex, br.gindex)

    # ------------------------------------------------------------ inference
    def behaviour_space(self, ctx: MapContext):
        key = (ctx.objects, ctx.chair)
        space = self._beh_spaces.get(key)
        if space is None:
            if len(self._beh_spaces) > 16:
                self._beh_spaces.clear()
            space = self._beh_spaces[key] = behaviour_space(ctx, self.beh_g)
        return space

    def resolve(self, word: str) -> str:
        return self.grammar.lexicon.resolve(word)[0]

    def parse(self, words):
        return self.grammar.parse(words)

    def understand(self, text: str, ctx: MapContext | None = None, method: str = "hdcg", k: int = 5,
                   beam: int = 3) -> Understanding:
        """Parse, then infer annotations and (on ctx, or an empty map) behaviours."""
        t0 = time.perf_counter()
        words = tokenize(text)
        unknown = [w for w in words if not self.grammar.lexicon.resolve(w)[1] and w != ","]
        u = Understanding(text, words, None, unknown)
        if not words:
            u.refused = "empty"
        elif len(words) > MAX_WORDS:
            u.refused = "too long"
        if u.refused:
            u.ms = (time.perf_counter() - t0) * 1000
            return u
        u.parse = self.parse(words)
        tree = u.parse.tree
        ann = self.ground_annotations(tree, method, beam)
        u.annotations = [(tuple(sorted(s)), p) for s, p, _ in ann.ranked[:k]]
        u.behaviours, factors = self.behaviours(tree, ctx or MapContext(), method, k, beam)
        u.factors = {"annotation": ann.factors, "behaviour": factors}
        u.ms = (time.perf_counter() - t0) * 1000
        return u

    def ground_annotations(self, tree, method: str = "hdcg", beam: int = 3):
        if method == "dcg":
            return infer(tree, self.ann_space, self.ann, self.resolve, beam)
        return infer(tree, self.ann_space, self.ann, self.resolve, beam, self.ann_rules, self.ann_rule_space)

    def behaviours(self, tree, ctx: MapContext, method: str = "hdcg", k: int = 5, beam: int = 3) -> tuple:
        """([(Behaviour, p)] best first, factors evaluated): the behaviours of
        the grounded trees, equal ones merged, each weighted by the
        probability that the regions it names exist. The map objects are the
        union of every particle's regions, so without that weight a
        hypothesis one particle in a hundred holds wins over the one every
        particle holds by fitting the words a little better (the planner then
        heads for a region 99 of its 100 map samples lack)."""
        inf = self.ground_behaviours(tree, ctx, method, beam)
        merged = {}
        for _, p, g in inf.ranked:
            b = behaviour_of(g.tree(tree))
            merged[b] = merged.get(b, 0.0) + p
        weighted = {b: p * existence(b, ctx) for b, p in merged.items()}
        # keep the total mass the beam found (exactly so when every region exists)
        z = sum(weighted.values())
        scale = sum(merged.values()) / z if z > 0 else 1.0
        ranked = sorted(((b, p * scale) for b, p in weighted.items()), key=lambda kv: -kv[1])
        return ranked[:k], inf.factors

    def ground_behaviours(self, tree, ctx: MapContext, method: str = "hdcg", beam: int = 3):
        space = self.behaviour_space(ctx)
        if method == "dcg":
            return infer(tree, space, self.beh, self.resolve, beam)
        return infer(tree, space, self.beh, self.resolve, beam, self.beh_rules, self.beh_rule_space)
