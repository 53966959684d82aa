"""The mapper process: wires channels to the semantic map filter and the
occupancy grid. No algorithm here.

    POSE                  latest chair pose (the pose of the next node); nodes in no
                          region while REGION_OBSERVATION is silent
    TAG_DETECTIONS        world positions of region tags (a region's wall samples)
    REGION_OBSERVATION    a filter step at each new node; sightings of other regions (regions
                          of the map once seen, from the chair's pose)
    LANGUAGE_ANNOTATIONS  annotations as observations (once per command)
    LIDAR_FRONT/REAR      occupancy grid, at most lidar_hz scans per scanner; its wall
                          direction orients the observed regions' boxes, and a corridor's
                          box reaches as far along it as the grid is seen free
    -> SEMANTIC_MAP every map_period_s (and after each command), OCCUPANCY_GRID every grid_period_s
"""
import bisect
import time
from collections import deque
from dataclasses import replace

import numpy as np

from .. import channels
from ..geometry import yaw_of
from ..observer.tag_pose import face_normal_xy
from ..runtime import Process
from .filter import FilterParams, SemanticMapFilter
from .messages import grid_message, semantic_map_message
from .occupancy import CORRIDOR_TYPES, GridParams, OccupancyGrid, corridor_axis, corridor_reach, scan_endpoints
from .relations import MODEL_PATH, RelationModel


class Mapper(Process):
    """Semantic mapper: particle filter over semantic maps, occupancy grid, frontiers."""
    name = "mapper"

    def __init__(self, bus, clock, n_particles: int = 100, seed: int = 0, model_path=MODEL_PATH,
                 map_period_s: float = 0.5, grid_period_s: float = 1.0, lidar_hz: float = 10.0,
                 lidar_max_range: float = 29.9, grid: GridParams | None = None,
                 params: FilterParams | None = None, observation_timeout_s: float = 1.0,
                 name: str | None = None):
        super().__init__(bus, clock, name=name)
        params = replace(params or FilterParams(), n_particles=n_particles)
        self.filter = SemanticMapFilter(RelationModel.load(model_path), params, seed)
        self.grid_params = grid or GridParams()
        self.grid: OccupancyGrid | None = None    # centred on the first pose
        self.pose: tuple[float, float, float] | None = None
        self.pose_times: deque = deque(maxlen=1000)    # the last ~20 s of POSE (utime, pose)
        self.tag_xy: dict[int, tuple[float, float]] = {}
        self.tag_facing: dict[int, np.ndarray] = {}   # tag id -> the xy direction its face looks
        self.lidar_period_us = int(1e6 / lidar_hz)
        self.lidar_max_range = lidar_max_range
        self.last_scan_us: dict[str, int] = {}
        self.counts = {"nodes": 0, "commands": 0, "scans": 0, "no_pose": 0}
        self.worst_update_ms = 0.0    # slowest filter update since the last status (measurement only)
        self.last_region_us: int | None = None
        self.observation_timeout_us = int(observation_timeout_s * 1e6)

        self.subscribe(channels.POSE, self.on_pose)
        self.subscribe(channels.TAG_DETECTIONS, self.on_tags)
        self.subscribe(channels.REGION_OBSERVATION, self.on_region)
        self.subscribe(channels.LANGUAGE_ANNOTATIONS, self.on_annotations)
        for chan in channels.LIDARS:
            self.subscribe(chan, self.on_lidar)
        self.every(map_period_s, self.publish_map, name="semantic_map")
        self.every(grid_period_s, self.publish_grid, name="occupancy_grid")

    @classmethod
    def add_arguments(cls, parser):
        parser.add_argument("--particles", type=int, default=100, help="number of particles (default 100)")
        parser.add_argument("--seed", type=int, default=0, help="rng seed of the filter")
        parser.add_argument("--model", default=str(MODEL_PATH), help="relation model (JSON)")
        parser.add_argument("--lidar-hz", type=float, default=10.0,
                            help="scans per second per LIDAR folded into the grid (default 10)")

    @classmethod
    def from_args(cls, bus, clock, args):
        return cls(bus, clock, n_particles=args.particles, seed=args.seed, model_path=args.model,
                   lidar_hz=args.lidar_hz, name=args.name)

    # -- inputs -------------------------------------------------------------------
    def on_pose(self, _chan, msg) -> None:
        self.pose = (float(msg.pos[0]), float(msg.pos[1]), yaw_of(msg.orientation))
        if not self.pose_times or msg.utime >= self.pose_times[-1][0]:
            self.pose_times.append((int(msg.utime), self.pose))
        # without region observations (no observer, or it stalled) the chair's
        # motion still makes nodes, in no region, so the planner has a path graph
        silent = self.last_region_us is None or msg.utime - self.last_region_us > self.observation_timeout_us
        if silent and self.filter.topo.needs_node(*self.pose):
            self.filter.add_node(*self.pose, "", False, 0.0, {})
            self.counts["nodes"] += 1
        if self.grid is None:
            self.grid = OccupancyGrid(self.pose[:2], self.grid_params)

    def on_tags(self, _chan, msg) -> None:
        for d in msg.detections:
            self.tag_xy[int(d.id)] = (float(d.pos_world[0]), float(d.pos_world[1]))
            facing = face_normal_xy(d.orientation_world)
            if facing is not None:
                self.tag_facing[int(d.id)] = facing

    def on_region(self, _chan, msg) -> None:
        if self.pose is None:
            self.counts["no_pose"] += 1
            return
        self.last_region_us = int(msg.utime)
        x, y, yaw = self.pose
        f = self.filter
        if f.topo.wants_node(x, y, yaw, msg.region_type, bool(msg.transition)):
            support = {t: self.tag_xy[t] for t in msg.tag_ids if t in self.tag_xy}
            t0 = time.perf_counter()
            nid = f.add_node(x, y, yaw, msg.region_type, bool(msg.transition), float(msg.confidence), support)
            rid = f.topo.node_region[nid]
            if msg.region_type in CORRIDOR_TYPES and rid >= 0 and self.grid is not None:
                found = corridor_axis(self.grid, (x, y), f.topo.regions[rid].angle)
                if found is not None:
                    angle, walls = found
                    f.extend_region(rid, corridor_reach(self.grid, (x, y), angle, self.lidar_max_range),
                                    walls, angle)
            self.worst_update_ms = max(self.worst_update_ms, (time.perf_counter() - t0) * 1e3)
            self.counts["nodes"] += 1
        if msg.nseen:
            f.add_sightings([(int(s.tag_id), s.region_type, float(s.pos[0]), float(s.pos[1]))
                             for s in msg.seen], float(msg.confidence), (x, y), self.tag_facing)

    def on_annotations(self, _chan, msg) -> None:
        if self.pose is None:
            self.counts["no_pose"] += 1
            raise ValueError(f"LANGUAGE_ANNOTATIONS {msg.command_id!r}: no POSE yet, cannot place it")
        sets = [(float(a.p), list(a.symbols)) for a in msg.sets]
        if self.filter.add_annotations(msg.command_id, sets, self.pose_at(msg.utime)):
            self.counts["commands"] += 1
            self.publish_map()

    def pose_at(self, utime: int) -> tuple[float, float, float]:
        """The chair's pose when the command was spoken (the relations are
        from where the speaker stood); the oldest kept if earlier, the latest if later."""
        times = [t for t, _ in self.pose_times]
        i = bisect.bisect_right(times, utime) - 1
        return self.pose_times[max(i, 0)][1] if self.pose_times else self.pose

    def on_lidar(self, chan, msg) -> None:
        if self.pose is None:
            self.counts["no_pose"] += 1
            return
        if msg.utime - self.last_scan_us.get(chan, -10 ** 18) < self.lidar_period_us:
            return
        self.last_scan_us[chan] = msg.utime
        origin, angles, ranges = scan_endpoints(np.asarray(msg.ranges), msg.rad0, msg.radstep,
                                                msg.mount, self.pose, self.lidar_max_range)
        self.grid.integrate(origin, angles, ranges, hit_limit=self.lidar_max_range)
        self.filter.topo.set_wall_axis(self.grid.wall_orientation())
        self.counts["scans"] += 1

    # -- outputs ------------------------------------------------------------------
    def publish_map(self) -> None:
        self.publish(channels.SEMANTIC_MAP, semantic_map_message(self.filter, self.clock.now_us()))

    def publish_grid(self) -> None:
        # Nothing before the first scan lands: a 0 x 0 grid is no map, and
        # the planner rejects it as malformed.
        if self.grid is not None and self.grid.known.any():
            self.publish(channels.OCCUPANCY_GRID, grid_message(self.grid, self.clock.now_us()))

    def publish_status(self) -> None:
        super().publish_status()
        self.worst_update_ms = 0.0

    def counters(self) -> str:
        c = self.counts
        return (f"nodes={c['nodes']} regions={len(self.filter.topo.regions)} commands={c['commands']} "
                f"scans={c['scans']} resamples={self.filter.resamples} no_pose={c['no_pose']} "
                f"worst_update_ms={self.worst_update_ms:.1f}")
