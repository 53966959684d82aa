"""The local controller: pure pursuit along the global path, slowed and
stopped for what the LIDARs see.

`track(pose, path, obstacles, ...)` is one control step: it picks the point
`lookahead_m` ahead along the path, turns in place when that point is far
off the heading, otherwise drives on the arc through it (omega = 2 v sin(alpha)
/ L), with the forward speed capped by the curvature, by the braking distance
to the nearest obstacle in the chair's swept corridor (and linearly
over a slow zone before it), and by the distance
left to the path's end; accelerations respect the chair's limits. Every
command is then checked against the LIDAR points over a short horizon
(`sweep_clear`: the rectangular footprint's corners, not only the corridor
ahead); a command that would touch is reduced to turning only, driving
only, or standing still.

`backout_command(pose, trail, obstacles, ...)` is the recovery from a
chair the sweep check holds still (turned inside a door, every command
touches a jamb): pure pursuit in reverse back along the positions it came
through, else straight back, each command checked by the same sweep of the
whole footprint, its rear included, grown by a smaller margin.
"""
from dataclasses import dataclass

import numpy as np


@dataclass
class ControlParams:
    max_speed: float = 1.0           # m/s (below the chair's limit: indoors)
    max_yaw_rate: float = 1.0        # rad/s
    max_accel: float = 0.8           # m/s^2
    max_decel: float = 1.5           # m/s^2
    lookahead_m: float = 0.5
    turn_in_place_rad: float = 0.4   # heading error above which the chair turns on the spot
    goal_tolerance_m: float = 0.25
    half_width_m: float = 0.33       # chair's half width
    front_m: float = 0.65            # body x of the chair's front edge
    rear_m: float = -0.45            # body x of the chair's rear edge
    body_margin_m: float = 0.02      # a LIDAR point this close to the footprint counts as contact
    backout_margin_m: float = 0.01   # ... when backing out of a wedge: a chair turned inside a door can
                                     # stand with a jamb within body_margin_m, where every command touches
    horizon_s: float = 0.6           # how far ahead a command is checked against the LIDAR points
    side_margin_m: float = 0.10      # extra corridor width each side (slows, never stops, the chair)
    creep_speed: float = 0.2         # m/s past obstacles in that margin only
    stop_gap_m: float = 0.25         # stand still when an obstacle is this close ahead of the front
    slow_zone_m: float = 1.5         # slow down linearly over this gap beyond stop_gap_m
    dt: float = 0.05                 # s, control period (20 Hz)

    @classmethod
    def from_chair_spec(cls, spec: dict, **overrides) -> "ControlParams":
        lim, base = spec["limits"], spec["base"]
        cx = base.get("footprint_center_x", 0.0)
        p = cls(max_speed=min(1.0, lim["max_speed"]), max_yaw_rate=min(1.0, lim["max_yaw_rate"]),
                max_accel=lim["max_accel"], max_decel=lim["max_decel"],
                half_width_m=0.5 * base["width"], front_m=cx + 0.5 * base["length"],
                rear_m=cx - 0.5 * base["length"])
        for k, v in overrides.items():
            setattr(p, k, v)
        return p


@dataclass
class Command:
    v: float
    omega: float
    done: bool = False          # the path's end is reached
    blocked: bool = False       # an obstacle stops the chair


def lidar_points(ranges, rad0: float, radstep: float, mount, max_range: float = 30.0) -> np.ndarray:
    """(N, 2) body-frame points of one planar scan (invalid returns dropped)."""
    r = np.asarray(ranges, float)
    ang = rad0 + radstep * np.arange(len(r))
    ok = (r > 0.05) & (r <= max_range) & np.isfinite(r)
    mx, my, myaw = mount
    a = ang[ok] + myaw
    return np.stack([mx + r[ok] * np.cos(a), my + r[ok] * np.sin(a)], axis=1)


def to_body(pose, x, y) -> tuple:
    """Local-frame x, y (scalars or arrays) in the body frame at pose (x, y, yaw)."""
    dx, dy = x - pose[0], y - pose[1]
    c, s = np.cos(pose[2]), np.sin(pose[2])
    return c * dx + s * dy, -s * dx + c * dy


def lookahead_point(xy, path: np.ndarray, lookahead_m: float) -> tuple:
    """(point lookahead_m along path past the closest point, distance left to the end)."""
    if len(path) == 1:
        return path[0], float(np.hypot(*(path[0] - xy)))
    seg = np.diff(path, axis=0)
    seglen = np.linalg.norm(seg, axis=1)
    s = np.concatenate([[0.0], np.cumsum(seglen)])
    rel = xy - path[:-1]
    t = np.clip((rel * seg).sum(1) / np.maximum(seglen ** 2, 1e-12), 0, 1)
    proj = path[:-1] + t[:, None] * seg
    k = int(np.argmin(np.linalg.norm(proj - xy, axis=1)))
    s_here = s[k] + t[k] * seglen[k]
    s_goal = min(s_here + lookahead_m, s[-1])
    pt = np.array([np.interp(s_goal, s, path[:, 0]), np.interp(s_goal, s, path[:, 1])])
    return pt, float(s[-1] - s_here + np.hypot(*(proj[k] - xy)))


def obstacle_clearance(points_body: np.ndarray, p: ControlParams, side_m: float) -> float:
    """Free distance (m) ahead of the chair's front edge in the corridor
    half_width_m + side_m either side of its centre line."""
    if len(points_body) == 0:
        return np.inf
    x, y = points_body[:, 0], points_body[:, 1]
    ahead = (x > p.front_m - 0.05) & (np.abs(y) < p.half_width_m + side_m)
    return float(x[ahead].min() - p.front_m) if ahead.any() else np.inf


class ObstacleMemory:
    """LIDAR points near the chair, held in the odometry frame on a cell_m
    lattice (newest point per cell), until the chair has moved keep_m
    (travel plus turn_radius_m times the turn) since they were seen, or
    after keep_s.

    The two 270-degree scanners at the chair's front and back leave its
    flanks blind: a door jamb beside the chair's middle is seen only before
    the chair reaches it. Remembered, the footprint sweep still keeps a
    chair that turns in the doorway off it (as a costmap's obstacle layer
    keeps what the sensor no longer sees). Forgetting by motion, not by
    time: a chair standing or turning slowly by a wall for longer than a
    couple of seconds forgot it and turned into it (po-01: minutes of wall
    contact in the kinematic simulator). keep_s still lets a person who
    walked past the flank be forgotten."""

    def __init__(self, keep_m: float = 3.0, keep_s: float = 30.0, radius_m: float = 2.0,
                 cell_m: float = 0.05, turn_radius_m: float = 0.6):
        self.keep_m, self.keep_s, self.radius_m, self.cell_m = keep_m, keep_s, radius_m, cell_m
        self.turn_radius_m = turn_radius_m
        self.xy, self.stamp, self.seen_at = np.zeros((0, 2)), np.zeros(0), np.zeros(0)
        self.moved_m, self._last = 0.0, None

    def add(self, points_body: np.ndarray, pose, now_s: float) -> None:
        x, y, yaw = pose
        if self._last is not None:
            lx, ly, lyaw = self._last
            self.moved_m += np.hypot(x - lx, y - ly) + self.turn_radius_m * abs(np.angle(np.exp(1j * (yaw - lyaw))))
        self._last = (x, y, yaw)
        c, s = np.cos(yaw), np.sin(yaw)
        near = points_body[np.hypot(points_body[:, 0], points_body[:, 1]) < self.radius_m]
        world = np.column_stack([x + c * near[:, 0] - s * near[:, 1], y + s * near[:, 0] + c * near[:, 1]])
        xy = np.concatenate([world, self.xy])
        stamp = np.concatenate([np.full(len(world), now_s), self.stamp])
        seen_at = np.concatenate([np.full(len(world), self.moved_m), self.seen_at])
        keep = (stamp > now_s - self.keep_s) & (seen_at > self.moved_m - self.keep_m) & \
            (np.hypot(xy[:, 0] - x, xy[:, 1] - y) < self.radius_m)
        xy, stamp, seen_at = xy[keep], stamp[keep], seen_at[keep]
        # One int64 key per cell, ordered as the (column, row) pairs are: a 1-D
        # unique sorts ~5x faster than np.unique(axis=0), and keeps the same points.
        cell = np.floor(xy / self.cell_m).astype(np.int64)
        _, first = np.unique((cell[:, 0] << 32) + cell[:, 1], return_index=True)
        self.xy, self.stamp, self.seen_at = xy[first], stamp[first], seen_at[first]   # newest kept

    def body_points(self, pose) -> np.ndarray:
        """(M, 2) the remembered points in the body frame at pose."""
        return np.column_stack(to_body(pose, self.xy[:, 0], self.xy[:, 1]))


def sweep_clear(points_body: np.ndarray, v: float, omega: float, p: ControlParams, steps: int = 6,
                margin_m: float | None = None) -> bool:
    """No LIDAR point enters the footprint (grown by margin_m, by default
    body_margin_m) while the chair follows (v, omega) for horizon_s: catches
    the corners of a rectangular chair turning by a door frame, which the
    corridor test ahead cannot see."""
    if len(points_body) == 0:
        return True
    m = p.body_margin_m if margin_m is None else margin_m
    near = points_body[np.hypot(points_body[:, 0], points_body[:, 1]) < 1.5 + abs(v) * p.horizon_s]
    if len(near) == 0:
        return True
    for t in np.linspace(p.horizon_s / steps, p.horizon_s, steps):
        th = omega * t
        if abs(omega) > 1e-6:
            dx, dy = v / omega * np.sin(th), v / omega * (1 - np.cos(th))
        else:
            dx, dy = v * t, 0.0
        c, s = np.cos(th), np.sin(th)
        qx, qy = near[:, 0] - dx, near[:, 1] - dy           # points in the body frame at time t
        bx, by = c * qx + s * qy, -s * qx + c * qy
        hit = (bx > p.rear_m - m) & (bx < p.front_m + m) & (np.abs(by) < p.half_width_m + m)
        if hit.any():
            return False
    return True


def safe_command(points_body: np.ndarray, v: float, omega: float, p: ControlParams) -> tuple:
    """(v, omega, blocked): the command, or the nearest safe one (turn only,
    drive only, stand still) when the command would touch an obstacle."""
    for cand in ((v, omega), (0.0, omega), (v, 0.0)):
        if (cand[0] != 0.0 or cand[1] != 0.0) and sweep_clear(points_body, cand[0], cand[1], p):
            return cand[0], cand[1], cand != (v, omega)
    return 0.0, 0.0, True


def backout_command(pose, trail: np.ndarray, points_body: np.ndarray, speed: float,
                    p: ControlParams) -> tuple | None:
    """(v <= 0, omega) backing the chair out the way it came, or None when no
    such command clears the footprint's sweep.

    trail (T, 2) holds the positions the chair drove through, oldest first.
    The target is the point lookahead_m back along it from the chair's
    closest point on it; the chair turns on the spot until its rear faces
    the target (undoing the turn that wedged it), then reverses on the arc
    through the target. If that touches, or the trail is used up, it
    reverses straight. Each at half and a quarter of its speed if need be:
    a slower command is checked over a shorter sweep (horizon_s at its
    speed), so the chair can still creep where a jamb lies within a full
    sweep; every tick checks again. The sweep is that of the footprint grown
    by backout_margin_m only (nav2's backup checks the bare footprint)."""
    candidates = []
    trail = np.asarray(trail, float).reshape(-1, 2)
    if len(trail):
        xy = np.asarray(pose[:2], float)
        target, remaining = lookahead_point(xy, trail[::-1], p.lookahead_m)
        bx, by = to_body(pose, *target)
        alpha = float(np.arctan2(-by, -bx))          # the target's bearing from the rear
        if remaining > p.goal_tolerance_m and abs(alpha) > p.turn_in_place_rad:
            candidates.append((0.0, float(np.clip(2.0 * alpha, -p.max_yaw_rate, p.max_yaw_rate))))
        elif remaining > p.goal_tolerance_m:
            curvature = 2.0 * by / max(bx * bx + by * by, 1e-6)
            candidates.append((-speed, float(np.clip(-speed * curvature, -p.max_yaw_rate, p.max_yaw_rate))))
    candidates.append((-speed, 0.0))
    for v, omega in candidates:
        for scale in (1.0, 0.5, 0.25):
            if sweep_clear(points_body, scale * v, scale * omega, p, margin_m=p.backout_margin_m):
                return scale * v, scale * omega
    return None


def _braking_speed(gap: float, p: ControlParams) -> float:
    """Speed from which the chair stops stop_gap_m short of an obstacle gap
    ahead, and slows linearly over slow_zone_m before it."""
    if not np.isfinite(gap):
        return np.inf
    room = max(0.0, gap - p.stop_gap_m)
    return min(np.sqrt(2 * p.max_decel * room), p.max_speed * room / p.slow_zone_m)


def track(pose, path: np.ndarray, obstacles_body: np.ndarray, v_prev: float,
          p: ControlParams) -> Command:
    """One control step from pose (x, y, yaw) along path (P, 2)."""
    xy = np.asarray(pose[:2], float)
    target, remaining = lookahead_point(xy, np.asarray(path, float), p.lookahead_m)
    if remaining <= p.goal_tolerance_m:
        return Command(0.0, 0.0, done=True)
    bx, by = to_body(pose, *target)
    alpha = float(np.arctan2(by, bx))
    L = max(float(np.hypot(bx, by)), 1e-3)
    if abs(alpha) > p.turn_in_place_rad:
        w = float(np.clip(2.0 * alpha, -p.max_yaw_rate, p.max_yaw_rate))
        v, w, blocked = safe_command(obstacles_body, 0.0, w, p)
        return Command(v, w, blocked=blocked)
    # What lies in the footprint's own corridor stops the chair; what lies only
    # in the margin beside it (a door jamb the chair passes 5 cm from) slows it
    # to creep_speed, and the footprint sweep below keeps it off the jamb.
    gap = obstacle_clearance(obstacles_body, p, p.body_margin_m)
    side_gap = obstacle_clearance(obstacles_body, p, p.side_margin_m)
    v_brake = _braking_speed(gap, p)
    if side_gap < gap:
        v_brake = min(v_brake, max(p.creep_speed, _braking_speed(side_gap, p)))
    v_end = np.sqrt(2 * p.max_decel * 0.5 * remaining)
    curvature = 2.0 * np.sin(alpha) / L
    v_curve = p.max_yaw_rate / max(abs(curvature), 1e-6)
    v = min(p.max_speed, v_brake, v_end, v_curve, v_prev + p.max_accel * p.dt)
    v = max(0.0, v) * max(0.2, np.cos(alpha))
    blocked = bool(np.isfinite(gap) and gap <= p.stop_gap_m)
    if blocked:
        v = 0.0
    omega = float(np.clip(v * curvature if v > 0.05 else 2.0 * alpha, -p.max_yaw_rate, p.max_yaw_rate))
    v, omega, swept = safe_command(obstacles_body, float(v), omega, p)
    return Command(float(v), omega, blocked=blocked or (swept and v == 0.0))
