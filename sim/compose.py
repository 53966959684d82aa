"""The simulated chair in a Composition, in one call:

    from procs.runtime import Composition
    from sim.compose import add_simulated_chair
    with Composition() as comp:
        sim = add_simulated_chair(comp, "paper_office", fidelity="fast", seed=3)
        ... comp.add(Observer, mode="detections"); comp.add(Mapper); ...
        comp.run_for(60.0)

At full and fast it adds the Simulator and the CAN motor driver
(drivers.can_motor) joined by a CAN bus private to this composition
(CompositionCanBus), so POSE and MOTOR_STATUS come from the driver as on
the chair; at kinematic only the Simulator (which then publishes POSE itself).
"""
from __future__ import annotations

import collections
import itertools
import math
import os

import can

from procs.geometry import wrap_angle

from .simulator import Simulator

_channels = itertools.count()


class CompositionCanBus(can.BusABC):
    """One end of a CAN bus inside one composition's thread: a frame sent
    reaches every other end of the same link, in the order sent, as on
    python-can's `virtual` bus, but as one shallow copy per receiver (the
    virtual bus deep-copies every frame, 80 us of the 300 us the simulator's
    motor controller took per 100 Hz step here). recv() never waits: in a
    single thread nothing arrives while it would wait."""

    def __init__(self, link: list, channel: str, **kwargs):
        self._link = link
        self._queue = collections.deque()
        self.channel_id = channel
        self.channel_info = f"composition bus {channel}"
        link.append(self)
        super().__init__(channel=channel, **kwargs)

    def send(self, msg: can.Message, timeout: float | None = None) -> None:
        for end in self._link:
            if end is not self:
                end._queue.append(can.Message(
                    timestamp=msg.timestamp, arbitration_id=msg.arbitration_id, is_extended_id=msg.is_extended_id,
                    is_remote_frame=msg.is_remote_frame, is_error_frame=msg.is_error_frame, channel=self.channel_id,
                    dlc=msg.dlc, data=bytearray(msg.data), is_fd=msg.is_fd, is_rx=True, bitrate_switch=msg.bitrate_switch,
                    error_state_indicator=msg.error_state_indicator, check=False))

    def recv(self, timeout: float | None = None) -> can.Message | None:
        while self._queue:
            msg = self._queue.popleft()
            if self._matches_filters(msg):
                return msg
        return None

    def shutdown(self) -> None:
        if self in self._link:
            self._link.remove(self)
        super().shutdown()


def add_simulated_chair(comp, world, fidelity: str = "fast", seed: int = 0, **sim_kwargs) -> Simulator:
    """Add the simulator (and at full/fast the CAN motor driver) to comp; returns the Simulator."""
    if fidelity == "kinematic":
        return comp.add(Simulator, world, fidelity=fidelity, seed=seed, **sim_kwargs)
    from drivers.can_motor.driver import CanMotorDriver
    channel, link = f"chair-sim-{os.getpid()}-{next(_channels)}", []
    sim = comp.add(Simulator, world, fidelity=fidelity, seed=seed, can_bus=CompositionCanBus(link, channel),
                   **sim_kwargs)
    comp.add(CanMotorDriver, CompositionCanBus(link, channel))
    return sim


def steer(pose, goal, speed: float = 1.0) -> tuple[float, float]:
    """(v, omega) of a proportional heading controller towards goal: turn
    on the spot when more than 0.6 rad off, slow down in proportion to the
    heading error otherwise."""
    err = wrap_angle(math.atan2(goal[1] - pose[1], goal[0] - pose[0]) - pose[2])
    return (speed * max(0.0, math.cos(err)) if abs(err) < 0.6 else 0.0), 2.0 * err


def follow_waypoints(comp, sim: Simulator, probe, waypoints, seconds: float, speed: float = 1.0,
                     reached_m: float = 0.5, period_s: float = 0.05, advance=None) -> None:
    """Drive the simulated chair through waypoints for `seconds` by
    publishing DRIVE_CMD on probe (a bus of comp) every period_s, steering
    on the TRUE pose: a test and benchmark driver, never a stack process.
    advance(seconds) runs the composition between commands (default
    comp.run_for; a benchmark passes a timed one)."""
    from chairlcm import drive_cmd_t
    from procs import channels
    advance = advance or comp.run_for
    goals = [tuple(w) for w in waypoints]
    for _ in range(int(round(seconds / period_s))):
        pose = sim.true_pose()
        if len(goals) > 1 and math.dist(pose[:2], goals[0]) < reached_m:
            goals.pop(0)
        v, omega = steer(pose, goals[0], speed)
        m = drive_cmd_t()
        m.utime, m.v, m.omega, m.source = comp.clock.now_us(), v, omega, "follow_waypoints"
        probe.publish(channels.DRIVE_CMD, m)
        advance(period_s)
