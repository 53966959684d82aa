"""The language process's shortcuts against the computations they replace:
a map context made only when read, and no re-grounding on a map context
equal to the last one grounded on."""
import pytest

from chairlcm import semantic_map_t
from procs import channels
from procs.language.behaviors import context_from_semantic_map
from procs.language.model import LanguageModel
from procs.language.process import LanguageProcess, _changed
from procs.runtime import Composition
from procs.tools.say import make_command

from language_maps import office_wing, region, semantic_map

TEXT = "go to the kitchen that is down the hall"


@pytest.fixture(scope="module")
def model():
    return LanguageModel.load()


def _maps():
    """Maps that change the answer, change it by less than the tolerance, and repeat."""
    wing = office_wing()
    moved = [region(1, "hallway", (4, 0, 24, 3)), region(2, "office", (0, 0, 4, 4)),
             region(4, "kitchen", (-6, 0, 0, 4)), region(7, "kitchen", (24, 0, 28, 4), observed=False)]
    mixes = [[(1.0, wing)], [(1.0, wing)], [(0.6, wing), (0.4, moved)], [(0.6, wing), (0.4, moved)],
             [(0.59, wing), (0.41, moved)], [(0.2, wing), (0.8, moved)], [(1.0, wing)], [(1.0, wing)],
             [(0.2, wing), (0.8, moved)]]
    return [semantic_map(m, utime=i) for i, m in enumerate(mixes)]


def test_behaviours_published_equal_a_re_grounding_of_every_map(model):
    maps = _maps()
    with Composition(start_us=1_000_000) as comp:
        proc = comp.add(LanguageProcess, model=model, min_interval_s=1.0)
        bus = comp.bus("probe")
        got = []
        bus.subscribe(channels.BEHAVIORS, lambda c, m: got.append([(list(b.steps), b.p) for b in m.behaviors]))
        bus.publish(channels.NL_COMMAND, make_command(TEXT, "c1", 1_000_000))
        comp.run_for(0.2)
        tree = proc.command[1].parse.tree
        for m in maps:
            bus.publish(channels.SEMANTIC_MAP, m)
            comp.run_for(1.1)
    # the same, re-grounding every map as it comes (each 1.1 s after the last: none is rate-limited)
    u = model.understand(TEXT, None, proc.method, proc.k)
    published = u.behaviours
    expected = [published]
    for m in maps:
        ctx = context_from_semantic_map(semantic_map_t.decode(m.encode()))
        new, _ = model.behaviours(tree, ctx, proc.method, proc.k)
        if _changed(published, new, proc.tolerance):
            published = new
            expected.append(new)
    assert len(expected) >= 3
    assert got == [[(list(b.steps), p) for b, p in dist] for dist in expected]
