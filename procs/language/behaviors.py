"""Behaviours: the map objects a command is grounded over, the behaviour a
grounded tree expresses, and the sentence the chair says back.

Map objects come from SEMANTIC_MAP as the union of the regions of all
particles, keyed by region id (the mapper keeps ids stable across
particles), each weighted by the particles that hold it. A region type the
command names but the map lacks becomes the placeholder `type:T`, so a
behaviour exists before any hypothesis does (docs/protocol.md).
"""
import math
from dataclasses import dataclass

from .. import vocab
from . import symbols as S
from .geometry import MapContext, MapObject
from .tree import Tree
from .words import DEFAULT_OBJECTIVE, region_name, relation_name

_KIND_ORDER = {S.TURN: 0, S.TRAV: 1, S.NAV: 2, S.NAVSUB: 2, S.STOP: 3}


@dataclass(frozen=True)
class Behaviour:
    steps: tuple          # ordered actions, the last is "stop"
    objective: str
    constraints: tuple    # sorted

    def key(self) -> tuple:
        return (self.steps, self.objective, self.constraints)


MIN_OBJECT_P = 0.05


def context_from_semantic_map(msg, min_p: float = MIN_OBJECT_P) -> MapContext:
    """The union over particles of their regions, weighted (semantic_map_t).
    Regions the particles holding them weigh less than min_p together are
    left out: the words would otherwise pick a hypothesis 1 particle in 100
    holds when it fits "down the hallway" a little better than the one all
    the others hold (the planner then heads for a region 99 of its 100 map
    samples lack). A type left without regions is the placeholder, as on an
    empty map."""
    acc = {}
    for particle in msg.particles:
        for r in particle.regions:
            if r.region_type not in vocab.REGION_TYPES:   # nothing the words can name
                continue
            a = acc.setdefault(r.id, {"w": 0.0, "types": {}, "observed": False, "cx": 0.0, "cy": 0.0,
                                      "poly": None})
            w = max(float(particle.weight), 1e-12)
            a["w"] += w
            a["types"][r.region_type] = a["types"].get(r.region_type, 0.0) + w
            a["observed"] |= bool(r.observed)
            a["cx"] += w * r.center[0]
            a["cy"] += w * r.center[1]
            if a["poly"] is None and r.npoints >= 3:
                a["poly"] = tuple((float(x), float(y)) for x, y in r.extent)
    objects = []
    total = sum(max(float(p.weight), 1e-12) for p in msg.particles)
    for rid in sorted(acc):
        a = acc[rid]
        if a["w"] < min_p * total:
            continue
        rtype = max(a["types"], key=a["types"].get)
        center = (a["cx"] / a["w"], a["cy"] / a["w"])
        poly = a["poly"] or _square(center, 1.0)
        objects.append(MapObject(f"r{rid}", rtype, a["observed"], center, poly, min(1.0, a["w"] / total)))
    chair = (0.0, 0.0, 0.0)
    node = {nid: xy for nid, xy in zip(msg.node_ids, msg.node_xy)}
    if msg.current_node in node:
        chair = (float(node[msg.current_node][0]), float(node[msg.current_node][1]), 0.0)
    return MapContext(tuple(objects), chair)


def _square(center, half):
    x, y = center
    return ((x - half, y - half), (x + half, y - half), (x + half, y + half), (x - half, y + half))


def context_from_spec(name: str, spec: dict) -> MapContext:
    """A corpus map context (corpus/maps.json entry)."""
    objs = []
    for o in spec["objects"]:
        x0, y0, x1, y1 = (float(v) for v in o["rect"])
        poly = ((x0, y0), (x1, y0), (x1, y1), (x0, y1))
        objs.append(MapObject(o["id"], o["type"], bool(o.get("observed", True)),
                              ((x0 + x1) / 2, (y0 + y1) / 2), poly))
    x, y, yaw = spec["chair"]
    return MapContext(tuple(objs), (float(x), float(y), math.radians(float(yaw))), name)


def behaviour_of(tree: Tree, root_symbols=None) -> Behaviour:
    """The behaviour a grounded tree expresses: the root's actions in the
    order the words give them (the lowest phrase that holds an action says
    where it was said), its objective and its constraints."""
    root = set(tree.groundings if root_symbols is None else root_symbols)
    spans = tree.spans()
    first = {}
    for node in tree.phrases():       # children before parents: lowest first
        for s in node.groundings:
            if s in root and s not in first:
                first[s] = spans[id(node)][0]
    parts = {s: S.parse_symbol(s) for s in root}
    actions = sorted((s for s, p in parts.items() if S.is_action(p)),
                     key=lambda s: (first.get(s, 0), _KIND_ORDER[parts[s].kind], s))
    steps = [a for a in actions if a != "stop"] + ["stop"]
    objectives = sorted(s for s, p in parts.items() if p.kind == S.OBJECTIVE)
    constraints = tuple(sorted(s for s, p in parts.items() if p.kind == S.CON))
    return Behaviour(tuple(steps), objectives[0] if objectives else DEFAULT_OBJECTIVE, constraints)


def existence(b: Behaviour, ctx: MapContext) -> float:
    """The probability that every region b names exists: the product of
    their particles' weights (MapObject.p; 1 for a placeholder or an object
    every particle holds)."""
    names = {o for s in b.steps + b.constraints for o in S.objects_of(S.parse_symbol(s))}
    p = 1.0
    for name in sorted(names):
        obj = ctx.by_id.get(name)
        if obj is not None:
            p *= obj.p
    return p


def _object_words(obj_id: str, ctx: MapContext | None) -> str:
    if obj_id.startswith("type:"):
        return "the " + region_name(obj_id[5:])
    o = ctx.by_id.get(obj_id) if ctx else None
    return f"the {region_name(o.type)}" if o else obj_id


def describe(b: Behaviour, ctx: MapContext | None) -> str:
    """'going to the kitchen down the hallway', 'turning left, then ...'."""
    mods = {}
    for c in b.constraints:
        p = S.parse_symbol(c)
        mods.setdefault(p.a, []).append(f"{relation_name(p.r)} {_object_words(p.b, ctx)}")
    phrases = []
    for step in b.steps:
        p = S.parse_symbol(step)
        if p.kind == S.NAV:
            phrases.append(" ".join(["going to", _object_words(p.a, ctx)] + mods.get(p.a, [])))
        elif p.kind == S.NAVSUB:
            rel = relation_name(p.r)
            phrases.append(f"going {'to the end of' if p.r == 'end_of' else rel} {_object_words(p.a, ctx)}")
        elif p.kind == S.TRAV:
            phrases.append(f"going through {_object_words(p.a, ctx)}")
        elif p.kind == S.TURN:
            phrases.append(f"turning {p.a}")
    if not phrases:
        return "stopping"
    text = ", then ".join(phrases)
    if b.objective != DEFAULT_OBJECTIVE:
        text += {"quickly": ", quickly", "comfortably": ", gently"}[b.objective]
    return text


def describe_annotations(symbols) -> str:
    """'a kitchen down the hallway' for the root annotation symbols."""
    out = []
    for s in sorted(symbols, key=lambda s: (S.parse_symbol(s).kind != S.TREL, s)):
        p = S.parse_symbol(s)
        if p.kind == S.TREL:
            out.append(f"a {region_name(p.a)} {relation_name(p.r)} the {region_name(p.b)}")
        elif p.kind == S.SUB:
            out.append(f"{relation_name(p.r)} the {region_name(p.a)}")
        elif p.kind == S.TYPE and not any(o.startswith(p.a + "(") for o in symbols):
            out.append(f"a {region_name(p.a)}")
    return "; ".join(out)
