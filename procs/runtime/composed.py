"""Composed mode: several processes stepped in one Python process on memq://
under a SimClock. Deterministic: messages are delivered in publish order,
timers due at the same time run in the order the processes were added."""
import lcm

from .bus import Bus
from .clock import SimClock


class _MemQueue(lcm.LCM):
    """LCM on memq:// that counts the messages published into it: a drain
    that finds nothing published since the queue was last seen empty needs
    no look at the queue, which memq:// answers through a pipe, a select()
    system call (2-7 us here) for every process step of the composition."""

    def __init__(self):
        super().__init__("memq://")
        self.published = 0

    def publish(self, channel, data):
        self.published += 1
        super().publish(channel, data)


class Composition:
    def __init__(self, start_us: int = 0, charge_compute: bool | str = False):
        self.lc = _MemQueue()
        self._quiet_at = 0        # lc.published when the queue was last seen empty
        self.clock = SimClock(start_us, charge_compute=charge_compute)
        self.processes = []
        self._closed = False

    def bus(self, name: str = "") -> Bus:
        """A bus on the shared memq:// instance, e.g. for a test's own probe."""
        return Bus(lc=self.lc, name=name)

    def add(self, process_cls, *args, name: str | None = None, **kwargs):
        """Build process_cls(bus, clock, *args, **kwargs) on the shared bus."""
        proc = process_cls(self.bus(name or process_cls.name), self.clock, *args, **kwargs)
        self.processes.append(proc)
        return proc

    def drain(self) -> int:
        """Deliver every queued message (and those their handlers publish)."""
        lc = self.lc
        if lc.published == self._quiet_at:
            return 0
        n = 0
        while True:
            seen = lc.published
            if lc.handle_timeout(0) <= 0:
                self._quiet_at = seen
                return n
            n += 1

    def run_until(self, utime: int, stop=None) -> None:
        """Advance the clock to utime, running timers and delivering messages.
        stop(): optional predicate checked after each event; True ends early."""
        self.drain()
        while True:
            deadline = min([p.next_deadline_us() for p in self.processes], default=utime + 1)
            if deadline > utime:
                break
            self.clock.set_us(deadline)
            for p in self.processes:
                # a process with nothing due has nothing to run nor to deliver
                if p.next_deadline_us() <= self.clock.now_us():
                    p.run_due()
                    self.drain()
            if stop is not None and stop():
                return
        self.clock.set_us(utime)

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
