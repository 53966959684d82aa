"""LCM logs and raw LCM traffic: reading lcm-logger's files, naming the type
of a message by its fingerprint, and per-channel statistics. Shared by
`chair log-info`, `chair replay`, `chair spy --text` and `chair demo`."""
import collections
import functools
import signal
import subprocess
from dataclasses import dataclass, field
from pathlib import Path

import lcm

from . import lcmgen

#: Every event of an LCM log starts with this sync word (LCM log format).
LOG_MAGIC = b"\xed\xa1\xda\x01"


class LogError(ValueError):
    """A file that is not a readable LCM log; the message names it."""


def check_log(path) -> Path:
    """path, if it is an LCM log (or empty); else LogError naming it."""
    path = Path(path)
    if not path.is_file():
        raise LogError(f"{path}: no such file")
    with path.open("rb") as f:
        head = f.read(4)
    if head and head != LOG_MAGIC:
        raise LogError(f"{path}: not an LCM log (starts with {head.hex()}, an LCM log starts with {LOG_MAGIC.hex()})")
    return path


def read_events(path):
    """Yield the lcm.Event of an LCM log in order (eventnum, timestamp in µs,
    channel, data). LogError if the file is missing or not an LCM log."""
    log = lcm.EventLog(str(check_log(path)), "r")
    try:
        yield from log
    finally:
        log.close()


@functools.cache
def types_by_fingerprint() -> dict[bytes, type]:
    return {cls._get_packed_fingerprint(): cls for cls in lcmgen.generated_types().values()}


def type_of(data: bytes):
    """The chairlcm type whose fingerprint starts data, or None."""
    return types_by_fingerprint().get(bytes(data[:8]))


def decode(data: bytes):
    """The decoded message, or None if no chairlcm type matches or it does not decode."""
    cls = type_of(data)
    if cls is None:
        return None
    try:
        return cls.decode(data)
    except Exception:  # malformed bytes behind a known fingerprint
        return None


@dataclass
class ChannelStats:
    """What one channel carried: count, bytes, first and last time, and the
    types its messages had (by fingerprint)."""
    count: int = 0
    nbytes: int = 0
    first_us: int | None = None
    last_us: int | None = None
    fingerprints: collections.Counter = field(default_factory=collections.Counter)

    def add(self, utime: int, data: bytes) -> None:
        self.count += 1
        self.nbytes += len(data)
        self.first_us = utime if self.first_us is None else self.first_us
        self.last_us = utime
        self.fingerprints[bytes(data[:8])] += 1

    @property
    def type_name(self) -> str:
        """The type's name; '?<fingerprint hex>' for an unknown one; several joined by '|'."""
        names = []
        for fp, _ in self.fingerprints.most_common():
            cls = types_by_fingerprint().get(fp)
            names.append(cls.__name__ if cls else f"?{fp.hex()}")
        return "|".join(names)

    @property
    def span_s(self) -> float:
        return (self.last_us - self.first_us) * 1e-6 if self.count else 0.0

    @property
    def rate_hz(self) -> float:
        """Mean rate between the first and last message (0 for fewer than two)."""
        return (self.count - 1) / self.span_s if self.span_s > 0 else 0.0

    def as_dict(self) -> dict:
        return {"type": self.type_name, "count": self.count, "bytes": self.nbytes,
                "rate_hz": round(self.rate_hz, 3), "first_us": self.first_us, "last_us": self.last_us}


def summarise(path) -> dict[str, ChannelStats]:
    """Per-channel statistics of a log."""
    stats: dict[str, ChannelStats] = {}
    for event in read_events(path):
        stats.setdefault(event.channel, ChannelStats()).add(event.timestamp, event.data)
    return stats


def run_lcm_tool(name: str, args: list[str]) -> int:
    """Run one of LCM's tools (lcm-logger, lcm-logplayer) to its end and
    return its exit code. Ctrl-C reaches it directly (same process group);
    SIGTERM, which reaches only us, is passed on as the SIGINT these tools
    stop cleanly on (lcm-logger flushes and closes its file)."""
    children = []

    def pass_on(*_):
        if children and children[0].poll() is None:
            children[0].send_signal(signal.SIGINT)
    # Installed first, so that a Ctrl-C while the tool starts is no traceback.
    previous = {sig: signal.signal(sig, pass_on) for sig in (signal.SIGINT, signal.SIGTERM)}
    try:
        children.append(subprocess.Popen([lcmgen.tool(name), *args]))
        rc = children[0].wait()
        # A Ctrl-C that lands before the tool has installed its own handler
        # kills it by SIGINT: it still stopped as asked (seen in CI at load 4,
        # exit 254 from a `chair log` stopped right after its file appeared).
        return 0 if rc == -signal.SIGINT else rc
    finally:
        for sig, handler in previous.items():
            signal.signal(sig, handler)
