"""Grounding features that generalise beyond the words seen with a symbol:
what a phrase's own words name, and which of several objects it means."""
from procs.language import corpus
from procs.language.features import FeatureIndex, behaviour_space, child_columns, phrase_meaning
from procs.language.tree import parse_tree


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
