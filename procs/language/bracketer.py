"""The corpus helper: a small deterministic bracketer and grounding annotator
for the hand-written sentences of corpus/hand_*.txt.

It is how the corpus trees were written, not part of understanding: its
output is stored in corpus/*.jsonl, reviewed by eye, and the parser and the
models learn from the stored trees only (`chair language corpus` rebuilds
the files). It knows a fixed word list; a word outside it is an error that
names the sentence, so every tree is built from tags it was told.

Trees use the paper's phrase types (S, SBAR, VP, PP, NP, WHNP, ADVP, PRT)
and Penn part-of-speech tags. Groundings follow the paper's figures:
  NP "the kitchen" -> kitchen; ADVP "down the hall" -> down(hallway);
  NP "the kitchen that is down the hall" -> kitchen, kitchen(down(hallway));
  a phrase above passes its children's symbols up, except those another
  symbol absorbs (a subspace or type that is the argument of a
  type-with-relation), so the root holds what the map should learn.
Behaviours ground the same phrases over the objects of a map (objects of the
named type, "type:T" when the map has none) and put actions at verb phrases.
"""
from dataclasses import dataclass

from .. import vocab
from . import symbols as S
from .tree import Tree
from .words import (DIRECTIONS, OBJECTIVE_WORDS, REGION_INDEX, REGION_PHRASES, RELATION_INDEX,
                    find_phrase, tokenize)

_TAGS = {
    "VB": """go head take bring drive wheel roll move get find continue enter turn stop wait park
             follow cross pass return come make carry push hurry reach visit let halt stay pull bear
             veer swing hook show keep be steer navigate proceed travel leave exit""",
    "VBP": "want need like are",
    "VBZ": "is",
    "MD": "could can would will 'd",
    "PRP": "me you i us it we",
    "PRP$": "my your our",
    "DT": "the a an this another",
    "WDT": "which",
    "NN": """kitchen kitchenette pantry hallway hall corridor passage passageway office study lab
             laboratory workshop lobby foyer entrance atrium elevator lift bank conference meeting
             boardroom room bathroom restroom toilet washroom loo classroom class seminar lecture
             lounge common sitting area student cafeteria canteen dining food court cafe library
             reading stairwell staircase stairway copy printer print mail copier storage storeroom
             supply closet reception desk welcome auditorium theater theatre end front
             side way fountain water door cabinet couch plant machine vending trash table
             break space men ladies chair favor u corner middle bit""",
    "NNS": "elevators lifts stairs toilets restrooms bathrooms labs offices halls hallways classrooms conference meeting",
    "JJ": """next main big small nearest closest first second far other quick careful gentle nice
             little open front north south east west""",
    "IN": """through past near by beside behind before at in into of from toward towards via for on
             with after until opposite beyond alongside facing""",
    "TO": "to",
    "RB": """down up along left right straight ahead quickly fast carefully safely slowly gently
             smoothly cautiously comfortably then there now just again back around across
             forward nearby asap right""",
    "RP": "over around out on off",
    "CC": "and or",
    "UH": "please hey ok okay thanks hi",
    "POS": "'s",
    "CD": "one two three",
    ",": ",",
}
LEX = {}
for _tag, _words in _TAGS.items():
    for _w in _words.split():
        LEX.setdefault(_w, _tag)

RELATION_WORDS_RB = {"down", "up", "along", "across"}     # ADVP heads when an NP follows
GOAL_PREPS = {"to", "into", "at", "in", "toward", "towards", "for", "on"}
DIRECTION_NOUNS = {"left", "right"}
TURN_VERBS = {"turn", "bear", "veer", "swing", "hook"}
STOP_VERBS = {"stop", "wait", "park", "halt", "stay"}
TRAVERSE_VERBS = {"cross", "follow"}
LANDMARK_WORDS = {t.split("_")[-1] for t in vocab.LANDMARK_TYPES} - {"elevator", "stairs"}   # region words too
LEAVE_VERBS = {"leave", "exit"}          # the place named is where the chair is: no goal
PHRASAL = {"over", "around", "out", "on", "back", "off"}
OF_NOUN_RELATIONS = {"end": "end_of", "left": "left_of", "right": "right_of",
                     "front": "in_front_of", "back": "behind"}


class BracketError(ValueError):
    pass


def _tag(words: list[str]) -> list[str]:
    tags = []
    for i, w in enumerate(words):
        if w not in LEX:
            raise BracketError(f"word {w!r} is not in the bracketer's word list")
        t = LEX[w]
        prev = words[i - 1] if i else ""
        nxt = words[i + 1] if i + 1 < len(words) else ""
        if w == "'s":
            t = "PRP" if prev == "let" else "VBZ" if prev in ("that", "it", "which", "there") else "POS"
        elif w == "that":
            t = "WDT"
        elif w in ("left", "right", "back", "front") and prev in ("the", "a", "your", "my"):
            t = "NN"
        elif w == "back" and prev in ("go", "come", "head"):
            t = "RP"
        elif w == "around" and prev in TURN_VERBS | {"come"}:
            t = "RP"
        elif w == "up" and prev == "pull":
            t = "RP"
        elif w in ("over", "on") and prev in ("go", "head", "come", "move"):
            t = "RP"
        elif w == "across" and nxt == "from":
            t = "RB"
        elif w == "like" and prev == "'d":
            t = "VB"
        elif w in ("stop", "turn", "right", "left") and prev in ("a",):
            t = "NN"
        elif w == "next" and nxt == "to":
            t = "JJ"
        elif w == "close" and nxt == "to":
            t = "RB"
        elif w in ("conference", "meeting") and nxt in ("room", "rooms"):
            t = "NN"
        elif w == "front" and prev == "in":
            t = "NN"
        elif w == "can" and prev == "trash":
            t = "NN"
        tags.append(t)
    return tags


for _phrases in REGION_PHRASES.values():
    for _p in _phrases:
        for _w in _p.split():
            LEX.setdefault(_w, "NNS" if _w.endswith("s") and _w not in ("class", "canteens") else "NN")

# "close" appears only as "close to"
LEX["close"] = "RB"
LEX["that"] = "WDT"


@dataclass
class _Tok:
    words: list
    tags: list
    i: int = 0

    def peek(self, k=0):
        j = self.i + k
        return (self.words[j], self.tags[j]) if j < len(self.words) else ("", "")

    def take(self) -> Tree:
        w, t = self.peek()
        self.i += 1
        return Tree(t, [w])

    def done(self):
        return self.i >= len(self.words)


NP_START = {"DT", "PRP$", "NN", "NNS", "JJ", "CD"}
NP_BODY = {"NN", "NNS", "JJ", "CD", "POS"}


def _np(tk: _Tok, allow_mods: bool) -> Tree:
    w, t = tk.peek()
    if t == "PRP":
        return Tree("NP", [tk.take()])
    kids = []
    if t in ("DT", "PRP$"):
        kids.append(tk.take())
    while (tk.peek()[1] in NP_BODY and not (tk.peek()[0] in ("next", "close") and tk.peek(1)[0] == "to")) \
            or (tk.peek()[0] in ("left", "right", "front", "back") and kids):
        kids.append(tk.take())
    if not kids or all(k.label in ("DT", "PRP$") for k in kids):
        raise BracketError(f"expected a noun phrase at word {tk.i} ({w!r})")
    np = Tree("NP", kids)
    if tk.peek()[0] == "of":
        np = Tree("NP", [np, Tree("PP", [tk.take(), _np(tk, allow_mods)])])
    while allow_mods:
        mod = _relation_phrase(tk) or _relative_clause(tk) or _landmark_place(tk, np)
        if mod is None:
            break
        np = Tree("NP", [np, mod])
    return np


def _landmark_place(tk: _Tok, np: Tree):
    """PP "in the lounge" of "the table in the lounge": where a landmark
    (no region type, so no symbol) is, which is what the phrase grounds to."""
    words = np.words()
    if words[-1] in LANDMARK_WORDS and find_phrase(words, REGION_INDEX) is None \
            and tk.peek()[0] in ("in", "on", "at") and tk.peek(1)[1] in NP_START:
        return Tree("PP", [tk.take(), _np(tk, True)])
    return None


def _starts_relation(tk: _Tok) -> bool:
    return (tk.peek()[0], tk.peek(1)[0]) in (("next", "to"), ("close", "to"), ("across", "from"))


def _relative_clause(tk: _Tok):
    w, t = tk.peek()
    if t != "WDT":
        return None
    save = tk.i
    wh = Tree("WHNP", [tk.take()])
    if tk.peek()[1] not in ("VBZ", "VBP"):
        tk.i = save
        return None
    vbz = tk.take()
    vp_kids = [vbz]
    while tk.peek()[0] in ("just", "right") and tk.peek(1)[1] in ("IN", "RB", "JJ"):
        vp_kids.append(tk.take())
    mod = _relation_phrase(tk)
    if mod is None:
        tk.i = save
        return None
    vp_kids.append(mod)
    return Tree("SBAR", [wh, Tree("S", [Tree("VP", vp_kids)])])


def _relation_phrase(tk: _Tok):
    """ADVP "down the hall", PP "past the lobby", PP "next to the lab", PP
    "across from ...", PP "at the end of ...", PP "to the left of ..."."""
    w, t = tk.peek()
    w1, t1 = tk.peek(1)
    if t == "RB" and w in RELATION_WORDS_RB and t1 in NP_START:
        return Tree("ADVP", [tk.take(), _np(tk, False)])
    if w == "next" and w1 == "to" or w == "close" and w1 == "to" or w == "across" and w1 == "from":
        a, b = tk.take(), tk.take()
        return Tree("PP", [a, b, _np(tk, False)])
    if t == "IN" and w not in GOAL_PREPS and w != "of" and t1 in NP_START:
        return Tree("PP", [tk.take(), _np(tk, False)])
    if w in ("at", "to", "in", "on") and w1 in ("the", "your") and tk.peek(2)[0] in OF_NOUN_RELATIONS \
            and tk.peek(3)[0] == "of":
        return Tree("PP", [tk.take(), _np(tk, False)])
    if w == "in" and w1 in ("front", "back") and tk.peek(2)[0] == "of":
        return Tree("PP", [tk.take(), _np(tk, False)])
    return None


def _pp_or_advp(tk: _Tok):
    w, t = tk.peek()
    w1, t1 = tk.peek(1)
    rel = _relation_phrase(tk)
    if rel is not None:
        return rel
    if t in ("IN", "TO") and t1 in NP_START | {"PRP"}:
        return Tree("PP", [tk.take(), _np(tk, True)])
    if t == "RB":
        kids = [tk.take()]
        while tk.peek()[1] == "RB" and tk.peek()[0] in ("ahead", "forward", "around", "again", "now"):
            kids.append(tk.take())
        return Tree("ADVP", kids)
    if t in ("TO", "IN") and t1 == "RB":
        return Tree("PP", [tk.take(), Tree("ADVP", [tk.take()])])
    return None


def _vp(tk: _Tok) -> Tree:
    w, t = tk.peek()
    kids = []
    while t == "RB" and w in ("just", "now", "then"):
        kids.append(tk.take())
        w, t = tk.peek()
    if t != "VB":
        raise BracketError(f"expected a verb at word {tk.i} ({w!r})")
    kids.append(tk.take())
    if tk.peek()[1] == "RP":
        kids.append(Tree("PRT", [tk.take()]))
    w, t = tk.peek()
    if t in NP_START | {"PRP"} and w not in ("left", "right") and not _starts_relation(tk):
        kids.append(_np(tk, allow_mods=True))
    while not tk.done():
        w, t = tk.peek()
        if t == "UH":
            kids.append(tk.take())
            continue
        if t == "RP":
            kids.append(Tree("PRT", [tk.take()]))
            continue
        j = 0
        while tk.peek(j)[1] in (",", "CC") or tk.peek(j)[0] == "then":
            j += 1
        if j and tk.peek(j)[1] in ("IN", "TO") and tk.peek(j + 1)[1] in NP_START:
            # "go down the hall and into the kitchen", "..., and then to the lab": one verb
            kids += [tk.take() for _ in range(j)]
            continue
        mod = _pp_or_advp(tk)
        if mod is None:
            break
        kids.append(mod)
    return Tree("VP", kids)


def _vp_list(tk: _Tok) -> Tree:
    vps, seps = [_vp(tk)], []
    while not tk.done():
        w, t = tk.peek()
        if t in (",", "CC") or w == "then":
            save = tk.i
            sep = []
            while tk.peek()[1] in (",", "CC") or tk.peek()[0] == "then":
                sep.append(tk.take())
            if tk.done() or tk.peek()[1] == "UH":
                tk.i = save
                break
            seps.append(sep)
            vps.append(_vp(tk))
        else:
            break
    if len(vps) == 1:
        return vps[0]
    kids = [vps[0]]
    for sep, vp in zip(seps, vps[1:]):
        kids.extend(sep)
        kids.append(vp)
    return Tree("VP", kids)


def bracket(text: str) -> Tree:
    """The tree of a sentence, phrase types and POS tags, no groundings."""
    words = tokenize(text)
    if not words:
        raise BracketError("empty sentence")
    tk = _Tok(words, _tag(words))
    kids = []
    while tk.peek()[1] in ("UH", ",") or tk.peek()[0] == "chair":
        kids.append(Tree("NP", [tk.take()]) if tk.peek()[0] == "chair" else tk.take())
    w, t = tk.peek()
    if t == "MD" and tk.peek(1)[0] == "you":
        kids += [tk.take(), Tree("NP", [tk.take()])]
        while tk.peek()[1] == "UH":
            kids.append(tk.take())
        kids.append(_vp_list(tk))
    elif w in ("i", "we") and tk.peek(1)[1] in ("MD", "VBP"):
        subj = Tree("NP", [tk.take()])
        vp = []
        if tk.peek()[1] == "MD":
            vp.append(tk.take())
        vp.append(Tree(tk.peek()[1] if tk.peek()[1] != "MD" else "VB", [tk.peek()[0]]))
        tk.i += 1
        if tk.peek()[0] == "to":
            vp.append(Tree("S", [Tree("VP", [tk.take(), _vp_list(tk)])]))
        else:
            vp.append(_np(tk, True))
            while (m := _pp_or_advp(tk)) is not None:
                vp.append(m)
        kids += [subj, Tree("VP", vp)]
    elif w == "let" and tk.peek(1)[0] == "'s":
        let, us = tk.take(), Tree("NP", [tk.take()])
        kids.append(Tree("VP", [let, us, Tree("S", [_vp_list(tk)])]))
    else:
        kids.append(_vp_list(tk))
    while tk.peek()[1] in ("UH", ","):
        kids.append(tk.take())
    if not tk.done():
        raise BracketError(f"could not bracket from word {tk.i} ({tk.peek()[0]!r}) on")
    return Tree("S", kids)


# ---------------------------------------------------------------- groundings
def _absorb(symbols: set) -> set:
    """Drop subspaces and types that a relation symbol already carries, and
    objects/subspaces that an action or constraint carries."""
    parts = [S.parse_symbol(s) for s in symbols]
    absorbed = set()
    for p in parts:
        if p.kind in (S.TREL, S.CON):
            absorbed |= {f"{p.r}({p.b})", p.b}
        if p.kind in (S.NAV, S.TRAV):
            absorbed.add(p.a)
        if p.kind == S.NAVSUB:
            absorbed |= {f"{p.r}({p.a})", p.a}
    return {s for s in symbols if s not in absorbed}


class Grounder:
    """Labels a bracketed tree's phrases with symbols. objects_of_type(t)
    gives the map objects for a type (behaviours); None: annotations."""

    def __init__(self, objects_of_type=None):
        self.objects_of_type = objects_of_type

    @property
    def behaviours(self):
        return self.objects_of_type is not None

    def refs(self, region_type: str) -> set:
        if not self.behaviours:
            return {region_type}
        objs = self.objects_of_type(region_type)
        return set(objs) if objs else {f"type:{region_type}"}

    def label(self, tree: Tree) -> Tree:
        if tree.is_preterminal:
            return Tree(tree.label, list(tree.children))
        kids = [self.label(c) for c in tree.children]
        node = Tree(tree.label, kids)
        node.groundings = tuple(sorted(self.ground(node)))
        return node

    def heads(self, syms) -> set:
        """Objects or types a phrase refers to (not its relations)."""
        out = set()
        for s in syms:
            p = S.parse_symbol(s)
            if p.kind in (S.TYPE, S.OBJ):
                out.add(s)
        return out

    def ground(self, node: Tree) -> set:
        words = [c.children[0] for c in node.leaf_children()]
        phr = node.phrase_children()
        child = set().union(*[set(c.groundings) for c in phr]) if phr else set()
        lab = node.label
        if lab == "NP":
            if not phr:
                t = find_phrase(words, REGION_INDEX)
                if t and words[-1] in OF_NOUN_RELATIONS and len(words) <= 2:
                    t = None
                return self.refs(t) if t else set()
            if len(phr) == 2 and phr[1].label == "PP" and phr[1].leaf_children()[0].children[0] == "of":
                rel = OF_NOUN_RELATIONS.get(phr[0].words()[-1])
                if rel:
                    return {f"{rel}({o})" for o in self.heads(phr[1].groundings)} | self._relations_only(phr[1].groundings)
                return child
            head = self.heads(phr[0].groundings)
            if not head:       # a landmark ("the water fountain next to the elevators"): its place
                return _absorb(child)
            subs = [S.parse_symbol(s) for s in child if S.parse_symbol(s).kind == S.SUB]
            out = set(phr[0].groundings)
            for sub in subs:
                for h in head:
                    if h != sub.a:
                        out.add(f"{h}({sub.r}({sub.a}))")
            out |= {s for c in phr[1:] for s in c.groundings if S.parse_symbol(s).kind in (S.TREL, S.CON)}
            if self.behaviours:
                out = self._choose_objects(out)
            return _absorb(out)
        if lab in ("PP", "ADVP"):
            rel = find_phrase(words, RELATION_INDEX) if words else None
            if rel and lab == "PP" and words[0] in GOAL_PREPS and words[0] != "at" and len(words) == 1:
                rel = None
            inner = child
            objective = self._objective(words)
            if objective and not phr and self.behaviours:
                return {objective}
            if rel is None:
                # the relation may come from an "of" noun phrase inside: keep what it has
                return inner
            out = {f"{rel}({h})" for h in self.heads(inner)}
            return out | self._relations_only(inner)
        if lab == "PRT":
            return set()
        if lab == "VP":
            return self._vp(node, words, phr, child)
        return _absorb(child)

    def _relations_only(self, syms) -> set:
        return {s for s in syms if S.parse_symbol(s).kind not in (S.TYPE, S.OBJ)}

    def _objective(self, words):
        for key, ws in OBJECTIVE_WORDS.items():
            if any(w in ws for w in words):
                return key
        return None

    def _choose_objects(self, syms):
        """A noun phrase with a relation names the one object the relation
        holds for: keep the objects that appear in a constraint."""
        cons = [S.parse_symbol(s) for s in sorted(syms) if S.parse_symbol(s).kind == S.CON]
        if not cons:
            return syms
        best = min(self.rank(c) for c in cons)
        kept = [c for c in cons if self.rank(c) == best][:1]
        chosen = {c.a for c in kept}
        keep = {s for s in syms if S.parse_symbol(s).kind not in (S.OBJ, S.CON) or s in chosen}
        return keep | {S.format_symbol(c) for c in kept}

    # behaviours: how well a constraint fits the corpus map (lower is better)
    rank = staticmethod(lambda con: 0)

    def _vp(self, node, words, phr, child):
        if not self.behaviours:
            return self._vp_annotation(node, phr, child)
        return self._vp_behaviour(node, words, phr, child)

    def _goal_and_subs(self, node, phr):
        goal, subs = set(), []
        verb_obj = [c for c in phr if c.label == "NP"]
        for c in phr:
            g = set(c.groundings)
            first = c.leaf_children()[0].children[0] if c.leaf_children() else ""
            if c.label == "NP" or (c.label == "PP" and first in GOAL_PREPS and not self._relations_only(g) - {
                    s for s in g if S.parse_symbol(s).kind in (S.TREL, S.CON)}):
                goal |= self.heads(g)
            else:
                subs += [S.parse_symbol(s) for s in sorted(g) if S.parse_symbol(s).kind == S.SUB]
        return goal, subs, verb_obj

    def _vp_annotation(self, node, phr, child):
        goal, subs, _ = self._goal_and_subs(node, phr)
        out = set(child)
        for g in goal:
            for sub in subs:
                if g != sub.a:
                    out.add(f"{g}({sub.r}({sub.a}))")
        return _absorb(out)

    def _vp_behaviour(self, node, words, phr, child):
        verb = next((c.children[0] for c in node.leaf_children()
                     if c.label == "VB" or c.children[0] in ("need", "want")), None)
        if verb is None:      # a conjunction of verb phrases, or "to VP"
            return _absorb(child)
        goal, subs, verb_obj = self._goal_and_subs(node, phr)
        subs = self.choose_subspaces(subs)
        if verb in TRAVERSE_VERBS | LEAVE_VERBS and verb_obj:
            goal -= self.heads(verb_obj[0].groundings)
        out = {s for s in child if S.parse_symbol(s).kind in (S.CON, S.OBJECTIVE)}
        out |= {s for s in child if S.is_action(S.parse_symbol(s))}
        direction = next((w for c in phr if c.label in ("ADVP", "PRT", "NP", "PP") and not c.groundings
                          for w in c.words() if w in DIRECTIONS), None)
        if verb in ("take", "make") and verb_obj and direction in ("left", "right") and not goal - {"me"}:
            verb = "turn"
        goal = set(self.choose(goal, subs))
        if verb in TURN_VERBS or (verb == "turn") or (verb in ("go", "head") and direction and not goal and not subs):
            if direction:
                out.add(f"turn({direction})")
            for g in goal:
                out.add(f"navigate({g})")
        elif verb in STOP_VERBS:
            if goal:
                out |= {f"navigate({g})" for g in goal}
            else:
                out |= {f"navigate({s.r}({s.a}))" for s in subs}
            out.add("stop")
        elif goal:
            out |= {f"navigate({g})" for g in goal}
            out |= {f"{g}({s.r}({s.a}))" for g in goal for s in subs if s.a != g}
        elif subs:
            for s in subs:
                out.add(f"traverse({s.a})" if s.r == "through" or verb in TRAVERSE_VERBS else f"navigate({s.r}({s.a}))")
        elif verb in TRAVERSE_VERBS and verb_obj:
            out |= {f"traverse({o})" for o in self.heads(verb_obj[0].groundings)}
        out |= {s for s in child if S.parse_symbol(s).kind == S.OBJECTIVE}
        if self._objective([verb]):            # "hurry to the restroom"
            out.add(self._objective([verb]))
        return _absorb(out)

    # behaviours: of several objects of the goal's type, the one the map says
    choose = staticmethod(lambda goal, subs: goal)
    choose_subspaces = staticmethod(lambda subs: subs)
