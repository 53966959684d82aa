"""Following one behaviour: the planner's state machine, without LCM.

The process feeds it the map distribution, the occupancy grid, the pose and
obstacles; it decides (policy argmin over A_t, eq. (15)) and controls (pure
pursuit). The three methods of DESIGN.md differ only in how an action is
chosen:

- `language`: the belief-space policy over the map distribution, once most
  of it places the step's target (`features.placed`: observed, or related
  to an observed region); until then the nearest frontier, as no_language;
- `known_map`: the true map is given; the step's target is grounded in it
  and the chair takes the shortest path into it, then stops;
- `no_language`: while no map sample holds the step's target, the nearest
  frontier (exploration); once one does, the policy.

A behaviour's steps run in order: navigate/traverse end when the chosen
action is stop (the policy's stop counts only where most of the belief has
the chair inside an observed region the step names: `arrival_belief`),
turn ends when the heading is reached, stop ends the behaviour (arrived).

Recovery (move_base's recovery behaviours, nav2's backup): a chair the
controller holds blocked for blocked_s backs out the way it came (the trail
of positions it drove through) by backup_m and decides again; after
max_recoveries back-outs in a row that did not free it the command fails.
How long the chair was held still and how many back-outs it took are in
`stalled_s` and `recoveries` and in every DecisionRecord.
"""
import time
from dataclasses import dataclass, field

import numpy as np

from .actions import Action, ActionParams, action_set
from .behaviour import Behaviour
from .belief import Belief
from .controller import ControlParams, ObstacleMemory, backout_command, sweep_clear, track
from .features import ground, grounded_share, placed
from .geometry import distance_to_boundaries, points_in_polygons, truncate_path
from .gridplan import PlanningGrid, distances_from, nearest_free_cell, planning_grid
from .policy import BeliefPolicy

METHODS = ("language", "known_map", "no_language")
IDLE, FOLLOWING, ARRIVED, FAILED = 0, 1, 2, 3
STATE_NAMES = {IDLE: "idle", FOLLOWING: "following", ARRIVED: "arrived", FAILED: "failed"}
_TURNS = {"left": np.pi / 2, "right": -np.pi / 2, "around": np.pi}


@dataclass
class FollowerParams:
    inflation_m: float = 0.30        # obstacles grow by this; the chair is 0.65 m wide, its
                                     # controller checks the whole footprint against the LIDARs
    plan_resolution: float = 0.1     # m per planning cell
    pad_m: float = 4.0               # unknown space added around the grid
    unknown_cost: float = 0.3        # extra cost per metre through unknown space
    step_m: float = 3.0              # drive at most this far along an action before deciding again
    replan_s: float = 8.0            # decide again at least this often while driving: the action is
                                     # executed (paper: "after executing the action ... we repeat"); a
                                     # decision every 2 s swung the chair between frontiers of nearly
                                     # equal cost, turning in place, for minutes (po-01 seeds 0 and 3)
    max_time_s: float = 600.0        # give up after this long on one command
    blocked_s: float = 1.5           # after being blocked this long, back out and decide again
    stuck_s: float = 2.0             # ... or after commanding motion this long that odometry does not show
    stuck_m: float = 0.02            # (moved less than this, turned less than stuck_rad: a contact the
    stuck_rad: float = 0.03          # LIDARs do not see, below their plane or in their blind flanks)
    backup_m: float = 0.5            # ... backing out this far along the way the chair came
    backup_s: float = 8.0            # ... for at most this long (turning its rear to that way included)
    backup_speed: float = 0.15       # m/s
    max_recoveries: int = 4          # back-outs in a row that did not free the chair: the command fails
    free_m: float = 1.0              # driven this far after a back-out, the chair is free again
    trail_m: float = 3.0             # how much of the way the chair came is kept to back out along
    trail_step_m: float = 0.05       # a position is added to the trail this far from the last one
    avoid_blocked_s: float = 30.0    # after backing up, leave out actions ending near the blocked one's end
    avoid_blocked_m: float = 0.5     # ... this near
    avoid_reached_m: float = 0.75    # leave out actions ending this near an end an earlier action of
                                     # the step brought the chair to (a memoryless policy swung between
                                     # two such ends 1.2 m apart in the start office for 250 s, po-01)
    arrive_depth_m: float = 1.4      # known_map: stop this far inside the target (odometry drifts)
    placed_belief: float = 0.5       # language: explore as no_language does until this share of the
                                     # belief has the step's target observed or related to an observed region
    stop_belief: float = 0.5         # language, no_language: stop only where at least this share of
                                     # the belief has the chair inside an observed region the step names
    actions: ActionParams = field(default_factory=ActionParams)


@dataclass
class DecisionRecord:
    """What one decision saw and chose (PLANNER_STATUS, DAgger)."""
    actions: list
    costs: np.ndarray
    chosen: int
    F: np.ndarray | None
    decision_ms: float
    step: int
    stalled_s: float = 0.0          # the follower's stalled_s and recoveries when it decided
    recoveries: int = 0


class Follower:
    def __init__(self, method: str = "language", policy: BeliefPolicy | None = None,
                 params: FollowerParams | None = None, control: ControlParams | None = None,
                 on_decision=None):
        if method not in METHODS:
            raise ValueError(f"method must be one of {', '.join(METHODS)}, not {method!r}")
        if method != "known_map" and policy is None:
            raise ValueError(f"method {method} needs a policy")
        self.method, self.policy = method, policy
        self.params = params or FollowerParams()
        self.control_params = control or ControlParams()
        #: on_decision(follower, record) -> index to execute or None (DAgger's expert hook)
        self.on_decision = on_decision
        self._grid: PlanningGrid | None = None
        self._grid_key, self._grid_cells = None, None
        self.frontiers = np.zeros((0, 2))
        self._belief: Belief | None = None
        self._make_belief = None
        self.pose = None
        self.obstacles = np.zeros((0, 2))
        self.memory = ObstacleMemory()
        self._far = {}              # scanner -> its latest scan's points beyond the memory's radius
        self.trail = np.zeros((0, 2))   # positions driven through, oldest first (kept across commands)
        self.reset()

    # -- inputs ------------------------------------------------------------------
    def reset(self):
        self.state = IDLE
        self.command_id, self.behaviour, self.step = "", None, 0
        self.path = np.zeros((0, 2))
        self.action: Action | None = None
        self.last: DecisionRecord | None = None
        self.distance_m = 0.0
        self.started_s = self.decided_s = self.blocked_since_s = self.backup_until_s = None
        self.backup_from = None     # where the back-out began
        self.stalled_s = 0.0        # held still by the sweep check with a path to drive
        self.recoveries = 0         # back-outs this command
        self.recovery_streak = 0    # ... in a row, without the chair driving free_m in between
        self.free_from_m = 0.0      # distance_m when the last back-out ended
        self._tick_s = None
        self._commanded = None      # (since s, pose then) while commanding motion
        self.turn_goal = None
        self.blocked_ends = []      # (end xy, until s): ends the chair could not reach
        self.reached_ends = []      # ends of the current step's actions the chair reached
        self.v = 0.0
        self.decisions = 0
        self.decision_ms = []
        self.message = ""

    def set_grid(self, cells, resolution, origin, frontiers=()) -> None:
        """The latest occupancy grid; planned on when a decision first needs it
        (grids come at 1 Hz, decisions every few seconds)."""
        self.frontiers = np.asarray(frontiers, float).reshape(-1, 2)
        key = (float(resolution), tuple(np.asarray(origin, float)), np.shape(cells))
        if self._grid_cells is not None and key == self._grid_key and np.array_equal(cells, self._grid_cells):
            return      # the same grid again (the known map's, or no new scans): keep its caches
        self._grid_key, self._grid_cells, self._grid = key, np.array(cells, copy=True), None

    @property
    def grid(self) -> PlanningGrid | None:
        if self._grid is None and self._grid_cells is not None:
            resolution, origin, _ = self._grid_key
            self._grid = planning_grid(self._grid_cells, resolution, origin, inflation_m=self.params.inflation_m,
                                       plan_resolution=self.params.plan_resolution,
                                       pad_m=self.params.pad_m, unknown_cost=self.params.unknown_cost)
        return self._grid

    def set_belief(self, belief) -> None:
        """The latest map distribution: a Belief, or a function that makes one,
        called once when a decision first reads it."""
        if callable(belief):
            self._belief, self._make_belief = None, belief
        else:
            self._belief, self._make_belief = belief, None

    @property
    def belief(self) -> Belief | None:
        if self._make_belief is not None:
            self._belief, self._make_belief = self._make_belief(), None
        return self._belief

    def set_pose(self, x, y, yaw) -> None:
        if self.pose is not None and self.state == FOLLOWING:
            self.distance_m += float(np.hypot(x - self.pose[0], y - self.pose[1]))
        self.pose = np.array([x, y, yaw], float)
        # Not while backing out: the trail is the way back, and what the chair backs over is cut off after.
        if self.backup_until_s is None and (len(self.trail) == 0 or
                                            np.hypot(*(self.trail[-1] - self.pose[:2])) >= self.params.trail_step_m):
            self.trail = _last_metres(np.vstack([self.trail, self.pose[:2]]), self.params.trail_m)

    def set_obstacles(self, scanner: str, points_body: np.ndarray, now_s: float) -> None:
        """One scanner's latest scan (body frame). The obstacles are every
        scanner's latest points beyond the memory's radius and what the
        LIDARs saw within it in the last seconds (ObstacleMemory: the
        chair's blind flanks), the latest scans included."""
        if self.pose is None:
            return
        self.memory.add(points_body, self.pose, now_s)
        self._far[scanner] = points_body[np.hypot(points_body[:, 0], points_body[:, 1]) >= self.memory.radius_m]
        self.obstacles = np.concatenate([*self._far.values(), self.memory.body_points(self.pose)])

    def command(self, command_id: str, behaviour: Behaviour, now_s: float) -> None:
        """A new command replaces the old one."""
        self.reset()
        self.command_id, self.behaviour = command_id, behaviour
        self.state, self.started_s = FOLLOWING, now_s

    # -- deciding ------------------------------------------------------------------
    @property
    def ready(self) -> bool:
        return self._grid_cells is not None and (self._belief is not None or self._make_belief is not None) \
            and self.pose is not None

    def current_step(self):
        return self.behaviour.steps[self.step] if self.behaviour else None

    def _finish(self, state: int, message: str) -> None:
        self.state, self.message = state, message
        self.path, self.action, self.v = np.zeros((0, 2)), None, 0.0

    def _advance(self, now_s: float) -> None:
        self.step += 1
        self.path, self.action, self.reached_ends = np.zeros((0, 2)), None, []
        nxt = self.current_step()
        if nxt is None or nxt.action == "stop":
            self._finish(ARRIVED, "arrived")
        elif nxt.action == "turn":
            self.turn_goal = self.pose[2] + _TURNS[nxt.direction]

    def _choose(self, actions, step, chair_xy) -> tuple | None:
        """(index, costs, F) under this follower's method; None when exploring
        finds nowhere left to go, or known_map no action into its target."""
        if self.method == "known_map":
            target = ground(self.belief.samples[0], step.target, chair_xy)
            if target is None:
                return 0, np.zeros(len(actions)), None
            if _depth(chair_xy, target.extent) >= self.params.arrive_depth_m or \
                    (_depth(chair_xy, target.extent) > 0 and not any(a.region_id == target.id for a in actions)):
                return 0, np.zeros(len(actions)), None
            costs = np.array([a.length if a.region_id == target.id else np.inf for a in actions])
            costs[0] = np.inf
            if not np.isfinite(costs).any():
                return None     # the target's actions were left out where the chair was blocked (not: stop)
            return int(np.argmin(costs)), costs, None
        if self.method == "no_language" and not any(
                ground(s, step.target, chair_xy) is not None for s in self.belief.samples):
            return _explore(actions)
        if self.method == "language" and \
                grounded_share(self.belief, step.target, chair_xy, placed) < self.params.placed_belief:
            return _explore(actions)
        d = self.policy.decide(actions, self.belief, step, self.behaviour, chair_xy)
        index = d.index
        if actions[index].kind == "stop" and \
                arrival_belief(self.belief, step.target, chair_xy) < self.params.stop_belief:
            index = int(np.argmin(np.where([a.kind == "stop" for a in actions], np.inf, d.costs)))
        return index, d.costs, d.F

    def _reachable(self, actions, now_s: float) -> list:
        """actions without those ending where the chair was just blocked (an
        end beside a wall the planning grid allows but the rectangular chair
        cannot reach would be chosen again from where the chair backed up to:
        move_base's recovery, clear the goal that failed), nor where an
        earlier action of this step brought it: from there the chair has
        seen what it could, and the policy, which has no memory, would
        otherwise go back and forth between two such ends. Stop is always
        kept; when no other action is left, every action is."""
        self.blocked_ends = [(xy, t) for xy, t in self.blocked_ends if t > now_s]
        avoid = [(xy, self.params.avoid_blocked_m) for xy, _ in self.blocked_ends] + \
            [(xy, self.params.avoid_reached_m) for xy in self.reached_ends]
        if not avoid:
            return actions
        ends, radius = np.array([xy for xy, _ in avoid]), np.array([r for _, r in avoid])
        kept = [a for a in actions if a.kind == "stop" or (np.hypot(*(ends - a.end).T) > radius).all()]
        return kept if any(a.kind != "stop" for a in kept) else actions

    def decide(self, now_s: float) -> DecisionRecord | None:
        """Choose the next action of the current step (None if nothing to decide)."""
        if self.state != FOLLOWING or not self.ready:
            return None
        if now_s - self.started_s > self.params.max_time_s:
            self._finish(FAILED, f"gave up after {self.params.max_time_s:.0f} s")
            return None
        step = self.current_step()
        if step.action == "stop":
            self._finish(ARRIVED, "arrived")
            return None
        if step.action == "turn":
            return None
        # made here if this is the first decision to read them, but not timed in decision_ms,
        # which stays the decision's own time, as when they were made on arrival
        grid, belief = self.grid, self.belief
        t0 = time.perf_counter()
        chair_xy = self.pose[:2]
        src = nearest_free_cell(grid, chair_xy)
        if src is None:
            self._finish(FAILED, "the chair is boxed in on the occupancy grid")
            return None
        field = distances_from(grid, src)
        every = action_set(belief, field, chair_xy, self.frontiers, self.params.actions)
        actions = self._reachable(every, now_s)
        choice = self._choose(actions, step, chair_xy)
        if choice is None and len(actions) < len(every):
            # the ends the chair was blocked short of were all that was left: try them again
            actions = every
            choice = self._choose(actions, step, chair_xy)
        if choice is None:
            self._finish(FAILED, f"nothing left to explore, and no {step.target} seen")
            return None
        index, costs, F = choice
        record = DecisionRecord(actions, costs, index, F, (time.perf_counter() - t0) * 1e3, self.step,
                                self.stalled_s, self.recoveries)
        if self.on_decision is not None:
            override = self.on_decision(self, record)
            if override is not None:
                record.chosen = index = int(override)
        self.last, self.decided_s = record, now_s
        self.decisions += 1
        self.decision_ms.append(record.decision_ms)
        chosen = actions[index]
        if chosen.kind == "stop":
            self._advance(now_s)
        else:
            self.action = chosen
            self.path = truncate_path(chosen.path, self.params.step_m)
        return record

    # -- driving ---------------------------------------------------------------------
    def due(self, now_s: float) -> bool:
        """A decision is due: no path, or replan_s since the last one (not while backing up)."""
        if self.state != FOLLOWING or not self.ready or self.backup_until_s is not None:
            return False
        step = self.current_step()
        if step is not None and step.action == "turn":
            return False
        return len(self.path) == 0 or self.decided_s is None or now_s - self.decided_s >= self.params.replan_s

    def control(self, now_s: float) -> tuple:
        """(v, omega) for this control tick."""
        dt = now_s - self._tick_s if self._tick_s is not None else 0.0
        self._tick_s = now_s
        if self.state != FOLLOWING or self.pose is None:
            self.v = 0.0
            return 0.0, 0.0
        step = self.current_step()
        if step is not None and step.action == "turn":
            return self._turn(step, now_s)
        if self.backup_until_s is not None:
            return self._back_out(now_s)
        if len(self.path) == 0:
            self.v = 0.0
            return 0.0, 0.0
        cmd = track(self.pose, self.path, self.obstacles, self.v, self.control_params)
        if cmd.done:
            if self.action is not None and np.array_equal(self.path[-1], self.action.end):
                self.reached_ends.append(self.action.end.copy())
            self.path = np.zeros((0, 2))
        if cmd.blocked:
            if cmd.v == 0.0 and cmd.omega == 0.0:
                self.stalled_s += dt
            self.blocked_since_s = self.blocked_since_s if self.blocked_since_s is not None else now_s
            if now_s - self.blocked_since_s > self.params.blocked_s:
                self._start_back_out(now_s)
                return 0.0, 0.0
        else:
            self.blocked_since_s = None
        if self._stuck(cmd.v, cmd.omega, now_s):
            self._start_back_out(now_s)
            return 0.0, 0.0
        self.v = cmd.v
        return cmd.v, cmd.omega

    def _stuck(self, v: float, omega: float, now_s: float) -> bool:
        """Whether the chair has been commanded (v, omega) for stuck_s without
        odometry showing it move stuck_m or turn stuck_rad. The sweep check
        sees only what the LIDARs see: a chair pressed against something
        else turned against it forever (po-01 at kinematic, 600 s, its front
        corner on a jamb the LIDAR saw 5 cm off; on the chair, a low step
        below the scan plane)."""
        if abs(v) < 0.02 and abs(omega) < 0.05:
            self._commanded = None
            return False
        if self._commanded is None:
            self._commanded = (now_s, self.pose.copy())
            return False
        since, then = self._commanded
        moved = np.hypot(*(self.pose[:2] - then[:2])) >= self.params.stuck_m or \
            abs(np.angle(np.exp(1j * (self.pose[2] - then[2])))) >= self.params.stuck_rad
        if moved:
            self._commanded = (now_s, self.pose.copy())
            return False
        if now_s - since < self.params.stuck_s:
            return False
        self._commanded = None
        return True

    def _start_back_out(self, now_s: float) -> None:
        """Back out, or fail when max_recoveries back-outs in a row left the
        chair where it could not drive free_m."""
        self.blocked_since_s, self.v = None, 0.0
        if self.distance_m - self.free_from_m >= self.params.free_m:
            self.recovery_streak = 0
        if self.recovery_streak >= self.params.max_recoveries:
            self._finish(FAILED, f"blocked: {self.recovery_streak} back-outs in a row did not free the chair "
                                 f"(held still {self.stalled_s:.0f} s)")
            return
        self.recovery_streak += 1
        self.recoveries += 1
        self._commanded = None
        self.backup_until_s, self.backup_from = now_s + self.params.backup_s, self.pose[:2].copy()
        if self.action is not None:
            self.blocked_ends.append((self.action.end.copy(), now_s + self.params.avoid_blocked_s))

    def _back_out(self, now_s: float) -> tuple:
        """(v, omega) backing out along the trail until backup_m from where
        it began, backup_s, or nothing is clear; then the chair decides again
        from where it is."""
        cmd = None
        if now_s < self.backup_until_s and np.hypot(*(self.pose[:2] - self.backup_from)) < self.params.backup_m:
            cmd = backout_command(self.pose, self.trail, self.obstacles, self.params.backup_speed,
                                  self.control_params)
        if cmd is not None:
            self.v = cmd[0]
            return cmd
        self.backup_until_s = self.backup_from = None
        self.v, self.path, self.free_from_m = 0.0, np.zeros((0, 2)), self.distance_m
        if len(self.trail):
            # the part of the way the chair backed over now lies ahead of it
            self.trail = self.trail[:int(np.argmin(np.hypot(*(self.trail - self.pose[:2]).T))) + 1]
        return 0.0, 0.0

    def _turn(self, step, now_s: float) -> tuple:
        """(0, omega) turning in place to the step's heading. The goal heading
        is set when the step begins (here, for a behaviour that starts with
        a turn: no earlier step's end set it). A turn the chair cannot make,
        a wall within the sweep of its corners, is given up after blocked_s:
        the next step plans from the heading the chair has."""
        if self.turn_goal is None:
            self.turn_goal = self.pose[2] + _TURNS[step.direction]
        err = float(np.angle(np.exp(1j * (self.turn_goal - self.pose[2]))))
        w = float(np.clip(2.0 * err, -self.control_params.max_yaw_rate, self.control_params.max_yaw_rate))
        if abs(err) >= 0.1 and sweep_clear(self.obstacles, 0.0, w, self.control_params):
            self.blocked_since_s = None
            return 0.0, w
        if abs(err) >= 0.1:
            self.blocked_since_s = self.blocked_since_s if self.blocked_since_s is not None else now_s
            if now_s - self.blocked_since_s <= self.params.blocked_s:
                return 0.0, 0.0
        self.turn_goal = self.blocked_since_s = None
        self._advance(now_s)
        return 0.0, 0.0


def _last_metres(path: np.ndarray, metres: float) -> np.ndarray:
    """The end of path (oldest first) that is at most metres long."""
    if len(path) < 2:
        return path
    back = np.concatenate([[0.0], np.cumsum(np.linalg.norm(np.diff(path[::-1], axis=0), axis=1))])
    return path[len(path) - int(np.searchsorted(back, metres, side="right")):]


def _explore(actions) -> tuple | None:
    """The nearest frontier; without one the nearest visited node, then the
    nearest place or region: exploring never stops the chair (all costs
    infinite, argmin took stop, and no_language "arrived" 9 m from the start
    when no frontier lay 1 m beyond the chair). None if no action moves it."""
    for kinds in (("frontier",), ("node",), ("place", "region")):
        costs = np.array([a.length if a.kind in kinds else np.inf for a in actions])
        if np.isfinite(costs).any():
            return int(np.argmin(costs)), costs, None
    return None


def arrival_belief(belief: Belief, ref, chair_xy) -> float:
    """The share of the belief in which the chair stands inside an observed
    region that ref names. The policy's stop is weighed over every sample,
    hypotheses too, and stopped the chair inside hypothesized kitchens that
    the observer, reporting a hallway there, had already contradicted (the
    whole-corpus eval at cfbb637: 26 of language's 42 failures declared
    arrival outside the goal, gen_01's "go to the kitchen" 11 m from it).
    A hypothesis is only where to look; arriving is in a region seen."""
    if ref is None:
        return 1.0
    return grounded_share(belief, ref, chair_xy, lambda r, _: r.observed and _depth(chair_xy, r.extent) > 0)


def _depth(xy, poly) -> float:
    """How far (m) xy lies inside poly; 0 outside."""
    p, q = np.asarray(xy, float)[None], np.asarray(poly, float)[None]
    return float(distance_to_boundaries(p, q)[0, 0]) if points_in_polygons(p, q)[0, 0] else 0.0
