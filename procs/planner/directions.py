"""Directions files (FORMATS.md "Directions"): load and validate.

    directions = load_directions(["procs/planner/directions/paper_office.yaml"])
    errors = validate_directions(path)          # [] when valid

Every fault names the file, the entry (`directions[3] (po-04)`) and what is
wrong; with worlds available, goals and routes are checked against them
(region and landmark ids exist, the goal is reachable, consecutive route
regions are connected). A file with any fault is rejected whole.
"""
import os
from dataclasses import dataclass
from pathlib import Path

import numpy as np
import yaml

CORPUS_DIR = Path(__file__).resolve().parent / "directions"
_KEYS = {"id", "text", "world", "start", "goal", "radius", "route"}


class DirectionsError(ValueError):
    def __init__(self, errors):
        self.errors = list(errors)
        super().__init__("\n".join(self.errors))


@dataclass
class Direction:
    id: str
    text: str
    world: str
    goal: dict                 # {"region": id} | {"landmark": id} | {"point": [x, y]}
    start: np.ndarray | None   # (3,) x, y (m), yaw (deg) or None: the world's start
    radius: float = 1.5
    route: tuple = ()
    source: str = ""

    def start_pose(self, world) -> np.ndarray:
        """x, y (m), yaw (rad)."""
        if self.start is None:
            return np.asarray(world.start, float)
        return np.array([self.start[0], self.start[1], np.radians(self.start[2])])


def _parse_entry(e, default_world, where) -> Direction:
    if not isinstance(e, dict):
        raise ValueError("must be a mapping with id, text and goal")
    unknown = set(e) - _KEYS
    if unknown:
        raise ValueError(f"unknown keys {sorted(unknown)}")
    for key in ("id", "text"):
        if not isinstance(e.get(key), str) or not e[key].strip():
            raise ValueError(f"{key} must be a non-empty string")
    world = e.get("world", default_world)
    if not isinstance(world, str) or not world:
        raise ValueError("no world: give world in the entry or at the top of the file")
    goal = e.get("goal")
    if not isinstance(goal, dict) or len(goal) != 1 or next(iter(goal)) not in ("region", "landmark", "point"):
        raise ValueError(f"goal must be one of {{region: ID}}, {{landmark: ID}}, {{point: [x, y]}}, not {goal!r}")
    if "point" in goal:
        pt = goal["point"]
        if not (isinstance(pt, list) and len(pt) == 2 and all(isinstance(v, (int, float)) for v in pt)):
            raise ValueError(f"goal point must be [x, y], not {pt!r}")
    elif not isinstance(next(iter(goal.values())), str):
        raise ValueError(f"goal {next(iter(goal))} must be an id string")
    start = None
    if "start" in e:
        pose = e["start"].get("pose") if isinstance(e["start"], dict) else None
        if not (isinstance(pose, list) and len(pose) == 3 and all(isinstance(v, (int, float)) for v in pose)):
            raise ValueError(f"start must be {{pose: [x, y, yaw_deg]}}, not {e['start']!r}")
        start = np.asarray(pose, float)
    radius = e.get("radius", 1.5)
    if isinstance(radius, bool) or not isinstance(radius, (int, float)) or radius <= 0:
        raise ValueError(f"radius must be a positive number, not {radius!r}")
    route = e.get("route", [])
    if not isinstance(route, list) or not all(isinstance(r, str) for r in route):
        raise ValueError(f"route must be a list of region ids, not {route!r}")
    return Direction(e["id"], e["text"].strip(), world, dict(goal), start, float(radius), tuple(route), where)


def _reachable(world, start_xy, goal, radius) -> bool:
    """The goal lies in the start's connected free space on the true plan
    (one labelling of the simulator's floor grid per world, cached on it)."""
    from scipy import ndimage
    from sim.floorgrid import build_grid, goal_mask
    grid = build_grid(world, resolution=0.1)
    key = ("planner_components", id(grid))
    if key not in world._cache:
        world._cache[key] = ndimage.label(grid.free)[0]
    labels = world._cache[key]
    r, c = grid.cell(start_xy)
    h, w = labels.shape
    window = labels[max(0, r - 10):r + 11, max(0, c - 10):c + 11]     # snap within 1 m
    ids = set(np.unique(window[window > 0]).tolist())
    return bool(ids & set(np.unique(labels[goal_mask(world, grid, goal, radius)]).tolist()))


def _check_against_world(d: Direction, world, errors, where) -> None:
    ids = {r.id for r in world.regions}
    goal_kind, goal_id = next(iter(d.goal.items()))
    if goal_kind == "region" and goal_id not in ids:
        errors.append(f"{where}: goal region {goal_id!r} is not in world {world.name}")
        return
    if goal_kind == "landmark" and goal_id not in {l.id for l in world.landmarks}:
        errors.append(f"{where}: goal landmark {goal_id!r} is not in world {world.name}")
        return
    bad = [r for r in d.route if r not in ids]
    if bad:
        errors.append(f"{where}: route regions {bad} are not in world {world.name}")
        return
    for a, b in zip(d.route, d.route[1:]):
        if b not in world.neighbors(a):
            errors.append(f"{where}: route goes from {a} to {b}, which share no opening")
    start = d.start_pose(world)
    if world.region_at(start[0], start[1]) is None:
        errors.append(f"{where}: start {start[:2].tolist()} is outside every region of {world.name}")
        return
    if d.route and world.region_at(start[0], start[1]).id != d.route[0]:
        errors.append(f"{where}: route starts at {d.route[0]} but the start lies in "
                      f"{world.region_at(start[0], start[1]).id}")
    if goal_kind == "region" and d.route and d.route[-1] != goal_id:
        errors.append(f"{where}: route ends at {d.route[-1]}, not at the goal region {goal_id}")
    blocker = _start_blocked_by(world, start[:2])
    if blocker:
        errors.append(f"{where}: start {start[:2].tolist()} is {blocker}")
    if not _reachable(world, start[:2], d.goal, d.radius):
        errors.append(f"{where}: the goal cannot be reached from the start")


START_CLEARANCE_M = 0.35    # about the chair's half width: its centre must be this clear of things


def _start_blocked_by(world, xy) -> str:
    """What the chair would stand in at xy ("" if nothing): a landmark's
    footprint or a wall, within START_CLEARANCE_M. The reachability test
    snaps the start within 1 m, so it does not catch a start on a table."""
    for lm in world.landmarks:
        c, s = np.cos(lm.yaw), np.sin(lm.yaw)
        dx, dy = xy[0] - lm.at[0], xy[1] - lm.at[1]
        local = np.abs([c * dx + s * dy, -s * dx + c * dy])
        if (local <= np.asarray(lm.size[:2]) / 2 + START_CLEARANCE_M).all():
            return f"on landmark {lm.id} (the chair's centre within {START_CLEARANCE_M} m of its footprint)"
    from sim.geometry import point_segment_distance
    walls = world.wall_segments()
    if len(walls):
        gap = min(point_segment_distance(xy, a, b) for a, b in walls) - world.wall_thickness / 2
        if gap < START_CLEARANCE_M:
            return f"{gap:.2f} m from a wall (the chair's centre must be {START_CLEARANCE_M} m clear)"
    return ""


def _read(path, worlds) -> tuple:
    from sim.world import WorldError, load_world
    path = Path(path)
    f = str(path)
    try:
        doc = yaml.safe_load(path.read_text())
    except (OSError, yaml.YAMLError) as exc:
        return [], [f"{f}: cannot read: {exc}"]
    if not isinstance(doc, dict) or not isinstance(doc.get("directions"), list):
        return [], [f"{f}: top level must be a mapping with a 'directions' list"]
    unknown = set(doc) - {"world", "directions"}
    errors = [f"{f}: unknown top-level key {k!r}" for k in sorted(unknown)]
    out, seen = [], set()
    for i, e in enumerate(doc["directions"]):
        where = f"{f}: directions[{i}]" + (f" ({e['id']})" if isinstance(e, dict) and "id" in e else "")
        try:
            d = _parse_entry(e, doc.get("world"), where)
        except ValueError as exc:
            errors.append(f"{where}: {exc}")
            continue
        if d.id in seen:
            errors.append(f"{where}: id {d.id!r} is used twice")
        seen.add(d.id)
        if worlds is not None:
            if d.world not in worlds:
                try:
                    worlds[d.world] = load_world(d.world)
                except (WorldError, OSError) as exc:
                    errors.append(f"{where}: world {d.world!r} does not load: {str(exc).splitlines()[0]}")
                    worlds[d.world] = None
            if worlds[d.world] is not None:
                _check_against_world(d, worlds[d.world], errors, where)
        out.append(d)
    return out, errors


def validate_directions(path, worlds: dict | None = None) -> list:
    """Every fault of a directions file, checked against its worlds."""
    return _read(path, {} if worlds is None else worlds)[1]


def load_directions(paths, worlds: dict | None = None) -> list:
    """Directions of every file (paths: one path or several), validated;
    DirectionsError lists all faults. worlds (name -> World) is filled as
    files name them."""
    if isinstance(paths, (str, os.PathLike)):
        paths = [paths]     # a str is iterable: each character would be read as a file
    worlds = {} if worlds is None else worlds
    out, errors, ids = [], [], {}
    for p in paths:
        ds, errs = _read(p, worlds)
        out.extend(ds)
        errors.extend(errs)
        for d in ds:   # within one file _read already reports a repeated id
            if ids.setdefault(d.id, str(p)) != str(p):
                errors.append(f"{d.source}: id {d.id!r} is also used in {ids[d.id]}")
    if errors:
        raise DirectionsError(errors)
    return out


def corpus_files() -> list:
    return sorted(CORPUS_DIR.glob("*.yaml"))
