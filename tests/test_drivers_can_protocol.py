"""The CAN codec (drivers/can_motor/protocol.py) and the pure kinematics."""
import math

import can
import numpy as np
import pytest

from drivers.can_motor import protocol
from drivers.can_motor.kinematics import (
    DriveLimits, body_velocity, integrate_odometry, limit_command, ramp, ramp_command, wheel_speeds,
)
from procs.chairspec import load_chair_spec

LIMITS = DriveLimits.from_spec(load_chair_spec())
TRACK = float(load_chair_spec()["drive"]["track_width"])


def setpoint(enc, left=0.5, right=-0.25, enable=1):
    return enc.encode(protocol.SETPOINT, {"LeftWheelSpeed": left, "RightWheelSpeed": right, "Enable": enable})


def test_crc8_is_sae_j1850():
    assert protocol.crc8(b"123456789") == 0x4B      # the catalogue check value of CRC-8/SAE-J1850
    assert protocol.crc8(b"") == 0x00


def test_every_frame_round_trips_with_counter_and_crc():
    enc, rx_driver, rx_ctrl = protocol.FrameEncoder(), protocol.FrameChecker(), \
        protocol.FrameChecker(protocol.FROM_DRIVER)
    samples = {
        protocol.SETPOINT: {"LeftWheelSpeed": 1.234, "RightWheelSpeed": -0.4, "Enable": 1},
        protocol.ESTOP: {"EStopEngage": 1},
        protocol.ENCODER: {"LeftTicks": 123456, "RightTicks": 7},
        protocol.STATUS: {"CurrentLeft": 12.3, "CurrentRight": -4.5, "BatteryVoltage": 25.15,
                          "TemperatureLeft": 36.0, "TemperatureRight": 40.0,
                          **{f: i % 2 for i, f in enumerate(protocol.FAULT_SIGNALS)}},
        protocol.HEARTBEAT: {"ControllerState": protocol.CONTROLLER_STATES["Enabled"], "SetpointsRejected": 3},
    }
    for name, signals in samples.items():
        for k in range(3):
            msg = enc.encode(name, signals)
            assert msg.arbitration_id == protocol.FRAME_IDS[name] and len(msg.data) == 8
            assert msg.data[6] >> 4 == k                       # alive counter
            assert msg.data[7] == protocol.frame_crc(msg.arbitration_id, msg.data)
            rx = rx_ctrl if name in protocol.FROM_DRIVER else rx_driver
            decoded = rx.check(msg)
            assert decoded is not None, rx.last_reject
            for key, value in signals.items():
                assert decoded[key] == pytest.approx(value, abs=1e-9), (name, key)
    assert protocol.fault_bits(samples[protocol.STATUS]) == 0b10101010
    assert protocol.fault_names(0b10) == ["FaultOverCurrentRight"]


def test_cycle_times_come_from_the_dbc():
    assert protocol.cycle_time_s(protocol.SETPOINT) == pytest.approx(0.02)   # 50 Hz
    assert protocol.cycle_time_s(protocol.ENCODER) == pytest.approx(0.01)    # 100 Hz
    assert protocol.cycle_time_s(protocol.STATUS) == pytest.approx(0.1)      # 10 Hz


def test_corrupted_frames_are_rejected_and_counted():
    enc, rx = protocol.FrameEncoder(), protocol.FrameChecker(protocol.FROM_DRIVER)
    good = setpoint(enc)
    for i in range(8):
        data = bytearray(good.data)
        data[i] ^= 0x04
        assert rx.check(can.Message(arbitration_id=good.arbitration_id, data=data, is_extended_id=False)) is None
    # the same payload on another id fails too: the id is inside the CRC
    estop_id = protocol.FRAME_IDS[protocol.ESTOP]
    assert rx.check(can.Message(arbitration_id=estop_id, data=good.data, is_extended_id=False)) is None
    short = can.Message(arbitration_id=good.arbitration_id, data=good.data[:7], is_extended_id=False)
    assert rx.check(short) is None
    assert rx.stats.bad_crc == 10 and rx.stats.accepted == 0
    assert rx.check(good) is not None


def test_replayed_and_repeated_frames_are_rejected():
    enc, rx = protocol.FrameEncoder(), protocol.FrameChecker(protocol.FROM_DRIVER)
    frames = [setpoint(enc, left=0.1 * i) for i in range(6)]
    for f in frames[:4]:
        assert rx.check(f) is not None
    assert rx.check(frames[3]) is None                      # repeated
    assert rx.check(frames[1]) is None                      # replayed single old frame
    assert rx.check(frames[2]) is None                      # ...and the one after it
    assert rx.check(frames[3]) is None                      # ...and a third in sequence: repeats the last accepted
    assert rx.stats.stale_counter == 4
    assert rx.check(frames[4])["LeftWheelSpeed"] == pytest.approx(0.4)   # the live stream goes on
    assert rx.check(frames[5]) is not None


def test_lost_frames_counted_and_restarted_sender_resyncs():
    enc, rx = protocol.FrameEncoder(), protocol.FrameChecker(protocol.FROM_DRIVER, max_delta=3)
    frames = [setpoint(enc) for _ in range(12)]
    assert rx.check(frames[0]) is not None
    assert rx.check(frames[3]) is not None                   # two lost: within max_delta
    assert rx.stats.lost == 2
    assert rx.check(frames[8]) is None                       # five missing: treated as out of order
    restarted = protocol.FrameEncoder()                      # a sender that restarted counts from 0
    results = [rx.check(setpoint(restarted)) is not None for _ in range(4)]
    assert results == [False, False, True, True]
    assert rx.stats.resyncs == 1


def test_frames_of_other_nodes_and_error_frames_are_ignored():
    rx = protocol.FrameChecker(protocol.FROM_CONTROLLER)
    assert rx.check(setpoint(protocol.FrameEncoder())) is None       # our own frame, echoed
    assert rx.check(can.Message(arbitration_id=0x7FF, data=bytes(8), is_extended_id=False)) is None
    assert rx.check(can.Message(arbitration_id=0x40, is_error_frame=True)) is None
    assert rx.stats.ignored == 3 and rx.stats.bad_crc == 0


def test_ticks_wrap_modulo_2_24():
    enc, rx = protocol.FrameEncoder(), protocol.FrameChecker()
    decoded = rx.check(enc.encode(protocol.ENCODER, {"LeftTicks": -3, "RightTicks": (1 << 24) + 5}))
    assert (decoded["LeftTicks"], decoded["RightTicks"]) == ((1 << 24) - 3, 5)
    assert protocol.tick_delta(2, (1 << 24) - 3) == 5
    assert protocol.tick_delta((1 << 24) - 3, 2) == -5


def test_out_of_range_setpoint_raises():
    with pytest.raises(Exception, match="LeftWheelSpeed"):
        setpoint(protocol.FrameEncoder(), left=40.0)


def test_layouts_derived_from_the_dbc_encode_and_decode_as_cantools():
    """The fast codec against cantools itself on random in-range values of
    every signal of every frame, the ends of each range included, and the
    strict range check at both ends."""
    rng = np.random.default_rng(11)
    for msg_def in protocol.database().messages:
        layout = protocol.LAYOUTS[msg_def.frame_id]
        for trial in range(300):
            values = {}
            for sig in msg_def.signals:
                lo, hi = sig.minimum, sig.maximum
                raw = int(rng.integers(round((lo - sig.offset) / sig.scale), round((hi - sig.offset) / sig.scale) + 1))
                value = (lo, hi)[trial] if trial < 2 else raw * sig.scale + sig.offset
                if trial % 3 == 2:            # between two raw steps: both round alike
                    value = min(max(value + float(rng.uniform(-0.49, 0.49)) * sig.scale, lo), hi)
                values[sig.name] = value
            data = layout.encode(values)
            assert data == msg_def.encode(values, scaling=True, strict=True), (msg_def.name, values)
            ours, theirs = layout.decode(data), msg_def.decode(data, decode_choices=False, scaling=True)
            assert ours.keys() == theirs.keys()
            for name, value in theirs.items():
                assert type(ours[name]) is type(value) and ours[name] == pytest.approx(value, abs=1e-12), name
        for sig in msg_def.signals:
            base = {s.name: s.minimum for s in msg_def.signals}
            for bad in (sig.minimum - abs(sig.scale), sig.maximum + abs(sig.scale)):
                with pytest.raises(ValueError, match=rf"{msg_def.name}: signal {sig.name} = .* outside its DBC range"):
                    layout.encode({**base, sig.name: bad})
    with pytest.raises(ValueError, match="EStop: missing signals EStopEngage; unknown signals Engage"):
        protocol.LAYOUTS[protocol.FRAME_IDS[protocol.ESTOP]].encode({"Engage": 1, "AliveCounter": 0, "CRC": 0})


def test_wheel_speeds_invert_body_velocity():
    left, right = wheel_speeds(0.7, 0.9, TRACK)
    assert right - left == pytest.approx(0.9 * TRACK)
    assert body_velocity(left, right, TRACK) == pytest.approx((0.7, 0.9))


def test_limits_speed_reverse_yaw_and_wheel():
    assert limit_command(5.0, 0.0, LIMITS, TRACK) == (LIMITS.max_speed, 0.0)
    assert limit_command(-5.0, 0.0, LIMITS, TRACK) == (-LIMITS.max_reverse_speed, 0.0)
    assert limit_command(0.0, 9.0, LIMITS, TRACK)[1] == LIMITS.max_yaw_rate
    v, omega = limit_command(1.2, 1.2, LIMITS, TRACK)        # outer wheel would be 1.536 m/s
    assert max(map(abs, wheel_speeds(v, omega, TRACK))) == pytest.approx(LIMITS.max_wheel_speed)
    assert omega / v == pytest.approx(1.0)                   # the curvature asked for is kept
    assert limit_command(float("nan"), 0.3, LIMITS, TRACK) == (0.0, 0.0)


def test_ramp_uses_accel_and_decel():
    assert ramp(0.0, 1.0, 0.1, 0.8, 1.5) == pytest.approx(0.08)
    assert ramp(1.0, 0.0, 0.1, 0.8, 1.5) == pytest.approx(0.85)
    assert ramp(0.5, -0.5, 0.1, 0.8, 1.5) == pytest.approx(0.35)     # reversing brakes first
    assert ramp(-0.2, -0.21, 0.1, 0.8, 1.5) == pytest.approx(-0.21)  # close enough: reach it
    v, omega = ramp_command(0.0, 0.0, 1.0, 1.0, 0.02, LIMITS, TRACK)
    assert v == pytest.approx(LIMITS.max_accel * 0.02)
    left, right = wheel_speeds(0.0, omega, TRACK)
    assert right - left == pytest.approx(2 * LIMITS.max_accel * 0.02)


def test_odometry_drives_a_closed_circle_and_a_straight_line():
    x = y = yaw = 0.0
    steps, radius = 1000, 2.0
    dyaw = 2 * math.pi / steps
    for _ in range(steps):
        x, y, yaw = integrate_odometry(x, y, yaw, (radius - TRACK / 2) * dyaw, (radius + TRACK / 2) * dyaw, TRACK)
    assert (x, y) == pytest.approx((0.0, 0.0), abs=1e-9)
    assert abs(yaw) < 1e-9
    x, y, yaw = integrate_odometry(0.0, 0.0, math.pi / 2, 1.0, 1.0, TRACK)
    assert (x, y, yaw) == pytest.approx((0.0, 1.0, math.pi / 2))
    # a quarter circle in one step is exact (constant curvature)
    x, y, yaw = integrate_odometry(0.0, 0.0, 0.0, (1 - TRACK / 2) * math.pi / 2, (1 + TRACK / 2) * math.pi / 2, TRACK)
    assert (x, y, yaw) == pytest.approx((1.0, 1.0, math.pi / 2))


def test_a_chair_spec_without_a_limit_is_named():
    spec = {**load_chair_spec(), "limits": {k: v for k, v in load_chair_spec()["limits"].items() if k != "max_accel"}}
    with pytest.raises(ValueError, match=r"limits.max_accel: missing"):
        DriveLimits.from_spec(spec)


def test_every_signal_of_the_dbc_is_documented():
    db = protocol.database()
    assert {m.name for m in db.messages} == set(protocol.FROM_DRIVER + protocol.FROM_CONTROLLER)
    for message in db.messages:
        assert message.comment and message.cycle_time, message.name
        assert message.length == 8 and not message.is_extended_frame
        for signal in message.signals:
            assert signal.comment, (message.name, signal.name)
            if signal.scale != 1 or signal.offset != 0:
                assert signal.unit and "scale" in signal.comment, (message.name, signal.name)
