"""The simulated chair moves as physics says: a straight drive down the
hallway, a collision with a wall, the motor controller's watchdog, the
same seed giving the same run, and physics at its rate and solver
tolerance driving as at finer ones. Composed (SimClock, the composition's
CAN bus and message queue)."""
import math

import can
import numpy as np
import pytest

from chairlcm import drive_cmd_t
from drivers.can_motor import protocol
from procs import channels
from procs.geometry import wrap_angle, yaw_of
from procs.runtime import Composition
from sim.compose import add_simulated_chair
from sim.physics import PHYSICS_HZ
from sim.simulator import Simulator


def drive(comp, probe, v, omega, seconds, period=0.05):
    for _ in range(int(round(seconds / period))):
        m = drive_cmd_t()
        m.utime, m.v, m.omega, m.source = comp.clock.now_us(), v, omega, "test"
        probe.publish(channels.DRIVE_CMD, m)
        comp.run_for(period)


def record(probe, *chans):
    got = {c: [] for c in chans}
    for c in chans:
        probe.subscribe(c, lambda ch, m: got[ch].append(m))
    return got


@pytest.mark.parametrize("fidelity", ["fast", "kinematic"])
def test_straight_drive_down_the_hallway_ends_where_physics_says(fidelity):
    with Composition() as comp:
        sim = add_simulated_chair(comp, "paper_office", fidelity=fidelity, start_pose=[2.0, 1.2, 0.0])
        probe = comp.bus("probe")
        got = record(probe, channels.POSE, channels.SIM_GROUND_TRUTH)
        drive(comp, probe, 1.0, 0.0, 8.0)
        drive(comp, probe, 0.0, 0.0, 3.0)
        x, y, yaw = sim.true_pose()
    # 0.8 m/s^2 up to 1 m/s (0.625 m), cruise to t = 8 s (6.75 m), 1.5 m/s^2 down (0.333 m)
    expected = 0.625 + 6.75 + 1.0 / (2 * 1.5)
    assert x - 2.0 == pytest.approx(expected, abs=0.15)
    assert abs(y - 1.2) < 0.05 and abs(yaw) < math.radians(1.0)
    # odometry agrees with the truth in the local frame (origin at the start pose)
    odo = got[channels.POSE][-1].pos
    assert odo[0] == pytest.approx(x - 2.0, rel=0.03) and abs(odo[1]) < 0.1
    truth = got[channels.SIM_GROUND_TRUTH]
    assert len(truth) == pytest.approx(11 * 50, abs=3)
    assert sim.counts["collisions"] == 0
    assert abs(truth[-1].vel[0]) < 0.02   # stopped


@pytest.mark.parametrize("fidelity", ["fast", "kinematic"])
def test_a_wall_stops_the_chair(fidelity):
    # facing the hallway's south wall at x = 4 (no door there); the wall's face is at y = 0.05
    with Composition() as comp:
        sim = add_simulated_chair(comp, "paper_office", fidelity=fidelity, start_pose=[4.0, 1.6, -math.pi / 2])
        probe = comp.bus("probe")
        drive(comp, probe, 0.5, 0.0, 4.0)
        stuck = sim.true_pose()
        drive(comp, probe, 0.5, 0.0, 2.0)
        end = sim.true_pose()
    front = 0.10 + 1.10 / 2   # footprint centre ahead of the axle plus half the length
    assert 0.05 + front - 0.02 <= end[1] <= 0.05 + front + 0.1
    assert abs(end[1] - stuck[1]) < 0.02       # pushing on does not get it through
    assert abs(end[0] - 4.0) < 0.1
    assert sim.counts["collisions"] >= 1


@pytest.mark.parametrize("fidelity", ["fast", "kinematic"])
def test_a_landmark_stops_the_chair_at_its_face(fidelity):
    """office_1's desk spans y 6.25 to 6.95; the chair drives at it. It
    stops where its front meets the desk, as the LIDAR sees it, not short of
    it (the kinematic chair kept 5 cm off landmarks, where the planner's
    2 cm sweep margin let it drive, and stood pushing for minutes)."""
    with Composition() as comp:
        sim = add_simulated_chair(comp, "paper_office", fidelity=fidelity, start_pose=[3.2, 4.8, math.pi / 2])
        probe = comp.bus("probe")
        drive(comp, probe, 0.5, 0.0, 5.0)
        end = sim.true_pose()
    front = 0.10 + 1.10 / 2
    assert 6.25 - front - 0.02 <= end[1] <= 6.25 - front + 0.01
    assert sim.counts["collisions"] >= 1


def test_a_kinematic_chair_passes_a_door_jamb_4_cm_off_its_end():
    """The bathroom door of paper_office spans x 0.9 to 2.1 in the wall y = 0;
    the chair drives south through it with its right side at x = 0.94. A
    jamb ends flat at the door, as the LIDAR and pybullet's boxes have it:
    the kinematic chair, whose walls had round ends half a wall past the
    door's edge, stopped there and turned against nothing. (pybullet keeps
    its own contact margin of a few centimetres, so at `fast` the chair
    scrapes this jamb.)"""
    with Composition() as comp:
        sim = add_simulated_chair(comp, "paper_office", fidelity="kinematic",
                                  start_pose=[0.9 + 0.04 + 0.65 / 2, 1.2, -math.pi / 2])
        probe = comp.bus("probe")
        drive(comp, probe, 0.5, 0.0, 5.0)
        end = sim.true_pose()
    assert end[1] < -1.0 and sim.counts["collisions"] == 0, (end, sim.counts["collisions"])


def test_motor_controller_watchdog_stops_the_wheels():
    """The test plays the driver on CAN: setpoints for 1 s, then silence."""
    channel = "watchdog-test"
    with Composition() as comp:
        sim = comp.add(Simulator, "paper_office", fidelity="fast",
                       can_bus=can.Bus(interface="virtual", channel=channel), start_pose=[4.0, 1.2, 0.0])
        driver_side = can.Bus(interface="virtual", channel=channel)
        enc = protocol.FrameEncoder()
        checker = protocol.FrameChecker(protocol.FROM_CONTROLLER)
        frames = []

        def pump():
            while (msg := driver_side.recv(timeout=0)) is not None:
                sig = checker.check(msg)
                if sig is not None:
                    frames.append((comp.clock.now(), msg.arbitration_id, sig))
        def run(seconds, send):
            for k in range(int(round(seconds / 0.005))):
                if send and k % 4 == 0:   # 50 Hz, as the driver
                    driver_side.send(enc.encode(protocol.SETPOINT, {"LeftWheelSpeed": 0.5, "RightWheelSpeed": 0.5,
                                                                   "Enable": 1}))
                comp.run_for(0.005)
                pump()
        run(1.0, send=True)
        t_last = comp.clock.now()
        speed = np.abs(sim.physics.wheel_state()[1]) * sim.physics.radius
        assert np.all(speed > 0.4)
        run(0.2 + 0.5 / 3.0 + 0.15, send=False)  # watchdog, braking from 0.5 m/s, settling
        speed = np.abs(sim.physics.wheel_state()[1]) * sim.physics.radius
        assert np.all(speed < 0.03), speed
        run(0.3, send=False)
        driver_side.shutdown()
    status = [(t, s) for t, fid, s in frames if fid == protocol.FRAME_IDS[protocol.STATUS]]
    assert any(s["FaultSetpointTimeout"] for t, s in status if t > t_last + 0.25)
    assert not any(s["FaultSetpointTimeout"] for t, s in status if t < t_last)
    enc_times = [t for t, fid, _ in frames if fid == protocol.FRAME_IDS[protocol.ENCODER]]
    assert np.median(np.diff(enc_times)) == pytest.approx(0.01, abs=0.001)   # 100 Hz
    assert len(status) == pytest.approx(10 * (frames[-1][0] - frames[0][0]), abs=2)   # 10 Hz


def _run(seed, fidelity="fast"):
    with Composition() as comp:
        sim = add_simulated_chair(comp, "paper_office", fidelity=fidelity, seed=seed, start_pose=[2.0, 5.0, -math.pi / 2])
        probe = comp.bus("probe")
        got = record(probe, channels.SIM_GROUND_TRUTH, channels.LIDAR_FRONT, channels.TAG_DETECTIONS)
        drive(comp, probe, 0.8, 0.0, 3.0)
        drive(comp, probe, 0.5, 0.6, 3.0)
    traj = np.array([[m.utime, *m.pos[:2], *m.orientation] for m in got[channels.SIM_GROUND_TRUTH]])
    scans = np.array([m.ranges for m in got[channels.LIDAR_FRONT]])
    tags = [(m.utime, d.id, *d.pos_world) for m in got[channels.TAG_DETECTIONS] for d in m.detections]
    return traj, scans, tags


def test_same_seed_same_run_composed():
    a, b, c = _run(7), _run(7), _run(8)
    assert np.array_equal(a[0], b[0]) and np.array_equal(a[1], b[1]) and a[2] == b[2]
    assert a[2], "no tags seen on the way out of the office"
    assert not np.array_equal(a[1], c[1])          # the noise follows the seed
    assert np.abs(a[0][:, 1:3] - c[0][:, 1:3]).max() < 1e-6   # physics does not


def test_kinematic_honours_estop_and_the_command_timeout():
    from chairlcm import estop_t
    with Composition() as comp:
        sim = add_simulated_chair(comp, "paper_office", fidelity="kinematic", start_pose=[2.0, 1.2, 0.0])
        probe = comp.bus("probe")
        drive(comp, probe, 1.0, 0.0, 2.0)
        assert sim.chair.v > 0.9
        e = estop_t()
        e.utime, e.engage, e.source, e.reason = comp.clock.now_us(), True, "test", "button"
        probe.publish(channels.ESTOP, e)
        comp.run_for(0.05)
        assert sim.chair.v == 0.0                       # a safety stop is immediate, not ramped
        x = sim.true_pose()[0]
        drive(comp, probe, 1.0, 0.0, 1.0)               # latched: commands do not move it
        assert sim.true_pose()[0] == pytest.approx(x)
        e.engage = False
        probe.publish(channels.ESTOP, e)
        drive(comp, probe, 0.5, 0.0, 1.0)
        assert sim.true_pose()[0] > x + 0.2             # released: new commands drive again
        comp.run_for(0.25 + 0.5 / 1.5 + 0.1)            # commands stop: timeout, then braking
        assert sim.chair.v == 0.0


def _turning_drive(physics_hz=None):
    """Straight, braking into a turn on the spot, arcs both ways, in the open
    middle of the lobby: (true pose, odometry's final POSE, collisions)."""
    kwargs = {} if physics_hz is None else {"physics_hz": physics_hz}
    with Composition() as comp:
        sim = add_simulated_chair(comp, "stata_lobby", fidelity="fast", start_pose=[3.0, 3.0, 0.0], **kwargs)
        probe = comp.bus("probe")
        got = record(probe, channels.POSE)
        drive(comp, probe, 1.0, 0.0, 3.0)
        drive(comp, probe, 0.0, 1.2, 1.3)      # braking from 1 m/s while turning left
        drive(comp, probe, 0.6, -0.6, 2.0)     # an arc to the right
        drive(comp, probe, 0.6, 0.6, 2.0)      # and to the left
        drive(comp, probe, 0.0, 0.0, 1.0)
        return sim.true_pose(), got[channels.POSE][-1], sim.counts["collisions"]


def test_wheels_do_not_slip_braking_into_a_turn():
    """Encoder odometry (the CAN driver's POSE) follows the true heading
    through a stop-and-turn and arcs both ways (touching a wall, wheels do
    slip): the wheels grip."""
    true, odo, collisions = _turning_drive()
    assert collisions == 0
    assert abs(true[2]) > 0.3                              # it did turn
    assert abs(wrap_angle(yaw_of(odo.orientation) - true[2])) < 0.03


def test_physics_at_its_default_rate_drives_as_at_twice_the_rate():
    """pybullet steps at sim.physics.PHYSICS_HZ (the motor controller at its
    100 Hz regardless): the same drive at twice the rate ends within a few
    centimetres and a degree."""
    assert PHYSICS_HZ == 50.0
    coarse, fine = _turning_drive(), _turning_drive(2 * PHYSICS_HZ)
    assert np.hypot(*(coarse[0][:2] - fine[0][:2])) < 0.05
    assert abs(wrap_angle(coarse[0][2] - fine[0][2])) < math.radians(1.0)
    assert np.hypot(*(np.subtract(coarse[1].pos[:2], fine[1].pos[:2]))) < 0.05


def test_the_solver_tolerance_drives_as_bullets_own(monkeypatch):
    """pybullet's solver stops at sim.physics.SOLVER_RESIDUAL, not at its own
    1e-7: the turning drive ends within a centimetre and a quarter degree of
    where it ends at 1e-7 (0.3 cm and 0.07 degrees here)."""
    import sim.physics
    ours = _turning_drive()
    monkeypatch.setattr(sim.physics, "SOLVER_RESIDUAL", 1e-7)
    bullets = _turning_drive()
    assert np.hypot(*(ours[0][:2] - bullets[0][:2])) < 0.01
    assert abs(wrap_angle(ours[0][2] - bullets[0][2])) < math.radians(0.25)
