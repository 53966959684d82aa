"""The direction corpus (procs/planner/directions/) loads and validates
against its worlds; bad files are rejected naming file, entry and fault."""
from collections import Counter

import pytest

from procs.planner.directions import DirectionsError, corpus_files, load_directions, validate_directions
from procs.vocab import LANDMARK_TYPES

LANDMARK_WORDS = [t.replace("_", " ") for t in LANDMARK_TYPES] + ["fountain"]


def test_corpus_is_valid_and_covers_the_worlds():
    worlds = {}
    directions = load_directions(corpus_files(), worlds)
    assert all(w is not None for w in worlds.values())
    per_world = Counter(d.world for d in directions)
    assert len(directions) >= 55, f"{len(directions)} directions: {dict(per_world)}"
    assert len(per_world) >= 4, dict(per_world)
    with_landmark = [d for d in directions if any(w in d.text for w in LANDMARK_WORDS)]
    assert 0.35 <= len(with_landmark) / len(directions) <= 0.65
    multi = [d for d in directions if any(k in d.text for k in (" then ", " and ", ", "))]
    assert len(multi) >= 10
    assert all(d.route for d in directions)


def test_one_path_is_one_file_not_its_characters():
    path = corpus_files()[0]
    assert [d.id for d in load_directions(str(path))] == [d.id for d in load_directions(path)] \
        == [d.id for d in load_directions([path])]


def test_bad_directions_name_file_entry_and_fault(tmp_path):
    bad = tmp_path / "bad.yaml"
    bad.write_text("""
world: paper_office
directions:
  - {id: a, text: go to the kitchen, goal: {region: kitchen_9}}
  - {id: b, text: go to the lab, goal: {region: lab_1}, route: [office_1, lab_1]}
  - {id: b, text: again, goal: {region: lab_1}}
  - {id: c, text: go, goal: {room: lab_1}}
  - {id: d, text: go, goal: {region: lab_1}, start: {pose: [-50, -50, 0]}}
  - {id: e, text: go, goal: {region: lab_1}, world: no_such_world}
  - {id: f, text: go, goal: {region: lab_1}, start: {pose: [22.0, 5.0, -90]}}
  - {id: g, text: go, goal: {region: lab_1}, start: {pose: [20.1, 5.0, 0]}}
""")
    errors = validate_directions(bad)
    text = "\n".join(errors)
    assert f"{bad}: directions[0] (a): goal region 'kitchen_9'" in text
    assert "directions[1] (b): route goes from office_1 to lab_1, which share no opening" in text
    assert "directions[2] (b): id 'b' is used twice" in text
    assert "directions[3] (c): goal must be one of" in text
    assert "directions[4] (d): start [-50.0, -50.0] is outside every region" in text
    assert "directions[5] (e): world 'no_such_world' does not load" in text
    assert "directions[6] (f): start [22.0, 5.0] is on landmark table_1" in text
    assert "directions[7] (g): start [20.1, 5.0] is " in text and "m from a wall" in text
    with pytest.raises(DirectionsError) as exc:
        load_directions([bad])
    assert len(exc.value.errors) == len(errors) == 8
    (tmp_path / "flat.yaml").write_text("- just a list\n")
    assert "top level must be a mapping" in validate_directions(tmp_path / "flat.yaml")[0]
