"""Real-time factors of the simulator at each fidelity level, composed, in
stata_lobby: the chair drives from the lobby to the far end of the east
hallway, back, up the north hallway and back, under a proportional heading
controller on the true pose, so the views change (a route without
doorways, so that this naive controller never scrapes a door jamb).

    .venv/bin/python benchmarks/sim_rtf.py [--world stata_lobby] [--seconds 30] [--repeat 3]
        [--fidelity full fast kinematic] [--renderer raycast|pybullet] [--lidar-rate HZ --lidar-step DEG]

Printed per level (the median of --repeat runs, each from a fresh composition):
  sim s / CPU s, simulator   simulated seconds per CPU second of the simulator
                             process with all its sensors: the CPU time of
                             the whole composition's event loop minus what
                             the CAN motor driver's own timers and handlers
                             took (at full and fast the driver is another
                             process on the chair and in `chair sim`). The
                             loop's own overhead and the simulator's
                             decoding of POSE stay in, so this is an upper
                             bound of what `python -m sim` would use.
                             This is the issue's measure.
  sim s / CPU s, composition the same for the whole composition (simulator
                             and CAN driver)
  sim s / wall s             of the whole composition; depends on what else
                             the machine runs
Targets (issue 4, this 2-core machine): full >= 3x, fast >= 30x, kinematic >= 200x.
The benchmark's own driver (the heading controller publishing DRIVE_CMD at
20 Hz) runs outside the composition's loop and is in none of the figures
but wall time. Only the CAN driver's callbacks are timed (all of them with
--breakdown): reading the thread's CPU clock is a system call, 6 us here,
and timing every callback of the simulator added 10 % to its figure at
kinematic.
"""
import argparse
import os
import statistics
import sys
import time
from pathlib import Path

import numpy as np

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT))

from procs.runtime import Composition  # noqa: E402
from procs.runtime.bus import Bus  # noqa: E402
from sim.compose import add_simulated_chair, follow_waypoints  # noqa: E402
from sim.floorgrid import shortest_path  # noqa: E402
from sim.simulator import Simulator  # noqa: E402
from sim.world import load_world  # noqa: E402

TARGETS = {"full": 3.0, "fast": 30.0, "kinematic": 200.0}


def route(world):
    """Start pose and waypoints: lobby centre, then the ends of the hallways leaving it."""
    lobby = next(r for r in world.regions if r.type == "lobby")
    centre = lobby.centroid
    goals = []
    for hall_id in world.neighbors(lobby.id):
        hall = world.region_by_id(hall_id)
        if hall.type != "hallway":
            continue
        lo, hi = hall.polygon.min(0), hall.polygon.max(0)
        mid = 0.5 * (lo + hi)
        far = max(((lo[0] + 1.0, mid[1]), (hi[0] - 1.0, mid[1]), (mid[0], lo[1] + 1.0), (mid[0], hi[1] - 1.0)),
                  key=lambda p: np.hypot(*(np.subtract(p, centre))))
        for a, b in ((centre, far), (far, centre)):
            goals += [tuple(q) for q in shortest_path(world, a, {"point": list(b)}, radius=0.3)[1][1:]]
    return [centre[0], centre[1], 0.0], goals * 4


class CallbackTimer:
    """CPU time (thread time) spent in the timers and subscription handlers
    of the processes whose bus has a given name. Handlers are wrapped as they
    are subscribed (patch() before the processes are built); their message
    decoding is not counted."""

    def __init__(self):
        self.cpu = {}            # process name -> s
        self.by_callback = {}    # (process name, timer name or channel) -> s
        self._subscribe = Bus.subscribe

    def _timed(self, name, what, fn):
        def timed(*args):
            t0 = time.thread_time()
            try:
                return fn(*args)
            finally:
                dt = time.thread_time() - t0
                self.cpu[name] = self.cpu.get(name, 0.0) + dt
                self.by_callback[name, what] = self.by_callback.get((name, what), 0.0) + dt
        return timed

    def patch(self, skip=()):
        """Time the handlers of every bus but those named in skip."""
        timer = self

        def subscribe(bus, channel, handler, *args, **kwargs):
            if bus.name not in skip:
                handler = timer._timed(bus.name, channel, handler)
            return timer._subscribe(bus, channel, handler, *args, **kwargs)
        Bus.subscribe = subscribe

    def unpatch(self):
        Bus.subscribe = self._subscribe

    def wrap_timers(self, proc):
        for t in proc._timers:
            t.fn = self._timed(proc.bus.name, f"timer {t.name}", t.fn)


def run(world, fidelity, seconds, renderer, breakdown=False, **sim_kwargs):
    """One drive: (wall s, CPU s of the loop, CPU s of the loop less the CAN driver, counts, ...).
    The simulator's callbacks are timed only with breakdown."""
    start, goals = route(world)
    timer = CallbackTimer()
    timer.patch(skip=() if breakdown else (Simulator.name,))
    try:
        with Composition() as comp:
            sim = add_simulated_chair(comp, world, fidelity=fidelity, renderer=renderer, start_pose=start,
                                      **sim_kwargs)
            for proc in comp.processes:
                if breakdown or proc is not sim:
                    timer.wrap_timers(proc)
            others = [p.bus.name for p in comp.processes if p is not sim]
            loop_cpu = [0.0]

            def advance(period_s):
                c0 = time.thread_time()
                comp.run_for(period_s)
                loop_cpu[0] += time.thread_time() - c0
            w0 = time.perf_counter()
            follow_waypoints(comp, sim, comp.bus("bench"), goals, seconds, advance=advance)
            wall = time.perf_counter() - w0
            sent = {p.bus.name: p.bus.stats.msgs_out for p in comp.processes}
            counts = dict(sim.counts)
    finally:
        timer.unpatch()
    return (wall, loop_cpu[0], loop_cpu[0] - sum(timer.cpu.get(n, 0.0) for n in others), counts, sent,
            timer.by_callback, loop_cpu[0] - sum(timer.cpu.values()))


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--world", default="stata_lobby")
    ap.add_argument("--seconds", type=float, default=30.0, help="simulated seconds per run")
    ap.add_argument("--repeat", type=int, default=3, help="runs per level; the median is printed")
    ap.add_argument("--fidelity", nargs="+", default=["full", "fast", "kinematic"], choices=list(TARGETS))
    ap.add_argument("--renderer", choices=["raycast", "pybullet"], default="raycast")
    ap.add_argument("--lidar-rate", type=float, help="Hz (default: the simulator's for each level)")
    ap.add_argument("--lidar-step", type=float, help="deg (default: the simulator's for each level)")
    ap.add_argument("--breakdown", action="store_true",
                    help="also print each process's timers and handlers in ms of CPU per simulated second "
                         "(of the last run of each level)")
    args = ap.parse_args(argv)
    lidar = {"lidar_rate": args.lidar_rate, "lidar_step_deg": args.lidar_step}
    world = load_world(args.world)
    # wall-clock rates depend on what else runs: say how busy the machine was
    print(f"{len(os.sched_getaffinity(0))} CPUs; load average {' '.join(f'{v:.1f}' for v in os.getloadavg())} "
          f"(1, 5, 15 min); 'load' below is the 1-minute average after each level")
    print(f"world {world.name}: {len(world.regions)} regions, {len(world.wall_segments())} wall segments, "
          f"{len(world.tags())} tags; {args.seconds:g} s simulated per run, median of {args.repeat}, "
          f"renderer {args.renderer}, LIDAR {args.lidar_rate or 'default'} Hz / {args.lidar_step or 'default'} deg")
    print(f"{'fidelity':<10} {'sim s / CPU s':>14} {'(composition)':>14} {'sim s / wall s':>15} {'target':>7} "
          f"{'load':>5}  simulator's output")
    for fid in args.fidelity:
        runs = [run(world, fid, args.seconds, args.renderer, args.breakdown, **lidar) for _ in range(args.repeat)]
        wall, cpu, sim_cpu = (statistics.median(r[k] for r in runs) for k in range(3))
        c = runs[-1][3]
        out = f"{c['scans']} scans, {c['frames']} frames, {c['tag_sets']} tag sets, {c['physics_steps']} physics " \
              f"steps, {runs[-1][4]['sim']} messages; collisions {c['collisions']}"
        print(f"{fid:<10} {args.seconds / sim_cpu:>14.1f} {args.seconds / cpu:>14.1f} {args.seconds / wall:>15.1f} "
              f"{TARGETS[fid]:>6.0f}x {os.getloadavg()[0]:>5.1f}  {out}")
        if args.breakdown:
            by_callback, rest = runs[-1][5], runs[-1][6]
            for (proc, what), t in sorted(by_callback.items(), key=lambda kv: -kv[1]):
                print(f"    {1e3 * t / args.seconds:7.2f} ms/s  {proc}: {what}")
            print(f"    {1e3 * rest / args.seconds:7.2f} ms/s  the event loop itself and message decoding")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
