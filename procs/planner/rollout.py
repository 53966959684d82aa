"""One episode of direction following in composed simulation.

    from procs.planner.rollout import run_episode
    run = run_episode(world, direction, "language", seed=0)   # FORMATS.md run fields

composes, on one procs.runtime.Composition under a SimClock (compute time
charged): the simulator (kinematic; or fast, with the CAN motor driver on a
virtual CAN bus), the observer (detections mode),
the semantic mapper (for `known_map` the true map instead, see
`KnownMapSource`), the language process and the planner. It publishes the
direction on NL_COMMAND, runs until the planner declares stop or gives up,
or the limits of FORMATS.md (600 s, 10 x shortest_m of travel), and measures
the run on the simulator's ground truth. For `no_language` the mapper
never sees LANGUAGE_ANNOTATIONS (the language process's are not published).

DAgger passes an `expert` and `beta`: every decision the planner makes is
labelled by the expert (a Demo of its feature moments and the expert's
action), and with probability beta the expert's action is executed instead
of the policy's.
"""
import functools
import importlib
import math
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np
from chairlcm import nl_command_t

from .. import channels
from ..geometry import wrap_angle, yaw_of
from ..runtime import Bus, Composition, Process
from .expert import Expert
from .follower import FOLLOWING
from .learning import Demo
from .process import Planner
from .truemap import Frame, true_belief, true_grid_msg, wall_grid

MAX_TIME_S = 600.0
MAX_TRAVEL_FACTOR = 10.0
FIDELITIES = ("kinematic", "fast", "full")

# The other processes of the stack, by module and class (imported when an episode runs).
SIMULATOR = ("sim.simulator", "Simulator")
CAN_DRIVER = ("drivers.can_motor.driver", "CanMotorDriver")
OBSERVER = ("procs.observer.process", "Observer")
MAPPER = ("procs.mapper.process", "Mapper")
LANGUAGE = ("procs.language.process", "LanguageProcess")


@functools.lru_cache(maxsize=4)
def _load_language_model(model_dir: Path, stamp: tuple):
    from ..language.model import LanguageModel
    return LanguageModel.load(model_dir)


def language_model(model_dir=None):
    """The language model in model_dir (default: the committed one), loaded
    once per process while its files stay the same: loading took 2 s of
    every episode."""
    from ..language.model import MODEL_DIR
    model_dir = Path(model_dir or MODEL_DIR).resolve()
    stamp = tuple((f.name, f.stat().st_mtime_ns, f.stat().st_size) for f in sorted(model_dir.glob("*")))
    return _load_language_model(model_dir, stamp)


def _class(spec):
    module, name = spec
    try:
        return getattr(importlib.import_module(module), name)
    except (ImportError, AttributeError) as exc:
        raise RuntimeError(f"rollout needs {module}.{name}, which is not available: {exc}") from None


class WithoutAnnotations(Bus):
    """The language process's bus in `no_language` runs: LANGUAGE_ANNOTATIONS
    are not published, so the mapper never adds regions from language."""

    def publish(self, channel: str, msg) -> None:
        if channel != channels.LANGUAGE_ANNOTATIONS:
            super().publish(channel, msg)


class KnownMapSource(Process):
    """The `known_map` method's map: the true semantic map (one particle) and
    the true occupancy grid in the odometry frame, as the mapper would publish
    them, for a chair localized in the known map: the odometry frame drifts
    from the world (wheel slip), so the map is placed by the latest odometry
    pose (POSE) against the true one (SIM_GROUND_TRUTH) and moved again when
    the drift has changed. Without that, a true map fixed at the start pose
    lies 0.85 m beside the LIDAR's walls after 30 m (measured in stata_lobby)."""
    name = "known_map"
    MOVE_M, MOVE_RAD = 0.03, np.radians(0.3)     # re-place the map when the drift changes this much

    def __init__(self, bus, clock, world, frame: Frame, name: str | None = None):
        super().__init__(bus, clock, name=name)
        self.world, self.frame = world, frame
        self._fg = wall_grid(world)
        self._odom = self._true = None
        self._place(frame)
        self.subscribe(channels.POSE, self.on_pose)
        self.subscribe(channels.SIM_GROUND_TRUTH, self.on_truth)
        self.every(0.5, self.publish_map)
        self.every(1.0, self.publish_grid)

    def _place(self, frame: Frame) -> None:
        from .belief import belief_to_msg
        self.frame = frame
        self.map_msg = belief_to_msg(true_belief(self.world, frame))
        self.grid_msg = true_grid_msg(self.world, frame, fg=self._fg)

    def on_pose(self, channel, msg):
        self._odom = (msg.pos[0], msg.pos[1], yaw_of(msg.orientation))

    def on_truth(self, channel, msg):
        self._true = (msg.pos[0], msg.pos[1], yaw_of(msg.orientation))

    def _localize(self) -> None:
        if self._odom is None or self._true is None:
            return
        frame = Frame.relating(self._odom, self._true)
        if math.hypot(frame.x - self.frame.x, frame.y - self.frame.y) > self.MOVE_M or \
                abs(wrap_angle(frame.yaw - self.frame.yaw)) > self.MOVE_RAD:
            self._place(frame)

    def publish_map(self):
        self._localize()
        self.map_msg.utime = self.clock.now_us()
        self.publish(channels.SEMANTIC_MAP, self.map_msg)

    def publish_grid(self):
        self.grid_msg.utime = self.clock.now_us()
        self.publish(channels.OCCUPANCY_GRID, self.grid_msg)


@dataclass
class EpisodeLog:
    truth: list = field(default_factory=list)        # (utime, x, y, yaw) true poses
    responses: list = field(default_factory=list)
    travelled_m: float = 0.0                          # running path length of truth

    def add_truth(self, m) -> None:
        # A running sum: the stop check runs after every event, and summing the
        # whole path each time made long episodes quadratic.
        x, y = m.pos[0], m.pos[1]
        if self.truth:
            self.travelled_m += math.hypot(x - self.truth[-1][1], y - self.truth[-1][2])
        self.truth.append((m.utime, x, y, yaw_of(m.orientation)))


MISLED_SHARE = 0.5     # states where more of the belief grounds the step wrongly are not labelled


class DaggerHook:
    """on_decision hook: label each state with the expert's action, execute
    the expert's action with probability beta. A state whose belief grounds
    the step to the wrong observed region (Expert.misled) is acted on but
    not labelled: its label would teach the policy to leave its landmark.

    The expert knows the true map and the chair's true pose (true_pose(),
    the simulator's): action ends are moved from the drifting odometry frame
    into the world through the current odometry-to-true transform."""

    def __init__(self, expert: Expert, frame: Frame, beta: float, rng: np.random.Generator, true_pose=None):
        self.expert, self.frame, self.beta, self.rng = expert, frame, beta, rng
        self.true_pose = true_pose
        self.demos: list = []
        self.misled = 0        # states not labelled: the belief's landmark is the wrong region

    def _to_world(self, follower):
        if self.true_pose is None:
            return self.frame.to_world
        odom, true = follower.pose, np.asarray(self.true_pose(), float)
        here = Frame(*true)            # the true pose, seen as a frame
        there = Frame(*odom)           # the odometry pose in local
        return lambda xy: here.to_world(there.to_local(xy))

    def __call__(self, follower, record):
        if record.F is None or follower.method != "language":
            return None
        from copy import copy
        step = follower.current_step()
        final = all(s.action not in ("navigate", "traverse") for s in follower.behaviour.steps[follower.step + 1:])
        to_world = self._to_world(follower)
        world_actions = []
        for a in record.actions:
            w = copy(a)
            w.end = to_world(a.end)
            world_actions.append(w)
        label, regret = self.expert.judge(world_actions, to_world(follower.pose[:2]), step, follower.belief, final)
        if self.expert.misled(follower.belief, step, follower.pose[:2], to_world, final) > MISLED_SHARE:
            self.misled += 1
        else:
            self.demos.append(Demo(record.F, label, regret))
        return label if self.rng.random() < self.beta else None


def run_episode(world, direction, method: str, seed: int, fidelity: str = "kinematic",
                policy=None, expert: Expert | None = None, beta: float = 0.0,
                particles: int | None = None, charge_compute: bool = True,
                language_model_dir=None, true_map: bool = False, max_time_s: float = MAX_TIME_S) -> dict:
    """Follow one direction; return the FORMATS.md run fields (plus `collisions`,
    `decisions` and, with an expert, `demos`: the labelled states).
    language_model_dir: a language model other than the committed one.
    true_map: the planner gets the true map (KnownMapSource) instead of the
    mapper's distribution whatever the method (fast bootstrap training).
    max_time_s: give up after this long (FORMATS.md's limit by default;
    DAgger uses less: a stuck policy keeps visiting the same state)."""
    from sim.world import shortest_path_length
    if fidelity not in FIDELITIES:
        raise ValueError(f"rollout fidelity must be one of {FIDELITIES}, not {fidelity!r}")
    start = direction.start_pose(world)
    frame = Frame.of(start)
    shortest = float(shortest_path_length(world, start[:2], direction.goal, radius=direction.radius))
    rng = np.random.default_rng(seed)
    log = EpisodeLog()
    with Composition(charge_compute=charge_compute) as comp:
        if fidelity in ("fast", "full"):
            # pybullet physics; the motor controller and the CAN driver on a private virtual CAN bus
            import can
            channel = f"rollout-{direction.id}-{seed}-{id(comp)}"
            sim = comp.add(_class(SIMULATOR), world, start_pose=start, fidelity=fidelity, seed=seed,
                           can_bus=can.Bus(interface="virtual", channel=channel))
            comp.add(_class(CAN_DRIVER), can.Bus(interface="virtual", channel=channel))
        else:
            sim = comp.add(_class(SIMULATOR), world, start_pose=start, fidelity=fidelity, seed=seed)
        # full: the simulator's rendered camera images, the AprilTag detector on them
        comp.add(_class(OBSERVER), mode=_class((OBSERVER[0], "MODE_OF_FIDELITY"))[fidelity])
        if method == "known_map" or true_map:
            comp.add(KnownMapSource, world, frame)
        else:
            comp.add(_class(MAPPER), seed=seed, **({"n_particles": particles} if particles else {}))
        lkw = {"model": language_model(language_model_dir)}
        if method == "no_language":
            # language never reaches the mapper: its annotations are not put on the bus
            language = _class(LANGUAGE)(WithoutAnnotations(lc=comp.lc, name="language"), comp.clock, **lkw)
            comp.processes.append(language)
        else:
            comp.add(_class(LANGUAGE), **lkw)
        hook = DaggerHook(expert, frame, beta, rng, sim.true_pose) if expert is not None else None
        planner = comp.add(Planner, method=method, policy=policy, on_decision=hook)
        probe = comp.bus("rollout")
        probe.subscribe(channels.SIM_GROUND_TRUTH, lambda ch, m: log.add_truth(m))
        probe.subscribe(channels.NL_RESPONSE, lambda ch, m: log.responses.append(m))
        comp.run_for(1.0)                                  # sensors and maps come up
        cmd = nl_command_t()
        cmd.utime, cmd.id, cmd.text, cmd.source = comp.clock.now_us(), f"{direction.id}-{seed}", direction.text, "eval"
        t0 = comp.clock.now()
        n0, travelled0 = len(log.truth), log.travelled_m
        probe.publish(channels.NL_COMMAND, cmd)
        f = planner.follower

        def done():
            travelled = log.travelled_m - travelled0
            return (f.command_id == cmd.id and f.state != FOLLOWING) or \
                comp.clock.now() - t0 > max_time_s or travelled > MAX_TRAVEL_FACTOR * max(shortest, 1.0)

        while not done():
            comp.run_for(0.5, stop=done)
        elapsed = comp.clock.now() - t0
        collisions = int(sim.counts["collisions"])
    return episode_result(world, direction, method, seed, log.truth[n0:], f, cmd.id, elapsed, shortest,
                          collisions, hook)


def _travel(truth) -> float:
    if len(truth) < 2:
        return 0.0
    xy = np.array([(t[1], t[2]) for t in truth])
    return float(np.linalg.norm(np.diff(xy, axis=0), axis=1).sum())


def end_error(world, direction, xy) -> float:
    """Distance (m) from xy to the goal region's polygon (0 inside), or to the landmark or point."""
    from sim.geometry import distance_to_boundary
    kind, gid = next(iter(direction.goal.items()))
    if kind == "region":
        r = world.region_by_id(gid)
        return 0.0 if r.contains(*xy) else float(distance_to_boundary(xy, r.polygon))
    target = np.asarray(gid, float) if kind == "point" else next(l.at for l in world.landmarks if l.id == gid)
    return float(np.hypot(*(np.asarray(xy) - target)))


def episode_result(world, direction, method, seed, truth, follower, command_id, elapsed_s, shortest,
                   collisions, hook) -> dict:
    from ..tools.results import spl
    stopped = follower.command_id == command_id and follower.state != FOLLOWING and \
        follower.message == "arrived"
    end = truth[-1] if truth else (0, *direction.start_pose(world))
    err = end_error(world, direction, end[1:3])
    radius_ok = err <= (0.0 if "region" in direction.goal else direction.radius)
    success = bool(stopped and radius_ok)
    distance = _travel(truth)
    ms = np.array(follower.decision_ms) if follower.decision_ms else np.zeros(1)
    run = {"direction": direction.id, "world": world.name, "method": method, "seed": int(seed),
           "success": success, "stopped": bool(stopped),
           "stop_pose": [round(float(end[1]), 3), round(float(end[2]), 3), round(float(np.degrees(end[3])), 2)],
           "distance_m": round(distance, 3), "time_s": round(float(elapsed_s), 3),
           "end_error_m": round(err, 3), "shortest_m": round(shortest, 3),
           "spl": round(spl(success, shortest, distance), 4),
           "decision_ms_p50": round(float(np.percentile(ms, 50)), 3),
           "decision_ms_p99": round(float(np.percentile(ms, 99)), 3),
           "collisions": collisions, "decisions": int(follower.decisions),
           "outcome": follower.message or ("following" if follower.state == FOLLOWING else "")}
    if hook is not None:
        run["demos"], run["misled_states"] = hook.demos, hook.misled
    return run
