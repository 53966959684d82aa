"""Composed mode: several processes stepped in one Python process under a
SimClock, on one in-process message queue that behaves as memq://
(LocalLCM). Deterministic: messages are delivered in publish order, timers
due at the same time run in the order the processes were added."""
import collections
import re

from .bus import Bus
from .clock import SimClock


class _Subscription:
    __slots__ = ("regex", "handler", "active", "scheduled")

    def __init__(self, channel: str, handler):
        # as LCM compiles a subscription: "^channel$", searched, so "A|B" matches "AX"
        self.regex, self.handler = re.compile(f"^{channel}$"), handler
        self.active = True          # not unsubscribed
        self.scheduled = False      # among the handlers of the message being delivered


class LocalLCM:
    """The part of lcm.LCM that buses use (subscribe, unsubscribe, publish,
    handle_timeout), for processes in one thread, delivering as LCM does on
    memq:// (test): a message published on a channel nobody subscribes to
    is dropped, the others are delivered in the order published, each to
    the subscriptions its channel matches when it is delivered, in LCM's
    order; one dropped by an earlier handler of the same message is
    skipped, one made by a handler waits for the next message. memq://
    passes every message through a pipe, a write, a select and a read
    system call (10 us here), more than most handlers take. Nothing arrives
    from outside the thread, so there is nothing to wait for and no file
    descriptor to select on.

    The subscribers of one message that do not change it share one decoded
    copy (shared_decoder): the mapper's SEMANTIC_MAP took 33 ms to decode,
    once for the planner and once again for the language process."""

    def __init__(self):
        self._subs = []                        # in subscription order
        self._matching = {}                    # channel -> its subscriptions, kept as LCM keeps them
        self._queue = collections.deque()      # (channel, data) in publish order
        self._decoded = {}                     # msg_type -> (data, decoded) of the message being delivered

    def subscribe(self, channel: str, handler) -> _Subscription:
        """handler(channel, data) for every message on a channel matching the regex channel."""
        sub = _Subscription(channel, handler)
        self._subs.append(sub)
        for name, subs in self._matching.items():
            if sub.regex.search(name):
                subs.append(sub)
        return sub

    def unsubscribe(self, sub: _Subscription) -> None:
        if not sub.active:
            raise ValueError("not subscribed")
        sub.active = False
        if not sub.scheduled:               # else once the message being delivered is done
            self._remove(sub)

    def _remove(self, sub: _Subscription) -> None:
        self._subs.remove(sub)
        # LCM takes a subscription out of each channel's list by moving the list's last into
        # its place, so the order of a channel's handlers can change when one goes
        for subs in self._matching.values():
            for i, other in enumerate(subs):
                if other is sub:
                    last = subs.pop()
                    if i < len(subs):
                        subs[i] = last
                    break

    def _handlers(self, channel: str) -> list:
        subs = self._matching.get(channel)
        if subs is None:
            subs = self._matching[channel] = [sub for sub in self._subs if sub.regex.search(channel)]
        return subs

    def shared_decoder(self, msg_type):
        """msg_type.decode, decoding each delivered message once for all who
        call it: a handler given the result must not change it."""
        decoded = self._decoded

        def decode(data):
            seen = decoded.get(msg_type)
            if seen is None or seen[0] is not data:
                seen = decoded[msg_type] = (data, msg_type.decode(data))
            return seen[1]
        return decode

    def publish(self, channel: str, data) -> None:
        if self._handlers(channel):
            self._queue.append((channel, data if type(data) is bytes else bytes(data)))

    def handle_timeout(self, timeout_ms: int = 0) -> int:
        """Deliver the oldest message: 1, or 0 when none is queued."""
        if not self._queue:
            return 0
        channel, data = self._queue.popleft()
        subs = self._handlers(channel)[:]
        for sub in subs:
            sub.scheduled = True
        try:
            for sub in subs:
                if sub.active:
                    sub.handler(channel, data)
        finally:
            self._decoded.clear()
            for sub in subs:
                sub.scheduled = False
            for sub in reversed(subs):      # LCM removes the dropped ones last first
                if not sub.active:
                    self._remove(sub)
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
