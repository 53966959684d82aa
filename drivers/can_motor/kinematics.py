"""Differential-drive kinematics of the chair: pure functions, SI units.

Body frame x forward, y left; yaw counter-clockwise. b is the track width
(m) between the drive wheels' contact points, r the wheel radius (m).

    wheel rim speeds   v_l = v - omega b / 2,  v_r = v + omega b / 2
    body velocity      v = (v_r + v_l) / 2,    omega = (v_r - v_l) / b
"""
import math
from dataclasses import dataclass

from procs.geometry import wrap_angle


def _numbers(spec: dict, section: str, keys) -> dict:
    """Positive numbers spec[section][key]; a ValueError names the entry."""
    out = {}
    for key in keys:
        try:
            out[key] = float(spec[section][key])
        except (KeyError, TypeError, ValueError) as exc:
            raise ValueError(f"deploy/chair.yaml: {section}.{key}: missing or not a number ({exc!r})") from None
        if not out[key] > 0:
            raise ValueError(f"deploy/chair.yaml: {section}.{key}: must be positive, not {out[key]}")
    return out


@dataclass(frozen=True)
class DriveLimits:
    """The chair's motion limits (deploy/chair.yaml `limits`)."""
    max_speed: float          # m/s forward
    max_reverse_speed: float  # m/s backward (a positive number)
    max_yaw_rate: float       # rad/s
    max_accel: float          # m/s^2 speeding up
    max_decel: float          # m/s^2 slowing down
    max_wheel_speed: float    # m/s at either wheel's rim

    @classmethod
    def from_spec(cls, spec: dict) -> "DriveLimits":
        return cls(**_numbers(spec, "limits", cls.__dataclass_fields__))


@dataclass(frozen=True)
class WheelGeometry:
    wheel_radius: float       # m
    track_width: float        # m
    ticks_per_rev: int

    @classmethod
    def from_spec(cls, spec: dict) -> "WheelGeometry":
        d = _numbers(spec, "drive", ("wheel_radius", "track_width", "encoder_ticks_per_rev"))
        return cls(d["wheel_radius"], d["track_width"], int(d["encoder_ticks_per_rev"]))

    @property
    def metres_per_tick(self) -> float:
        return 2.0 * math.pi * self.wheel_radius / self.ticks_per_rev


def wheel_speeds(v: float, omega: float, track_width: float) -> tuple[float, float]:
    """Left and right rim speeds (m/s) for body speed v (m/s) and yaw rate omega (rad/s)."""
    half = 0.5 * omega * track_width
    return v - half, v + half


def body_velocity(v_left: float, v_right: float, track_width: float) -> tuple[float, float]:
    """v (m/s) and omega (rad/s) from the wheels' rim speeds."""
    return 0.5 * (v_left + v_right), (v_right - v_left) / track_width


def limit_command(v: float, omega: float, limits: DriveLimits, track_width: float) -> tuple[float, float]:
    """Clamp a command to the speed, reverse-speed and yaw-rate limits, then
    scale v and omega together (keeping the curvature the command asked for)
    until neither wheel exceeds max_wheel_speed. NaN or inf means stop."""
    if not (math.isfinite(v) and math.isfinite(omega)):
        return 0.0, 0.0
    v = min(max(v, -limits.max_reverse_speed), limits.max_speed)
    omega = min(max(omega, -limits.max_yaw_rate), limits.max_yaw_rate)
    left, right = wheel_speeds(v, omega, track_width)
    fastest = max(abs(left), abs(right))
    if fastest > limits.max_wheel_speed:
        scale = limits.max_wheel_speed / fastest
        v, omega = v * scale, omega * scale
    return v, omega


def ramp(current: float, target: float, dt: float, accel: float, decel: float) -> float:
    """Move current toward target by at most accel*dt while the magnitude
    grows (same sign) and at most decel*dt while it shrinks or reverses."""
    speeding_up = current * target > 0 and abs(target) > abs(current) or current == 0.0
    step = (accel if speeding_up else decel) * dt
    return current + min(max(target - current, -step), step)


def ramp_command(v_now: float, omega_now: float, v_target: float, omega_target: float,
                 dt: float, limits: DriveLimits, track_width: float) -> tuple[float, float]:
    """Acceleration-limit a command: v with max_accel/max_decel; omega with
    the angular rates that give the same rim acceleration, 2 a / b."""
    to_angular = 2.0 / track_width
    v = ramp(v_now, v_target, dt, limits.max_accel, limits.max_decel)
    omega = ramp(omega_now, omega_target, dt, limits.max_accel * to_angular,
                 limits.max_decel * to_angular)
    return v, omega


def integrate_odometry(x: float, y: float, yaw: float, d_left: float, d_right: float,
                       track_width: float) -> tuple[float, float, float]:
    """The pose after the wheels rolled d_left and d_right metres, assuming
    constant curvature over the step (exact arc; the straight-line limit when
    the heading change is tiny)."""
    ds = 0.5 * (d_left + d_right)
    dyaw = (d_right - d_left) / track_width
    if abs(dyaw) < 1e-9:
        x += ds * math.cos(yaw + 0.5 * dyaw)
        y += ds * math.sin(yaw + 0.5 * dyaw)
    else:
        radius = ds / dyaw
        x += radius * (math.sin(yaw + dyaw) - math.sin(yaw))
        y -= radius * (math.cos(yaw + dyaw) - math.cos(yaw))
    return x, y, wrap_angle(yaw + dyaw)
