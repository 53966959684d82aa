"""Composed mode: several processes stepped in one Python process under a
SimClock, on one in-process message queue that behaves as memq://
(LocalLCM). Deterministic: messages are delivered in publish order, timers
due at the same time run in the order the processes were added."""
import collections
import re

from .bus import Bus
from .clock import SimClock


class LocalLCM:
    """The part of lcm.LCM that buses use (subscribe, unsubscribe, publish,
    handle_timeout), for processes in one thread, with memq://'s behaviour:
    a message published on a channel nobody subscribes to is dropped, the
    others are delivered in the order published, each to the subscriptions
    whose channel regex matches it when it is delivered, in the order they
    were made. memq:// passes every message through a pipe, a write, a
    select and a read system call (10 us here), more than most handlers
    take. Nothing arrives from outside the thread, so there is nothing to
    wait for and no file descriptor to select on."""

    def __init__(self):
        self._subs = []                        # (pattern, handler) in subscription order
        self._matching = {}                    # channel -> handlers, rebuilt when the subscriptions change
        self._queue = collections.deque()      # (channel, data) in publish order

    def subscribe(self, channel: str, handler):
        """handler(channel, data) for every message on a channel matching the regex channel."""
        sub = (re.compile(channel), handler)
        self._subs.append(sub)
        self._matching.clear()
        return sub

    def unsubscribe(self, sub) -> None:
        self._subs.remove(sub)
        self._matching.clear()

    def _handlers(self, channel: str) -> list:
        handlers = self._matching.get(channel)
        if handlers is None:
            handlers = self._matching[channel] = [h for pattern, h in self._subs if pattern.fullmatch(channel)]
        return handlers

    def publish(self, channel: str, data) -> None:
        if self._handlers(channel):
            self._queue.append((channel, data if type(data) is bytes else bytes(data)))

    def handle_timeout(self, timeout_ms: int = 0) -> int:
        """Deliver the oldest message: 1, or 0 when none is queued."""
        if not self._queue:
            return 0
        channel, data = self._queue.popleft()
        for handler in self._handlers(channel):
            handler(channel, data)
        return 1


class Composition:
    def __init__(self, start_us: int = 0, charge_compute: bool | str = False):
        self.lc = LocalLCM()
        self.clock = SimClock(start_us, charge_compute=charge_compute)
        self.processes = []
        self._closed = False

    def bus(self, name: str = "") -> Bus:
        """A bus on the shared queue, e.g. for a test's own probe."""
        return Bus(lc=self.lc, name=name)

    def add(self, process_cls, *args, name: str | None = None, **kwargs):
        """Build process_cls(bus, clock, *args, **kwargs) on the shared bus."""
        proc = process_cls(self.bus(name or process_cls.name), self.clock, *args, **kwargs)
        self.processes.append(proc)
        return proc

    def drain(self) -> int:
        """Deliver every queued message (and those their handlers publish)."""
        lc, n = self.lc, 0
        while lc.handle_timeout(0):
            n += 1
        return n

    def run_until(self, utime: int, stop=None) -> None:
        """Advance the clock to utime, running timers and delivering messages.
        stop(): optional predicate checked after each event; True ends early."""
        self.drain()
        processes, clock = self.processes, self.clock
        while True:
            dues = [p.next_deadline_us() for p in processes]
            deadline = min(dues, default=utime + 1)
            if deadline > utime:
                break
            clock.set_us(deadline)
            delivered = False
            for p, due in zip(processes, dues):
                # a process's timers change only when it runs them or when a handler adds
                # one, so its deadline is asked again only after a message was delivered
                if delivered:
                    due = p.next_deadline_us()
                # a process with nothing due has nothing to run nor to deliver
                if due <= clock.now_us():
                    p.run_due()
                    delivered = self.drain() > 0 or delivered
            if stop is not None and stop():
                return
        clock.set_us(utime)

    def run_for(self, seconds: float, stop=None) -> None:
        self.run_until(self.clock.now_us() + int(round(seconds * 1e6)), stop=stop)

    def close(self) -> None:
        if self._closed:
            return
        self._closed = True
        for p in reversed(self.processes):
            p.close()

    def __enter__(self):
        return self

    def __exit__(self, *exc):
        self.close()
        return False
