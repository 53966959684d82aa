"""Shared fixtures: a test-private LCM URL and real subprocesses that are
always cleaned up (their whole process group)."""
import itertools
import os
import signal
import subprocess
import sys
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[1]
PYTHON = sys.executable
_ports = itertools.count(20000 + (os.getpid() % 1000) * 20)


def free_lcm_url() -> str:
    """UDP multicast on loopback-only TTL and a port no other test uses."""
    return f"udpm://239.255.76.67:{next(_ports)}?ttl=0"


@pytest.fixture
def lcm_url():
    return free_lcm_url()


@pytest.fixture
def spawn():
    """spawn(args, **popen_kwargs) -> Popen, in its own process group; every
    process spawned is killed (group-wide) when the test ends."""
    procs = []

    def _spawn(args, **kw):
        kw.setdefault("cwd", ROOT)
        kw.setdefault("start_new_session", True)
        p = subprocess.Popen(args, **kw)
        procs.append(p)
        return p

    yield _spawn
    for p in procs:
        if p.poll() is None:
            try:
                os.killpg(p.pid, signal.SIGTERM)
                p.wait(timeout=5)
            except (ProcessLookupError, subprocess.TimeoutExpired):
                try:
                    os.killpg(p.pid, signal.SIGKILL)
                except ProcessLookupError:
                    pass
                p.wait()


@pytest.fixture(scope="session")
def model():
    """The mapper's committed relation model (loaded once)."""
    from procs.mapper.relations import RelationModel
    return RelationModel.load()
