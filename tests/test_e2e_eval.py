"""`chair eval` in composed simulation: results.json that validates against
FORMATS.md, report.md, and broken worlds and entries named and skipped while
the rest still run. The composed run uses known_map (deterministic, about 20 s
an episode at kinematic fidelity); the language method end to end is
test_e2e_sim.py's."""
import json
import subprocess

import pytest

from procs.evaluation.catalog import load_catalog
from procs.evaluation.metrics import method_table, ratios_to_reference
from procs.tools.results import validate_results

from conftest import PYTHON, ROOT

GOOD_AND_BROKEN = """\
world: paper_office
directions:
  - id: ok-kitchen
    text: go to the kitchen that is down the hallway
    goal: {region: kitchen_1}
  - id: bad-goal
    text: go to the kitchen
    goal: {region: kitchen_99}
  - id: ok-lab
    text: go to the lab across the hallway
    goal: {region: lab_1}
  - text: an entry without an id
    goal: {region: lab_1}
  - id: bad-world
    text: go to the lab
    world: broken_world
    goal: {region: lab_1}
"""
BROKEN_WORLD = """\
name: broken_world
regions:
  - {id: a, type: no_such_type, polygon: [[0, 0], [1, 0], [1, 1]]}
start: {pose: [0.5, 0.5, 0]}
"""


@pytest.fixture
def broken_inputs(tmp_path):
    (tmp_path / "worlds").mkdir()
    (tmp_path / "worlds" / "broken_world.yaml").write_text(BROKEN_WORLD)
    path = tmp_path / "mixed.yaml"
    path.write_text(GOOD_AND_BROKEN)
    return path, tmp_path / "worlds"


def test_catalog_keeps_good_entries_and_names_every_broken_one(broken_inputs):
    path, worlds = broken_inputs
    cat = load_catalog([path], [worlds])
    assert [d.id for d in cat.directions] == ["ok-kitchen", "ok-lab"]
    text = "\n".join(cat.problems)
    assert "broken_world.yaml: world skipped" in text and "no_such_type" in text
    assert f"{path}: directions[1] (bad-goal)" in text and "kitchen_99" in text
    assert f"{path}: directions[3]" in text and "id must be a non-empty string" in text
    assert f"{path}: directions[4] (bad-world)" in text and "broken_world" in text
    assert len(cat.problems) == 4, text


def test_ratios_pair_episodes_with_known_map():
    def run(method, d, seed, dist, time_s):
        return {"world": "w", "direction": d, "seed": seed, "method": method, "distance_m": dist,
                "time_s": time_s, "success": True, "stopped": True, "end_error_m": 0.0, "spl": 1.0,
                "decision_ms_p50": 1.0, "decision_ms_p99": 2.0}
    runs = [run("known_map", "a", 0, 10, 20), run("known_map", "b", 0, 30, 40),
            run("language", "a", 0, 12, 22), run("language", "b", 0, 33, 50),
            run("language", "c", 0, 99, 99)]        # no known_map partner: not in the ratio
    d = ratios_to_reference(runs, "distance_m")
    assert d["known_map"] == 1.0 and d["language"] == pytest.approx(45 / 40)
    assert ratios_to_reference(runs, "time_s")["language"] == pytest.approx(72 / 60)
    assert method_table(runs)["language"]["n"] == 3


@pytest.mark.timeout(400)
def test_chair_eval_runs_the_good_entries_and_reports_the_broken(broken_inputs, tmp_path):
    path, worlds = broken_inputs
    out = tmp_path / "out"
    p = subprocess.run([PYTHON, "-m", "procs.cli", "eval", "--directions", str(path), "--worlds", str(worlds),
                        "--methods", "known_map", "--fidelity", "kinematic", "--workers", "2",
                        "--out", str(out), "-q"], cwd=ROOT, capture_output=True, text=True, timeout=380)
    assert p.returncode == 0, p.stderr[-3000:]
    for needle in ("directions[1] (bad-goal)", "directions[3]", "directions[4] (bad-world)", "broken_world.yaml"):
        assert needle in p.stderr, p.stderr
    doc = json.loads((out / "results.json").read_text())
    assert validate_results(doc) == []
    assert doc["fidelity"] == "kinematic"
    assert sorted((r["direction"], r["method"]) for r in doc["runs"]) == [
        ("ok-kitchen", "known_map"), ("ok-lab", "known_map")]
    for r in doc["runs"]:
        assert r["success"] and r["end_error_m"] == 0.0 and r["distance_m"] >= r["shortest_m"] * 0.95, r
    assert len(doc["skipped"]) == 4
    report = (out / "report.md").read_text()
    assert "| known_map | 2 | 100% |" in report and "bad-goal" in report
    assert (out / "methods.png").stat().st_size > 10_000

    # An evaluation stopped early leaves its journal only: --merge reports what it finished.
    stopped = tmp_path / "stopped"
    stopped.mkdir()
    lines = (out / "runs.jsonl").read_text().splitlines()
    (stopped / "runs.jsonl").write_text(lines[0] + "\n")
    p = subprocess.run([PYTHON, "-m", "procs.cli", "eval", "--merge", str(stopped), "--out", str(tmp_path / "merged"),
                        "-q"], cwd=ROOT, capture_output=True, text=True, timeout=120)
    assert p.returncode == 0, p.stderr[-3000:]
    merged = json.loads((tmp_path / "merged" / "results.json").read_text())
    assert validate_results(merged) == [] and merged["fidelity"] == "kinematic"
    assert [r["direction"] for r in merged["runs"]] == [json.loads(lines[0])["direction"]]


def test_cross_validation_splits_are_disjoint_and_seeded():
    import numpy as np
    from procs.evaluation.crossval import split, summarize_trials
    a = split(55, 28, 27, np.random.default_rng([0, 3]))
    b = split(55, 28, 27, np.random.default_rng([0, 3]))
    assert len(a[0]) == 28 and len(a[1]) == 27 and not set(a[0]) & set(a[1])
    assert all((x == y).all() for x, y in zip(a, b))
    assert not (split(55, 28, 27, np.random.default_rng([0, 4]))[0] == a[0]).all()
    s = summarize_trials([{"with": 1.0, "without": 2.0, "with_success": 1.0, "without_success": 0.5},
                          {"with": 3.0, "without": 2.0, "with_success": 0.0, "without_success": 0.5}])
    assert s["with_lower_share"] == 0.5 and s["with_mean"] == 2.0 and s["without_success"] == 0.5
