"""Grounding features that generalise beyond the words seen with a symbol:
what a phrase's own words name, and which of several objects it means."""
import numpy as np

from procs.geometry import distance_to_boundary, points_in_polygon
from procs.language import corpus
from procs.language.behaviors import context_from_semantic_map
from procs.language.features import FeatureIndex, _behaviour_layout, behaviour_space, child_columns, phrase_meaning
from procs.language.geometry import MapObject, gaps
from procs.language.tree import parse_tree

from language_maps import office_wing, region, semantic_map


def _meaning(text):
    return phrase_meaning(parse_tree(text), lambda w: w)


def test_phrase_meaning_reads_the_longest_names_of_a_phrases_own_words():
    assert _meaning("(NP (DT the) (NN break) (NN room))") == {"t:kitchen"}
    assert _meaning("(NP (DT the) (JJ main) (NN office))") == {"t:office"}      # not "main hall"
    assert _meaning("(NP (NP (DT the) (NN end)) (PP (IN of) (NP (DT the) (NN hall))))") == {"r:end_of"}
    assert _meaning("(PP (JJ next) (TO to) (NP (DT the) (NN lab)))") == {"r:next_to", "t:lab"}
    assert _meaning("(VP (VB turn) (ADVP (RB right)))") == {"d:right", "d:any"}
    assert _meaning("(ADVP (RB fast))") == {"o:quickly"}
    # a phrase's words, not its descendants': the verb phrase names no type
    assert _meaning("(VP (VB go) (PP (TO to) (NP (DT the) (NN kitchen))))") == set()


def _picked(space, gindex, children):
    cols = child_columns(space, gindex)
    pos, col = space.child_entries(frozenset(children), cols)
    pick = gindex.ix["k=obj&child=a_pick"]
    return {space.symbols[p] for p, c in zip(pos, col) if c == pick}


def test_of_two_kitchens_the_phrase_means_the_near_one_or_the_one_down_the_hall():
    ctx = corpus.load_maps()["m2"]        # kitchens r2 (down the hall, far) and r3 (behind, near)
    gindex = FeatureIndex()
    space = behaviour_space(ctx, gindex)
    assert _picked(space, gindex, {"r2", "r3"}) == {"r3"}
    assert _picked(space, gindex, {"r2", "r3", "down(r1)"}) == {"r2"}
    assert _picked(space, gindex, {"r2", "r3", "r2(down(r1))"}) == {"r2"}
    assert _picked(space, gindex, {"r2", "r1"}) == {"r1", "r2"}      # one of each type


def _static(space):
    m = space.static.tocsr()
    return m.shape, m.indptr.tolist(), m.indices.tolist(), m.data.tolist()


def test_a_map_whose_regions_moved_shares_the_layout_and_gets_its_own_geometry():
    wing = office_wing([region(9, "kitchen", (14, 3, 18, 6), observed=False)])
    gindex = FeatureIndex()
    first = behaviour_space(context_from_semantic_map(semantic_map([(1.0, wing)])), gindex)
    # the chair in the hallway: distances, the region it is in and the relations all change
    moved_ctx = context_from_semantic_map(semantic_map([(0.6, wing), (0.4, office_wing())], chair_xy=(12.0, 1.5)))
    moved = behaviour_space(moved_ctx, gindex)
    assert moved.shared is first.shared and moved.symbols == first.symbols
    assert _static(moved) != _static(first)
    _behaviour_layout.cache_clear()
    fresh = behaviour_space(moved_ctx, gindex)
    assert fresh.shared is not moved.shared
    assert _static(fresh) == _static(moved)
    assert (fresh.holds == moved.holds).all() and (fresh.ent_dist == moved.ent_dist).all()


def test_gaps_of_all_pairs_are_each_pairs_gap():
    def pair_gap(a, b):
        if not a.polygon or not b.polygon:
            return float("inf")
        if points_in_polygon(a.polygon, b.polygon).any() or points_in_polygon(b.polygon, a.polygon).any():
            return 0.0
        return min(distance_to_boundary(a.polygon, b.polygon).min(), distance_to_boundary(b.polygon, a.polygon).min())

    rng = np.random.default_rng(0)
    objs = []
    for i in range(12):
        c, h, th = rng.uniform(-10, 10, 2), rng.uniform(0.5, 5, 2), rng.uniform(0, np.pi)
        rot = np.array([[np.cos(th), -np.sin(th)], [np.sin(th), np.cos(th)]])
        n = 3 + i % 4
        corners = np.c_[np.cos(np.arange(n) * 2 * np.pi / n), np.sin(np.arange(n) * 2 * np.pi / n)] * h @ rot.T + c
        objs.append(MapObject(f"r{i}", "office", True, tuple(c), () if i == 5 else tuple(map(tuple, corners))))
    g = gaps(objs)
    assert 0 < (g == 0).sum() < g.size
    for i, a in enumerate(objs):
        for j, b in enumerate(objs):
            if i != j:
                assert g[i, j] == pair_gap(a, b)
