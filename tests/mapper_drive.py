"""A scripted drive through a world and what the observer would report
along it, computed from the world geometry here in the tests (the mapper
never reads a world file).

The observer's contract (procs/observer/regions.py): the region type the
chair is in, a transition flag when it changes, the tags supporting it, and
every remembered tag of another region within 12 m as a region seen. Its
cameras look 60 degrees either side of the heading; a tag of another region
is seen only through an opening of the chair's region.
"""
from collections import Counter
from dataclasses import dataclass

import numpy as np

from procs.geometry import wrap_angle
from sim.world import load_world, WORLDS_DIR

PAPER_OFFICE = WORLDS_DIR / "paper_office.yaml"
#: office start -> out of the door -> down the hallway -> into the kitchen
PAPER_OFFICE_ROUTE = [(2.0, 5.0), (2.0, 1.2), (22.0, 1.2), (22.0, 5.0)]


@dataclass
class Step:
    t: float                 # s since the start
    pose: tuple              # x, y, yaw
    region_id: str           # the true region (for the test's own checks)
    region_type: str
    transition: bool
    support: dict            # tag id -> (x, y)
    seen: list               # (tag id, region type, x, y)
    facing: dict             # tag id -> the unit xy direction its face looks


def route_poses(waypoints, step_m: float = 0.25):
    poses = []
    for a, b in zip(waypoints[:-1], waypoints[1:]):
        a, b = np.asarray(a, float), np.asarray(b, float)
        d = float(np.linalg.norm(b - a))
        yaw = float(np.arctan2(b[1] - a[1], b[0] - a[0]))
        poses += [(*(a + (b - a) * s / d), yaw) for s in np.arange(0.0, d, step_m)]
    poses.append((*waypoints[-1], poses[-1][2]))
    return poses


def _crosses(a, b, c, d) -> bool:
    def orient(p, q, r):
        return (q[0] - p[0]) * (r[1] - p[1]) - (q[1] - p[1]) * (r[0] - p[0])
    return orient(a, b, c) * orient(a, b, d) < 0 and orient(c, d, a) * orient(c, d, b) < 0


def observe_drive(world, waypoints, speed: float = 1.0, step_m: float = 0.25,
                  fov_deg: float = 60.0, reach_m: float = 12.0):
    """The observer's reports at each pose of the drive (one per step_m)."""
    remembered: dict[int, tuple] = {}
    steps, prev = [], None
    for i, (x, y, yaw) in enumerate(route_poses(waypoints, step_m)):
        here = world.region_at(x, y)
        if here is None:
            continue
        for reg in world.regions:
            for tag in reg.tags:
                v = tag.at - (x, y)
                if np.hypot(*v) > reach_m:
                    continue
                bearing = wrap_angle(np.arctan2(v[1], v[0]) - yaw)
                if abs(bearing) > np.radians(fov_deg):
                    continue
                visible = reg.id == here.id or any(
                    set(o.between) == {reg.id, here.id} and _crosses((x, y), tag.at, o.p0, o.p1)
                    for o in world.openings)
                if visible:
                    remembered[tag.id] = (reg.type, reg.id, (float(tag.at[0]), float(tag.at[1])),
                                          (float(np.cos(tag.yaw)), float(np.sin(tag.yaw))))
        near = {tid: v for tid, v in remembered.items() if np.hypot(v[2][0] - x, v[2][1] - y) <= reach_m}
        steps.append(Step(i * step_m / speed, (x, y, yaw), here.id, here.type,
                          prev is not None and here.id != prev,
                          {tid: v[2] for tid, v in near.items() if v[1] == here.id},
                          [(tid, v[0], *v[2]) for tid, v in sorted(near.items()) if v[1] != here.id],
                          {tid: v[3] for tid, v in near.items()}))
        prev = here.id
    return steps


def feed(f, step: Step) -> None:
    """What the mapper process does with one REGION_OBSERVATION."""
    x, y, yaw = step.pose
    if f.topo.wants_node(x, y, yaw, step.region_type, step.transition):
        f.add_node(x, y, yaw, step.region_type, step.transition, 0.9, step.support)
    if step.seen:
        f.add_sightings(step.seen, 0.9, (x, y), step.facing)


def paper_office():
    return load_world(PAPER_OFFICE)


def rooms_met(world, drive) -> list[str]:
    """Sorted types of the regions a drive visits or sees a tag of: what its
    map's observed regions should be, one per room."""
    room_of = {t.id: r for r in world.regions for t in r.tags}
    met = {s.region_id: s.region_type for s in drive}
    met.update({room_of[tid].id: room_of[tid].type for s in drive for tid, *_ in s.seen})
    return sorted(met.values())


def sub_multiset(small, big) -> bool:
    """Every item of small occurs in big at least as many times."""
    return not (Counter(small) - Counter(big))
