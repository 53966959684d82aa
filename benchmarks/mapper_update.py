"""Semantic map filter: time of one update (target < 20 ms median with 100
particles, an annotation set of 3 symbols, a 50 m x 50 m building), and how
it grows with the number of particles and of visited regions.

The building: two 50 m hallways joined by a cross hallway, 5 m x 10 m rooms
on both sides (36 rooms of 15 types, a kitchen at the far end). The drive
starts in a room, the command "go to the kitchen down the hallway" comes
with annotation sets of 3 symbols, and the chair visits every room along
the way, so the map grows to 39 visited regions. The observer's reports
are computed from the layout (region type, transition, the room's corners as
its wall tags). One update = SemanticMapFilter.add_node at a new node (every
0.75 m or at a transition): placement, DP grounding, constraint
re-sampling, eq. (10) re-weighting, resampling. Also timed: the annotation
update, and building + encoding SEMANTIC_MAP (the process's 2 Hz cost).

    .venv/bin/python benchmarks/mapper_update.py [--particles 10 100 1000] [--png mapper_update.png]
                                                 [--wall-axis 0]

--wall-axis gives the regions' boxes the building's wall direction, as the
process does once its occupancy grid knows it (here no grid: the filter alone).
"""
import argparse
import time

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402
import numpy as np  # noqa: E402
from tqdm import tqdm  # noqa: E402

from procs.mapper.filter import FilterParams, SemanticMapFilter  # noqa: E402
from procs.mapper.messages import semantic_map_message  # noqa: E402
from procs.mapper.relations import RelationModel  # noqa: E402
from procs.vocab import REGION_TYPES  # noqa: E402

ANNOTATIONS = [(0.7, ["kitchen", "down(hallway)", "kitchen(down(hallway))"]),
               (0.3, ["kitchen", "kitchen(down(hallway))"])]
ROOM_TYPES = [t for t in REGION_TYPES if t not in ("hallway", "kitchen")]


def building():
    """Boxes (x0, x1, y0, y1, type, door x) of the 50 m x 50 m floor."""
    regs = [(0, 50, 10, 12.5, "hallway", None), (0, 50, 37.5, 40, "hallway", None),
            (24, 26.5, 12.5, 37.5, "hallway", None)]
    k = 0
    for y0, y1 in ((0, 10), (12.5, 22.5), (27.5, 37.5), (40, 50)):
        for x0 in range(0, 50, 5):
            if y0 in (12.5, 27.5) and 20 <= x0 < 30:
                continue            # the cross hallway runs here
            regs.append((x0, x0 + 5, y0, y1, ROOM_TYPES[k % len(ROOM_TYPES)], x0 + 2.5))
            k += 1
    x0, x1, y0, y1, _, door = regs[-1]
    regs[-1] = (x0, x1, y0, y1, "kitchen", door)
    return regs


def region_at(regs, x, y):
    for i, (x0, x1, y0, y1, *_rest) in enumerate(regs):
        if x0 <= x < x1 and y0 <= y < y1:
            return i
    return None


def route(regs):
    """Start in the first south room, visit every room off both hallways."""
    pts = [(2.5, 5.0), (2.5, 11.25)]
    for hall_y, sides in ((11.25, (0, 12.5)), (38.75, (27.5, 40))):
        if hall_y > 20:
            pts += [(25.25, 11.25), (25.25, 38.75)]
        for x0, x1, y0, y1, t, door in regs[3:]:
            if y0 in sides:
                inside = 6.0 if y0 < hall_y else y0 + 4.0
                pts += [(door, hall_y), (door, inside), (door, hall_y)]
    out = []
    for a, b in zip(pts[:-1], pts[1:]):
        a, b = np.array(a), np.array(b)
        d = np.linalg.norm(b - a)
        if d == 0:
            continue
        yaw = float(np.arctan2(*(b - a)[::-1]))
        out += [(*(a + (b - a) * s / d), yaw) for s in np.arange(0, d, 0.25)]
    return out


def run(n: int, model, regs, poses, seed: int = 0, wall_axis: float | None = None):
    f = SemanticMapFilter(model, FilterParams(n_particles=n), seed=seed)
    f.topo.set_wall_axis(wall_axis)
    prev, update_ms, regions, ann_ms, at_transition = None, [], [], None, []
    for i, (x, y, yaw) in enumerate(poses):
        ri = region_at(regs, x, y)
        if ri is None:
            continue
        x0, x1, y0, y1, t, _ = regs[ri]
        trans = prev is not None and ri != prev
        prev = ri
        tags = {1000 * ri + c: xy for c, xy in enumerate([(x0, y0), (x1, y0), (x1, y1), (x0, y1)])}
        if f.topo.wants_node(x, y, yaw, t, trans):
            t0 = time.perf_counter()
            f.add_node(x, y, yaw, t, trans, 0.9, tags)
            update_ms.append((time.perf_counter() - t0) * 1e3)
            regions.append(len(f.topo.regions))
            at_transition.append(trans)
        if i == 0:
            t0 = time.perf_counter()
            f.add_annotations("bench", ANNOTATIONS, (x, y, yaw))
            ann_ms = (time.perf_counter() - t0) * 1e3
    t0 = time.perf_counter()
    msg = semantic_map_message(f, 0)
    data = msg.encode()
    msg_ms = (time.perf_counter() - t0) * 1e3
    return (np.array(update_ms), np.array(regions), np.array(at_transition), ann_ms, msg_ms,
            (len(data), msg.nparticles), f)


def main() -> int:
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("--particles", type=int, nargs="+", default=[10, 100, 1000])
    ap.add_argument("--png", default="mapper_update.png", help="plot of update time vs regions")
    ap.add_argument("--wall-axis", type=float, default=None,
                    help="the building's wall direction (deg) the regions' boxes follow (default: unknown)")
    args = ap.parse_args()
    model = RelationModel.load()
    regs = building()
    poses = route(regs)
    bins = [(1, 5), (6, 10), (11, 20), (21, 30), (31, 40)]
    print(f"building 50 m x 50 m, {len(regs)} regions; drive {len(poses) * 0.25:.0f} m")
    fig, ax = plt.subplots(figsize=(7, 4.5))
    for n in tqdm(args.particles, desc="particle counts"):
        ms, regions, trans, ann_ms, msg_ms, (nbytes, distinct), f = run(n, model, regs, poses, wall_axis=None if args.wall_axis is None else np.radians(args.wall_axis))
        by_bin = []
        for lo, hi in bins:
            sel = (regions >= lo) & (regions <= hi)
            by_bin.append(f"{lo}-{hi}: {np.median(ms[sel]):.2f}" if sel.any() else f"{lo}-{hi}: -")
        tqdm.write(f"P={n:5d}  updates {len(ms)}  median {np.median(ms):.2f} ms  p90 {np.percentile(ms, 90):.2f}"
              f"  max {ms.max():.2f}  at transitions {np.median(ms[trans]):.2f} | annotation {ann_ms:.1f} ms | SEMANTIC_MAP build+encode "
              f"{msg_ms:.1f} ms, {nbytes / 1e3:.0f} kB, {distinct} distinct particles | visited regions {regions[-1]}, resamples {f.resamples}")
        tqdm.write("         median ms by visited regions  " + "  ".join(by_bin))
        order = np.argsort(regions, kind="stable")
        ax.plot(regions[order], ms[order], ".", ms=3, label=f"{n} particles")
    ax.axhline(20, color="r", lw=0.8, ls="--", label="20 ms target")
    ax.set_yscale("log")
    ax.set_xlabel("visited regions")
    ax.set_ylabel("filter update (ms)")
    ax.legend()
    fig.tight_layout()
    fig.savefig(args.png, dpi=110)
    print(f"wrote {args.png}")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
