"""Typed LCM bus.

A handler receives the decoded message. A message that fails to decode, or a
handler that raises, is counted, logged at most once per channel per second,
kept in the recent-errors list that the process status reports, and the
process goes on: nothing on the bus can stop a process.
"""
import collections
import logging
import re
import time
import traceback
from dataclasses import dataclass, field

import lcm

from .. import channels

log = logging.getLogger("chair.bus")


@dataclass
class BusStats:
    msgs_in: int = 0
    msgs_out: int = 0
    decode_errors: int = 0
    handler_errors: int = 0
    per_channel_in: collections.Counter = field(default_factory=collections.Counter)
    recent_errors: collections.deque = field(default_factory=lambda: collections.deque(maxlen=8))


class Bus:
    """One process's view of an LCM instance.

    Several Bus objects may share one lcm.LCM (composed mode, on the composition's in-process queue);
    each keeps its own subscriptions and counters.
    """

    def __init__(self, url: str | None = None, lc: lcm.LCM | None = None, name: str = ""):
        self.lc = lc if lc is not None else (lcm.LCM(url) if url else lcm.LCM())
        self.name = name
        self.stats = BusStats()
        self._subs = []
        self._last_log = {}
        self._closed = False

    # -- receiving ---------------------------------------------------------
    def subscribe(self, channel: str, handler, msg_type=None, readonly: bool = False):
        """Call handler(channel, msg) with each decoded message on channel.

        msg_type defaults to the channel's type in procs/channels.py; give it
        explicitly for a regex channel or one not in the table.
        readonly: the handler never changes msg (nor keeps it to change later),
        so on a composition's queue it may get the copy other such handlers get.
        """
        msg_type = msg_type or channels.type_of(channel)
        shared = getattr(self.lc, "shared_decoder", None) if readonly else None
        decode = shared(msg_type) if shared is not None else msg_type.decode

        def on_raw(chan, data):
            self.stats.msgs_in += 1
            self.stats.per_channel_in[chan] += 1
            try:
                msg = decode(data)
            except Exception as exc:  # ValueError on fingerprint, struct.error on truncation
                self.stats.decode_errors += 1
                self.report_error(chan, f"decode as {msg_type.__name__}: {exc}")
                return
            try:
                handler(chan, msg)
            except Exception as exc:
                self.stats.handler_errors += 1
                self.report_error(chan, f"handler: {exc!r}", tb=traceback.format_exc())

        sub = self.lc.subscribe(channel, on_raw)
        self._subs.append(sub)
        return sub

    def subscribe_pattern(self, pattern: str, handler, types: dict):
        """Subscribe a regex; decode each matching channel by types[channel]."""
        for chan, t in types.items():
            if re.fullmatch(pattern, chan):
                self.subscribe(chan, handler, t)

    def report_error(self, channel: str, text: str, tb: str | None = None) -> None:
        line = f"{channel}: {text}"
        self.stats.recent_errors.append(line)
        now = time.monotonic()  # log rate limiting only; not process logic
        if now - self._last_log.get(channel, -1e9) >= 1.0:
            self._last_log[channel] = now
            log.warning("%s%s%s", f"[{self.name}] " if self.name else "", line,
                        f"\n{tb}" if tb and log.isEnabledFor(logging.DEBUG) else "")

    def handle(self, timeout_s: float) -> bool:
        """Dispatch at most one message; wait up to timeout_s. True if one came."""
        return self.lc.handle_timeout(max(0, int(timeout_s * 1000))) > 0

    def fileno(self) -> int:
        return self.lc.fileno()

    # -- sending -----------------------------------------------------------
    def publish(self, channel: str, msg) -> None:
        """msg: an lcm-gen message, or the bytes its encode() gives (a sender
        that packs a frequent message itself, as the simulator does)."""
        self.lc.publish(channel, msg if isinstance(msg, bytes) else msg.encode())
        self.stats.msgs_out += 1

    def close(self) -> None:
        """Drop this bus's subscriptions. Safe to call twice."""
        if self._closed:
            return
        self._closed = True
        for sub in self._subs:
            try:
                self.lc.unsubscribe(sub)
            except Exception:
                pass
        self._subs.clear()
