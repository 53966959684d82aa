"""Wall and CPU time of whole composed episodes (procs.planner.rollout.run_episode),
compute time not charged, so the same seed gives the same episode on any
machine and two versions of the code can be compared run for run.

    .venv/bin/python benchmarks/e2e_episode.py po-01:0 po-02:1 [--method language] [--fidelity kinematic]
    PYTHONPATH=/tmp/before .venv/bin/python benchmarks/e2e_episode.py po-01:0     # the same under other code

Prints one JSON line per episode: the run's fields (distance, time, decisions,
stop pose, outcome), its wall and CPU seconds (time.process_time), and the
UTC time and load average when it began.
"""
import argparse
import json
import os
import time

from procs.planner.directions import CORPUS_DIR, load_directions
from procs.planner.rollout import run_episode

FIELDS = ("direction", "seed", "method", "success", "outcome", "distance_m", "time_s", "decisions",
          "stop_pose", "end_error_m", "collisions")


def main(argv=None):
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("episodes", nargs="+", help="DIRECTION_ID:SEED")
    ap.add_argument("--directions", default=str(CORPUS_DIR / "paper_office.yaml"))
    ap.add_argument("--method", default="language", choices=("language", "known_map", "no_language"))
    ap.add_argument("--fidelity", default="kinematic", choices=("kinematic", "fast"))
    ap.add_argument("--max-time", type=float, default=None, help="simulated seconds before giving up")
    args = ap.parse_args(argv)
    worlds = {}
    directions = {d.id: d for d in load_directions([args.directions], worlds)}
    for spec in args.episodes:
        did, seed = spec.rsplit(":", 1)
        d = directions[did]
        extra = {"max_time_s": args.max_time} if args.max_time else {}
        load, utc = os.getloadavg()[0], time.strftime("%H:%M:%S", time.gmtime())
        wall, cpu = time.perf_counter(), time.process_time()
        run = run_episode(worlds[d.world], d, args.method, int(seed), fidelity=args.fidelity,
                          charge_compute=False, **extra)
        wall, cpu = time.perf_counter() - wall, time.process_time() - cpu
        print(json.dumps({**{k: run[k] for k in FIELDS}, "wall_s": round(wall, 1), "cpu_s": round(cpu, 1),
                          "load": round(load, 2), "utc": utc}), flush=True)


if __name__ == "__main__":
    main()
