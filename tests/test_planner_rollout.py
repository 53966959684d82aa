"""run_episode composes the whole stack (kinematic simulator, observer,
language, the true map for known_map, planner) and reports FORMATS.md run
fields measured on the simulator's ground truth."""
from procs.planner.directions import CORPUS_DIR, load_directions
from procs.planner.rollout import run_episode
from procs.tools.results import RUN_FIELDS, validate_results


def test_known_map_episode_reaches_the_kitchen_with_valid_results():
    worlds = {}
    d = next(d for d in load_directions([CORPUS_DIR / "paper_office.yaml"], worlds) if d.id == "po-01")
    run = run_episode(worlds["paper_office"], d, "known_map", seed=1)
    assert set(RUN_FIELDS) <= set(run)
    doc = {"fidelity": "kinematic", "runs": [{k: run[k] for k in RUN_FIELDS}],
           "summary": {"known_map": {"n": 1, "success_rate": 1.0, "distance_m_mean": run["distance_m"],
                                     "distance_m_std": 0.0, "time_s_mean": run["time_s"], "time_s_std": 0.0,
                                     "end_error_m_mean": 0.0, "spl_mean": run["spl"]}}}
    assert validate_results(doc) == []
    assert run["success"] and run["stopped"] and run["end_error_m"] == 0.0, run
    assert run["collisions"] == 0
    assert run["shortest_m"] < run["distance_m"] < 1.15 * run["shortest_m"]
    assert 0 < run["decision_ms_p50"] <= run["decision_ms_p99"]
    assert run["time_s"] > run["distance_m"] / 1.2          # no faster than the chair's top speed


def test_a_full_fidelity_episode_sees_its_tags_in_rendered_images(monkeypatch):
    """At full fidelity the composed episode is the stack chair sim runs: the
    simulator renders the cameras and the observer runs the AprilTag
    detector on the images (no detections computed from geometry), and
    language still takes the chair from the start office to the bathroom."""
    from procs.observer.detector import TagDetector
    seen = {"images": 0, "tags": 0}
    detect = TagDetector.detect

    def counting(self, gray, *args, **kwargs):
        tags, unknown = detect(self, gray, *args, **kwargs)
        seen["images"] += 1
        seen["tags"] += len(tags)
        return tags, unknown
    monkeypatch.setattr(TagDetector, "detect", counting)
    worlds = {}
    d = next(d for d in load_directions([CORPUS_DIR / "paper_office.yaml"], worlds) if d.id == "po-07")
    run = run_episode(worlds["paper_office"], d, "language", seed=0, fidelity="full")
    assert seen["images"] > 100 and seen["tags"] > 20, seen
    assert run["success"] and run["stopped"] and run["collisions"] == 0, run
