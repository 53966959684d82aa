"""The runtime with real processes: two toy processes give the same message
sequence standalone (UDP multicast) and composed (memq://, SimClock); bad
input is counted, never fatal; SIGTERM stops cleanly; timers follow the
simulated clock."""
import os
import signal
import subprocess
import sys
import time

from chairlcm import nl_command_t, pose_t, process_status_t

from procs import channels
from procs.runtime import Bus, Composition, Process, WallClock
from procs.toy import TOY_PING, TOY_PONG, TYPES
from procs.toy.ping import Ping
from procs.toy.pong import Pong
from procs.toy.probe import Probe

STATUS_PONG = channels.status_channel("pong")
N = 12


def sequence(probe):
    return [(c, m.text) for c, m in probe.received if c in TYPES]


def start_pong(spawn, lcm_url, probe):
    pong = spawn([sys.executable, "-m", "procs.toy.pong", "--lcm-url", lcm_url],
                 stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True)
    probe.wait(lambda: probe.messages(STATUS_PONG), 15, "first STATUS_PONG of the pong process")
    return pong


def probe_on(lcm_url):
    return Probe(Bus(lcm_url, name="probe"), {**TYPES, STATUS_PONG: process_status_t})


def test_same_sequence_standalone_and_composed(spawn, lcm_url):
    expected = [(ch, str(i)) for i in range(1, N + 1) for ch in (TOY_PING, TOY_PONG)]

    def composed_run():
        with Composition() as comp:
            comp.add(Pong)
            ping = comp.add(Ping, count=N)
            probe = Probe(comp.bus("probe"), TYPES)
            comp.run_until(60_000_000, stop=lambda: ping.done)
        assert ping.done and ping.answered == list(range(1, N + 1))
        return probe

    composed = composed_run()
    assert sequence(composed) == expected
    # Deterministic: a second run gives the same messages at the same simulated times.
    timed = [(c, m.utime, m.text) for c, m in composed.received]
    assert [(c, m.utime, m.text) for c, m in composed_run().received] == timed
    assert [t for c, t, _ in timed if c == TOY_PING] == [i * 100_000 for i in range(N)]

    probe = probe_on(lcm_url)
    start_pong(spawn, lcm_url, probe)
    ping_proc = spawn([sys.executable, "-m", "procs.toy.ping", "--lcm-url", lcm_url, "--count", str(N)],
                      stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True)
    probe.wait(lambda: ping_proc.poll() is not None, 30, "the ping process's exit")
    probe.wait(lambda: len(sequence(probe)) >= 2 * N, 5, f"{2 * N} toy messages")
    out, err = ping_proc.communicate()
    assert ping_proc.returncode == 0, err
    assert f"sent {N}, answered {N}" in out
    assert sequence(probe) == sequence(composed)


def test_bad_input_is_counted_and_not_fatal(spawn, lcm_url):
    probe = probe_on(lcm_url)
    pong = start_pong(spawn, lcm_url, probe)
    good = nl_command_t()
    good.id, good.text = "ping-7", "7"
    not_a_number = nl_command_t()
    not_a_number.id, not_a_number.text = "ping-x", "x"
    fingerprint = nl_command_t._get_packed_fingerprint()
    bad = [pose_t().encode(),                                  # wrong fingerprint
           good.encode()[:-3],                                 # truncated
           bytes(range(7)),                                    # shorter than a fingerprint
           fingerprint + b"\x00" * 8 + b"\xff\xff\xff\xff"]    # a string longer than the message
    for data in bad:
        probe.bus.lc.publish(TOY_PING, data)
    probe.bus.publish(TOY_PING, not_a_number)  # decodes, but the handler raises
    probe.bus.publish(TOY_PING, good)
    probe.wait(lambda: [m for m in probe.messages(TOY_PONG) if m.text == "7"], 10, "the answer to ping 7")
    assert pong.poll() is None, "pong died on bad input"

    def counted():
        return [s for s in probe.messages(STATUS_PONG) if s.msgs_in >= len(bad) + 2]
    probe.wait(counted, 10, "a STATUS_PONG counting every message sent")
    status = counted()[-1]
    assert (status.decode_errors, status.handler_errors) == (len(bad), 1)
    assert status.nerrors == len(status.errors) == len(bad) + 1
    assert all(e.startswith(TOY_PING + ": ") for e in status.errors)
    assert sum("decode as nl_command_t" in e for e in status.errors) == len(bad)
    assert any("ValueError" in e for e in status.errors)


def test_sigterm_stops_standalone_process_with_exit_code_0(spawn, lcm_url):
    probe = probe_on(lcm_url)
    pong = start_pong(spawn, lcm_url, probe)
    pong.send_signal(signal.SIGTERM)
    out, err = pong.communicate(timeout=10)
    assert pong.returncode == 0, err
    assert "Traceback" not in err


class SignalledMidHandler(Process):
    """Sends itself SIGTERM from inside a timer, then goes on working."""
    name = "signalled"

    def __init__(self, bus, clock):
        super().__init__(bus, clock)
        self.finished_handler = False
        self.subscribe(TOY_PING, lambda c, m: None, TYPES[TOY_PING])
        self.every(0.05, self.work)

    def work(self):
        os.kill(os.getpid(), signal.SIGTERM)
        time.sleep(0.2)  # the signal arrives while this handler still runs
        self.finished_handler = True


def test_sigterm_finishes_the_current_handler_then_releases_the_bus(lcm_url):
    before = signal.getsignal(signal.SIGTERM)
    bus = Bus(lcm_url)
    proc = SignalledMidHandler(bus, WallClock())
    assert len(bus._subs) == 1
    proc.run()
    assert proc.finished_handler
    assert bus._closed and bus._subs == []
    assert signal.getsignal(signal.SIGTERM) is before


class Ticker(Process):
    name = "ticker"

    def __init__(self, bus, clock, log):
        super().__init__(bus, clock)
        self.log = log
        self.every(0.25, lambda: log.append((clock.now_us(), "quarter")), name="quarter")
        self.every(0.4, lambda: log.append((clock.now_us(), "offset")), name="offset", phase_s=0.1)


def test_timers_run_at_simulated_times():
    log = []
    with Composition(start_us=5_000_000) as comp:
        status = Probe(comp.bus("probe"), {channels.status_channel("ticker"): process_status_t})
        comp.add(Ticker, log)
        comp.run_for(1.0)
        assert comp.clock.now_us() == 6_000_000
    assert log == [(5_000_000, "quarter"), (5_100_000, "offset"), (5_250_000, "quarter"),
                   (5_500_000, "quarter"), (5_500_000, "offset"), (5_750_000, "quarter"),
                   (5_900_000, "offset"), (6_000_000, "quarter")]
    assert [m.utime for _, m in status.received] == [5_000_000, 6_000_000]
    assert all(m.loop_latency_ms == 0 for _, m in status.received)


def test_bad_input_is_logged_at_most_once_per_channel_per_second(caplog):
    started = time.monotonic()
    with Composition() as comp:
        pong = comp.add(Pong)
        sender = comp.bus("sender")
        for i in range(50):
            sender.lc.publish(TOY_PING, bytes([i]) * 20)
        with caplog.at_level("WARNING", logger="chair.bus"):
            comp.drain()
        status = pong.status()
    elapsed = time.monotonic() - started
    warnings = [r for r in caplog.records if TOY_PING in r.getMessage()]
    assert 1 <= len(warnings) <= 1 + int(elapsed)
    assert status.decode_errors == 50 and status.msgs_in == 50
    assert status.nerrors == len(status.errors) == 8  # the most recent ones only


class Overrunning(Process):
    """A timer whose work takes longer than its period."""
    name = "overrunning"

    def __init__(self, bus, clock):
        super().__init__(bus, clock)
        self.every(0.1, lambda: time.sleep(0.15), name="slow")


def test_status_reports_loop_latency_when_work_overruns():
    with Composition(charge_compute=True) as comp:
        statuses = Probe(comp.bus("probe"), {channels.status_channel("overrunning"): process_status_t})
        comp.add(Overrunning)
        comp.run_for(1.05)
    latencies = [m.loop_latency_ms for _, m in statuses.received]
    assert len(latencies) == 2 and latencies[0] == 0.0
    assert latencies[1] >= 50.0  # each 0.15 s of charged work makes the next 0.1 s tick late


def test_readonly_subscribers_of_one_message_share_one_decoded_copy():
    """On a composition's queue, the handlers that promise not to change a
    message get one decoded copy of it, equal to what their own decode would
    give; any other handler decodes its own; a message that does not decode
    is counted by every subscriber."""
    got = {}
    with Composition() as comp:
        buses = {name: comp.bus(name) for name in ("a", "b", "own")}
        for name, bus in buses.items():
            bus.subscribe(TOY_PING, lambda c, m, name=name: got.setdefault(name, []).append(m),
                          TYPES[TOY_PING], readonly=name != "own")
        sender = comp.bus("sender")
        sent = []
        for i in range(3):
            msg = nl_command_t()
            msg.utime, msg.id, msg.text = i, f"ping-{i}", str(i)
            sent.append(msg.encode())
            sender.publish(TOY_PING, msg)
        sender.lc.publish(TOY_PING, b"not a message")
        comp.drain()
    for i, data in enumerate(sent):
        a, b, own = (got[name][i] for name in ("a", "b", "own"))
        assert a is b and a is not own
        assert a.encode() == own.encode() == data
    assert len({id(m) for m in got["a"]}) == 3
    assert all(bus.stats.decode_errors == 1 and bus.stats.msgs_in == 4 for bus in buses.values())
