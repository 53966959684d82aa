"""Where the simulator's time goes: samples the main thread's stack while
the chair drives (as in benchmarks/sim_rtf.py) or while a whole composed
rollout runs (procs/planner/rollout.py run_episode: simulator, observer,
mapper, language, planner), and prints the share of samples per part of
the repo and, within sim/, per module.

    .venv/bin/python benchmarks/sim_profile.py --fidelity kinematic [--seconds 30] [--world stata_lobby]
    .venv/bin/python benchmarks/sim_profile.py --rollout po-01 [--method language] [--fidelity kinematic]

A sample taken while the composition runs (Composition.run_until on the
stack) counts for the innermost frame in this repo's own code (numpy,
pybullet, cantools and LCM calls count for the repo code calling them), so
"sim/raycast2d" includes its numpy work and "drivers/can_motor" the
cantools encoding it asks for; samples outside it (building processes,
grids, the episode's shortest path) count as setup. A sampler thread
reads the main thread's frame every --interval seconds; it needs the GIL to do so, so samples are
taken when the main thread releases it or at Python's switch interval,
which is set to a tenth of the sampling interval while sampling. C code
called through ctypes (sim/*.c) releases the GIL and so is sampled more
often than its share: for CPU per timer and handler of a drive, use
`benchmarks/sim_rtf.py --breakdown`.
"""
import argparse
import collections
import sys
import threading
import time
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT))

from procs.runtime import Composition  # noqa: E402
import sim.simulator as sim_simulator  # noqa: E402
from sim.compose import add_simulated_chair, follow_waypoints  # noqa: E402
from sim.world import load_world  # noqa: E402

from sim_rtf import route  # noqa: E402

#: folders whose modules are reported one by one; other repo code by its first two path parts
PER_MODULE = ("sim",)


def area(filename: str) -> str | None:
    """The repo part a source file belongs to, or None outside the repo's own code."""
    try:
        rel = Path(filename).resolve().relative_to(ROOT)
    except ValueError:
        return None
    if rel.parts[0].startswith(".") or rel.parts[0] == "benchmarks":
        return None
    if rel.parts[0] in PER_MODULE:
        return str(rel.with_suffix(""))
    return "/".join(rel.parts[:2]) if len(rel.parts) > 2 else rel.parts[0]


class StackSampler:
    """Counts, for the thread it was created in, the repo area of the innermost repo frame."""

    def __init__(self, interval_s: float):
        self.interval_s = interval_s
        self.thread_id = threading.get_ident()
        self.counts = collections.Counter()
        self._areas = {}
        self._stop = threading.Event()
        self._thread = threading.Thread(target=self._run, daemon=True)

    def _area_of(self, code) -> str | None:
        a = self._areas.get(code.co_filename, "?")
        if a == "?":
            a = self._areas[code.co_filename] = area(code.co_filename)
        return a

    def _run(self) -> None:
        running = Composition.run_until.__code__
        while not self._stop.wait(self.interval_s):
            frame = sys._current_frames().get(self.thread_id)
            inner, f = None, frame
            while f is not None and f.f_code is not running:
                if inner is None and self._area_of(f.f_code) is not None:
                    inner = f
                f = f.f_back
            if f is None:
                self.counts["(setup)"] += 1
            else:
                self.counts[self._area_of(inner.f_code) if inner is not None else "(outside the repo)"] += 1

    def __enter__(self):
        # the main thread hands over the GIL at most every switch interval (5 ms by
        # default), which would bias samples towards code that releases it (C calls)
        self._switch = sys.getswitchinterval()
        sys.setswitchinterval(self.interval_s / 10)
        self._thread.start()
        return self

    def __exit__(self, *exc):
        self._stop.set()
        self._thread.join()
        sys.setswitchinterval(self._switch)


def drive(world, fidelity: str, seconds: float) -> None:
    start, goals = route(world)
    with Composition() as comp:
        sim = add_simulated_chair(comp, world, fidelity=fidelity, start_pose=start)
        follow_waypoints(comp, sim, comp.bus("bench"), goals, seconds)


def rollout(direction_id: str, method: str, fidelity: str) -> dict:
    from procs.planner.directions import CORPUS_DIR, load_directions
    from procs.planner.policy import DEFAULT_WEIGHTS, BeliefPolicy
    from procs.planner.expert import Expert
    from procs.planner.rollout import run_episode
    worlds = {}
    files = sorted(Path(CORPUS_DIR).glob("*.yaml"))
    direction = next((d for d in load_directions(files, worlds) if d.id == direction_id), None)
    if direction is None:
        raise SystemExit(f"--rollout: no direction {direction_id!r} in {CORPUS_DIR}")
    policy, trained = None, Path(DEFAULT_WEIGHTS).exists()
    if method != "known_map":
        # the planner's trained weights when committed; else an untrained policy, which still
        # runs every process of the stack (its decisions are worse, its cost the same)
        policy = BeliefPolicy.load(DEFAULT_WEIGHTS) if trained else BeliefPolicy()
        print(f"policy: {DEFAULT_WEIGHTS if trained else f'untrained (no {DEFAULT_WEIGHTS}): the expert drives'}")
    # without trained weights the expert acts (DAgger with beta 1): the policy still decides at
    # every step, so every process does its work, and the chair gets somewhere
    expert = None if method == "known_map" or trained else Expert(worlds[direction.world], direction)
    return run_episode(worlds[direction.world], direction, method, seed=0, fidelity=fidelity, policy=policy,
                       expert=expert, beta=1.0)


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--fidelity", choices=("full", "fast", "kinematic"), default="kinematic")
    ap.add_argument("--world", default="stata_lobby", help="world of the drive (not of --rollout)")
    ap.add_argument("--seconds", type=float, default=30.0, help="simulated seconds of the drive")
    ap.add_argument("--rollout", metavar="DIRECTION", help="profile run_episode on this direction id instead")
    ap.add_argument("--method", default="language", choices=("known_map", "language", "no_language"))
    ap.add_argument("--kinematic-lidar", type=float, nargs=2, metavar=("HZ", "DEG"),
                    help="LIDAR rate and beam step at kinematic instead of sim.simulator.KINEMATIC_LIDAR "
                         "(e.g. 40 0.25, the chair's), to see what the chair's scans would cost a rollout")
    ap.add_argument("--interval", type=float, default=0.001, help="seconds between samples")
    args = ap.parse_args(argv)
    if args.kinematic_lidar:
        sim_simulator.KINEMATIC_LIDAR = tuple(args.kinematic_lidar)
    world = None if args.rollout else load_world(args.world)
    w0, c0 = time.perf_counter(), time.process_time()
    with StackSampler(args.interval) as sampler:
        if args.rollout:
            run = rollout(args.rollout, args.method, args.fidelity)
            what = (f"rollout {args.rollout} ({args.method}, {args.fidelity}): {run['time_s']:.1f} s simulated, "
                    f"success {run['success']}")
        else:
            drive(world, args.fidelity, args.seconds)
            what = f"drive in {world.name} at {args.fidelity}, {args.seconds:g} s simulated"
    wall, cpu = time.perf_counter() - w0, time.process_time() - c0
    setup = sampler.counts.pop("(setup)", 0)
    total = sum(sampler.counts.values())
    print(f"{what}; kinematic LIDAR {sim_simulator.KINEMATIC_LIDAR[0]:g} Hz / {sim_simulator.KINEMATIC_LIDAR[1]:g} deg")
    print(f"{wall:.1f} s wall, {cpu:.1f} s CPU; {setup + total} samples, {setup} of them in setup")
    sim_share = sum(n for a, n in sampler.counts.items() if a.startswith("sim/")) / max(total, 1)
    print(f"while running: simulator (sim/) {100 * sim_share:.1f} % of the samples")
    for a, n in sampler.counts.most_common():
        print(f"  {100 * n / total:5.1f} %  {a}")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
