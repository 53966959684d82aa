"""The trained models: deterministic training, DCG and HDCG grounding,
factor counts, the committed model."""
import filecmp

import pytest

from procs.language import corpus
from procs.language.behaviors import context_from_semantic_map
from procs.language.model import LanguageModel

from language_maps import office_wing, region, semantic_map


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


def test_behaviours_name_regions_the_map_distribution_holds(model):
    """A kitchen hypothesis fits "down the hallway" better, but only 1 % of
    the particles hold it: the behaviour names the one the others hold, and
    at an even split the better fit wins."""
    hall = [region(1, "hallway", (4, 0, 24, 3)), region(2, "office", (0, 0, 4, 4))]
    most = hall + [region(8, "kitchen", (8, 3, 12, 6), observed=False)]
    few = hall + [region(9, "kitchen", (24, 0, 28, 4), observed=False)]
    text = "go to the kitchen that is down the hallway"
    picks = {}
    for w in (0.5, 0.01):
        ctx = context_from_semantic_map(semantic_map([(1 - w, most), (w, few)]))
        picks[w] = model.understand(text, ctx).behaviours[0][0].steps[0]
    assert picks == {0.5: "navigate(r9)", 0.01: "navigate(r8)"}


def test_behaviours_weigh_the_regions_they_name_by_their_existence(model):
    """The same geometry, r9 held by every particle or by half of them: a
    behaviour naming r9 keeps half its probability relative to one that
    does not, and the total stays what the beam found."""
    hall = [region(1, "hallway", (4, 0, 24, 3)), region(2, "office", (0, 0, 4, 4))]
    a = hall + [region(8, "kitchen", (16, 3, 20, 6), observed=False)]
    b = a + [region(9, "kitchen", (24, 0, 28, 4), observed=False)]
    text = "go to the kitchen that is down the hallway"
    every = dict(model.understand(text, context_from_semantic_map(semantic_map([(1.0, b)]))).behaviours)
    half = dict(model.understand(text, context_from_semantic_map(semantic_map([(0.5, a), (0.5, b)]))).behaviours)
    top = max(every, key=every.get)
    assert not any("r9" in s for s in top.steps + top.constraints)
    named = [beh for beh in every if any("r9" in s for s in beh.steps + beh.constraints)]
    assert named and all(beh in half for beh in named)
    for beh in named:
        assert half[beh] / half[top] == pytest.approx(0.5 * every[beh] / every[top], rel=1e-9)
    assert sum(half.values()) == pytest.approx(sum(every.values()), rel=1e-9)
