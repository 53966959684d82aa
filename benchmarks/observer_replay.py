"""Replays runs saved by `observer_quality.py --record DIR` through the
observer's region logic (LIDAR walls and the tracker, as procs/observer
runs them now) and scores them as observer_quality.py does, with every
wrong time step put in one class, the first that applies:

  before first tag      no region's tag has been in a camera's view yet
  unknowable            the chair's region has had no tag in view yet and the
                        observer named another type ("" is scored right there)
  said unknown          "" where the region's type could be known
  after transition      within 1 s after the chair entered the region (late)
  before transition     within 1 s before the chair leaves the region (early)
  near opening          within 1 m of an opening (a doorway or a passage)
  neighbour's type      the type of a region adjacent to the true one
  other

The detections are those the recorded run's detector found, so a change to
the region rule is measured in seconds instead of a full simulated run;
detector changes need the full benchmark.

    .venv/bin/python benchmarks/observer_replay.py DIR/*.pkl [--stretches]
"""
import argparse
import json
import time
from collections import Counter
from pathlib import Path

import numpy as np

from chairlcm import planar_lidar_t, pose_t, tag_detection_t
from procs import channels
from procs.runtime import Composition

from observer_quality import TimedObserver, load_run, score

CLASSES = ("before first tag", "unknowable", "said unknown", "after transition", "before transition",
           "near opening", "neighbour's type", "other")
WINDOW_US = 1_000_000
NEAR_OPENING_M = 1.0


def replay(run) -> tuple[list, dict]:
    """The REGION_OBSERVATIONs the observer publishes now on the run's
    recorded inputs, and its CPU times."""
    observations = []
    with Composition() as comp:
        obs = comp.add(TimedObserver, mode="detections")
        comp.bus("probe").subscribe(channels.REGION_OBSERVATION, lambda _c, m: observations.append(m))
        for kind, a, b in run["inputs"]:
            if kind == "pose":
                obs.on_pose(a, pose_t.decode(b))
            elif kind == "lidar":
                obs.on_lidar(a, planar_lidar_t.decode(b))
            else:
                utime, chair_xy = a
                obs.observe(utime, np.array(chair_xy), [tag_detection_t.decode(d) for d in b])
                comp.drain()
        return observations, dict(obs.cpu_ms)


def _distance_to_segments(xy, segments: np.ndarray) -> float:
    a, b = segments[:, 0], segments[:, 1]
    ab = b - a
    f = np.clip(np.einsum("ij,ij->i", xy - a, ab) / np.maximum(np.einsum("ij,ij->i", ab, ab), 1e-12), 0, 1)
    return float(np.min(np.hypot(*(a + f[:, None] * ab - xy).T)))


def classify(world, run, wrong) -> Counter:
    """Class (CLASSES) -> number of wrong steps; wrong is score()'s (xy, said, true type, utime)."""
    openings = np.array([[o.p0, o.p1] for o in world.openings], float).reshape(-1, 2, 2)
    first_tag = min(run["revealed"].values(), default=np.inf)
    changes, prev = [], None
    for u, x, y, _ in run["truth"]:
        r = world.region_at(x, y)
        if r is not None and prev is not None and r.id != prev.id:
            changes.append(u)
        prev = r or prev
    changes = np.array(changes or [-10 ** 18])
    out = Counter()
    for xy, said, _true, u in wrong:
        region = world.region_at(*xy)
        knowable = run["revealed"].get(region.id, np.inf) <= u
        said = "" if said == "?" else said
        since = u - changes[changes <= u].max(initial=-10 ** 18)
        until = changes[changes > u].min(initial=10 ** 18) - u
        neighbour_types = {world.region_by_id(n).type for n in world.neighbors(region.id)}
        if u < first_tag:
            kind = "before first tag"
        elif not knowable:
            kind = "unknowable"
        elif not said:
            kind = "said unknown"
        elif since <= WINDOW_US:
            kind = "after transition"
        elif until <= WINDOW_US:
            kind = "before transition"
        elif len(openings) and _distance_to_segments(np.asarray(xy), openings) < NEAR_OPENING_M:
            kind = "near opening"
        elif said in neighbour_types:
            kind = "neighbour's type"
        else:
            kind = "other"
        out[kind] += 1
    return out


def main() -> int:
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("runs", nargs="+", type=Path, help="runs saved by observer_quality.py --record")
    ap.add_argument("--stretches", action="store_true", help="also print the wrong stretches")
    args = ap.parse_args()
    steps = right = 0
    for path in args.runs:
        world, run = load_run(path)
        t0 = time.perf_counter()
        run["observations"], run["cpu_ms"] = replay(run)
        replay_s = time.perf_counter() - t0
        res = score(world, run)
        classes = classify(world, run, res.pop("_wrong"))
        steps += res["region_steps"]
        right += round(res["region_accuracy"] * res["region_steps"])
        print(json.dumps({"world": res["world"], "region_steps": res["region_steps"],
                          "region_accuracy": round(res["region_accuracy"], 4),
                          "region_accuracy_strict": round(res["region_accuracy_strict"], 4),
                          "unknowable_steps": res["unknowable_steps"],
                          "unknowable_said_unknown": res["unknowable_steps_said_unknown"],
                          "transitions": res["transitions"], "missed": res["transitions_missed"],
                          "spurious": res["transitions_spurious"],
                          "latency_s_median": res["latency_s_median"],
                          "region_update_ms_mean": round(res["region_update_ms_mean"], 3),
                          "walls_ms_per_scan_mean": round(res["walls_ms_per_scan_mean"], 3),
                          "replay_s": round(replay_s, 1),
                          "wrong": {k: classes[k] for k in CLASSES if classes[k]}}))
        if args.stretches:
            for s in res["wrong_stretches"]:
                print("   ", s)
    print(f"all: region accuracy {right / max(steps, 1):.4f} over {steps} steps")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
