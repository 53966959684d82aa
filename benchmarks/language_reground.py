"""CPU time of the language process's re-grounding on maps of 5, 11 and 20 regions.

    .venv/bin/python benchmarks/language_reground.py [--repeat 20]

On every new SEMANTIC_MAP (at most once per second) the language process
grounds the stored parse of the current command again on the new map
(procs/language/process.py `flush`: `LanguageModel.behaviours`), and in
composed simulation its CPU time is charged to the simulated clock. Two
cases, both on maps the model has not grounded on before:

- moved: the map's regions are those of the last map, the particles'
  weights (and so the regions' centres) and the chair's place changed:
  the common case over a drive, where new regions are rare;
- new regions: the regions have ids the model has not seen.

The maps are tests/language_maps.py's office wing (5 regions) with rooms
added along its hallway, some of them hypotheses; "go to the kitchen that
is down the hallway" (po-01). Thread CPU time, so other jobs on the machine
count less than in the wall clock; the load average is printed.
"""
import argparse
import os
import statistics
import sys
from pathlib import Path
import time

import numpy as np

sys.path.insert(0, str(Path(__file__).resolve().parents[1] / "tests"))
from language_maps import office_wing, region, semantic_map  # noqa: E402

from procs import vocab  # noqa: E402
from procs.language.behaviors import context_from_semantic_map  # noqa: E402
from procs.language.features import map_objects  # noqa: E402
from procs.language.model import LanguageModel  # noqa: E402

TEXT = "go to the kitchen that is down the hallway"


def wing(n_regions: int, first_id: int = 1, chair=(1.0, 1.0), weight: float = 1.0):
    """The office wing with n_regions - 5 rooms along both sides of its
    hallway and past its end, every third a hypothesis (not observed), in
    two particles of weights weight and 1 - weight: the second holds every
    region 0.5 m further east, so the weight moves the regions' centres."""
    extra = []
    for i in range(n_regions - 5):
        x = 4.0 + 4.0 * (i // 2) if i < 10 else 28.0 + 4.0 * (i - 10)
        y0, y1 = ((3.0, 6.0) if i % 2 else (-3.0, 0.0)) if i < 10 else (4.0, 8.0)
        rtype = vocab.REGION_TYPES[(3 + i) % len(vocab.REGION_TYPES)]
        extra.append(region(10 + i, rtype, (x, y0, x + 3.5, y1), observed=i % 3 != 2))
    particles = [office_wing(extra), office_wing(extra)]
    for k, regions in enumerate(particles):
        for r in regions:
            r.id += first_id - 1
            r.center[0] += 0.5 * k
    return context_from_semantic_map(semantic_map([(weight, particles[0]), (1.0 - weight, particles[1])],
                                                  chair_xy=chair))


def reground_ms(model, tree, ctx) -> float:
    t0 = time.thread_time()
    model.behaviours(tree, ctx)
    return (time.thread_time() - t0) * 1000


def main():
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("--repeat", type=int, default=20, help="maps of each size and case")
    args = ap.parse_args()
    model = LanguageModel.load()
    tree = model.parse(model.understand(TEXT).words).tree
    rng = np.random.default_rng(0)
    load = os.getloadavg()[0]
    print(f'"{TEXT}": thread CPU ms per re-grounding (LanguageModel.behaviours on the stored parse), '
          f"{args.repeat} maps each")
    print(f"{'regions':>8}{'objects':>9}{'moved median':>14}{'p90':>7}{'new regions median':>20}{'p90':>7}")
    for n in (5, 11, 20):
        model.behaviours(tree, wing(n))          # the regions' first map: the model has seen them
        moved = [reground_ms(model, tree, wing(n, chair=tuple(rng.uniform([0.5, 0.5], [20.0, 2.5])),
                                               weight=rng.uniform(0.5, 1.0)))
                 for _ in range(args.repeat)]
        new = [reground_ms(model, tree, wing(n, first_id=1000 * (k + 1))) for k in range(args.repeat)]
        print(f"{n:8d}{len(map_objects(wing(n))):9d}{statistics.median(moved):14.1f}"
              f"{float(np.percentile(moved, 90)):7.1f}{statistics.median(new):20.1f}{float(np.percentile(new, 90)):7.1f}")
    print(f"(objects: the regions and a placeholder for each type the map lacks; "
          f"load average {load:.1f} before, {os.getloadavg()[0]:.1f} after)")


if __name__ == "__main__":
    main()
