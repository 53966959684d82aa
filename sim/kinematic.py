"""The `kinematic` chair: no physics. It follows (v, omega) commands under the
chair's speed and acceleration limits (the CAN driver's own limit and ramp
functions, drivers/can_motor/kinematics.py), refuses any step that would
put its footprint into a wall or landmark of the floor plan, and keeps an
odometry estimate that drifts like wheel odometry.

Odometry drift: each step's travelled distance ds and turn dyaw are
observed as ds (1 + e_s) and dyaw (1 + e_y) + b |ds|, with e_s ~ N(0,
dist_noise^2), e_y ~ N(0, turn_noise^2) drawn per step from the seeded rng
and a fixed yaw bias b (rad per metre) drawn once: the slip and
wheel-diameter errors of differential-drive odometry. The odometry frame
`local` is the chair's start pose, as for the CAN driver's odometry.

Collisions: the footprint's outline must keep half a wall's thickness from
every wall centre line (the wall's face) and off every landmark; a step that
would bring it closer, and closer than before the step, is refused. So a
chair touching a wall can still back off, turn away or slide along it,
and only motion into the wall is stopped.
"""
from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from drivers.can_motor.kinematics import DriveLimits, integrate_odometry, limit_command, ramp_command
from procs.geometry import wrap_angle

from .floorgrid import build_grid

#: slope bound of FloorGrid.distance_at's bilinear interpolation of a Euclidean distance transform
LIPSCHITZ = math.sqrt(2.0)


@dataclass(frozen=True)
class OdometryNoise:
    dist_noise: float = 0.01       # relative, per step
    turn_noise: float = 0.02       # relative, per step
    yaw_bias_sigma: float = 0.002  # rad per metre, std of the fixed bias


def footprint_points(spec: dict, spacing: float = 0.1) -> np.ndarray:
    """(N, 2) points on the outline of the chair's footprint, body frame."""
    L, W = spec["base"]["length"], spec["base"]["width"]
    cx = spec["base"]["footprint_center_x"]
    xs = np.linspace(cx - L / 2, cx + L / 2, int(np.ceil(L / spacing)) + 1)
    ys = np.linspace(-W / 2, W / 2, int(np.ceil(W / spacing)) + 1)
    return np.concatenate([np.stack([xs, np.full_like(xs, -W / 2)], 1), np.stack([xs, np.full_like(xs, W / 2)], 1),
                           np.stack([np.full_like(ys, xs[0]), ys], 1), np.stack([np.full_like(ys, xs[-1]), ys], 1)])


class KinematicChair:
    def __init__(self, world, spec: dict, start_pose, rng: np.random.Generator,
                 noise: OdometryNoise = OdometryNoise()):
        self.limits = DriveLimits.from_spec(spec)
        self.track = float(spec["drive"]["track_width"])
        self.grid = build_grid(world, clearance=0.5 * world.wall_thickness, resolution=0.025)
        self.min_clearance = 0.5 * world.wall_thickness
        self.outline = footprint_points(spec)
        self.radius = float(np.linalg.norm(self.outline, axis=1).max())   # of the outline about the origin
        # tuples of Python floats, not arrays: the step's arithmetic is scalar, and a new array
        # per step and per reading cost more than the step's own sums
        self.pose = tuple(float(v) for v in start_pose)   # true x, y, yaw in the world
        self.odom = (0.0, 0.0, 0.0)                         # x, y, yaw in local
        self.v = self.omega = 0.0
        self.rng = rng
        self.noise = noise
        self.yaw_bias = float(rng.normal(0.0, noise.yaw_bias_sigma))
        self._draws = []                               # the steps' standard normals drawn ahead, last first
        self.collisions = 0
        self.distance = 0.0
        self._outline_at = None                        # (pose, outline clearance) last computed

    def clearance(self, pose) -> float:
        """Smallest distance (m) from the footprint's outline to a wall line or
        landmark; far from everything, the cheap lower bound (the body
        origin's distance less the outline's radius) stands in for it."""
        x, y, _ = pose
        centre = self.grid.distance_at_xy(x, y)
        if centre - self.radius > self.min_clearance + 0.05:
            return centre - self.radius
        return self._outline_clearance(pose)

    def _outline_clearance(self, pose) -> float:
        x, y, yaw = pose
        c, s = math.cos(yaw), math.sin(yaw)
        m = float(self.grid.distance_at(self.outline @ np.array([[c, s], [-s, c]]) + [x, y]).min())
        self._outline_at = (pose, m)
        return m

    def allowed(self, pose) -> bool:
        """May the chair step from self.pose to pose: clearance(pose) >= min_clearance,
        or no less than clearance(self.pose)?

        Decided exactly so, but without the outline where a bound settles it:
        the interpolated distance field is sqrt(2)-Lipschitz (between cell
        centres it changes by at most one cell per cell along each axis) and no
        outline point moves further than |dxy| + radius |dyaw|, so an outline
        clearance m at pose q is at least m - sqrt(2) (|dxy| + radius |dyaw|)
        at pose p. Along a corridor this skips most outline evaluations."""
        x, y, yaw = pose
        if self.grid.distance_at_xy(x, y) - self.radius > self.min_clearance + 0.05:
            return True
        if self._outline_at is not None:
            (qx, qy, qyaw), m = self._outline_at
            moved = math.hypot(x - qx, y - qy) + self.radius * abs(wrap_angle(yaw - qyaw))
            if m - LIPSCHITZ * moved >= self.min_clearance:
                return True
        candidate = self._outline_clearance(pose)
        return candidate >= self.min_clearance or candidate >= self.clearance(self.pose) - 1e-6

    def step(self, dt: float, v_cmd: float, omega_cmd: float, stop_now: bool = False) -> None:
        """Advance dt seconds towards the command (stop_now: a safety stop, zero at once)."""
        if stop_now:
            self.v = self.omega = 0.0
            return
        v, omega = limit_command(v_cmd, omega_cmd, self.limits, self.track)
        self.v, self.omega = ramp_command(self.v, self.omega, v, omega, dt, self.limits, self.track)
        half = 0.5 * self.omega * self.track * dt
        ds = self.v * dt
        if ds == 0.0 and half == 0.0:
            return
        x, y, yaw = self.pose
        new = integrate_odometry(x, y, yaw, ds - half, ds + half, self.track)
        if not self.allowed(new):
            # the chair does not move into the wall; like a chair scraping along
            # one, it keeps whichever of the travel or the turn is still free
            self.collisions += 1
            travel = integrate_odometry(x, y, yaw, ds, ds, self.track)
            turn = (x, y, wrap_angle(yaw + 2 * half / self.track))
            if ds and self.allowed(travel):
                new, self.omega, half = travel, 0.0, 0.0
            elif half and self.allowed(turn):
                new, self.v, ds = turn, 0.0, 0.0
            else:
                self.v = self.omega = 0.0
                return
        self.pose = new
        self.distance += abs(ds)
        n = self.noise
        if not self._draws:
            # 256 steps' draws in one call, the same values in the same order as two per step:
            # a numpy call per step cost more than the step's arithmetic
            self._draws = self.rng.standard_normal(512).tolist()[::-1]
        e_s, e_y = self._draws.pop(), self._draws.pop()
        ds_o = ds * (1.0 + n.dist_noise * e_s)
        dyaw_o = self.omega * dt * (1.0 + n.turn_noise * e_y) + self.yaw_bias * abs(ds)
        x, y, yaw = self.odom
        self.odom = (x + ds_o * math.cos(yaw + 0.5 * dyaw_o), y + ds_o * math.sin(yaw + 0.5 * dyaw_o),
                     wrap_angle(yaw + dyaw_o))
