"""The process base class: owns timers, status and the standalone loop; a
process fills in its handlers and timers.

    class Echo(Process):
        name = "echo"
        def __init__(self, bus, clock):
            super().__init__(bus, clock)
            self.count = 0                     # build all state first,
            self.subscribe(POSE, self.on_pose) # then subscribe
            self.every(0.5, self.tick)

The same object runs standalone (run(), wall clock, UDP multicast) or
composed (Composition steps it under a SimClock on its in-process queue).
"""
import logging
import select
import signal
import threading

from chairlcm import process_status_t

from .. import channels
from .bus import Bus
from .clock import Clock

log = logging.getLogger("chair.process")


class _Timer:
    __slots__ = ("period_us", "fn", "due", "name")

    def __init__(self, period_us, fn, due, name):
        self.period_us, self.fn, self.due, self.name = period_us, fn, due, name


class Process:
    name = "process"
    status_period_s = 1.0

    def __init__(self, bus: Bus, clock: Clock, name: str | None = None):
        if name:
            self.name = name
        self.bus = bus
        if not bus.name:
            bus.name = self.name
        self.clock = clock
        self._timers: list[_Timer] = []
        self._worst_latency_us = 0
        self._stop = threading.Event()
        self._closed = False
        self.every(self.status_period_s, self.publish_status, name="status")

    # -- wiring --------------------------------------------------------------
    def subscribe(self, channel: str, handler, msg_type=None, readonly: bool = False):
        """handler(channel, msg); decode and handler errors are counted by the bus.
        readonly: see Bus.subscribe."""
        return self.bus.subscribe(channel, self._charged(handler), msg_type, readonly)

    def publish(self, channel: str, msg) -> None:
        self.bus.publish(channel, msg)

    def every(self, period_s: float, fn, name: str | None = None, phase_s: float = 0.0):
        """Call fn() every period_s seconds of the process's clock."""
        period_us = max(1, int(round(period_s * 1e6)))
        self._timers.append(_Timer(period_us, fn, self.clock.now_us() + int(phase_s * 1e6),
                                   name or getattr(fn, "__name__", "timer")))

    def _charged(self, fn):
        """Wrap a callback so that composed runs can charge its compute time."""
        clock = self.clock
        if not clock.charges_compute:
            return fn

        timer = clock.compute_timer

        def wrapped(*args):
            t0 = timer()
            try:
                return fn(*args)
            finally:
                clock.advance(timer() - t0)
        return wrapped

    # -- stepping ---------------------------------------------------------------
    def next_deadline_us(self) -> int:
        return min([t.due for t in self._timers])      # a list: half the cost of a generator

    def run_due(self) -> None:
        """Run every timer that is due at the clock's current time."""
        now = self.clock.now_us()
        for t in self._timers:
            if t.due > now:
                continue
            self._worst_latency_us = max(self._worst_latency_us, now - t.due)
            t.due += t.period_us
            if t.due <= now:  # far behind: skip missed ticks instead of bursting
                t.due = now + t.period_us
            try:
                self._charged(t.fn)()
            except Exception as exc:
                self.bus.stats.handler_errors += 1
                self.bus.report_error(f"timer {t.name}", repr(exc))
            now = self.clock.now_us()

    def status(self) -> process_status_t:
        s = self.bus.stats
        msg = process_status_t()
        msg.utime = self.clock.now_us()
        msg.name = self.name
        msg.msgs_in, msg.msgs_out = s.msgs_in, s.msgs_out
        msg.decode_errors, msg.handler_errors = s.decode_errors, s.handler_errors
        msg.loop_latency_ms = self._worst_latency_us / 1000.0
        counters = self.counters()
        msg.errors = ([counters] if counters else []) + list(s.recent_errors)
        msg.nerrors = len(msg.errors)
        return msg

    def counters(self) -> str:
        """Hook: one line of this process's own counts (scans, drops, nodes,
        ...), the first of errors[] on its status channel, so that a look at
        STATUS_<NAME> or `chair ps` tells how it is doing. "" for none."""
        return ""

    def publish_status(self) -> None:
        msg = self.status()
        self._worst_latency_us = 0
        self.publish(channels.status_channel(self.name), msg)

    # -- standalone loop -----------------------------------------------------
    def run(self, install_signal_handlers: bool = True) -> None:
        """Run until stop() or SIGINT/SIGTERM; the current handler finishes first."""
        run_together([self], install_signal_handlers)

    def stop(self) -> None:
        self._stop.set()

    def on_close(self) -> None:
        """Hook: release devices and files. Called once."""

    def close(self) -> None:
        """Stop and release the bus. Safe to call twice."""
        self._stop.set()
        if self._closed:
            return
        self._closed = True
        try:
            self.on_close()
        finally:
            self.bus.close()

    def __enter__(self):
        return self

    def __exit__(self, *exc):
        self.close()
        return False


def run_together(processes: list[Process], install_signal_handlers: bool = True) -> None:
    """Run processes whose buses share one lcm.LCM in this thread, each on its
    own clock, until any of them stops (or SIGINT/SIGTERM); then close them
    all, last first. `chair launch` runs a sheriff and its deputy so."""
    lc = processes[0].bus.lc
    if any(p.bus.lc is not lc for p in processes):
        raise ValueError("run_together: the processes must share one lcm.LCM")
    previous = {}
    if install_signal_handlers and threading.current_thread() is threading.main_thread():
        for sig in (signal.SIGINT, signal.SIGTERM):
            previous[sig] = signal.signal(sig, lambda *_: [p.stop() for p in processes])
    fd = lc.fileno()
    try:
        while not any(p._stop.is_set() for p in processes):
            for p in processes:
                p.run_due()
            wait_s = min((p.next_deadline_us() - p.clock.now_us()) * 1e-6 for p in processes)
            # Wake at least every 0.1 s so a stop request is seen promptly.
            wait_s = min(max(wait_s, 0.0), 0.1)
            try:
                ready, _, _ = select.select([fd], [], [], wait_s)
            except InterruptedError:
                continue
            if ready:
                lc.handle()
    finally:
        # Restored so that a host (a test, chair) gets its own handlers back.
        for sig, handler in previous.items():
            signal.signal(sig, handler)
        for p in reversed(processes):
            p.close()
