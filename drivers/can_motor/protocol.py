"""The chair's CAN protocol: the one codec that the driver and the (simulated)
motor controller both use. The frames and signals are defined in
chair_motor.dbc beside this file. cantools reads it; each frame is then
encoded and decoded by a FrameLayout derived from cantools' definition at
load time (shifts and masks of the payload read as one little-endian
integer, the DBC's own ranges checked as cantools' strict encoding does),
which gives cantools' bytes and values (test) at a fraction of its per-frame
cost: the simulator exchanges 180 frames per simulated second.

End-to-end protection, the same on every frame of the DBC:

- AliveCounter, bits 52-55 (high nibble of byte 6): the sender adds one
  modulo 16 for every frame of that id it sends.
- CRC, byte 7: CRC-8/SAE-J1850 (polynomial 0x1D, initial value 0xFF, not
  reflected, final XOR 0xFF; check value 0x4B for b"123456789"), computed over
  the frame id as two bytes (low byte first, so that a frame on the wrong id
  fails) followed by data bytes 0..6. This is AUTOSAR E2E profile 1's CRC
  with the frame id as its data id.

API (stable; extend only):

    FRAME_IDS[name]          frame id of ESTOP, SETPOINT, ENCODER, STATUS, HEARTBEAT
    cycle_time_s(name)       the frame's period from the DBC (GenMsgCycleTime)
    FrameEncoder().encode(name, signals) -> can.Message
        physical signal values by DBC name (m/s, A, V, degC, ticks); fills
        AliveCounter and CRC. Tick counts may be any integer: they are sent
        modulo TICKS_MODULUS (free-running counters).
    FrameChecker(names).check(msg) -> dict | None
        the decoded physical signals of a valid frame whose name is in
        names, else None; rejected frames are counted in .stats
        (bad_crc, stale_counter, ...). Frames of ids not in names (a node's
        own frames, which python-can's udp_multicast delivers back to it) are
        ignored and counted as such; error frames are the caller's business.
    FROM_DRIVER, FROM_CONTROLLER   the names each side sends
    tick_delta(new, old)     signed tick difference across the 2**24 wrap
    fault_bits(signals)      the MotorStatus fault signals as one int (bit i = FAULT_SIGNALS[i])
    fault_names(bits)        the names of the set fault bits
    crc8(data)               CRC-8/SAE-J1850 of bytes
    CONTROLLER_STATES        ControllerHeartbeat.ControllerState values by name

Frame and signal names (see the DBC for scale and unit of each):

    ESTOP      "EStop"               driver -> controller  EStopEngage
    SETPOINT   "DriveSetpoint"       driver -> controller  LeftWheelSpeed, RightWheelSpeed (m/s), Enable
    ENCODER    "EncoderTicks"        controller -> driver  LeftTicks, RightTicks
    STATUS     "MotorStatus"         controller -> driver  CurrentLeft/Right (A), BatteryVoltage (V),
                                                           TemperatureLeft/Right (degC), Fault* bits
    HEARTBEAT  "ControllerHeartbeat" controller -> driver  ControllerState, SetpointsRejected
"""
import math
from dataclasses import dataclass
from functools import lru_cache
from pathlib import Path

import can
import cantools

DBC_PATH = Path(__file__).resolve().with_name("chair_motor.dbc")

ESTOP = "EStop"
SETPOINT = "DriveSetpoint"
ENCODER = "EncoderTicks"
STATUS = "MotorStatus"
HEARTBEAT = "ControllerHeartbeat"

FROM_DRIVER = (ESTOP, SETPOINT)
FROM_CONTROLLER = (ENCODER, STATUS, HEARTBEAT)

COUNTER = "AliveCounter"
CRC = "CRC"
COUNTER_MODULUS = 16
TICKS_MODULUS = 1 << 24
TICK_SIGNALS = ("LeftTicks", "RightTicks")

FAULT_SIGNALS = (
    "FaultOverCurrentLeft", "FaultOverCurrentRight", "FaultOverTemperature",
    "FaultUnderVoltage", "FaultOverVoltage", "FaultSetpointTimeout",
    "FaultEStopLatched", "FaultEncoder",
)
CONTROLLER_STATES = {"Boot": 0, "Ready": 1, "Enabled": 2, "Fault": 3, "EStop": 4}


@lru_cache(maxsize=1)
def database() -> cantools.database.can.Database:
    return cantools.database.load_file(str(DBC_PATH))


FRAME_IDS = {m.name: m.frame_id for m in database().messages}
_NAMES = {fid: name for name, fid in FRAME_IDS.items()}


_CYCLE_S = {m.name: m.cycle_time / 1000.0 for m in database().messages}


def cycle_time_s(name: str) -> float:
    return _CYCLE_S[name]


def _crc8_table() -> tuple:
    table = []
    for byte in range(256):
        crc = byte
        for _ in range(8):
            crc = ((crc << 1) ^ 0x1D) & 0xFF if crc & 0x80 else (crc << 1) & 0xFF
        table.append(crc)
    return tuple(table)


_CRC8_TABLE = _crc8_table()


def _crc8_register(data, crc: int = 0xFF) -> int:
    """The CRC-8/SAE-J1850 register after data, from crc (before the final XOR)."""
    for byte in data:
        crc = _CRC8_TABLE[crc ^ byte]
    return crc


def crc8(data: bytes) -> int:
    """CRC-8/SAE-J1850: poly 0x1D, init 0xFF, no reflection, xorout 0xFF."""
    return _crc8_register(data) ^ 0xFF


@lru_cache(maxsize=None)
def _id_register(frame_id: int) -> int:
    return _crc8_register((frame_id & 0xFF, (frame_id >> 8) & 0xFF))


def frame_crc(frame_id: int, data: bytes) -> int:
    """The CRC byte of a frame: over the id (2 bytes, low first) and data[0:7]
    (the register after the id is kept per id: it is the same every frame)."""
    return _crc8_register(data[:7], _id_register(frame_id)) ^ 0xFF


def tick_delta(new: int, old: int) -> int:
    """new - old for free-running 24-bit tick counters, in [-2**23, 2**23)."""
    d = (new - old) % TICKS_MODULUS
    return d - TICKS_MODULUS if d >= TICKS_MODULUS // 2 else d


def fault_bits(signals: dict) -> int:
    return sum(1 << i for i, name in enumerate(FAULT_SIGNALS) if signals.get(name))


def fault_names(bits: int) -> list[str]:
    return [name for i, name in enumerate(FAULT_SIGNALS) if bits >> i & 1]


@dataclass(frozen=True)
class _SignalPlace:
    name: str
    start: int            # bit of the payload read as a little-endian integer
    mask: int             # (1 << length) - 1
    sign_bit: int         # 1 << (length - 1) for a signed signal, else 0
    scale: float          # int where the DBC's scale and offset are integers, as in cantools
    offset: float
    low: float            # the DBC's range, widened as cantools' strict check widens it
    high: float


class FrameLayout:
    """One DBC message as places in its payload, derived from cantools'
    definition: encode(physical values) -> payload bytes with the range
    check of cantools' strict encoding, decode(bytes) -> physical values as
    cantools decodes them (decode_choices=False). Only little-endian,
    non-multiplexed integer signals, which is what chair_motor.dbc has; any
    other signal is refused when the DBC is loaded, naming it."""

    def __init__(self, msg_def):
        self.name, self.length = msg_def.name, msg_def.length
        if msg_def.is_multiplexed():
            raise ValueError(f"{DBC_PATH}: {msg_def.name}: multiplexed frames are not supported")
        places = []
        for sig in msg_def.signals:
            if sig.byte_order != "little_endian" or sig.is_float:
                raise ValueError(f"{DBC_PATH}: {msg_def.name}.{sig.name}: only little-endian integer signals "
                                 f"are supported, not {sig.byte_order}{' float' if sig.is_float else ''}")
            conv = sig.conversion
            slack = abs(conv.scale) * 1e-6
            places.append(_SignalPlace(sig.name, sig.start, (1 << sig.length) - 1,
                                       (1 << (sig.length - 1)) if sig.is_signed else 0, conv.scale, conv.offset,
                                       -math.inf if sig.minimum is None else sig.minimum - slack,
                                       math.inf if sig.maximum is None else sig.maximum + slack))
        self.places = tuple(places)
        self.names = frozenset(p.name for p in places)

    def encode(self, values: dict) -> bytes:
        if len(values) != len(self.places) or values.keys() != self.names:
            missing, extra = sorted(self.names - values.keys()), sorted(values.keys() - self.names)
            raise ValueError(f"{self.name}: " + "; ".join(
                ([f"missing signals {', '.join(missing)}"] if missing else [])
                + ([f"unknown signals {', '.join(extra)}"] if extra else [])))
        payload = 0
        for p in self.places:
            value = values[p.name]
            if not p.low <= value <= p.high:
                raise ValueError(f"{self.name}: signal {p.name} = {value} is outside its DBC range "
                                 f"[{p.low:g}, {p.high:g}]")
            payload |= (round((value - p.offset) / p.scale) & p.mask) << p.start
        return payload.to_bytes(self.length, "little")

    def decode(self, data: bytes) -> dict:
        payload = int.from_bytes(data, "little")
        out = {}
        for p in self.places:
            raw = (payload >> p.start) & p.mask
            if raw & p.sign_bit:
                raw -= p.mask + 1
            out[p.name] = raw * p.scale + p.offset
        return out


LAYOUTS = {m.frame_id: FrameLayout(m) for m in database().messages}


class FrameEncoder:
    """Encodes frames of the DBC, keeping one alive counter per frame id."""

    def __init__(self):
        self._counters = {fid: 0 for fid in FRAME_IDS.values()}

    def encode(self, name: str, signals: dict) -> can.Message:
        fid = FRAME_IDS[name]
        values = dict(signals)
        for tick in TICK_SIGNALS:
            if tick in values:
                values[tick] = int(values[tick]) % TICKS_MODULUS
        values[COUNTER] = self._counters[fid]
        values[CRC] = 0
        data = bytearray(LAYOUTS[fid].encode(values))
        data[7] = frame_crc(fid, data)
        self._counters[fid] = (self._counters[fid] + 1) % COUNTER_MODULUS
        return can.Message(arbitration_id=fid, data=data, is_extended_id=False)


@dataclass
class CheckStats:
    accepted: int = 0
    bad_crc: int = 0          # wrong CRC, wrong length, remote or extended frame on our id
    stale_counter: int = 0    # alive counter repeated or too far from the last accepted one
    lost: int = 0             # frames missing between accepted counters (gaps)
    resyncs: int = 0          # accepted after a sender restart (see FrameChecker)
    ignored: int = 0          # frames of the DBC this receiver does not consume, unknown ids


class FrameChecker:
    """Validates received frames: CRC, then alive counter, then decodes.

    A frame is accepted when its counter is 1..max_delta ahead of the last
    accepted frame of its id (max_delta - 1 frames may be lost in between).
    A repeated (delta 0) or out-of-order frame is rejected as stale. After a
    sender restart the receiver re-synchronises once resync_frames rejected
    frames in a row continued each other's sequence: the next frame in that
    sequence is accepted (never one that repeats the last accepted counter).
    So a replay of up to resync_frames old frames is always rejected, and a
    restarted sender is back after resync_frames rejected frames.
    """

    def __init__(self, names=FROM_CONTROLLER, max_delta: int = 3, resync_frames: int = 2):
        self.ids = {FRAME_IDS[n] for n in names}
        self.max_delta = max_delta
        self.resync_frames = resync_frames
        self.stats = CheckStats()
        self.last_reject = ""
        self._last = {}      # frame id -> last accepted counter
        self._rejected = {}  # frame id -> (last rejected counter, in-sequence run length)

    def reset(self) -> None:
        """Forget the counters (e.g. after a bus fault); the next frames sync afresh."""
        self._last.clear()
        self._rejected.clear()

    def check(self, msg: can.Message) -> dict | None:
        fid = msg.arbitration_id
        if fid not in self.ids or msg.is_error_frame:
            self.stats.ignored += 1
            return None
        name = _NAMES[fid]
        data = bytes(msg.data)
        if (len(data) != 8 or msg.is_remote_frame or msg.is_extended_id
                or data[7] != frame_crc(fid, data)):
            return self._reject("bad_crc", f"{name}: bad CRC or malformed frame {data.hex()}")
        counter = data[6] >> 4
        last = self._last.get(fid)
        delta = None if last is None else (counter - last) % COUNTER_MODULUS
        if delta is not None and not 1 <= delta <= self.max_delta:
            prev, run = self._rejected.get(fid, (None, -1))
            run = run + 1 if prev is not None and (counter - prev) % COUNTER_MODULUS == 1 else 0
            if run < self.resync_frames or delta == 0:
                self._rejected[fid] = (counter, run)
                return self._reject("stale_counter",
                                    f"{name}: stale alive counter {counter} after {last}")
            self.stats.resyncs += 1
        elif delta is not None:
            self.stats.lost += delta - 1
        self._last[fid] = counter
        self._rejected.pop(fid, None)
        self.stats.accepted += 1
        return LAYOUTS[fid].decode(data)

    def _reject(self, kind: str, text: str):
        setattr(self.stats, kind, getattr(self.stats, kind) + 1)
        self.last_reject = text
        return None
