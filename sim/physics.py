"""The pybullet side of the simulator: one private client per simulator
(p.DIRECT, or GUI on request), the world's bodies, the wheelchair, wheel
velocity motors, stepping and pose read-back. Cameras render in a client
of their own (sim/renderer.py).

Wheels are under velocity control with a torque limit (the motor's stall
torque): the controller's ramped rim speeds are their targets, the
torque limit and the chair's mass give the physical acceleration, and a
wall stops the chair while the motors push against it.
"""
from __future__ import annotations

import contextlib
import ctypes
import functools
import math
import os
import sys

import numpy as np
import pybullet as p
from pybullet_utils import bullet_client

from .chair_urdf import write_chair_urdf
from .scene import CHAIR_GROUP, FLOOR_GROUP, WORLD_GROUP, build_collision_world, build_scene, cache_dir

#: per wheel, N m: enough for 1.5 m/s^2 with 120 kg on 0.17 m wheels, and to climb a 1:12 ramp
WHEEL_TORQUE = 40.0
#: steps per second: at 50 Hz a straight drive, arcs and a wall stop end within a centimetre of
#: 100 Hz (tests/test_sim_drive.py) for half the CPU; the motor controller still runs at its
#: encoder frames' 100 Hz, reading the wheels between steps at their speeds (wheel_angles)
PHYSICS_HZ = 50.0
WHEEL_FRICTION = 2.0
#: Bullet's solver stops its (at most 50) passes of a step once a pass's impulse corrections, squared,
#: sum to less than this, (N s)^2: under 0.3 N of force over a 50 Hz step on a 1060 N chair. At
#: pybullet's 1e-7 a driving step cost 220 us here, at this 130 us (benchmarks/sim_rtf.py: the
#: physics step is most of `fast`). The drives of tests/test_sim_drive.py and sim_rtf.py end within
#: 1.3 cm and 0.25 degrees of where they ended at 1e-7, about as close as at 100 Hz (test; 1e-4
#: bought no more time and moved them 2-3 cm; 1e-5 half the time and half the distance)
SOLVER_RESIDUAL = 3e-5
CASTER_LINKS = ("front_left_caster", "front_right_caster", "rear_left_caster", "rear_right_caster")


@contextlib.contextmanager
def quiet_stdout():
    """pybullet's C side prints its argv and build time on connect; keep them off stdout."""
    sys.stdout.flush()
    saved = os.dup(1)
    try:
        with open(os.devnull, "w") as null:
            os.dup2(null.fileno(), 1)
        yield
    finally:
        # C's stdio buffers what pybullet printed: flush it into /dev/null before fd 1 comes back
        ctypes.CDLL(None).fflush(None)
        os.dup2(saved, 1)
        os.close(saved)


class PhysicsChair:
    def __init__(self, world, spec: dict, start_pose, physics_hz: float = PHYSICS_HZ, gui: bool = False):
        with quiet_stdout():
            self.pb = bullet_client.BulletClient(connection_mode=p.GUI if gui else p.DIRECT)
        pb = self.pb
        self.dt = 1.0 / physics_hz
        pb.setGravity(0, 0, -9.81)
        # one solver pass per step: at 50 Hz a straight drive and a turn on the
        # spot match their results at 100 Hz within millimetres
        pb.setPhysicsEngineParameter(fixedTimeStep=self.dt, numSubSteps=1, deterministicOverlappingPairs=1,
                                     solverResidualThreshold=SOLVER_RESIDUAL)
        # headless, physics needs only collision shapes; with a window, the scene to look at
        if gui:
            build_scene(pb, world)
        else:
            build_collision_world(pb, world)
        self.radius = float(spec["drive"]["wheel_radius"])
        urdf = write_chair_urdf(cache_dir() / "wheelchair.urdf", spec)
        x, y, yaw = start_pose
        self.body = pb.loadURDF(str(urdf), [x, y, 0.002], pb.getQuaternionFromEuler([0, 0, yaw]),
                                flags=pb.URDF_USE_INERTIA_FROM_FILE)
        # pybullet reports the base's centre of mass; the body frame is offset from it
        self.com_offset = tuple(pb.getDynamicsInfo(self.body, -1)[3])
        names = {pb.getJointInfo(self.body, j)[12].decode(): j for j in range(pb.getNumJoints(self.body))}
        self.wheels = [names["left_wheel"], names["right_wheel"]]
        # the body box meets walls and landmarks; wheels and casters only the floor, so
        # the wheels' contact spheres (round in every direction) never touch a wall
        pb.setCollisionFilterGroupMask(self.body, -1, CHAIR_GROUP, WORLD_GROUP | FLOOR_GROUP)
        for link in names.values():
            pb.setCollisionFilterGroupMask(self.body, link, CHAIR_GROUP, FLOOR_GROUP)
        for c in CASTER_LINKS:
            pb.changeDynamics(self.body, names[c], lateralFriction=0.0, rollingFriction=0.0, spinningFriction=0.0)
        for w in self.wheels:
            # Bullet's solver friction is soft: at 1.0 a chair braking into a turn slips 10 %
            # of its yaw on the wheels (5.6 % at 1.2, under 2 % at 1.5, 0 at 2.0, where arcs
            # accelerating out of a turn are within 2 %); rubber on a floor grips like 2.0 here
            pb.changeDynamics(self.body, w, lateralFriction=WHEEL_FRICTION, rollingFriction=0.0,
                              spinningFriction=0.0)
            pb.setJointMotorControl2(self.body, w, p.VELOCITY_CONTROL, targetVelocity=0.0, force=WHEEL_TORQUE)
        # called every step: pybullet's functions bound to this client once, not through
        # BulletClient's per-call attribute lookup
        cid = pb._client
        self._step = functools.partial(p.stepSimulation, physicsClientId=cid)
        self._motors = functools.partial(p.setJointMotorControlArray, self.body, self.wheels, p.VELOCITY_CONTROL,
                                         forces=[WHEEL_TORQUE, WHEEL_TORQUE], physicsClientId=cid)
        self._joints = functools.partial(p.getJointStates, self.body, self.wheels, physicsClientId=cid)
        self._base = functools.partial(p.getBasePositionAndOrientation, self.body, physicsClientId=cid)
        self._velocity = functools.partial(p.getBaseVelocity, self.body, physicsClientId=cid)
        self._targets = None
        self.set_wheel_speeds(0.0, 0.0)
        # settle onto the floor
        for _ in range(20):
            pb.stepSimulation()
        self._pose = self._joint_states = None
        self.stepped_at = None            # clock time (s) of the last step()

    def set_wheel_speeds(self, left: float, right: float) -> None:
        """Rim speeds (m/s) the motors hold, torque permitting."""
        targets = (left / self.radius, right / self.radius)
        if targets != self._targets:      # the motors keep their targets between calls
            self._motors(targetVelocities=targets)
            self._targets = targets

    def step(self, now: float) -> None:
        """One physics step, taken at clock time now (s)."""
        self._step()
        self._pose = self._joint_states = None
        self.stepped_at = now

    def _wheel_joints(self):
        """The wheels' joint states of the last step (read once per step: the
        controller reads them at 100 Hz, twice a step)."""
        if self._joint_states is None:
            self._joint_states = self._joints()
        return self._joint_states

    def touching(self) -> bool:
        """The chair's body touches a wall or landmark."""
        return bool(self.pb.getContactPoints(bodyA=self.body, linkIndexA=-1))

    def pose(self) -> np.ndarray:
        """True x, y, yaw of the chair's body frame."""
        return np.array(self.pose_xyyaw())

    def pose_xyyaw(self) -> tuple[float, float, float]:
        """pose() as Python floats, read once per step: the ground truth at 50 Hz and the
        scans at 80 Hz take it so (an array per reading cost as much as pybullet's call)."""
        if self._pose is None:
            (px, py, _), (qx, qy, qz, qw) = self._base()
            # the rotation's first two rows (quaternion to matrix), applied to the centre-of-mass offset
            r00, r01, r02 = 1 - 2 * (qy * qy + qz * qz), 2 * (qx * qy - qz * qw), 2 * (qx * qz + qy * qw)
            r10, r11, r12 = 2 * (qx * qy + qz * qw), 1 - 2 * (qx * qx + qz * qz), 2 * (qy * qz - qx * qw)
            cx, cy, cz = self.com_offset
            self._pose = (px - (r00 * cx + r01 * cy + r02 * cz), py - (r10 * cx + r11 * cy + r12 * cz),
                          math.atan2(r10, r00))
        return self._pose

    def velocity(self) -> tuple[tuple, tuple]:
        """Linear (m/s) and angular (rad/s) velocity of the base, world frame."""
        return self._velocity()

    def wheel_angles(self, at: float) -> tuple[float, float]:
        """Wheel angles (rad) at clock time `at` (s): the last step's, turned
        on at the wheels' speeds to `at`, as an encoder read between two
        physics steps sees the wheels turning (it reads them at 100 Hz)."""
        (left, w_left, *_), (right, w_right, *_) = self._wheel_joints()
        ahead = 0.0 if self.stepped_at is None else at - self.stepped_at
        return left + w_left * ahead, right + w_right * ahead

    def wheel_state(self) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """Wheel angles (rad), angular speeds (rad/s) and motor torques (N m)."""
        states = self._wheel_joints()
        return (np.array([s[0] for s in states]), np.array([s[1] for s in states]),
                np.array([s[3] for s in states]))

    def close(self) -> None:
        try:
            self.pb.disconnect()
        except p.error:
            pass
