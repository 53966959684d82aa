"""`chair sim` end to end: the simulator and the whole stack as real
processes under the process manager over UDP multicast (a private LCM port
and a private CAN group), following the paper's direction in paper_office.

Fidelity `fast` (physics and LIDAR, tag detections from geometry): on two
loaded cores the rendered cameras of `full` plus the detector cannot keep
real time reliably, and what this test checks is the integration of real
processes, which `fast` exercises the same way (sim, CAN driver over
udp_multicast, observer, mapper, language, planner, lcm-logger)."""
import os
import re
import signal
import subprocess
import time
from pathlib import Path

import psutil
import pytest

from procs import channels
from procs.tools.lcmlog import read_events

from conftest import PYTHON, ROOT

pytestmark = pytest.mark.timeout(400)
CHAIR = [PYTHON, "-m", "procs.cli"]
DIRECTION = "go to the kitchen that is down the hallway"


def stack_pids(lcm_url: str) -> list:
    """Processes started for this test's stack: every command inherits its LCM URL."""
    found = []
    for p in psutil.process_iter(["pid"]):
        try:
            if p.environ().get("LCM_DEFAULT_URL") == lcm_url and p.pid != os.getpid():
                found.append(p.pid)
        except (psutil.NoSuchProcess, psutil.AccessDenied, psutil.ZombieProcess):
            continue
    return found


def kill_stack(lcm_url: str) -> None:
    for pid in stack_pids(lcm_url):
        try:
            os.kill(pid, signal.SIGKILL)
        except ProcessLookupError:
            pass


def sim_cmd(tmp_path, lcm_url, *extra):
    group = f"239.74.{os.getpid() % 250 + 1}.{int(lcm_url.split(':')[-1].split('?')[0]) % 250 + 1}"
    return CHAIR + ["sim", DIRECTION, "--fidelity", "fast", "--lcm-url", lcm_url, "--can-group", group,
                    "--log", str(tmp_path / "run.lcmlog"), *extra]


@pytest.mark.parametrize("method", ["language", "known_map"])
def test_chair_sim_reaches_the_kitchen(tmp_path, lcm_url, spawn, method):
    """The whole stack as real processes (sim, CAN driver, observer, mapper,
    language, planner) follows the direction to the kitchen: with the
    learned belief-space policy over the mapper's distribution (`language`,
    chair sim's default; 8 of 8 seeds arrived at 25 to 29 m, full and fast,
    on 22 Dec), and with the true map given (`known_map`: KnownMapSource
    published by the harness instead of the mapping group)."""
    try:
        p = spawn(sim_cmd(tmp_path, lcm_url, "--method", method, "--timeout", "240"), stdout=subprocess.PIPE,
                  stderr=subprocess.STDOUT, text=True)
        out, _ = p.communicate(timeout=380)
        assert p.returncode == 0, out[-4000:]
        assert "success True  goal kitchen_1  end error 0.00 m" in out, out[-4000:]
        assert "every process stopped" in out
        assert re.search(r"stack: .*kitchen", out), "the language process never said what it understood"
        distance = float(re.search(r"distance (\d+\.\d+) m", out).group(1))
        assert 15.0 < distance < 60.0, out[-2000:]
        assert stack_pids(lcm_url) == []
        counts = {}
        for ev in read_events(tmp_path / "run.lcmlog"):
            counts[ev.channel] = counts.get(ev.channel, 0) + 1
        for ch in (channels.SIM_GROUND_TRUTH, channels.POSE, channels.NL_COMMAND, channels.SEMANTIC_MAP,
                   channels.BEHAVIORS, channels.DRIVE_CMD, channels.PLANNER_STATUS, channels.REGION_OBSERVATION):
            assert counts.get(ch, 0) > 0, f"{ch} missing from the log: {sorted(counts)}"
        assert (tmp_path / "run.png").stat().st_size > 20_000
    finally:
        kill_stack(lcm_url)


def test_ctrl_c_stops_every_process(tmp_path, lcm_url, spawn):
    try:
        # known_map: the planner needs no learned weights, so this tests only the process management
        p = spawn(sim_cmd(tmp_path, lcm_url, "--method", "known_map"), stdout=subprocess.PIPE,
                  stderr=subprocess.STDOUT, text=True)
        lines = []
        deadline = time.monotonic() + 200
        while time.monotonic() < deadline:
            line = p.stdout.readline()
            lines.append(line)
            if "stack up" in line or not line:
                break
        assert any("stack up" in l for l in lines), "".join(lines)[-3000:]
        running = stack_pids(lcm_url)
        assert len(running) >= 5, f"expected the stack's processes, found {running}"
        p.send_signal(signal.SIGINT)
        out, _ = p.communicate(timeout=60)
        assert "interrupted by SIGINT" in out and "every process stopped" in out, out[-3000:]
        assert p.returncode == 1
        assert all(not psutil.pid_exists(pid) or psutil.Process(pid).status() == psutil.STATUS_ZOMBIE
                   for pid in running)
        assert stack_pids(lcm_url) == []
    finally:
        kill_stack(lcm_url)


def test_a_crashing_process_fails_the_run_and_stops_the_rest(tmp_path, lcm_url, spawn):
    config = (ROOT / "deploy" / "sim.pmd").read_text()
    crashing = re.sub(r'cmd "planner" \{ exec = "[^"]*"',
                      lambda m: 'cmd "planner" { exec = "${CHAIR_PYTHON} -c \'import sys; sys.exit(7)\'"', config)
    assert crashing != config
    path = tmp_path / "crash.pmd"
    path.write_text(crashing)
    try:
        p = spawn(sim_cmd(tmp_path, lcm_url, "--config", str(path)), stdout=subprocess.PIPE,
                  stderr=subprocess.STDOUT, text=True)
        out, _ = p.communicate(timeout=200)
        assert p.returncode == 1, out[-3000:]
        assert re.search(r"failed: planner exited \d+ times \(exit code 7\)", out), out[-3000:]
        assert "every process stopped" in out
        assert stack_pids(lcm_url) == []
    finally:
        kill_stack(lcm_url)
