"""The planner process: wires LCM channels to a Follower.

Subscribes SEMANTIC_MAP, OCCUPANCY_GRID, BEHAVIORS, POSE, LIDAR_FRONT/REAR;
publishes DRIVE_CMD at 20 Hz (zero when idle), PLANNER_STATUS per decision
(and at 1 Hz), NL_RESPONSE on arrival or giving up. A BEHAVIORS message for
a new command replaces the command being followed; one for the same command
(re-grounded on a changed map) updates its behaviour but keeps the step.
"""
import numpy as np
from chairlcm import drive_cmd_t, nl_response_t, planner_candidate_t, planner_status_t

from .. import channels
from ..chairspec import load_chair_spec
from ..runtime import Process
from .behaviour import behaviour_from_msg
from .belief import belief_from_msg
from .controller import ControlParams, lidar_points
from .follower import ARRIVED, FAILED, FOLLOWING, METHODS, Follower, FollowerParams
from .policy import DEFAULT_WEIGHTS, BeliefPolicy
from ..geometry import yaw_of

CONTROL_HZ = 20.0
MAX_STATUS_PATH = 200


class Planner(Process):
    """Belief-space planner: chooses actions over the map distribution and drives."""
    name = "planner"

    def __init__(self, bus, clock, method: str = "language", policy: BeliefPolicy | None = None,
                 params: FollowerParams | None = None, on_decision=None, name: str | None = None):
        super().__init__(bus, clock, name=name)
        spec = load_chair_spec()
        if policy is None and method != "known_map":
            policy = BeliefPolicy.load(DEFAULT_WEIGHTS)
        self.follower = Follower(method, policy, params, ControlParams.from_chair_spec(spec),
                                 on_decision=on_decision)
        self.lidar_mounts = {ch: spec["lidars"][ch] for ch in channels.LIDARS if ch in spec["lidars"]}
        self._reported = None
        self.subscribe(channels.SEMANTIC_MAP, self.on_map, readonly=True)
        self.subscribe(channels.OCCUPANCY_GRID, self.on_grid)
        self.subscribe(channels.BEHAVIORS, self.on_behaviors)
        self.subscribe(channels.POSE, self.on_pose)
        for ch in channels.LIDARS:
            self.subscribe(ch, self.on_lidar)
        self.every(1.0 / CONTROL_HZ, self.tick, name="control")
        self.every(1.0, self.publish_planner_status, name="planner_status", phase_s=0.5)

    @classmethod
    def add_arguments(cls, parser):
        parser.add_argument("--method", choices=METHODS, default="language",
                            help="how to follow directions (DESIGN.md): default language")
        parser.add_argument("--weights", default=str(DEFAULT_WEIGHTS),
                            help="policy weights (JSON from `chair planner train`)")
        parser.add_argument("--no-belief", action="store_true",
                            help="reason over the most likely map sample only")

    @classmethod
    def from_args(cls, bus, clock, args):
        policy = None if args.method == "known_map" else BeliefPolicy.load(args.weights, not args.no_belief)
        return cls(bus, clock, method=args.method, policy=policy, name=args.name)

    # -- inputs: a bad message raises ValueError, which the bus counts and reports --
    def on_map(self, channel, msg):
        if not msg.particles:
            raise ValueError("semantic map without particles")
        # converted only if a decision reads it: maps come at 2 Hz, decisions every few seconds
        self.follower.set_belief(lambda: belief_from_msg(msg))

    def on_grid(self, channel, msg):
        if msg.width <= 0 or msg.height <= 0 or msg.size != msg.width * msg.height \
                or len(msg.cells) != msg.size or not msg.resolution > 0:
            raise ValueError(f"grid {msg.width}x{msg.height} with {len(msg.cells)} cells "
                             f"and resolution {msg.resolution}: inconsistent")
        cells = np.asarray(msg.cells, np.int8).reshape(msg.height, msg.width)
        self.follower.set_grid(cells, msg.resolution, (msg.origin_x, msg.origin_y), msg.frontiers)

    def on_behaviors(self, channel, msg):
        behaviour = behaviour_from_msg(msg)
        f = self.follower
        if msg.command_id == f.command_id and f.state == FOLLOWING:
            f.behaviour = behaviour if len(behaviour.steps) == len(f.behaviour.steps) else f.behaviour
            return
        if msg.command_id == f.command_id and f.state in (ARRIVED, FAILED):
            return
        f.command(msg.command_id, behaviour, self.clock.now())
        self._reported = None

    def on_pose(self, channel, msg):
        self.follower.set_pose(float(msg.pos[0]), float(msg.pos[1]), yaw_of(msg.orientation))

    def on_lidar(self, channel, msg):
        m = self.lidar_mounts.get(channel)
        mount = msg.mount if any(msg.mount) else (m["x"], m["y"], np.radians(m["yaw"]))
        self.follower.set_obstacles(channel, lidar_points(msg.ranges, msg.rad0, msg.radstep, mount),
                                    self.clock.now())

    # -- timers ---------------------------------------------------------------------
    def tick(self):
        f = self.follower
        now = self.clock.now()
        if f.due(now):
            if f.decide(now) is not None:
                self.publish_planner_status()
        v, omega = f.control(now)
        cmd = drive_cmd_t()
        cmd.utime, cmd.v, cmd.omega, cmd.source = self.clock.now_us(), v, omega, self.name
        self.publish(channels.DRIVE_CMD, cmd)
        if f.state in (ARRIVED, FAILED) and self._reported != f.command_id:
            self._reported = f.command_id
            self.publish_planner_status()
            self.publish_response()

    def publish_response(self):
        f = self.follower
        msg = nl_response_t()
        msg.utime, msg.command_id = self.clock.now_us(), f.command_id
        msg.status = nl_response_t.STATUS_ARRIVED if f.state == ARRIVED else nl_response_t.STATUS_FAILED
        msg.text = ("I have arrived" if f.state == ARRIVED else f"I could not follow the direction: {f.message}")
        self.publish(channels.NL_RESPONSE, msg)

    def publish_planner_status(self):
        f = self.follower
        msg = planner_status_t()
        msg.utime, msg.command_id, msg.state, msg.method = self.clock.now_us(), f.command_id, f.state, f.method
        msg.step, msg.distance_m = f.step, f.distance_m
        rec = f.last
        msg.chosen_action = f.action.label if f.action is not None else (
            "stop" if f.state == ARRIVED else "")
        msg.decision_ms = rec.decision_ms if rec else 0.0
        for a, c in zip(rec.actions, rec.costs) if rec else ():
            cand = planner_candidate_t()
            cand.action, cand.cost, cand.end = a.label, float(c) if np.isfinite(c) else 1e9, [float(v) for v in a.end]
            msg.candidates.append(cand)
        msg.ncandidates = len(msg.candidates)
        path = f.path[:: max(1, len(f.path) // MAX_STATUS_PATH + 1)] if len(f.path) else f.path
        msg.path = [[float(x), float(y)] for x, y in path]
        msg.npath = len(msg.path)
        self.publish(channels.PLANNER_STATUS, msg)
