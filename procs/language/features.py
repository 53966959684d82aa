"""Features of the DCG factors: language features of a phrase, and grounding
spaces whose symbols carry static features (kind, type, relation, map
geometry) and child features (does the symbol match a child's grounding).

A factor's score is l^T W g: every language feature crossed with every
grounding feature (paper: features crossing language and grounding). The
Space keeps g in two parts so that whole spaces are scored with a few
array operations: a sparse matrix of static features, and child features
computed from index arrays over the children's groundings.
"""
import functools
from dataclasses import dataclass, field
from typing import NamedTuple

import numpy as np
import scipy.sparse as sp

from . import symbols as S
from .geometry import (MapContext, chair_inside, distance_from_chair, nearest_of_type, placeholder,
                       relations_between)
from .words import (ACTION_KINDS, DIRECTIONS, OBJECTIVE_WORDS, OBJECTIVES, REGION_PHRASES,
                    RELATION_PHRASES)
from .. import vocab

# Features of a symbol given the phrase's children (eq ... a_fits) and given
# what the phrase's own words name (*_named). "eq_any" is eq under one column
# for every kind, so passing a grounding up is learnt once for all kinds.
CHILD_FEATURES = ("eq", "eq_any", "a_obj", "b_obj", "a_sub_r", "rb_sub", "a_sub_any", "a_head", "a_fits",
                  "a_pick", "a_named", "b_named", "r_named", "x_named")
KIND_INDEPENDENT = {"eq_any": "child=eq"}


def _meaning_index():
    """(phrase words, meaning) for every name of a type, relation, objective
    and direction, longest first: 't:kitchen', 'r:down', 'o:quickly', 'd:left'."""
    pairs = [(tuple(p.split()), f"t:{k}") for k, ps in REGION_PHRASES.items() for p in ps]
    pairs += [(tuple(p.split()), f"r:{k}") for k, ps in RELATION_PHRASES.items() for p in ps]
    pairs += [((w,), f"o:{k}") for k, ws in OBJECTIVE_WORDS.items() for w in ws]
    pairs += [((d,), f"d:{d}") for d in DIRECTIONS]
    return sorted(pairs, key=lambda kv: -len(kv[0]))


def _by_first_word(pairs) -> dict:
    """First word -> the (phrase, meaning) pairs it begins, in their order:
    a phrase's words are tried only against names that can match there."""
    out = {}
    for phrase, meaning in pairs:
        out.setdefault(phrase[0], []).append((phrase, meaning))
    return out


MEANING_INDEX = _meaning_index()
_MEANINGS_FROM = _by_first_word(MEANING_INDEX)


def own_words(node, resolve) -> list[str]:
    """The words a phrase says itself, in order: its preterminals, the words
    of its base-phrase children and the first word of its other children
    ("the end" + "of" of "the end of the hall")."""
    out = []
    for c in node.children:
        if c.is_preterminal:
            out.append(resolve(c.children[0]))
        elif all(g.is_preterminal for g in c.children):
            out += [resolve(g.children[0]) for g in c.children]
        elif c.children[0].is_preterminal:
            out.append(resolve(c.children[0].children[0]))
    return out


def phrase_meaning(node, resolve) -> frozenset:
    """The types, relations, objectives and directions a phrase's own words
    name (longest name first, names do not overlap); the grounding side
    matches them against each symbol (the *_named features), so a word that
    names a type grounds every symbol of that type, seen in training or not."""
    words = tuple(own_words(node, resolve))
    out, i = set(), 0
    while i < len(words):
        for phrase, meaning in _MEANINGS_FROM.get(words[i], ()):
            if words[i:i + len(phrase)] == phrase:
                out.add(meaning)
                i += len(phrase)
                break
        else:
            i += 1
    if any(m.startswith("d:") for m in out):
        out.add("d:any")
    return frozenset(out)


def language_features(node, resolve) -> list[str]:
    """Words (resolved by the lexicon), tags and phrase types of one phrase:
    its own words, its label and its children's labels."""
    out = ["BIAS", "P=" + node.label]
    for c in node.children:
        if c.is_preterminal:
            w = resolve(c.children[0])
            out += [f"w={w}", f"t={c.label}", f"P={node.label}&w={w}"]
        else:
            # the child's label with its first word (PP:to, ADVP:down) tells
            # a goal from a route, which the children's groundings alone do not
            first = c.children[0]
            head = resolve(first.children[0]) if isinstance(first, type(c)) and first.is_preterminal else ""
            out += [f"c={c.label}", f"c={c.label}:{head}"]
            if all(isinstance(g, type(c)) and g.is_preterminal for g in c.children):
                # a base phrase's words ("the end", "the left") matter above it
                out += [f"cw={resolve(g.children[0])}" for g in c.children]
    return out


class FeatureIndex:
    """Feature name -> column; frozen after training so unseen names drop."""

    def __init__(self, names=()):
        self.names = list(names)
        self.ix = {n: i for i, n in enumerate(self.names)}
        self.frozen = bool(self.names)

    def get(self, name):
        i = self.ix.get(name)
        if i is None and not self.frozen:
            i = self.ix[name] = len(self.names)
            self.names.append(name)
        return i

    def __len__(self):
        return len(self.names)


def _rule_names(sym: S.Sym, type_of) -> list[str]:
    """The HDCG rules a symbol needs: its types, relation, action kind, objective."""
    k = sym.kind
    out = [f"T:{type_of(o)}" for o in S.objects_of(sym)]
    if sym.r:
        out.append(f"R:{sym.r}")
    if S.is_action(sym):
        out.append(f"A:{S.action_kind(sym)}")
    if k == S.OBJECTIVE:
        out.append(f"O:{sym.a}")
    return out


_RELATION_INDEX = {r: i for i, r in enumerate(vocab.RELATIONS)}
_TYPE_KEYS = tuple(f"t:{t}" for t in vocab.REGION_TYPES)
_RELATION_KEYS = tuple(f"r:{r}" for r in vocab.RELATIONS)
RULES_ANNOTATION = tuple([f"T:{t}" for t in vocab.REGION_TYPES] + [f"R:{r}" for r in vocab.RELATIONS])
RULES_BEHAVIOUR = RULES_ANNOTATION + tuple(f"A:{a}" for a in ACTION_KINDS) + tuple(f"O:{o}" for o in OBJECTIVES)


@dataclass
class Space:
    """A grounding space: symbols with static features and index arrays."""
    symbols: list
    parts: list
    static: sp.csr_matrix            # (M, n_static) 0/1
    a_id: np.ndarray                 # entity index of a (-1: none)
    b_id: np.ndarray
    r_id: np.ndarray
    kind_id: np.ndarray
    entities: list                   # entity names (types or objects)
    requires: sp.csr_matrix          # (M, n_rules) rules each symbol needs (HDCG)
    rule_names: tuple
    ent_type: np.ndarray | None = None   # (E+1,) region type index of each entity, -1: none
    ent_dist: np.ndarray | None = None   # (E+1,) m from the chair (behaviours; inf: placeholder)
    x_key: list | None = None        # what an objective, turn or rule symbol is named by ('o:quickly')
    holds: np.ndarray | None = None  # (E+1, R+1, E+1): relation r holds of objects a, b (behaviours)
    # caches of what follows from the symbols alone, not from a map's geometry:
    # one dict for the spaces of every map with the same objects (_behaviour_layout)
    shared: dict = field(default_factory=dict, repr=False)
    _table: np.ndarray | None = field(default=None, init=False, repr=False)    # feature_table cache
    _table_n: int = field(default=0, init=False, repr=False)
    _ent_lists: tuple | None = field(default=None, init=False, repr=False)    # _pick() cache

    def constructed(self, missing_rules: np.ndarray) -> np.ndarray:
        """HDCG, eq. (1): indexes of the symbols Gamma(R) holds, those that
        need none of the missing rules (a boolean vector over rule_names)."""
        if "needs" not in self.shared:      # each symbol's rules as bits of one integer
            bits = np.left_shift(np.uint64(1), np.arange(len(self.rule_names), dtype=np.uint64))
            needs = (self.requires.toarray().astype(np.uint64) * bits).sum(axis=1).astype(np.uint64)
            self.shared["needs"] = (bits, needs)
        bits, needs = self.shared["needs"]
        missing = np.bitwise_or.reduce(bits[missing_rules])
        return ((needs & missing) == 0).nonzero()[0]

    def __post_init__(self):
        if "index" not in self.shared:
            x_symbols = {}
            for i, key in enumerate(self.x_key or ()):
                if key:
                    x_symbols.setdefault(key, []).append(i)
            self.shared.update(index={s: i for i, s in enumerate(self.symbols)}, marks={},
                               ent_index={e: i for i, e in enumerate(self.entities)}, x_symbols=x_symbols)
        self.index, self._marks = self.shared["index"], self.shared["marks"]
        self.ent_index, self.x_symbols = self.shared["ent_index"], self.shared["x_symbols"]

    def __len__(self):
        return len(self.symbols)

    def static_matrix(self, n_features: int) -> sp.csr_matrix:
        """The static features with as many columns as the model has."""
        if self.static.shape[1] != n_features:
            self.static.resize((len(self.symbols), n_features))
        return self.static

    def feature_table(self, n_features: int) -> np.ndarray:
        """(M, most features of a symbol) static feature columns, padded with
        n_features (a column the caller holds at zero): scoring a few
        symbols is then one gather, not a sparse row slice."""
        if self._table is None or self._table.shape[0] != len(self.symbols) or self._table_n != n_features:
            csr = self.static_matrix(n_features).tocsr()
            counts = np.diff(csr.indptr)
            table = np.full((len(self.symbols), max(1, int(counts.max(initial=0)))), n_features, dtype=np.int64)
            row = np.repeat(np.arange(len(self.symbols)), counts)
            table[row, np.arange(len(csr.indices)) - csr.indptr[row]] = csr.indices
            self._table, self._table_n = table, n_features
        return self._table

    def _pick(self, objs, head, fits) -> list:
        """Of the objects the children name (entity indexes), per type, the
        one a phrase means: one a child's relation is about (head), else
        one the named relation holds for (fits), else any; of those, the
        nearest to the chair, the first of equals ("the kitchen" of two is
        the near one; "the kitchen down the hall" the one down it).
        In Python: a phrase's children name a few objects."""
        if self._ent_lists is None:
            dist = self.ent_dist if self.ent_dist is not None else np.zeros(len(self.ent_type))
            self._ent_lists = (self.ent_type.tolist(), dist.tolist())
        types, dist = self._ent_lists
        by_type = {}
        for e in sorted(set(objs)):
            by_type.setdefault(types[e], []).append(e)
        out = []
        for cand in by_type.values():
            for prefer in (head, fits):
                preferred = [e for e in cand if e in prefer]
                if preferred:
                    cand = preferred
                    break
            out.append(min(cand, key=dist.__getitem__))
        return out

    def _mark(self, s: str) -> tuple:
        """What a child grounding sets in child_entries: (its index here or
        None, the entity mask it marks ("obj", "sub", "head" or ""), its
        relation index, its entity index (-1: none, marks nothing))."""
        m = self._marks.get(s)
        if m is None:
            i = self.index.get(s)
            if s[:2] in ("T:", "R:", "A:", "O:"):      # HDCG rules match only themselves
                m = (i, "", -1, -1)
            else:
                p = S.parse_symbol(s)
                a = self.ent_index.get(p.a, -1)
                mask = ("obj" if p.kind in (S.TYPE, S.OBJ) else "sub" if p.kind == S.SUB
                        else "head" if p.kind in (S.TREL, S.CON) else "")
                m = (i, mask, _RELATION_INDEX[p.r] if mask == "sub" else -1, a)
            self._marks[s] = m
        return m

    def _blocks(self) -> dict:
        """Where child_entries keeps each child feature's values in one
        boolean vector: per entity (obj, sub_any, head, fits, pick,
        ent_named; the last entity is "none", never set), per (relation,
        entity) sub, per relation rel_named, per symbol eq and x_named, and
        a last slot, "none", that is never set."""
        if "blocks" not in self.shared:
            E, R, M = len(self.entities) + 1, len(vocab.RELATIONS) + 1, len(self.symbols)
            out, off = {}, 0
            for name, n in (("obj", E), ("sub", R * E), ("sub_any", E), ("head", E), ("fits", E), ("pick", E),
                            ("ent_named", E), ("rel_named", R), ("eq", M), ("x_named", M), ("none", 1)):
                out[name], off = off, off + n
            out["size"] = off
            # what the phrase's own words may name -> the slots that naming sets
            named = {}
            for e, t in enumerate(self.ent_type[:-1].tolist() if self.ent_type is not None else ()):
                named.setdefault(_TYPE_KEYS[t], []).append(out["ent_named"] + e)
            for r, key in enumerate(_RELATION_KEYS):
                named.setdefault(key, []).append(out["rel_named"] + r)
            for key, ix in self.x_symbols.items():
                named.setdefault(key, []).extend(out["x_named"] + i for i in ix)
            self.shared["blocks"], self.shared["named_slots"] = out, named
        return self.shared["blocks"]

    def child_slots(self, col: np.ndarray) -> np.ndarray:
        """(len(CHILD_FEATURES), M): where child_entries finds feature f of
        symbol j, given col (child_columns), "none" where f does not apply."""
        b = self._blocks()
        E, R, M = len(self.entities) + 1, len(vocab.RELATIONS) + 1, len(self.symbols)
        a, b_, r, j = self.a_id % E, self.b_id % E, self.r_id % R, np.arange(M)    # -1: the "none" entity, relation
        at = {"eq": b["eq"] + j, "eq_any": b["eq"] + j, "a_obj": b["obj"] + a, "b_obj": b["obj"] + b_,
              "a_sub_r": b["sub"] + r * E + a, "rb_sub": b["sub"] + r * E + b_, "a_sub_any": b["sub_any"] + a,
              "a_head": b["head"] + a, "a_fits": b["fits"] + a, "a_pick": b["pick"] + a,
              "a_named": b["ent_named"] + a, "b_named": b["ent_named"] + b_, "r_named": b["rel_named"] + r,
              "x_named": b["x_named"] + j}
        return np.array([np.where(col[f] >= 0, at[cf], b["none"]) for f, cf in enumerate(CHILD_FEATURES)],
                        dtype=np.int64).reshape(len(CHILD_FEATURES), M)

    def child_entries(self, child_symbols, columns: "ChildColumns", subset=None, named=frozenset()):
        """Nonzero child features for a set of child groundings and the
        meanings the phrase's words name (phrase_meaning):
        (symbol positions, column indexes), positions into subset when given,
        grouped by feature in CHILD_FEATURES order, ascending in each group.
        The features' values are set in one boolean vector (_blocks) and
        read for every symbol and feature by one gather through
        columns.slot: a phrase's children ground few symbols."""
        b = self._blocks()
        E, R = len(self.entities) + 1, len(vocab.RELATIONS) + 1
        on, objs, head, sub = [], [], set(), False
        for s in child_symbols:
            i, mask, r, a = self._mark(s)
            if i is not None:
                on.append(b["eq"] + i)
            if not mask or a < 0:          # entity -1 is "no entity", never a match
                continue
            if mask == "obj":
                objs.append(a)
                on.append(b["obj"] + a)
            elif mask == "sub":
                sub = True
                on += [b["sub"] + r * E + a, b["sub_any"] + a]
            else:
                head.add(a)
                on.append(b["head"] + a)
        for key in named:
            on += self.shared["named_slots"].get(key, ())
        v = np.zeros(b["size"], bool)
        v[on] = True
        fits = set()
        if sub and self.holds is not None:
            # does the object stand in a relation a child names (the kitchen
            # *down the hall*: which kitchen is down it)
            held = self.holds.reshape(E, -1) @ v[b["sub"]:b["sub"] + R * E].astype(np.int64) > 0
            held[-1] = False
            v[b["fits"]:b["fits"] + E] = held
            fits = set(held.nonzero()[0].tolist())
        if objs:
            v[[b["pick"] + e for e in self._pick(objs, head, fits)]] = True
        # row-major nonzero: by feature, then by position
        if subset is None:
            f, pos = v[columns.slot].nonzero()
            return pos, columns.col[f, pos]
        f, pos = v[columns.slot[:, subset]].nonzero()
        return pos, columns.col[f, subset[pos]]


class _Layout(NamedTuple):
    """A space's symbols and what they need, apart from their static
    features: the same for every map that holds the same objects, and so
    are the caches in shared (Space.shared)."""
    symbols: list
    parts: list
    a_id: np.ndarray
    b_id: np.ndarray
    r_id: np.ndarray
    kind_id: np.ndarray
    entities: list
    requires: sp.csr_matrix
    rule_names: tuple
    ent_type: np.ndarray
    x_key: list
    shared: dict


def _layout(symbols, entities, type_of, rule_names) -> _Layout:
    parts = [S.parse_symbol(s) if not s.startswith(("T:", "R:", "A:", "O:")) else S.Sym("rule", s)
             for s in symbols]
    ent = {e: i for i, e in enumerate(entities)}
    rel = {r: i for i, r in enumerate(vocab.RELATIONS)}
    kinds = sorted({p.kind for p in parts})
    rix = {r: i for i, r in enumerate(rule_names)}
    rr, rc = [], []
    for i, p in enumerate(parts):
        if p.kind == "rule":
            continue
        for name in _rule_names(p, type_of):
            rr.append(i)
            rc.append(rix[name])
    requires = sp.csr_matrix((np.ones(len(rr)), (rr, rc)), shape=(len(symbols), len(rule_names)))
    objs_ = lambda p, x: ent.get(x, -1) if p.kind not in (S.TURN, S.OBJECTIVE, "rule") else -1
    tix = {t: i for i, t in enumerate(vocab.REGION_TYPES)}
    ent_type = np.array([tix[type_of(e)] for e in entities] + [-1], dtype=np.int64)
    return _Layout(list(symbols), parts,
                   np.array([objs_(p, p.a) for p in parts], dtype=np.int64),
                   np.array([objs_(p, p.b) for p in parts], dtype=np.int64),
                   np.array([rel.get(p.r, -1) for p in parts], dtype=np.int64),
                   np.array([kinds.index(p.kind) for p in parts], dtype=np.int64),
                   list(entities), requires, tuple(rule_names), ent_type, [_named_by(p) for p in parts], {})


def _feature_entries(static_feats) -> tuple:
    """Each symbol's feature names -> (rows, name ids, names) for _static_matrix."""
    names, rows, ids = {}, [], []
    for i, feats in enumerate(static_feats):
        for f in feats:
            rows.append(i)
            ids.append(names.setdefault(f, len(names)))
    return np.array(rows, dtype=np.int64), np.array(ids, dtype=np.int64), list(names)


def _static_matrix(n_symbols: int, rows: np.ndarray, ids: np.ndarray, names: list,
                   gindex: FeatureIndex) -> sp.csr_matrix:
    """The 0/1 matrix with feature names[ids[i]] on row rows[i]. The entries
    come symbol by symbol, each symbol's features in order, and a gindex
    still learning its features (training) is given the names in the order
    they first appear there, so that it numbers them as it always has."""
    if gindex.frozen:
        order = range(len(names))
    else:
        uniq, first = np.unique(ids, return_index=True)
        order = uniq[np.argsort(first)].tolist()
    column = np.full(len(names), -1, dtype=np.int64)
    for i in order:
        c = gindex.get(names[i])
        if c is not None:
            column[i] = c
    cols = column[ids]
    known = cols >= 0
    return sp.csr_matrix((np.ones(int(known.sum())), (rows[known], cols[known])),
                         shape=(n_symbols, max(len(gindex), 1)))


def _build_space(symbols, static_feats, entities, gindex: FeatureIndex, type_of, rule_names) -> Space:
    layout = _layout(symbols, entities, type_of, rule_names)
    return Space(static=_static_matrix(len(symbols), *_feature_entries(static_feats), gindex), **layout._asdict())


def _named_by(p: S.Sym) -> str:
    """The meaning (phrase_meaning) that names an objective, a turn or a rule."""
    if p.kind == S.OBJECTIVE:
        return f"o:{p.a}"
    if p.kind == S.TURN:
        return f"d:{p.a}"
    if p.kind == "rule":
        cat, name = p.a.split(":")
        return {"T": f"t:{name}", "R": f"r:{name}", "O": f"o:{name}"}.get(cat, "d:any" if name == "turn" else "")
    return ""


def _kind_feats(p: S.Sym) -> list[str]:
    k = p.kind
    out = [f"k={k}"]
    if p.r:
        out.append(f"k={k}&r={p.r}")
    return out


def annotation_space(gindex: FeatureIndex) -> Space:
    """The full 3,485-symbol annotation space."""
    syms = S.annotation_symbols()
    feats = []
    for s in syms:
        p = S.parse_symbol(s)
        f = _kind_feats(p) + [f"k={p.kind}&a={p.a}"]
        if p.b:
            f.append(f"k={p.kind}&b={p.b}")
        feats.append(f)
    return _build_space(syms, feats, list(vocab.REGION_TYPES), gindex, lambda t: t, RULES_ANNOTATION)


def map_objects(ctx: MapContext) -> list:
    """The objects a behaviour may name: the map's regions and a placeholder
    for every region type the map holds none of."""
    present = {o.type for o in ctx.objects}
    return list(ctx.objects) + [placeholder(t) for t in vocab.REGION_TYPES if t not in present]


def _dist_bin(d: float) -> str:
    return "inf" if d == float("inf") else "near" if d < 6 else "mid" if d < 15 else "far"


_DIST_BINS = ("near", "mid", "far", "inf")
_SLOTS = 8           # the most static features a behaviour symbol has
_OBJECT_SYMBOLS = ((S.OBJ, ""), (S.NAV, ""), (S.TRAV, "")) + tuple(
    (k, r) for r in vocab.RELATIONS for k in (S.SUB, S.NAVSUB))     # an object's symbols, in order
_OBJECT_KINDS = (S.OBJ, S.NAV, S.TRAV, S.SUB, S.NAVSUB)


class _BehaviourFeatures(NamedTuple):
    """A behaviour space's static features before the map's geometry: one
    row of _SLOTS feature name ids per symbol, in the order the features
    were always listed (-1: none, or one the geometry decides), and the
    name ids the geometry chooses from."""
    names: list
    fixed: np.ndarray        # (M, _SLOTS)
    kind: np.ndarray         # (J,) _OBJECT_KINDS index of an object's J symbols
    dist: np.ndarray         # (kind, distance bin) -> "k=K&dist=B"
    hyp: np.ndarray          # (kind,) "k=K&hyp", likewise nearest and inside
    nearest: np.ndarray
    inside: np.ndarray
    con: tuple               # (a, r, b) entity and relation indexes of the constraint rows
    con_holds: np.ndarray    # (relation, holds) -> "k=con&r=R&fails", "k=con&r=R&holds"
    bnearest: int


@functools.lru_cache(maxsize=8)
def _behaviour_layout(objects: tuple) -> tuple:
    """(_Layout, _BehaviourFeatures) of the behaviour space over objects
    ((id, type, placeholder), ...: map_objects): the same while the map's
    regions keep their ids and types, as they do over most of a drive,
    however their centres and weights move."""
    rels, E = vocab.RELATIONS, len(objects)
    names = {}
    name = lambda n: names.setdefault(n, len(names))
    # an object's symbol: k=K, k=K&r=R, its type, distance, ph or hyp, nearest, inside, and k=sub&r=R&type=T;
    # a constraint: k=con, k=con&r=R, atype, btype, holds or fails, aph, bph, bnearest
    syms, rows = [], []
    for oid, t, ph in objects:
        for k, r in _OBJECT_SYMBOLS:
            syms.append(S.format_symbol(S.Sym(k, oid, r)))
            rows.append([name(f"k={k}"), name(f"k={k}&r={r}") if r else -1, name(f"k={k}&type={t}"), -1,
                         name(f"k={k}&ph") if ph else -1, -1, -1, name(f"k={k}&r={r}&type={t}") if k == S.SUB else -1])
    con = np.array([(ia, ir, ib) for ia in range(E) for ir in range(len(rels)) for ib in range(E)
                    if objects[ia][0] != objects[ib][0]], dtype=np.int64).reshape(-1, 3).T
    ph = np.array([p for _, _, p in objects], bool)
    a_type = np.array([name(f"k=con&atype={t}") for _, t, _ in objects], dtype=np.int64)
    b_type = np.array([name(f"k=con&btype={t}") for _, t, _ in objects], dtype=np.int64)
    con_rows = np.full((con.shape[1], _SLOTS), -1, dtype=np.int64)
    con_rows[:, 0] = name("k=con")
    con_rows[:, 1] = np.array([name(f"k=con&r={r}") for r in rels], dtype=np.int64)[con[1]]
    con_rows[:, 2], con_rows[:, 3] = a_type[con[0]], b_type[con[2]]
    con_rows[ph[con[0]], 5] = name("k=con&aph")
    con_rows[ph[con[2]], 6] = name("k=con&bph")
    syms += [f"{objects[a][0]}({rels[r]}({objects[b][0]}))" for a, r, b in con.T.tolist()]
    tail = [(S.Sym(S.TURN, d), [name("k=turn"), name(f"k=turn&a={d}")]) for d in DIRECTIONS]
    tail += [(S.Sym(S.STOP), [name("k=stop")])]
    tail += [(S.Sym(S.OBJECTIVE, o), [name("k=objective"), name(f"k=objective&a={o}")]) for o in OBJECTIVES]
    syms += [S.format_symbol(p) for p, _ in tail]
    rows += [ids + [-1] * (_SLOTS - len(ids)) for _, ids in tail]
    fixed = np.concatenate([np.array(rows[:E * len(_OBJECT_SYMBOLS)], dtype=np.int64).reshape(-1, _SLOTS), con_rows,
                            np.array(rows[E * len(_OBJECT_SYMBOLS):], dtype=np.int64).reshape(-1, _SLOTS)])
    table = lambda fmt: np.array([name(fmt.format(k=k)) for k in _OBJECT_KINDS], dtype=np.int64)
    dist = np.array([[name(f"k={k}&dist={b}") for b in _DIST_BINS] for k in _OBJECT_KINDS], dtype=np.int64)
    hyp, nearest, inside = table("k={k}&hyp"), table("k={k}&nearest"), table("k={k}&inside")
    con_holds = np.array([[name(f"k=con&r={r}&fails"), name(f"k=con&r={r}&holds")] for r in rels], dtype=np.int64)
    bnearest = name("k=con&bnearest")
    features = _BehaviourFeatures(list(names), fixed, np.array([_OBJECT_KINDS.index(k) for k, _ in _OBJECT_SYMBOLS]),
                                  dist, hyp, nearest, inside, tuple(con), con_holds, bnearest)
    types = {oid: t for oid, t, _ in objects}
    return _layout(syms, [oid for oid, _, _ in objects], types.__getitem__, RULES_BEHAVIOUR), features


def behaviour_space(ctx: MapContext, gindex: FeatureIndex) -> Space:
    """Every behaviour symbol over a map: objects, subspaces, constraints,
    actions and objectives, with geometry features relative to the chair."""
    objs = map_objects(ctx)
    layout, f = _behaviour_layout(tuple((o.id, o.type, o.placeholder) for o in objs))
    E, R = len(objs), len(vocab.RELATIONS)
    full = MapContext(tuple(objs), ctx.chair)
    dist = [distance_from_chair(o, ctx.chair) for o in objs]
    holds = np.zeros((E + 1, R + 1, E + 1), bool)
    holds[:E, :R, :E] = relations_between(objs, ctx.chair)
    grid = f.fixed.copy()
    per_object = grid[:E * len(_OBJECT_SYMBOLS)].reshape(E, len(_OBJECT_SYMBOLS), _SLOTS)
    per_object[:, :, 3] = f.dist[f.kind[None, :], np.array([_DIST_BINS.index(_dist_bin(d)) for d in dist])[:, None]]
    per_object[np.array([not o.placeholder and not o.observed for o in objs], bool), :, 4] = f.hyp[f.kind]
    nearest = np.array([nearest_of_type(o, full) for o in objs], bool)
    per_object[nearest, :, 5] = f.nearest[f.kind]
    per_object[np.array([chair_inside(o, ctx.chair) for o in objs], bool), :, 6] = f.inside[f.kind]
    a, r, b = f.con
    con = grid[E * len(_OBJECT_SYMBOLS):E * len(_OBJECT_SYMBOLS) + len(a)]
    con[:, 4] = f.con_holds[r, holds[a, r, b].astype(np.int64)]
    con[nearest[b], 7] = f.bnearest
    rows, slots = (grid >= 0).nonzero()
    space = Space(static=_static_matrix(len(grid), rows, grid[rows, slots], f.names, gindex), **layout._asdict())
    space.holds = holds
    space.ent_dist = np.array(dist + [np.inf])
    return space


def rule_space(rule_names, gindex: FeatureIndex) -> Space:
    """The HDCG's first level: one symbol per rule (type, relation, action
    kind, objective) that may construct the grounding space."""
    feats = [["k=rule", f"k=rule&cat={r[0]}", f"k=rule&id={r}"] for r in rule_names]
    return _build_space(list(rule_names), feats, [], gindex, lambda t: t, rule_names)


class ChildColumns(NamedTuple):
    """A model's child feature columns over a space (child_columns)."""
    col: np.ndarray      # (len(CHILD_FEATURES), M): column of feature (kind of j, CHILD_FEATURES[f]), -1 if none
    slot: np.ndarray     # (len(CHILD_FEATURES), M): Space.child_slots of col


def child_columns(space: Space, gindex: FeatureIndex) -> ChildColumns:
    kinds = sorted({p.kind for p in space.parts})
    rows = []
    for cf in CHILD_FEATURES:
        name = KIND_INDEPENDENT.get(cf)
        per_kind = [gindex.get(name or f"k={k}&child={cf}") if _applies(k, cf) else None for k in kinds]
        col = np.array([-1 if v is None else v for v in per_kind], dtype=np.int64)
        rows.append(col[space.kind_id])
    col = np.array(rows, dtype=np.int64).reshape(len(CHILD_FEATURES), len(space))
    return ChildColumns(col, space.child_slots(col))


def _applies(kind: str, cf: str) -> bool:
    if cf in ("eq", "eq_any"):
        return True
    if cf == "x_named":
        return kind in ("rule", S.TURN, S.OBJECTIVE)
    if kind in ("rule", S.TURN, S.STOP, S.OBJECTIVE):
        return False
    if cf in ("b_obj", "rb_sub", "b_named"):
        return kind in (S.TREL, S.CON)
    if cf == "r_named":
        return kind in (S.SUB, S.TREL, S.CON, S.NAVSUB)
    if cf == "a_fits":
        return kind in (S.OBJ, S.NAV, S.TRAV)
    return True
