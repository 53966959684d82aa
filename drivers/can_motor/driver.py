"""The CAN motor / odometry driver process: DRIVE_CMD and ESTOP in, wheel
setpoints out on CAN; encoder frames in, POSE and MOTOR_STATUS out.

Thread-free: a clock-driven timer polls the python-can bus with
recv(timeout=0), so composed runs (SimClock, `virtual` bus) are
deterministic and the standalone run needs no reader thread.

Bus configuration follows python-can: -i/--interface, -c/--channel,
-b/--bitrate and --bus-kwargs on the command line, else the environment
(CAN_INTERFACE, CAN_CHANNEL, CAN_BITRATE, CAN_CONFIG) or python-can's
configuration file (~/.canrc, can.ini).
"""
import argparse
import math
import struct

import can
import can.cli
from chairlcm import motor_status_t, pose_t

from procs import channels
from procs.chairspec import load_chair_spec
from procs.geometry import quat_wxyz_from_yaw
from procs.runtime import Process

from . import protocol
from .kinematics import DriveLimits, WheelGeometry, limit_command, ramp_command, wheel_speeds
from .odometry import WheelOdometry
from .safety import SafetySupervisor

# SocketCAN error classes in an error frame's id (linux/can/error.h)
CAN_ERROR_CLASSES = {
    0x001: "TX timeout", 0x002: "lost arbitration", 0x004: "controller problem",
    0x008: "protocol violation", 0x010: "transceiver status", 0x020: "no ACK",
    0x040: "bus-off", 0x080: "bus error", 0x100: "controller restarted",
}


def describe_error_frame(msg: can.Message) -> str:
    classes = [text for bit, text in CAN_ERROR_CLASSES.items() if msg.arbitration_id & bit]
    return "CAN error frame: " + (", ".join(classes) or f"id 0x{msg.arbitration_id:x}")


def _pose_fields(x: float, y: float, yaw: float, v: float, omega: float) -> tuple:
    """pose_t's pos, vel, orientation, rotation_rate and accel of a planar pose, flat."""
    return (float(x), float(y), 0.0, float(v * math.cos(yaw)), float(v * math.sin(yaw)), 0.0,
            *quat_wxyz_from_yaw(yaw), 0.0, 0.0, float(omega), 0.0, 0.0, 0.0)


def pose_message(utime: int, x: float, y: float, yaw: float, v: float = 0.0, omega: float = 0.0) -> pose_t:
    """A planar pose_t: position (m) and heading (rad) in `local`, forward
    speed v (m/s) along the heading and yaw rate omega (rad/s)."""
    f = _pose_fields(x, y, yaw, v, omega)
    msg = pose_t()
    msg.utime = int(utime)
    msg.pos, msg.vel, msg.orientation = list(f[0:3]), list(f[3:6]), list(f[6:10])
    msg.rotation_rate, msg.accel = list(f[10:13]), list(f[13:16])
    return msg


_POSE_WIRE = struct.Struct(">8sq16d")
_POSE_FINGERPRINT = pose_t._get_packed_fingerprint()


def encode_pose(utime: int, x: float, y: float, yaw: float, v: float = 0.0, omega: float = 0.0) -> bytes:
    """pose_message(...).encode(), byte for byte (test), in one struct.pack:
    the driver publishes POSE at 50 Hz, the simulator SIM_GROUND_TRUTH (and
    POSE at kinematic) too, and building the pose_t to encode it took 3x as long."""
    return _POSE_WIRE.pack(_POSE_FINGERPRINT, int(utime), *_pose_fields(x, y, yaw, v, omega))


class CanMotorDriver(Process):
    """CAN motor / odometry driver: DRIVE_CMD, ESTOP -> CAN setpoints; encoders -> POSE, MOTOR_STATUS."""

    name = "can-motor"
    POLL_PERIOD_S = protocol.cycle_time_s(protocol.ENCODER)
    CONTROL_PERIOD_S = protocol.cycle_time_s(protocol.SETPOINT)
    STATUS_PERIOD_S = protocol.cycle_time_s(protocol.STATUS)
    ESTOP_PERIOD_S = protocol.cycle_time_s(protocol.ESTOP)
    MAX_FRAMES_PER_POLL = 1000
    CONTROLLER_SILENT_S = 0.5     # MOTOR_STATUS.fault says so after this long without controller frames

    def __init__(self, bus, clock, can_bus: can.BusABC, spec: dict | None = None, name: str | None = None):
        super().__init__(bus, clock, name=name)
        spec = spec or load_chair_spec()
        self.can_bus = can_bus
        self.limits = DriveLimits.from_spec(spec)
        self.geometry = WheelGeometry.from_spec(spec)
        self.safety = SafetySupervisor(float(spec["safety"]["cmd_timeout_s"]))
        self.odometry = WheelOdometry(self.geometry, self.limits.max_wheel_speed)
        self.encoder = protocol.FrameEncoder()
        self.checker = protocol.FrameChecker(protocol.FROM_CONTROLLER)
        self.v = self.omega = 0.0             # ramped body command being sent
        self.setpoint = (0.0, 0.0)            # m/s, last wheel setpoints sent
        self.enabled = False
        self.controller = {}                  # last MotorStatus signals
        self.controller_state = None          # last ControllerHeartbeat.ControllerState
        self.subscribe(channels.DRIVE_CMD, self.on_drive_cmd)
        self.subscribe(channels.ESTOP, self.on_estop)
        self.every(self.POLL_PERIOD_S, self.poll_can, name="poll_can")
        self.every(self.CONTROL_PERIOD_S, self.control, name="control")
        self.every(self.STATUS_PERIOD_S, self.publish_motor_status, name="motor_status")
        self.every(self.ESTOP_PERIOD_S, self.send_estop, name="estop_frame")

    # -- command line --------------------------------------------------------
    @classmethod
    def add_arguments(cls, parser: argparse.ArgumentParser) -> None:
        can.cli.add_bus_arguments(parser, group_title=(
            "CAN bus (python-can; unset options come from CAN_INTERFACE, CAN_CHANNEL, "
            "CAN_BITRATE or ~/.canrc)"))
        parser.add_argument("--chair-spec", default=None, help="chair description (default deploy/chair.yaml)")

    @classmethod
    def from_args(cls, bus, clock, args):
        try:
            spec = load_chair_spec(args.chair_spec) if args.chair_spec else None
        except ValueError as exc:
            raise SystemExit(f"{args.name}: {exc}") from None
        try:
            can_bus = can.cli.create_bus_from_namespace(args)
        except argparse.ArgumentError as exc:
            raise SystemExit(f"{args.name}: cannot open the CAN bus: {exc.__cause__ or exc}") from None
        try:
            return cls(bus, clock, can_bus, spec=spec, name=args.name)
        except ValueError as exc:
            can_bus.shutdown()
            raise SystemExit(f"{args.name}: {exc}") from None

    # -- LCM inputs ----------------------------------------------------------
    def on_drive_cmd(self, channel, msg) -> None:
        self.safety.command(self.clock.now(), msg.v, msg.omega, msg.utime * 1e-6)

    def on_estop(self, channel, msg) -> None:
        self.safety.estop(self.clock.now(), bool(msg.engage), f"{msg.source}: {msg.reason}")
        self.send_estop()
        self.control()

    # -- CAN -----------------------------------------------------------------
    def poll_can(self) -> None:
        now = self.clock.now()
        for _ in range(self.MAX_FRAMES_PER_POLL):
            try:
                msg = self.can_bus.recv(timeout=0)
            except can.CanError as exc:
                self.bus_fault(f"CAN receive failed: {exc}")
                return
            if msg is None:
                break
            if msg.is_error_frame:
                self.bus_fault(describe_error_frame(msg))
                continue
            signals = self.checker.check(msg)
            if signals is None:
                if self.checker.last_reject:
                    self.bus.report_error("CAN", self.checker.last_reject)
                    self.checker.last_reject = ""
                continue
            self.safety.controller_frame(now)
            self.on_controller_frame(msg.arbitration_id, signals, now)
        if self.can_bus.state == can.BusState.ERROR:
            self.bus_fault("CAN bus-off (bus state ERROR)")
        self.odometry.stale(now, 5 * self.POLL_PERIOD_S)

    def on_controller_frame(self, frame_id: int, signals: dict, now: float) -> None:
        if frame_id == protocol.FRAME_IDS[protocol.ENCODER]:
            self.odometry.update(now, signals["LeftTicks"], signals["RightTicks"])
        elif frame_id == protocol.FRAME_IDS[protocol.STATUS]:
            if not self.controller and signals["FaultEStopLatched"]:
                # a latch this driver did not see set (it restarted): keep it
                self.safety.estop(now, True, "latched in the motor controller")
            self.controller = signals
        elif frame_id == protocol.FRAME_IDS[protocol.HEARTBEAT]:
            self.controller_state = signals["ControllerState"]

    def bus_fault(self, text: str) -> None:
        if not self.safety.fault:
            self.bus.report_error("CAN", text)
        self.safety.bus_error(self.clock.now(), text)
        self.v = self.omega = 0.0

    def send(self, name: str, signals: dict) -> bool:
        try:
            self.can_bus.send(self.encoder.encode(name, signals), timeout=0.01)
            return True
        except can.CanError as exc:
            self.bus_fault(f"CAN send failed: {exc}")
            return False

    def send_estop(self) -> None:
        """The latched state, to the controller. Until the controller's first
        status tells whether it holds a latch, only an engage is sent: a
        restarted driver must not release a stop it never saw."""
        if self.controller or self.safety.estop_latched:
            self.send(protocol.ESTOP, {"EStopEngage": int(self.safety.estop_latched)})

    # -- control loop (50 Hz) ------------------------------------------------
    def control(self) -> None:
        """Setpoints for this period, then the odometry pose."""
        self.poll_can()
        now = self.clock.now()
        target = self.safety.target(now)
        if target.stop_now:
            self.v = self.omega = 0.0
        else:
            v, omega = limit_command(target.v, target.omega, self.limits, self.geometry.track_width)
            self.v, self.omega = ramp_command(self.v, self.omega, v, omega, self.CONTROL_PERIOD_S,
                                              self.limits, self.geometry.track_width)
        left, right = wheel_speeds(self.v, self.omega, self.geometry.track_width)
        self.enabled = target.enabled
        if self.send(protocol.SETPOINT, {"LeftWheelSpeed": left, "RightWheelSpeed": right,
                                         "Enable": int(target.enabled)}):
            self.setpoint = (left, right)
        self.publish_pose()

    def publish_pose(self) -> None:
        odo = self.odometry
        self.publish(channels.POSE, encode_pose(self.clock.now_us(), odo.x, odo.y, odo.yaw, *odo.body_velocity()))

    def motor_status(self) -> motor_status_t:
        s, c = self.safety, self.controller
        msg = motor_status_t()
        msg.utime = self.clock.now_us()
        msg.state = s.state
        msg.enabled = self.enabled
        msg.setpoint_left, msg.setpoint_right = self.setpoint
        msg.speed_left, msg.speed_right = self.odometry.v_left, self.odometry.v_right
        msg.current_left = c.get("CurrentLeft", 0.0)
        msg.current_right = c.get("CurrentRight", 0.0)
        msg.battery_voltage = c.get("BatteryVoltage", 0.0)
        msg.temperature_left = c.get("TemperatureLeft", 0.0)
        msg.temperature_right = c.get("TemperatureRight", 0.0)
        msg.fault_bits = protocol.fault_bits(c)
        msg.frames_rejected_crc = self.checker.stats.bad_crc
        msg.frames_rejected_counter = self.checker.stats.stale_counter
        msg.cmd_timeouts = s.cmd_timeouts
        msg.fault = s.fault or (f"e-stop latched ({s.estop_reason})" if s.estop_latched else "")
        silent = s.controller_silent_s(self.clock.now())
        if not msg.fault and silent > self.CONTROLLER_SILENT_S:
            msg.fault = ("no frame from the motor controller yet" if math.isinf(silent)
                         else f"no frame from the motor controller for {silent:.1f} s")
        return msg

    def counters(self) -> str:
        st = self.checker.stats
        states = {v: k for k, v in protocol.CONTROLLER_STATES.items()}
        return (f"CAN {self.can_bus.channel_info}: state {('OK', 'ESTOP', 'FAULT')[self.safety.state]}, "
                f"controller {states.get(self.controller_state, 'silent')}, frames accepted {st.accepted}, "
                f"bad CRC {st.bad_crc}, stale counter {st.stale_counter}, lost {st.lost}, "
                f"resyncs {st.resyncs}, odometry jumps {self.odometry.jumps}, "
                f"cmd timeouts {self.safety.cmd_timeouts}")

    def publish_motor_status(self) -> None:
        self.publish(channels.MOTOR_STATUS, self.motor_status())

    def on_close(self) -> None:
        try:
            self.send(protocol.SETPOINT, {"LeftWheelSpeed": 0.0, "RightWheelSpeed": 0.0, "Enable": 0})
        finally:
            self.can_bus.shutdown()
