"""The LIDAR driver: SCIP 2.0 encoding and parsing, and the driver process
against the fake scanner process over TCP and a pseudo-terminal, with
checksum errors, a dropped link and a silent link."""
import math
import subprocess
import time

import lcm
import numpy as np
import pytest
from chairlcm import planar_lidar_t, process_status_t

from conftest import PYTHON
from drivers.lidar import scip
from drivers.lidar.driver import LidarDriver, plan_request
from drivers.lidar.fake_scanner import UTM_30LX, FakeScanner, room_ranges_mm, split_requests
from drivers.lidar.timesync import ScannerClock
from procs import channels
from procs.chairspec import load_chair_spec
from procs.runtime import Composition

SPEC = load_chair_spec()


def test_character_encoding_matches_the_spec_examples():
    assert scip.decode_values(b"CB", 2) == [1234]
    assert scip.decode_values(b"1Dh", 3) == [5432]
    assert scip.decode_values(b"m2@0", 4) == [16000000]
    for n in (2, 3, 4):
        values = [0, 1, 63, 64, (1 << (6 * n)) - 1]
        assert scip.decode_values(b"".join(scip.encode_value(v, n) for v in values), n) == values
    with pytest.raises(ValueError):
        scip.encode_value(1 << 12, 2)
    with pytest.raises(scip.ScipError):
        scip.decode_values(b"\x01\x02\x03", 3)


def test_checksums_match_the_spec_examples():
    assert chr(scip.checksum(b"00")) == "P"
    assert chr(scip.checksum(b"99")) == "b"
    resp = scip.ResponseParser().feed(b"PP\n00P\nDMIN:20;4\nDMAX:5600;_\nARES:1024;\\\nAMIN:44;7\n"
                                      b"AMAX:725;o\nAFRT:384;6\nSCAN:600;e\n\n")[0]
    info, bad = scip.parse_info(resp)
    assert bad == 0 and resp.status_ok
    assert info == {"DMIN": "20", "DMAX": "5600", "ARES": "1024", "AMIN": "44", "AMAX": "725",
                    "AFRT": "384", "SCAN": "600"}
    info, bad = scip.parse_info(scip.ResponseParser().feed(b"PP\n00P\nDMIN:21;4\n\n")[0])
    assert bad == 1 and info == {}


@pytest.mark.parametrize("cmd", ["MD", "ME", "MS"])
def test_scan_round_trip_split_anywhere(cmd):
    req = scip.ScanRequest(cmd, 0, 1080, 1, 0, 0)
    ranges, intensities = room_ranges_mm(req, UTM_30LX, np.random.default_rng(1))
    ranges = [min(r, 4095) for r in ranges] if cmd == "MS" else ranges
    wire = scip.encode_scan(req, 16777215, ranges, intensities)
    lines = wire.split(b"\n")
    assert lines[1] == b"99b" and all(len(line) == 65 for line in lines[3:-3])  # 64 + checksum
    parser = scip.ResponseParser()
    responses = []
    for i in range(0, len(wire), 97):                 # arrives in arbitrary pieces
        responses += parser.feed(wire[i:i + 97])
    assert len(responses) == 1
    scan, bad, why = scip.decode_scan(responses[0], req)
    assert bad == 0, why
    assert scan.timestamp_ms == 16777215 and scan.ranges_mm == ranges
    assert scan.intensities == (intensities if cmd == "ME" else [])


def test_bad_blocks_short_scans_and_garbage_are_caught():
    req = scip.ScanRequest("MD", 0, 1080, 1, 0, 0)
    ranges, _ = room_ranges_mm(req, UTM_30LX, np.random.default_rng(2))
    wire = bytearray(scip.encode_scan(req, 100, ranges))
    wire[200] = 0x30 + ((wire[200] - 0x30 + 5) & 0x3F)   # inside the 3rd data block
    parser = scip.ResponseParser()
    scan, bad, why = scip.decode_scan(parser.feed(b"\x00garbage\n\n" + bytes(wire))[0], req)
    assert scan is None and bad == 1 and "checksum" in why
    assert parser.garbage == len(b"\x00garbage\n\n")
    short = scip.encode_scan(scip.ScanRequest("MD", 0, 1079, 1, 0, 0), 100, ranges[:-1])
    scan, bad, why = scip.decode_scan(parser.feed(short)[0], req)
    assert scan is None and bad == 0 and "1080 values for 1081 steps" in why


def test_plan_request_covers_the_configured_field_of_view():
    mount = SPEC["lidars"][channels.LIDAR_FRONT]
    params = {k: str(v) for k, v in UTM_30LX.items()}
    req = plan_request(params, mount["fov"], mount["step"], mount["rate"], False)
    assert (req.cmd, req.start, req.end, req.cluster, req.interval) == ("MD", 0, 1080, 1, 0)
    req = plan_request(params, 180.0, 0.5, 10.0, True)       # every 4th of the 40 Hz scans
    assert (req.cmd, req.start, req.end, req.cluster, req.nsteps, req.interval) == ("ME", 180, 900, 2, 361, 3)
    req = plan_request(params, 360.0, 0.25, 40.0, False)     # more than the scanner sees: clamped
    assert (req.start, req.end) == (0, 1080)


def test_scanner_clock_unwraps_and_takes_the_least_delayed_offset():
    clock = ScannerClock(window=50)
    rng = np.random.default_rng(0)
    offset_us = 1_700_000_000_000_000
    errors = []
    for k in range(400):
        sensor_ms = (16_776_000 + 25 * k) % scip.TIMESTAMP_MODULUS      # wraps after 40 scans
        true_us = offset_us + (16_776_000 + 25 * k) * 1000
        delay = int(rng.exponential(3000)) + 500
        errors.append(clock.to_host_us(sensor_ms, true_us + delay) - true_us)
    assert max(abs(e) for e in errors[60:]) < 1000               # within 1 ms once the window fills
    assert all(e >= 0 for e in errors)
    # a first scan delayed 80 ms, then prompt ones: the estimate drops, time does not go back
    clock = ScannerClock()
    out = [clock.to_host_us(1000 + 25 * k, (1000 + 25 * k) * 1000 + (80_000 if k == 0 else 500)) for k in range(5)]
    assert all(b > a for a, b in zip(out, out[1:]))
    assert out[-1] == (1000 + 100) * 1000 + 500
    # the scanner restarts its counter (no wrap): times stay within the one
    # delay it cannot yet tell, not 2^24 ms ahead
    host = (1000 + 200) * 1000
    assert clock.to_host_us(5, host + 500) == host + 500
    assert clock.to_host_us(30, host + 25_500) == host + 25_500


# -- the driver process against the fake scanner process ---------------------
def start_fake(spawn, *args):
    fake = spawn([PYTHON, "-m", "drivers.lidar.fake_scanner", *args], stdout=subprocess.PIPE, text=True)
    words = fake.stdout.readline().split()        # LISTENING tcp PORT | LISTENING pty PATH
    assert words[:1] == ["LISTENING"], words
    return words[2]


class Listener:
    def __init__(self, lcm_url, status_name):
        self.lc = lcm.LCM(lcm_url)
        self.scans, self.statuses = [], []
        self.lc.subscribe(channels.LIDAR_FRONT, lambda ch, d: self.scans.append(planar_lidar_t.decode(d)))
        self.lc.subscribe(channels.status_channel(status_name),
                          lambda ch, d: self.statuses.append(process_status_t.decode(d)))

    def until(self, pred, timeout_s):
        end = time.monotonic() + timeout_s
        while time.monotonic() < end:
            self.lc.handle_timeout(50)
            if pred():
                return True
        return False

    def counter(self, key):
        """A counter from the driver's status line, e.g. 'bad blocks'."""
        line = self.statuses[-1].errors[0]
        return int(line.split(f"{key} ")[1].split(",")[0])


def check_scan_geometry(msg):
    assert msg.nranges == 1081 and msg.nranges == len(msg.ranges)
    assert msg.rad0 == pytest.approx(math.radians(-135.0))
    assert msg.radstep == pytest.approx(math.radians(0.25))
    mount = SPEC["lidars"][channels.LIDAR_FRONT]
    assert tuple(msg.mount) == pytest.approx((mount["x"], mount["y"], math.radians(mount["yaw"])))
    # the fake's room: walls 3.0 m ahead, 2.5 m to the left, 1.5 m to the right
    front, left, right = (msg.ranges[round((math.radians(a) - msg.rad0) / msg.radstep)] for a in (0, 90, -90))
    assert (front, left, right) == pytest.approx((3.0, 2.5, 1.5), abs=0.02)


def test_driver_reconnects_after_a_drop_and_counts_bad_blocks(lcm_url, spawn):
    port = start_fake(spawn, "--port", "0", "--corrupt-every", "7", "--drop-after", "40",
                      "--timestamp-start", str(scip.TIMESTAMP_MODULUS - 500))
    spawn([PYTHON, "-m", "drivers.lidar", "--lcm-url", lcm_url, "--name", "lidar-test",
           "--tcp", f"127.0.0.1:{port}", "--channel", channels.LIDAR_FRONT])
    rx = Listener(lcm_url, "lidar-test")
    assert rx.until(lambda: rx.statuses and rx.counter("reconnects") >= 2 and len(rx.scans) >= 80, 30.0), \
        rx.statuses[-1].errors if rx.statuses else "no status"
    assert rx.counter("bad blocks") >= 5
    # One spoiled block per spoiled scan, and at most one more per link drop:
    # a scan cut short by the drop can also lose the block it was cut in
    # (in a CI run at load 4: 15 bad blocks, 14 bad scans, 2 reconnects).
    blocks, scans = rx.counter("bad blocks"), rx.counter("bad scans")
    assert scans <= blocks <= scans + rx.counter("reconnects"), (blocks, scans)
    assert any("bad checksum" in e for s in rx.statuses for e in s.errors)
    assert any("link lost" in e for s in rx.statuses for e in s.errors)
    check_scan_geometry(rx.scans[-1])
    assert rx.scans[0].nintensities == 0
    utimes = [m.utime for m in rx.scans]
    assert all(b > a for a, b in zip(utimes, utimes[1:]))       # across the scanner's 2^24 ms wrap
    assert abs(utimes[-1] / 1e6 - time.time()) < 2.0


def test_driver_reopens_a_silent_link_and_streams_intensities(lcm_url, spawn):
    port = start_fake(spawn, "--port", "0", "--stall-after", "20")
    spawn([PYTHON, "-m", "drivers.lidar", "--lcm-url", lcm_url, "--name", "lidar-stall", "--intensity",
           "--link-timeout", "0.5", "--tcp", f"127.0.0.1:{port}"])
    rx = Listener(lcm_url, "lidar-stall")
    assert rx.until(lambda: len(rx.scans) >= 45 and rx.statuses and rx.counter("reconnects") >= 2, 30.0)
    assert any("no data for 0.5 s" in e for s in rx.statuses for e in s.errors)
    msg = rx.scans[-1]
    check_scan_geometry(msg)
    assert msg.nintensities == msg.nranges and min(msg.intensities) > 0


def test_driver_over_a_serial_pseudo_terminal_replugged(lcm_url, spawn, tmp_path):
    device = start_fake(spawn, "--pty", str(tmp_path / "ttyHOKUYO"), "--corrupt-every", "5", "--drop-after", "30")
    spawn([PYTHON, "-m", "drivers.lidar", "--lcm-url", lcm_url, "--name", "lidar-serial",
           "--serial", device, "--baudrate", "115200"])
    rx = Listener(lcm_url, "lidar-serial")
    assert rx.until(lambda: len(rx.scans) >= 60 and rx.statuses and rx.counter("bad blocks") >= 2
                    and rx.counter("reconnects") >= 1, 30.0), rx.statuses[-1].errors if rx.statuses else None
    assert "serial:" + device in rx.statuses[-1].errors[0]
    assert "UTM-30LX H0000001" in rx.statuses[-1].errors[0]
    assert any("link lost" in e and "Input/output error" in e for s in rx.statuses for e in s.errors)
    check_scan_geometry(rx.scans[-1])


# -- the driver's handshake against the fake scanner in this process ---------
class LoopbackTransport:
    """A FakeScanner behind the driver's transport interface, no socket."""

    def __init__(self, scanner):
        self.scanner, self.opened, self.out, self.inbox = scanner, 0, bytearray(), bytearray()

    def describe(self):
        return "loopback"

    def open(self):
        self.opened += 1
        self.scanner.new_link()
        self.out.clear()

    def write(self, data):
        self.inbox += data
        for line in split_requests(self.inbox):
            self.out += self.scanner.answer(line)

    def read(self):
        data = bytes(self.out)
        self.out.clear()
        return data

    def close(self):
        pass


class LyingScanner(FakeScanner):
    """Its PP answer claims steps it then refuses, or leaves out a key."""

    def __init__(self, pp_override, **kw):
        super().__init__(**kw)
        self.pp_override = pp_override

    def answer(self, line):
        if line.startswith(b"PP"):
            params = {k: v for k, v in {**self.params, **self.pp_override}.items() if v is not None}
            return scip.encode_info(line, params)
        return super().answer(line)


def run_driver(scanner, seconds):
    transport = LoopbackTransport(scanner)
    with Composition() as comp:
        driver = comp.add(LidarDriver, transport, channels.LIDAR_FRONT)
        comp.run_for(seconds)
        return driver, transport, list(driver.bus.stats.recent_errors)


def test_a_scan_request_the_scanner_refuses_is_reported_and_retried():
    scanner = LyingScanner({"AMAX": 1080}, params={**UTM_30LX, "AMAX": 700})
    driver, transport, errors = run_driver(scanner, 2.0)
    assert any("MD: status '04' (end step out of range)" in e for e in errors), errors
    assert transport.opened >= 3 and driver.scans == 0 and driver.state != "streaming"


def test_a_parameter_answer_without_ares_is_reported():
    driver, transport, errors = run_driver(LyingScanner({"ARES": None}), 1.0)
    assert any("PP answer lacks" in e and "ARES" in e for e in errors), errors
    assert transport.opened >= 2


def test_a_mute_scanner_times_out_with_growing_back_off():
    class Mute(FakeScanner):
        def answer(self, line):
            return b""
    driver, transport, errors = run_driver(Mute(), 10.0)
    assert any("no data for 1.0 s in state handshake" in e for e in errors)
    # opened at 0, then 1.0 s timeout + 0.25, 0.5, 1, 2 s of back-off: 5 openings in 10 s
    assert transport.opened == 5
