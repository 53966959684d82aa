"""Quality of the region observer over full simulated runs, scored against
ground truth (issue 6's figures).

For each world: the simulator at `full` fidelity (physics, LIDAR ray casts,
rendered cameras) with the CAN motor driver (POSE from wheel odometry) and
the observer (images mode), composed under a SimClock. A route driver in
this script visits the world's regions (greedy nearest-first tour through
the openings, paths from sim.floorgrid on the true plan, pure pursuit from
procs.planner.controller), publishing DRIVE_CMD. SIM_GROUND_TRUTH and the
world file are used ONLY here, for driving and scoring; the observer sees
the tag registry, POSE, LIDAR and images like on the chair.

Figures, per world and overall:
  region accuracy   share of REGION_OBSERVATION time steps (frame sets) with the
                    right answer (target >= 98%). The right answer is the type
                    of the region the true pose is in once that region's type
                    can be known: once one of its tags has been in a camera's
                    view (region_tags_in_view: in the field of view, facing
                    the camera, unoccluded, at least 10 px wide) at this or
                    an earlier frame set. Before that (the first seconds of a run,
                    a room entered with none of its tags in view yet) nothing
                    the chair senses names the type: the honest answer is
                    unknown (""), which the observer publishes and which is
                    scored right, as is the true type; any other type is
                    wrong. Steps inside a wall's thickness have no true region
                    and are not scored. `region_accuracy_strict` scores every
                    step against the true type ("" wrong), for comparison
  transition latency  for each true change of region (the chair's origin
                    enters another polygon), the time to the first
                    observation flagged transition with the new type
                    (target median < 0.5 s); missed ones are counted
  tag position error  |pos_world - true tag centre| in the odometry frame `local`
                    for detections at most 5 m from the camera (target < 0.15 m);
                    this includes the wheel odometry's drift, so the error of
                    the observer alone is given too: pos_camera put in the
                    world with the TRUE pose at the image's time
  region logic CPU  milliseconds of the observer's wall and region work (LIDAR
                    scans to barriers, the tracker) per simulated second, and
                    per frame set (mean, p99)

    .venv/bin/python benchmarks/observer_quality.py [WORLD ...] [--regions N] [--out DIR]

Writes DIR/observer_quality.json and a PNG per world (true path, where the
observer was wrong, tag errors).
"""
import argparse
import json
import pickle
import time
from collections import defaultdict
from pathlib import Path

import numpy as np
from tqdm import tqdm

from chairlcm import drive_cmd_t, region_observation_t, tag_detection_list_t
from procs import channels
from procs.chairspec import load_chair_spec
from procs.observer.process import Observer
from procs.geometry import yaw_of
from procs.planner.controller import ControlParams, lidar_points, track
from procs.runtime import Composition, Process
from sim.cameras import body_to_world, cameras_from_spec
from sim.compose import add_simulated_chair
from scipy import ndimage
from sim.floorgrid import build_grid, shortest_path
from sim.geometry import points_in_polygon
from sim.scene import tag_quad_centre
from sim.world import WORLDS_DIR, load_world

DEFAULT_WORLDS = ("paper_office", "stata_lobby", "gen_01")


#: m: paths keep this far from walls (the chair's half width 0.325 plus room to steer)
PATH_CLEARANCE = 0.45
SPIN_RATE = 0.8  # rad/s
DOOR_DEPTH = 0.9  # m: the chair lines up this far before an opening and leaves this far after it


class RouteDriver(Process):
    """Drives the true pose along a list of paths, after one turn on the spot
    at the start (the cameras look only ahead: without it the chair may leave
    its first room before seeing any of its tags); records what the scorer needs."""
    name = "route-driver"

    def __init__(self, bus, clock, world, legs, spec, name=None):
        super().__init__(bus, clock, name=name)
        self.world, self.legs, self.leg = world, legs, 0
        # a narrow swept corridor: the paths already keep PATH_CLEARANCE from walls
        self.params = ControlParams.from_chair_spec(spec, side_margin_m=0.03)
        self.spin_until = None
        self.v = 0.0
        self.pose = None
        self.obstacles = np.zeros((0, 2))
        self.truth, self.observations, self.detections = [], [], []
        self.stuck_since = None
        self.subscribe(channels.SIM_GROUND_TRUTH, self.on_truth)
        self.subscribe(channels.LIDAR_FRONT, self.on_lidar)
        self.subscribe(channels.REGION_OBSERVATION, lambda c, m: self.observations.append(m))
        self.subscribe(channels.TAG_DETECTIONS, lambda c, m: self.detections.append(m))
        self.every(self.params.dt, self.drive, name="drive")

    def on_truth(self, _c, m):
        self.pose = np.array([m.pos[0], m.pos[1], yaw_of(m.orientation)])
        self.truth.append((m.utime, *self.pose))

    def on_lidar(self, _c, m):
        self.obstacles = lidar_points(m.ranges, m.rad0, m.radstep, m.mount)

    @property
    def done(self) -> bool:
        return self.leg >= len(self.legs)

    def drive(self):
        if self.pose is not None and self.spin_until is None:
            self.spin_until = self.clock.now() + 2 * np.pi / SPIN_RATE + 0.5
        if self.pose is None or self.done:
            cmd = (0.0, 0.0)
        elif self.clock.now() < self.spin_until:
            cmd = (0.0, SPIN_RATE)
        else:
            c = track(self.pose, self.legs[self.leg], self.obstacles, self.v, self.params)
            if c.done:
                self.leg += 1
            cmd = (c.v, c.omega)
            # an obstacle the plan did not know (a corner cut): skip to the next leg after 5 s
            if c.blocked:
                self.stuck_since = self.stuck_since or self.clock.now()
                if self.clock.now() - self.stuck_since > 5.0:
                    self.leg, self.stuck_since = self.leg + 1, None
            else:
                self.stuck_since = None
        self.v = cmd[0]
        msg = drive_cmd_t()
        msg.utime = self.clock.now_us()
        msg.v, msg.omega = float(cmd[0]), float(cmd[1])
        msg.source = "observer-quality"
        self.publish(channels.DRIVE_CMD, msg)


class TimedObserver(Observer):
    """The observer, with the CPU time of its wall and region work recorded,
    and (record=True) the region logic's inputs in the order they came, for
    benchmarks/observer_replay.py: POSE, LIDAR scans and each frame set's detections."""

    def __init__(self, *args, record: bool = False, **kwargs):
        self.cpu_ms = defaultdict(list)
        self.inputs = [] if record else None
        super().__init__(*args, **kwargs)

    def on_pose(self, chan, msg):
        if self.inputs is not None:
            self.inputs.append(("pose", chan, msg.encode()))
        super().on_pose(chan, msg)

    def on_lidar(self, chan, msg):
        if self.inputs is not None:
            self.inputs.append(("lidar", chan, msg.encode()))
        t0 = time.process_time()
        super().on_lidar(chan, msg)
        self.cpu_ms["walls"].append((time.process_time() - t0) * 1e3)

    def observe(self, utime, chair_xy, detections):
        if self.inputs is not None:
            self.inputs.append(("observe", (utime, tuple(map(float, chair_xy))), [d.encode() for d in detections]))
        t0 = time.process_time()
        super().observe(utime, chair_xy, detections)
        self.cpu_ms["regions"].append((time.process_time() - t0) * 1e3)


#: px: a tag whose black square spans fewer pixels is not counted as in view (the detector
#: finds about half the tags of 9 px at 320x240, sim/tag_model.json)
MIN_EDGE_PX = 10.0
MAX_VIEW_ANGLE = np.radians(75.0)


def region_tags_in_view(world, cameras: dict, pose) -> set[str]:
    """The regions with a tag the chair's cameras see from the true pose
    (x, y, yaw): within a camera's horizontal field of view, facing it within
    75 deg, at least MIN_EDGE_PX wide in the image (foreshortened), with no
    wall between (the world's wall centre lines; landmarks do not occlude)."""
    regions = {r.id for r in world.regions}
    tags = [t for t in world.tags() if t.owner in regions]
    if not tags:
        return set()
    at = np.array([t.at for t in tags])
    normal = np.array([[np.cos(t.yaw), np.sin(t.yaw)] for t in tags])
    size = np.array([t.size for t in tags])
    walls = world.wall_segments()
    x, y, yaw = pose
    c, s = np.cos(yaw), np.sin(yaw)
    seen = set()
    for cam in cameras.values():
        origin = np.array([x + c * cam["x"] - s * cam["y"], y + s * cam["x"] + c * cam["y"]])
        half_fov = np.radians(cam["hfov"]) / 2
        f = cam["width"] / 2 / np.tan(half_fov)
        d = at - origin
        dist = np.hypot(*d.T)
        bearing = (np.arctan2(d[:, 1], d[:, 0]) - yaw - np.radians(cam["yaw"]) + np.pi) % (2 * np.pi) - np.pi
        cos_view = -np.einsum("ij,ij->i", d, normal) / np.maximum(dist, 1e-9)
        ok = (np.abs(bearing) < half_fov) & (cos_view > np.cos(MAX_VIEW_ANGLE)) & \
             (f * size * cos_view / np.maximum(dist, 1e-9) >= MIN_EDGE_PX)
        for k in np.flatnonzero(ok):
            if tags[k].owner not in seen and not _crosses_any(origin, at[k], walls):
                seen.add(tags[k].owner)
    return seen


def _crosses_any(p, q, segments) -> bool:
    """Whether segment p-q properly crosses any of segments (M, 2, 2)."""
    def orient(a, b, pts):
        return (b[0] - a[0]) * (pts[..., 1] - a[1]) - (b[1] - a[1]) * (pts[..., 0] - a[0])
    a, b = segments[:, 0], segments[:, 1]
    o1, o2 = orient(p, q, a), orient(p, q, b)
    o3 = (b[:, 0] - a[:, 0]) * (p[1] - a[:, 1]) - (b[:, 1] - a[:, 1]) * (p[0] - a[:, 0])
    o4 = (b[:, 0] - a[:, 0]) * (q[1] - a[:, 1]) - (b[:, 1] - a[:, 1]) * (q[0] - a[:, 0])
    return bool(np.any((o1 * o2 < 0) & (o3 * o4 < 0)))


def reveal_times(world, utimes, truth) -> dict[str, int]:
    """Region id -> the first of utimes at which one of its tags is in view
    (region_tags_in_view on the true pose): from then on its type can be known."""
    cameras = load_chair_spec()["cameras"]
    out = {}
    for u in utimes:
        for rid in region_tags_in_view(world, cameras, true_pose_at(truth, u)):
            out.setdefault(rid, u)
    return out


def inner_point(world, region):
    """A point well inside a region and free of landmarks: the free cell of
    the region farthest from its walls (on sim.floorgrid's grid)."""
    grid = world._cache.setdefault("observer_quality_grid", build_grid(world, PATH_CLEARANCE))
    H, W = grid.free.shape
    rows, cols = np.mgrid[0:H, 0:W]
    xy = grid.xy(rows.ravel(), cols.ravel())
    inside = points_in_polygon(xy, region.polygon).reshape(H, W) & grid.free
    depth = ndimage.distance_transform_edt(inside)
    r, c = np.unravel_index(int(np.argmax(depth)), depth.shape)
    return grid.xy(np.array([r]), np.array([c]))[0]


def door_points(world, opening, into: str, depth: float = DOOR_DEPTH):
    """The points depth before and after an opening's centre along its
    normal, walking into region `into`: the chair crosses squarely."""
    e = opening.p1 - opening.p0
    n = np.array([-e[1], e[0]]) / np.linalg.norm(e)
    if not world.region_by_id(into).contains(*(opening.center + 0.2 * n)):
        n = -n
    return opening.center - depth * n, opening.center + depth * n


def plan_route(world, n_regions: int | None):
    """Legs (paths) of a depth-first tour over the regions' openings from
    the start region: through each opening squarely (door_points), into each
    new region's inner point, and back out the way it came, until n_regions
    are visited (all reachable by default)."""
    adj = world.adjacency()
    start = world.region_at(*world.start[:2])
    xy = np.asarray(world.start[:2], float)
    legs, visited = [], [start.id]

    grid = world._cache.setdefault("observer_quality_grid", build_grid(world, PATH_CLEARANCE))

    def go(to_xy):
        nonlocal xy
        to_xy = np.asarray(to_xy, float)
        if grid.line_free(xy, to_xy):  # most legs, in one room: no search needed
            legs.append(np.array([xy, to_xy]))
            xy = to_xy
            return True
        length, path = shortest_path(world, xy, {"point": [float(v) for v in to_xy]}, radius=0.2,
                                     clearance=PATH_CLEARANCE)
        if not np.isfinite(length):
            return False
        if len(path) > 1:
            legs.append(np.vstack([path, to_xy]))
        xy = to_xy
        return True

    def cross(opening, into):
        before, after = door_points(world, opening, into)
        if go(before):
            legs.append(np.array([before, after]))
            return go_to(after)
        return False

    def go_to(p):
        nonlocal xy
        xy = np.asarray(p, float)
        return True

    def visit(region_id):
        for other, opening in adj[region_id]:
            if other in visited or (n_regions is not None and len(visited) >= n_regions):
                continue
            if not cross(opening, other):
                continue
            visited.append(other)
            go(inner_point(world, world.region_by_id(other)))
            visit(other)
            cross(opening, region_id)

    visit(start.id)
    return legs, visited


def run_world(world, n_regions, max_sim_s: float, fidelity: str = "full", record: bool = False):
    spec = load_chair_spec()
    legs, visited = plan_route(world, n_regions)
    wall0 = time.perf_counter()
    with Composition() as comp:
        add_simulated_chair(comp, world, fidelity=fidelity)
        obs = comp.add(TimedObserver, mode="images" if fidelity == "full" else "detections", record=record)
        driver = comp.add(RouteDriver, world, legs, spec)
        with tqdm(total=len(legs), desc=world.name, unit="leg") as bar:
            while not driver.done and comp.clock.now() < max_sim_s:
                comp.run_for(1.0)
                bar.update(driver.leg - bar.n)
        counts = dict(obs.counts)
        sim_s = comp.clock.now()
        reached = driver.leg
        revealed = reveal_times(world, [o.utime for o in driver.observations], driver.truth)
    return {"visited": visited, "legs": len(legs), "legs_reached": reached, "sim_s": sim_s,
            "wall_s": time.perf_counter() - wall0, "observer_counts": counts,
            "revealed": revealed, "cpu_ms": dict(obs.cpu_ms),
            "truth": driver.truth, "observations": driver.observations, "detections": driver.detections,
            "inputs": obs.inputs}


def save_run(run, world, path: Path) -> None:
    """A run as plain data (LCM messages encoded), for benchmarks/observer_replay.py."""
    path.parent.mkdir(parents=True, exist_ok=True)
    data = dict(run, world=str(world.path), observations=[m.encode() for m in run["observations"]],
                detections=[m.encode() for m in run["detections"]])
    path.write_bytes(pickle.dumps(data))


def load_run(path: Path):
    """(world, run) saved by save_run, the messages decoded again."""
    data = pickle.loads(Path(path).read_bytes())
    data["observations"] = [region_observation_t.decode(b) for b in data["observations"]]
    data["detections"] = [tag_detection_list_t.decode(b) for b in data["detections"]]
    return load_world(data.pop("world")), data


def local_from_world(world):
    """Odometry frame `local` = the chair's start pose (sim/simulator.py)."""
    x0, y0, yaw0 = world.start
    c, s = np.cos(yaw0), np.sin(yaw0)
    R = np.array([[c, s], [-s, c]])
    return lambda xy: (np.asarray(xy, float)[..., :2] - [x0, y0]) @ R.T


def true_pose_at(truth, utime):
    """The true pose (x, y, yaw) at utime, interpolated in SIM_GROUND_TRUTH."""
    t = np.array([u for u, *_ in truth])
    i = int(np.clip(np.searchsorted(t, utime), 1, len(t) - 1))
    (u0, *p0), (u1, *p1) = truth[i - 1], truth[i]
    f = float(np.clip((utime - u0) / max(u1 - u0, 1), 0.0, 1.0))
    p0, p1 = np.array(p0), np.array(p1)
    dyaw = (p1[2] - p0[2] + np.pi) % (2 * np.pi) - np.pi
    return np.array([p0[0] + f * (p1[0] - p0[0]), p0[1] + f * (p1[1] - p0[1]), p0[2] + f * dyaw])


def true_region(world, truth, utime):
    x, y, _ = true_pose_at(truth, utime)
    return world.region_at(x, y), (x, y)


def score(world, run):
    truth, obs = run["truth"], run["observations"]
    # region accuracy over observation time steps
    right, strict, wrong_xy, steps, unknown, unknowable, unknowable_said_unknown = 0, 0, [], 0, 0, 0, 0
    for o in obs:
        region, xy = true_region(world, truth, o.utime)
        if region is None:  # inside a wall's thickness: no true region
            continue
        steps += 1
        strict += o.region_type == region.type
        unknown += not o.region_type
        knowable = run["revealed"].get(region.id, np.inf) <= o.utime
        if not knowable:
            unknowable += 1
            unknowable_said_unknown += not o.region_type
        if o.region_type == region.type or (not knowable and not o.region_type):
            right += 1
        else:
            wrong_xy.append((xy, o.region_type or "?", region.type, o.utime))
    # true transitions: the region id changes along the true path
    changes, prev = [], None
    for u, x, y, _ in truth:
        r = world.region_at(x, y)
        if r is None:
            continue
        if prev is not None and r.id != prev.id:
            changes.append((u, r.type))
        prev = r
    latencies, missed = [], 0
    flagged = [(o.utime, o.region_type) for o in obs if o.transition]
    for k, (u, kind) in enumerate(changes):
        nxt = changes[k + 1][0] if k + 1 < len(changes) else np.inf
        hits = [fu for fu, ft in flagged if ft == kind and u - 1_000_000 <= fu < min(nxt, u + 5_000_000)]
        if hits:
            latencies.append((hits[0] - u) * 1e-6)
        else:
            missed += 1
    spurious = sum(1 for fu, ft in flagged
                   if not any(u - 1_000_000 <= fu < u + 5_000_000 and ft == kind for u, kind in changes))
    # tag position error within 5 m
    to_local = local_from_world(world)
    true_tag = {t.id: np.r_[to_local(tag_quad_centre(t, world)[:2]), tag_quad_centre(t, world)[2]]
                for t in world.tags()}
    true_world = {t.id: tag_quad_centre(t, world) for t in world.tags()}
    mounts = {c.channel: c for c in cameras_from_spec(load_chair_spec())}
    errors, own, far = [], [], 0
    for m in run["detections"]:
        body = body_to_world(true_pose_at(truth, m.utime))
        for d in m.detections:
            if np.linalg.norm(d.pos_camera) <= 5.0 and d.id in true_tag:
                errors.append(float(np.linalg.norm(np.array(d.pos_world) - true_tag[d.id])))
                p = body.compose(mounts[d.camera].mount).apply(d.pos_camera)
                own.append(float(np.linalg.norm(p - true_world[d.id])))
            else:
                far += 1
    errors, own = np.array(errors), np.array(own)
    return {
        "world": world.name, "sim_s": round(run["sim_s"], 1), "wall_s": round(run["wall_s"], 1),
        "regions_visited": run["visited"][: run["legs_reached"] + 1], "legs": run["legs"],
        "legs_reached": run["legs_reached"],
        "region_steps": steps, "region_accuracy": right / steps if steps else float("nan"),
        "region_accuracy_strict": strict / steps if steps else float("nan"),
        "region_unknown_steps": unknown, "unknowable_steps": unknowable,
        "unknowable_steps_said_unknown": unknowable_said_unknown,
        "transitions": len(changes), "transitions_missed": missed, "transitions_spurious": spurious,
        "latency_s_median": float(np.median(latencies)) if latencies else float("nan"),
        "latency_s_p90": float(np.percentile(latencies, 90)) if latencies else float("nan"),
        "latencies_s": [round(v, 3) for v in latencies],
        "tag_detections_within_5m": int(len(errors)), "tag_detections_beyond_5m": far,
        "tag_error_m_median": float(np.median(errors)) if len(errors) else float("nan"),
        "tag_error_m_p95": float(np.percentile(errors, 95)) if len(errors) else float("nan"),
        "tag_error_m_max": float(errors.max()) if len(errors) else float("nan"),
        "tag_share_under_0_15m": float(np.mean(errors < 0.15)) if len(errors) else float("nan"),
        "tag_error_true_pose_m_median": float(np.median(own)) if len(own) else float("nan"),
        "tag_error_true_pose_m_p95": float(np.percentile(own, 95)) if len(own) else float("nan"),
        "tag_error_true_pose_m_max": float(own.max()) if len(own) else float("nan"),
        "observer_counts": run["observer_counts"],
        **cpu_figures(run["cpu_ms"], run["sim_s"]),
        "wrong_stretches": wrong_stretches(wrong_xy, obs[0].utime if obs else 0),
        "_wrong": wrong_xy,
    }


def wrong_stretches(wrong, t0_us: int) -> list:
    """Consecutive wrong steps with the same answers, as [start s, end s, x, y, said, true]."""
    out = []
    for xy, said, true, u in wrong:
        t = round((u - t0_us) * 1e-6, 2)
        if out and out[-1][4:] == [said, true] and t - out[-1][1] < 0.15:
            out[-1][1] = t
        else:
            out.append([t, t, round(float(xy[0]), 2), round(float(xy[1]), 2), said, true])
    return out


def cpu_figures(cpu_ms: dict, sim_s: float) -> dict:
    walls, regions = (np.array(cpu_ms.get(k, [0.0])) for k in ("walls", "regions"))
    return {"region_logic_cpu_ms_per_sim_s": float((walls.sum() + regions.sum()) / max(sim_s, 1e-9)),
            "region_update_ms_mean": float(regions.mean()), "region_update_ms_p99": float(np.percentile(regions, 99)),
            "walls_ms_per_scan_mean": float(walls.mean())}


def plot(world, run, result, path: Path):
    import matplotlib
    matplotlib.use("Agg")
    import matplotlib.pyplot as plt
    fig, ax = plt.subplots(figsize=(10, 6))
    for a, b in world.wall_segments():
        ax.plot([a[0], b[0]], [a[1], b[1]], color="0.3", lw=1.5)
    for r in world.regions:
        c = r.centroid
        ax.text(c[0], c[1], r.type, ha="center", fontsize=7, color="0.4")
    tr = np.array([(x, y) for _, x, y, _ in run["truth"]])
    ax.plot(tr[:, 0], tr[:, 1], color="tab:blue", lw=1, label="true path")
    if result["_wrong"]:
        w = np.array([xy for xy, *_ in result["_wrong"]])
        ax.scatter(w[:, 0], w[:, 1], color="tab:red", s=8, zorder=3, label="wrong region type")
    ax.set_aspect("equal")
    ax.legend(loc="upper right", fontsize=8)
    ax.set_title(f"{world.name}: region accuracy {result['region_accuracy']:.1%}, "
                 f"transition latency median {result['latency_s_median']:.2f} s, "
                 f"tag error median {result['tag_error_m_median']:.3f} m")
    fig.tight_layout()
    fig.savefig(path, dpi=110)
    plt.close(fig)


def main() -> int:
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("worlds", nargs="*", help=f"world names or files (default: {', '.join(DEFAULT_WORLDS)} where present)")
    ap.add_argument("--regions", type=int, default=None, help="regions to visit per world (default all)")
    ap.add_argument("--max-sim-s", type=float, default=900.0, help="simulated seconds per world at most")
    ap.add_argument("--out", default="benchmarks/results/observer_quality", help="output directory")
    ap.add_argument("--fidelity", choices=("full", "fast"), default="full",
                    help="full: rendered images through the detector (the figures); fast: the "
                         "simulator's geometric detections, to try the region logic quickly")
    ap.add_argument("--record", metavar="DIR", default=None,
                    help="also save each world's run (the observer's inputs, ground truth) to "
                         "DIR/<world>.pkl for benchmarks/observer_replay.py")
    args = ap.parse_args()
    names = args.worlds or [w for w in DEFAULT_WORLDS if (WORLDS_DIR / f"{w}.yaml").exists()]
    missing = [w for w in (args.worlds or DEFAULT_WORLDS) if not Path(w).exists() and not (WORLDS_DIR / f"{w}.yaml").exists()]
    if missing:
        print(f"worlds not present (not run): {', '.join(missing)}")
    out = Path(args.out)
    out.mkdir(parents=True, exist_ok=True)
    results = []
    for name in names:
        world = load_world(name if Path(name).exists() else WORLDS_DIR / f"{name}.yaml")
        run = run_world(world, args.regions, args.max_sim_s, args.fidelity, record=bool(args.record))
        if args.record:
            save_run(run, world, Path(args.record) / f"{world.name}.pkl")
        res = score(world, run)
        plot(world, run, res, out / f"observer_quality_{world.name}.png")
        res.pop("_wrong")
        results.append(res)
        print(json.dumps({k: v for k, v in res.items() if k not in ("latencies_s", "wrong_stretches")}, indent=None))
    if results:
        steps = sum(r["region_steps"] for r in results)
        lat = [v for r in results for v in r["latencies_s"]]
        summary = {"region_accuracy": sum(r["region_accuracy"] * r["region_steps"] for r in results) / steps,
                   "latency_s_median": float(np.median(lat)) if lat else float("nan"),
                   "transitions": sum(r["transitions"] for r in results),
                   "transitions_missed": sum(r["transitions_missed"] for r in results),
                   "region_accuracy_strict": sum(r["region_accuracy_strict"] * r["region_steps"]
                                                 for r in results) / steps,
                   "tag_error_m_median": float(np.nanmedian([r["tag_error_m_median"] for r in results])),
                   "tag_error_true_pose_m_median": float(np.nanmedian([r["tag_error_true_pose_m_median"]
                                                                       for r in results]))}
        (out / "observer_quality.json").write_text(json.dumps({"fidelity": args.fidelity, "worlds": results,
                                                                "summary": summary}, indent=1))
        print("summary", json.dumps(summary))
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
