"""The trained models: deterministic training, DCG and HDCG grounding,
factor counts, the committed model."""
import filecmp

import pytest

from procs.language import corpus
from procs.language.behaviors import context_from_semantic_map
from procs.language.model import LanguageModel

from language_maps import office_wing, semantic_map


@pytest.fixture(scope="module")
def model():
    return LanguageModel.load()


def _small():
    A = [e for e in corpus.load("annotation") if e.source == "hand"][:40]
    B = [e for e in corpus.load("behavior") if e.source == "hand" and e.map in ("m1", "m5")][:30]
    return A, B, corpus.load_maps()


def test_training_is_deterministic_to_the_byte(tmp_path):
    A, B, maps = _small()
    for d in ("one", "two"):
        LanguageModel.train(A, B, maps, max_iter=15).save(tmp_path / d)
    for f in ("model.json", "weights.bin"):
        assert filecmp.cmp(tmp_path / "one" / f, tmp_path / "two" / f, shallow=False)
    again = LanguageModel.load(tmp_path / "one")
    u = again.understand("take me to the kitchen")
    assert u.annotations and u.behaviours


def test_training_fits_its_examples():
    A, B, maps = _small()
    m = LanguageModel.train(A, B, maps, max_iter=60)
    ok = sum(set(m.ground_annotations(e.tree, "dcg").ranked[0][0]) == set(e.tree.groundings) for e in A)
    assert ok >= 0.9 * len(A)


def test_the_papers_sentence(model):
    for method in ("dcg", "hdcg"):
        u = model.understand("go to the kitchen that is down the hall", None, method)
        assert u.parse.complete
        symbols, p = u.annotations[0]
        assert set(symbols) == {"kitchen", "kitchen(down(hallway))"}, (method, u.annotations)
        assert 0 < p <= 1 and abs(sum(q for _, q in u.annotations) - 1) < 1e-6
        assert u.behaviours[0][0].steps == ("navigate(type:kitchen)", "stop")


def test_behaviour_on_a_map_picks_the_kitchen_down_the_hall(model):
    ctx = context_from_semantic_map(semantic_map([(1.0, office_wing())]))
    for method in ("dcg", "hdcg"):
        b, p = model.understand("take me to the kitchen down the hallway", ctx, method).behaviours[0]
        assert b.steps == ("navigate(r3)", "stop"), (method, b)
        assert b.constraints == ("r3(down(r1))",)


def test_hdcg_evaluates_far_fewer_factors(model):
    text = "could you please take me to the meeting room next to the elevators"
    d = model.understand(text, None, "dcg")
    h = model.understand(text, None, "hdcg")
    assert d.annotations[0][0] == h.annotations[0][0]
    assert d.factors["annotation"] >= 20 * h.factors["annotation"]
    assert d.factors["annotation"] % 3485 == 0


def test_unknown_words_and_synonyms(model):
    u = model.understand("please take me to the washroom")
    assert not u.unknown_words and "bathroom" in u.annotations[0][0]
    u = model.understand("take me to the zorp")
    assert u.unknown_words == ["zorp"]
    assert u.annotations[0][0] == ()


def test_landmark_phrases_keep_the_region_goal(model):
    """Directions of the planner's corpus (never in the language corpus): a
    landmark is not a goal the symbols can name, the region it is in is."""
    cases = {"go to the kitchen with the vending machine": "type:kitchen",
             "go to the table in the lounge": "type:lounge",
             "go down the hallway past the water fountain and into the kitchen": "type:kitchen",
             "go to the lounge that is past the water fountain": "type:lounge"}
    for text, goal in cases.items():
        u = model.understand(text)
        assert not u.unknown_words, (text, u.unknown_words)
        steps = u.behaviours[0][0].steps
        assert steps[-2:] == (f"navigate({goal})", "stop"), (text, steps)
        assert goal.split(":")[1] in u.annotations[0][0], (text, u.annotations[0])
