"""The parallel corpus: size, coverage, format, and errors that name the
file and the entry."""
import json

import pytest

from procs import vocab
from procs.language import corpus
from procs.language import symbols as S
from procs.language.tree import PHRASE_TYPES, binarize, debinarize, parse_tree
from procs.language.words import tokenize


@pytest.fixture(scope="module")
def examples():
    return corpus.load("annotation"), corpus.load("behavior")


def test_sizes_and_sources(examples):
    for exs in examples:
        hand = [e for e in exs if e.source == "hand"]
        assert len(exs) >= 150 and len(hand) >= 100
        gen = [e for e in exs if e.source == "generated"]
        ids = {e.id for e in hand}
        assert gen and all(e.origin in ids for e in gen)


def test_hand_examples_cover_every_region_type_and_relation(examples):
    types, rels = set(), set()
    for exs in examples:
        for e in exs:
            if e.source != "hand":
                continue
            for node in e.tree.phrases():
                for s in node.groundings:
                    p = S.parse_symbol(s)
                    rels.add(p.r)
                    if p.kind in (S.TYPE, S.TREL):
                        types.update({p.a, p.b})
    assert set(vocab.REGION_TYPES) <= types
    assert set(vocab.RELATIONS) <= rels


def test_trees_use_the_paper_phrase_types_and_bracket_round_trip(examples):
    labels = set()
    for exs in examples:
        for e in exs:
            assert parse_tree(e.tree.to_text()) == e.tree
            assert debinarize(binarize(e.tree)).to_text(False) == e.tree.to_text(False)
            assert e.tree.words() == tokenize(e.text)
            labels |= {n.label for n in e.tree.phrases()}
    assert labels <= set(PHRASE_TYPES)
    assert {"S", "SBAR", "VP", "PP", "NP", "WHNP", "ADVP", "PRT"} <= labels


def test_paper_example_tree(examples):
    ann = {e.text: e for e in examples[0]}
    e = ann["go to the kitchen that is down the hall"]
    assert set(e.tree.groundings) == {"kitchen", "kitchen(down(hallway))"}
    nodes = {n.label: n for n in e.tree.phrases()}
    assert nodes["ADVP"].groundings == ("down(hallway)",)
    assert nodes["WHNP"].groundings == ()


def test_behaviour_examples_carry_map_and_behaviour(examples):
    maps = corpus.load_maps()
    beh = {(e.map, e.text): e for e in examples[1]}
    e = beh[("m2", "go to the kitchen down the hall")]
    assert e.behaviour.steps == ("navigate(r2)", "stop") and e.behaviour.constraints == ("r2(down(r1))",)
    assert maps["m2"].by_id["r2"].type == "kitchen"
    assert beh[("m5", "go to the kitchen")].behaviour.steps == ("navigate(type:kitchen)", "stop")


def _write(tmp_path, lines, maps=None):
    (tmp_path / corpus.ANNOTATIONS).write_text("\n".join(lines) + "\n")
    (tmp_path / corpus.MAPS).write_text(json.dumps(maps or {}))
    return tmp_path


def test_bad_entries_are_rejected_naming_file_and_entry(tmp_path):
    good = {"id": "x1", "source": "hand", "text": "go", "tree": "(S (VP (VB go)))"}
    cases = [
        ("not json", "needs JSON"),
        (json.dumps({**good, "tree": "(S (VP (VB go)"}), "entry 'x1': tree"),
        (json.dumps({**good, "tree": "(S{kitchn} (VP (VB go)))"}), "'kitchn' is not a known symbol"),
        (json.dumps({**good, "tree": "(XP (VB go))"}), "phrase type 'XP'"),
        (json.dumps({**good, "source": "typed"}), "source must be hand or generated"),
        (json.dumps({**good, "source": "generated"}), "needs 'from'"),
    ]
    for line, message in cases:
        d = _write(tmp_path, [line])
        with pytest.raises(corpus.CorpusError) as err:
            corpus.load("annotation", d)
        assert str(d / corpus.ANNOTATIONS) in str(err.value) and message in str(err.value)
    d = _write(tmp_path, [json.dumps(good), json.dumps(good)])
    with pytest.raises(corpus.CorpusError, match="duplicate id 'x1'"):
        corpus.load("annotation", d)


def test_landmarks_keep_the_region_grounding_and_leaving_is_no_goal(examples):
    """Landmarks have no symbol: "with the vending machine", "past the water
    fountain" ground nothing, a landmark "in the lobby" goes to the lobby,
    one "next to the elevators" to the place next to them."""
    ann = {e.text: set(e.tree.groundings) for e in examples[0] if e.source == "hand"}
    assert ann["go to the lounge with the vending machine"] == {"lounge"}
    assert ann["go to the couch in the lobby"] == {"lobby"}
    assert ann["go to the cafeteria that is past the water fountain"] == {"cafeteria"}
    beh = {(e.map, e.text): e.behaviour for e in examples[1] if e.source == "hand"}
    assert beh[("m1", "go down the hall past the water fountain and into the kitchen")].steps == (
        "navigate(r3)", "stop")
    assert beh[("m5", "leave the office and go to the library")].steps == ("navigate(type:library)", "stop")
    assert beh[("m9", "go to the water fountain next to the elevators")].steps == ("navigate(next_to(r4))", "stop")
    assert beh[("m8", "go down the hall to the library and then to the cafeteria")].steps == (
        "navigate(r4)", "navigate(r6)", "stop")


def test_the_planners_directions_are_not_in_the_corpus(examples):
    """procs/planner/directions is the held-out check of benchmarks/language_directions.py;
    only its one-phrase directions ("go to the kitchen") also occur here."""
    from procs.planner.directions import corpus_files, load_directions
    texts = {e.text for exs in examples for e in exs if e.source == "hand"}
    shared = {d.text for d in load_directions(corpus_files())} & texts
    assert all(len(t.split()) <= 5 for t in shared), shared
