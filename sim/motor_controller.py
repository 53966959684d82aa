"""The simulated motor controller: the chair's dual-channel controller on
the CAN bus, driving the pybullet wheels.

It speaks chair_motor.dbc through the drivers' one codec
(drivers/can_motor/protocol.py) and follows the controller rules of
drivers/can_motor/fake_controller.py, whose frame handling it inherits:
DriveSetpoint and EStop frames checked by CRC and alive counter,
EncoderTicks at 100 Hz, MotorStatus and ControllerHeartbeat at 10 Hz, and
the wheels stopped by the controller itself when no valid setpoint came
for safety.controller_watchdog_s (deploy/chair.yaml). What differs is the
plant: the rim speeds it commands (ramped at its current-limited
acceleration) are pybullet wheel-motor targets, its encoder counts are the
simulated wheels' true angles, and its currents come from the motor
torques physics reports.
"""
from __future__ import annotations

import math

import can

from drivers.can_motor import protocol
from drivers.can_motor.fake_controller import FakeMotorController
from drivers.can_motor.kinematics import ramp

#: N m of wheel torque per ampere of motor current (motor constant times gear ratio)
TORQUE_PER_AMP = 2.0
IDLE_CURRENT_A = 0.8
BATTERY_V = 25.2
BATTERY_OHM = 0.02


class SimMotorController(FakeMotorController):
    def __init__(self, can_bus: can.BusABC, physics, spec: dict):
        super().__init__(can_bus, spec, battery_voltage=BATTERY_V)
        self.physics = physics
        self.counts_per_rad = self.geometry.ticks_per_rev / (2.0 * math.pi)

    def move(self, dt: float) -> None:
        """Ramp the commanded rim speeds; physics turns the wheels."""
        for i, target in enumerate(self.targets()):
            self.wheel_speed[i] = ramp(self.wheel_speed[i], target, dt, self.accel, self.brake_decel)
        self.physics.set_wheel_speeds(*self.wheel_speed)

    def ticks(self) -> tuple[int, int]:
        left, right = self.physics.wheel_angles(self._t)     # _t: the time of this step
        return math.floor(left * self.counts_per_rad), math.floor(right * self.counts_per_rad)

    def frame_signals(self, name: str) -> dict:
        signals = super().frame_signals(name)
        if name == protocol.STATUS:
            torques = self.physics.wheel_state()[2]
            currents = [t / TORQUE_PER_AMP + math.copysign(IDLE_CURRENT_A, t) for t in torques]
            signals["CurrentLeft"], signals["CurrentRight"] = currents
            signals["BatteryVoltage"] = BATTERY_V - BATTERY_OHM * sum(abs(c) for c in currents)
        return signals
