"""The PCKY parser and its lexicon."""
import pytest

from procs.language import corpus
from procs.language.lexicon import UNK, signature
from procs.language.parser import Grammar
from procs.language.words import tokenize


@pytest.fixture(scope="module")
def grammar():
    return Grammar([e.tree for e in corpus.load("annotation") + corpus.load("behavior")])


def test_parses_the_papers_sentence_with_the_papers_phrase_types(grammar):
    p = grammar.parse(tokenize("go to the kitchen that is down the hall"))
    assert p.complete and not p.unused_words
    assert p.tree.to_text() == ("(S (VP (VB go) (PP (TO to) (NP (NP (DT the) (NN kitchen)) (SBAR (WHNP (WDT that)) "
                                "(S (VP (VBZ is) (ADVP (RB down) (NP (DT the) (NN hall))))))))))")


def test_multi_step_direction(grammar):
    p = grammar.parse(tokenize("go down the hall, turn left, and stop at the lab"))
    assert p.complete
    vps = [n for n in p.tree.phrases() if n.label == "VP" and n.leaf_children() and n.leaf_children()[0].label == "VB"]
    assert [v.leaf_children()[0].children[0] for v in vps] == ["go", "turn", "stop"]


def test_unseen_words_back_off_instead_of_failing(grammar):
    lex = grammar.lexicon
    assert not lex.known("washroom") and lex.resolve("washroom") == ("restroom", True)
    assert lex.tag_scores("washroom").keys() == lex.tag_scores("restroom").keys()
    assert lex.resolve("seven") == ("seven", True) and set(lex.tag_scores("42")) == {"CD"}
    assert lex.resolve("zorp") == (UNK, False) and lex.tag_scores("zorp")
    assert signature("zooming") == "-ing" and signature("zorpily") == "-ly" and signature("über") == "#foreign"
    p = grammar.parse(tokenize("please take me to the zorp"))
    assert p.complete
    nps = [n for n in p.tree.phrases() if n.label == "NP" and "zorp" in n.words()]
    assert nps, p.tree


def test_no_full_parse_gives_the_best_partial_parse_and_the_unused_words(grammar):
    p = grammar.parse(tokenize("kitchen the go"))
    assert not p.complete and p.tree.label == "FRAG"
    assert p.tree.words() == ["kitchen", "the", "go"]
    assert p.unused_words and set(p.unused_words) <= {"kitchen", "the", "go"}
    p = grammar.parse(tokenize("the kitchen down the hall the the"))
    assert not p.complete and any(n.label == "NP" and len(n.words()) >= 2 for n in p.tree.phrases())
    assert "the" in p.unused_words


def test_annotated_grammar_attaches_prepositions_by_what_they_say():
    """Held-out sentences: a goal after a route attaches to the verb, a
    relation after a goal modifies the noun (Klein and Manning's splits)."""
    held = {"go through the kitchen to the lounge", "go to the kitchen down the hall",
            "take me to the printer room quickly"}
    exs = corpus.load("annotation") + corpus.load("behavior")
    held_ids = {e.id for e in exs if e.text in held}
    g = Grammar([e.tree for e in exs if e.id not in held_ids and e.origin not in held_ids])
    vp = g.parse(tokenize("go through the kitchen to the lounge")).tree.children[0]
    assert [c.label for c in vp.phrase_children()] == ["PP", "PP"], vp
    pp = g.parse(tokenize("go to the kitchen down the hall")).tree.children[0].phrase_children()[0]
    assert [c.label for c in pp.phrase_children()[0].phrase_children()] == ["NP", "ADVP"], pp
    vp = g.parse(tokenize("take me to the printer room quickly")).tree.children[0]
    assert [c.label for c in vp.phrase_children()] == ["NP", "PP", "ADVP"], vp


def test_annotation_is_removed_from_parses_and_splits_closed_classes():
    from procs.language.parser import annotate, split_tag, strip_annotation
    t = corpus.load("annotation")[0].tree.without_groundings()
    assert t.words() == "go to the kitchen that is down the hall".split()
    a = annotate(t)
    assert "(NP^PP (NP^NP (DT the) (NN kitchen))" in a.to_text()
    assert "(ADVP=rel (RB=rel down) (NP^ADVP=rel " in a.to_text()
    assert strip_annotation(a).to_text() == t.to_text()
    assert split_tag("IN", "past") == "IN=rel" and split_tag("IN", "of") == "IN=of"
    assert split_tag("RB", "quickly") == "RB=obj" and split_tag("RB", "left") == "RB=dir"
    assert split_tag("NN", "kitchen") == "NN" and split_tag("TO", "to") == "TO"


def test_coordinated_verb_phrases_are_not_flattened(grammar):
    """The annotated grammar's @ nodes name the sibling before them, so a verb
    with its object and a following ", VP" is not read as one flat phrase."""
    from procs.language.tree import binarize, parse_tree
    t = parse_tree("(VP (VB go) (ADVP (RB down)) (, ,) (VP (VB stop)))")
    assert binarize(t, sibling=True).to_text() == \
        "(VP (VB go) (@VP>VB (ADVP (RB down)) (@VP>ADVP (, ,) (VP (VB stop)))))"
    for text in ("leave the office and go to the auditorium down the hall",
                 "leave the office, turn left and go down the hallway to the lounge"):
        vp = grammar.parse(tokenize(text)).tree.children[0]
        assert vp.phrase_children()[0].to_text(False) == "(VP (VB leave) (NP (DT the) (NN office)))", vp
