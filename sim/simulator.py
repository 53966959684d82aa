"""The simulator process: a world, the wheelchair in it, and the chair's
sensor channels, at one of three fidelity levels (DESIGN.md):

    full       pybullet physics; the motor controller on CAN; LIDAR_FRONT/REAR;
               CAMERA_LEFT/CENTER/RIGHT rendered (grey, intrinsics and mount set)
               by sim/raycast_camera.py, or pybullet's TinyRenderer on request
    fast       as full, but TAG_DETECTIONS from geometry (sim/tag_model.py)
               instead of images
    kinematic  no physics and no CAN: the chair follows DRIVE_CMD itself
               (limits, ramps, ESTOP and the 250 ms command timeout of the CAN
               driver) and publishes POSE (odometry with drift); sensors as fast,
               but the LIDARs scan at 10 Hz with 1 degree beams unless told otherwise

Always: SIM_GROUND_TRUTH (pose_t, true pose in the world file's frame, for
evaluation only). At full and fast, POSE and MOTOR_STATUS come from the CAN
motor driver (drivers.can_motor) integrating the controller's encoder
frames, exactly as on the chair. The odometry frame `local` has its origin
at the chair's start pose at every level.

Everything runs on the process's clock: standalone the wall clock, composed
the Composition's SimClock (physics is stepped by a timer), and the same
seed gives the same run.
"""
from __future__ import annotations

import argparse
import math
import os
from dataclasses import replace
from pathlib import Path

import numpy as np

from chairlcm import pose_t

from drivers.can_motor import protocol
from drivers.can_motor.driver import encode_pose

from procs import channels
from procs.chairspec import load_chair_spec
from procs.geometry import yaw_of
from procs.observer.images import gray_image_msg
from procs.runtime import Process

from .cameras import cameras_from_spec
from .lidar import encode_scan, lidars_from_spec, scan
from .raycast2d import SegmentCaster, solid_outlines
from .scene import tag_quad_centre
from .tag_model import CameraRig, TagArray, TagModelParams, WorldTag, detect, encode_detections
from .world import World, load_world

FIDELITIES = ("full", "fast", "kinematic")
RENDERERS = ("raycast", "pybullet")
GROUND_TRUTH_HZ = 50.0
#: kinematic's LIDAR defaults (rate Hz, step deg): a tenth of the chair's beams per second, which is
#: what lets it run two orders of magnitude faster than real time (benchmarks/sim_rtf.py)
KINEMATIC_LIDAR = (10.0, 1.0)
KINEMATIC_HZ = GROUND_TRUTH_HZ       # the step publishes SIM_GROUND_TRUTH too
CONTACT_HZ = 20.0          # wall-contact checks per second (a collision is counted once per touch)
TAG_SET_HZ = 10.0


def world_or_exit(name) -> World:
    """load_world for command lines: a bad file ends the program with its faults, no traceback."""
    from .world import WorldError
    try:
        return load_world(name)
    except WorldError as exc:
        raise SystemExit(str(exc)) from None


class _PoseBytes:
    """POSE for Bus.subscribe as its bytes, checked as pose_t.decode checks
    them (its fingerprint, and a fixed size): only a tag set (10 Hz) needs
    the odometry pose, so only it decodes one of the 50 a second."""

    FINGERPRINT, SIZE = pose_t._get_packed_fingerprint(), len(pose_t().encode())

    @classmethod
    def decode(cls, data: bytes) -> bytes:
        if len(data) < cls.SIZE or data[:8] != cls.FINGERPRINT:
            raise ValueError("Decode error")
        return data


class Simulator(Process):
    """pybullet simulator: a world, the wheelchair, its sensors and motor controller."""

    name = "sim"

    def __init__(self, bus, clock, world: World | str | Path, fidelity: str = "full", seed: int = 0,
                 can_bus=None, start_pose=None, camera_size: tuple[int, int] | None = None,
                 physics_hz: float | None = None, gui: bool = False, tag_params: TagModelParams | None = None,
                 renderer: str = "raycast", lidar_rate: float | None = None, lidar_step_deg: float | None = None,
                 spec: dict | None = None, name: str | None = None):
        super().__init__(bus, clock, name=name)
        if fidelity not in FIDELITIES:
            raise ValueError(f"fidelity must be one of {', '.join(FIDELITIES)}, not {fidelity!r}")
        if renderer not in RENDERERS:
            raise ValueError(f"renderer must be one of {', '.join(RENDERERS)}, not {renderer!r}")
        if fidelity != "kinematic" and can_bus is None:
            raise ValueError(f"fidelity {fidelity!r} needs a CAN bus for the motor controller "
                             f"(python-can: udp_multicast standalone, virtual composed)")
        self.world = world if isinstance(world, World) else load_world(world)
        self.fidelity = fidelity
        self.spec = spec or load_chair_spec()
        self.start_pose = np.array(self.world.start if start_pose is None else start_pose, float)
        if self.world.region_at(*self.start_pose[:2]) is None:
            raise ValueError(f"{self.world.path}: start pose {self.start_pose[:2].tolist()} is outside every region")
        seeds = np.random.SeedSequence(seed).spawn(4)
        self.rng_lidar, self.rng_tags, self.rng_odom, _ = (np.random.default_rng(s) for s in seeds)
        if fidelity == "kinematic":
            lidar_rate = KINEMATIC_LIDAR[0] if lidar_rate is None else lidar_rate
            lidar_step_deg = KINEMATIC_LIDAR[1] if lidar_step_deg is None else lidar_step_deg
        self.lidars = [replace(l, rate=lidar_rate or l.rate,
                               step=np.radians(lidar_step_deg) if lidar_step_deg else l.step)
                       for l in lidars_from_spec(self.spec)]
        self.cameras = cameras_from_spec(self.spec, camera_size)
        self.rig = CameraRig(self.cameras)
        self.lidar_casters = {l.channel: SegmentCaster(solid_outlines(self.world, l.z)) for l in self.lidars}
        cam_z = float(np.mean([c.mount.t[2] for c in self.cameras]))
        self.occluder = SegmentCaster(solid_outlines(self.world, cam_z))
        self.world_tags = TagArray([WorldTag.facing(t.id, t.type, t.size, tag_quad_centre(t, self.world), t.yaw)
                                    for t in self.world.tags()])
        self.tag_params = tag_params or TagModelParams.load()
        self.counts = {"physics_steps": 0, "scans": 0, "frames": 0, "tag_sets": 0, "detections": 0,
                       "no_pose": 0, "collisions": 0}
        self.odom_from_pose = None          # latest POSE (x, y, yaw) at fast fidelity, decoded when asked
        self._pose_bytes = None             # latest POSE as it came
        self.physics = self.controller = self.chair = self.safety = self.renderer = None
        self._touching = False

        if fidelity == "kinematic":
            from drivers.can_motor.safety import SafetySupervisor
            from .kinematic import KinematicChair
            self.chair = KinematicChair(self.world, self.spec, self.start_pose, self.rng_odom)
            self.safety = SafetySupervisor(float(self.spec["safety"]["cmd_timeout_s"]))
            self.subscribe(channels.DRIVE_CMD, self.on_drive_cmd)
            self.subscribe(channels.ESTOP, self.on_estop)
            self.every(1.0 / KINEMATIC_HZ, self.kinematic_step, name="kinematic")
        else:
            from .motor_controller import SimMotorController
            from .physics import PHYSICS_HZ, PhysicsChair
            self.physics = PhysicsChair(self.world, self.spec, self.start_pose, physics_hz or PHYSICS_HZ, gui=gui)
            self.controller = SimMotorController(can_bus, self.physics, self.spec)
            if fidelity == "full":
                if renderer == "pybullet":
                    from .renderer import SceneRenderer
                    self.renderer = SceneRenderer(self.world)
                else:
                    from .raycast_camera import RaycastCamera
                    self.renderer = RaycastCamera(self.world, self.world_tags.tags)
            self.contact_every = max(1, round(1.0 / (self.physics.dt * CONTACT_HZ)))
            self.every(self.physics.dt, self.physics_step, name="physics")
            self.every(protocol.cycle_time_s(protocol.ENCODER), lambda: self.controller.step(self.clock.now()),
                       name="motor_controller")
            if fidelity == "fast":
                self.subscribe(channels.POSE, self.on_pose, _PoseBytes)

        if fidelity != "kinematic":
            # at kinematic the step publishes it after POSE, as this timer did at the same instants
            self.every(1.0 / GROUND_TRUTH_HZ, self.publish_ground_truth, name="ground_truth")
        for k, lidar in enumerate(self.lidars):
            # scanners spread over the period, as unsynchronised devices are
            self.every(1.0 / lidar.rate, lambda l=lidar: self.publish_scan(l), name=lidar.channel,
                       phase_s=k / (len(self.lidars) * lidar.rate))
        if fidelity == "full":
            self.every(1.0 / self.cameras[0].rate, self.publish_images, name="cameras")
        else:
            self.every(1.0 / TAG_SET_HZ, self.publish_tags, name="tags")

    # -- command line --------------------------------------------------------
    @classmethod
    def add_arguments(cls, parser: argparse.ArgumentParser) -> None:
        import can.cli
        parser.add_argument("world", help="world file, or a name in sim/worlds/ (e.g. paper_office)")
        parser.add_argument("--fidelity", choices=FIDELITIES, default="full",
                            help="full: rendered cameras; fast: tag detections from geometry; "
                                 "kinematic: no physics, follows DRIVE_CMD itself (default full)")
        parser.add_argument("--seed", type=int, default=0, help="noise seed (default 0)")
        parser.add_argument("--start", type=float, nargs=3, metavar=("X", "Y", "YAW_DEG"),
                            help="start pose instead of the world's")
        parser.add_argument("--camera-size", default=None, metavar="WxH",
                            help="camera resolution, e.g. 640x480 (default deploy/chair.yaml's, 320x240)")
        parser.add_argument("--renderer", choices=RENDERERS, default="raycast",
                            help="full fidelity's cameras: raycast (per-column rays in the plan, ~1 ms a "
                                 "frame) or pybullet (TinyRenderer, the 3D scene, ~20-50 ms a frame)")
        parser.add_argument("--lidar-rate", type=float, default=None,
                            help="LIDAR scans per second (default deploy/chair.yaml's 40; kinematic: %g)"
                            % KINEMATIC_LIDAR[0])
        parser.add_argument("--lidar-step", type=float, default=None, metavar="DEG",
                            help="LIDAR beam spacing in degrees (default 0.25; kinematic: %g)" % KINEMATIC_LIDAR[1])
        parser.add_argument("--gui", action="store_true", help="open pybullet's window (needs a display)")
        can.cli.add_bus_arguments(parser, group_title=(
            "CAN bus of the simulated motor controller (python-can; default: udp_multicast on "
            "its default group, or CAN_INTERFACE / CAN_CHANNEL)"))

    @classmethod
    def from_args(cls, bus, clock, args):
        import can
        import can.cli
        world = world_or_exit(args.world)
        size = None
        if args.camera_size:
            try:
                w, h = (int(v) for v in args.camera_size.lower().split("x"))
            except ValueError:
                raise SystemExit(f"--camera-size: expected WxH such as 640x480, not {args.camera_size!r}")
            size = (w, h)
        start = None
        if args.start:
            start = [args.start[0], args.start[1], np.radians(args.start[2])]
        can_bus = None
        if args.fidelity != "kinematic":
            if getattr(args, "interface", None) is None and not os.environ.get("CAN_INTERFACE"):
                args.interface = "udp_multicast"
                if getattr(args, "channel", None) is None:
                    from can.interfaces.udp_multicast import UdpMulticastBus
                    args.channel = UdpMulticastBus.DEFAULT_GROUP_IPv4
            can_bus = can.cli.create_bus_from_namespace(args)
        return cls(bus, clock, world, fidelity=args.fidelity, seed=args.seed, can_bus=can_bus,
                   start_pose=start, camera_size=size, gui=args.gui, renderer=args.renderer,
                   lidar_rate=args.lidar_rate, lidar_step_deg=args.lidar_step, name=args.name)

    # -- state -----------------------------------------------------------------
    def true_pose(self) -> np.ndarray:
        return np.array(self._true_xyyaw())

    def _true_xyyaw(self) -> tuple[float, float, float]:
        # Python floats for the sensors: the scans and tag sets read them one by one
        return self.chair.pose if self.chair is not None else self.physics.pose_xyyaw()

    def odometry_pose(self) -> tuple[float, float, float] | None:
        """The odometry pose (local frame) a consumer of POSE would use now, or None."""
        if self.chair is not None:
            return self.chair.odom
        if self.odom_from_pose is None and self._pose_bytes is not None:
            msg = pose_t.decode(self._pose_bytes)
            self.odom_from_pose = (msg.pos[0], msg.pos[1], float(yaw_of(msg.orientation)))
        return self.odom_from_pose

    # -- kinematic -------------------------------------------------------------
    def on_drive_cmd(self, channel, msg) -> None:
        self.safety.command(self.clock.now(), msg.v, msg.omega, msg.utime * 1e-6)

    def on_estop(self, channel, msg) -> None:
        self.safety.estop(self.clock.now(), bool(msg.engage), f"{msg.source}: {msg.reason}")

    def kinematic_step(self) -> None:
        target = self.safety.target(self.clock.now())
        before = self.chair.collisions
        self.chair.step(1.0 / KINEMATIC_HZ, target.v if target.enabled else 0.0,
                        target.omega if target.enabled else 0.0, stop_now=target.stop_now)
        self.counts["collisions"] += self.chair.collisions - before
        self.publish(channels.POSE, encode_pose(self.clock.now_us(), *self.chair.odom, self.chair.v, self.chair.omega))
        self.publish_ground_truth()

    # -- physics ---------------------------------------------------------------
    def physics_step(self) -> None:
        self.physics.step(self.clock.now())
        self.counts["physics_steps"] += 1
        if self.counts["physics_steps"] % self.contact_every == 0:
            # a collision is the moment the body first touches, not every step it stays in contact
            touching = self.physics.touching()
            self.counts["collisions"] += touching and not self._touching
            self._touching = touching

    def on_pose(self, channel, data: bytes) -> None:
        self._pose_bytes, self.odom_from_pose = data, None

    # -- outputs ---------------------------------------------------------------
    def publish_ground_truth(self) -> None:
        # Python floats: encode_pose's arithmetic on numpy scalars cost 30 % more
        if self.chair is not None:
            (x, y, yaw), v, omega = self.chair.pose, self.chair.v, self.chair.omega
        else:
            x, y, yaw = self.physics.pose_xyyaw()
            lin, ang = self.physics.velocity()
            v, omega = lin[0] * math.cos(yaw) + lin[1] * math.sin(yaw), ang[2]
        self.publish(channels.SIM_GROUND_TRUTH, encode_pose(self.clock.now_us(), x, y, yaw, v, omega))

    def publish_scan(self, lidar) -> None:
        ranges = scan(lidar, self.lidar_casters[lidar.channel], self._true_xyyaw(), self.rng_lidar)
        self.counts["scans"] += 1
        self.publish(lidar.channel, encode_scan(self.clock.now_us(), ranges, lidar))

    def publish_images(self) -> None:
        utime = self.clock.now_us()
        pose = self.true_pose()
        for cam in self.cameras:
            gray = self.renderer.render_gray(cam, pose)
            self.publish(cam.channel, gray_image_msg(gray, utime, cam.K, cam.mount.t, cam.mount_quat))
            self.counts["frames"] += 1

    def publish_tags(self) -> None:
        odom = self.odometry_pose()
        if odom is None:
            self.counts["no_pose"] += 1
            return
        dets = detect(self.world_tags, self.rig, self._true_xyyaw(), odom, self.occluder,
                      self.tag_params, self.rng_tags)
        self.counts["tag_sets"] += 1
        self.counts["detections"] += len(dets)
        self.publish(channels.TAG_DETECTIONS, encode_detections(self.clock.now_us(), "sim_geometry", odom, dets))

    def on_close(self) -> None:
        if self.controller is not None:
            try:
                self.controller.can_bus.shutdown()
            except Exception:
                pass
        for part in (self.renderer, self.physics):
            close = getattr(part, "close", None)   # the raycast renderer holds nothing to release
            if close is not None:
                close()
