"""Run many episodes, each whole in one worker process.

    jobs = [Job(world, direction, "language", seed=0, fidelity="fast")]
    runs, failures = run_jobs(jobs, workers=2)

An episode is procs.planner.rollout.run_episode: the stack composed under a
simulated clock with compute time charged, measured on ground truth. W
workers are W OS processes (multiprocessing, spawned so that no pybullet or
LCM state is shared); each takes whole episodes, so results do not depend on
W. An episode that raises is reported as a failure naming the job and the
error, and the others go on.
"""
import json
import time
import traceback
from dataclasses import dataclass, field
from pathlib import Path

from tqdm import tqdm

from ..tools.workers import in_workers


@dataclass
class Job:
    world: object                 # sim.world.World
    direction: object             # procs.planner.directions.Direction
    method: str
    seed: int
    fidelity: str = "fast"
    episode_kw: dict = field(default_factory=dict)   # more run_episode keywords (policy, particles, ...)

    @property
    def label(self) -> str:
        return f"{self.direction.id} ({self.world.name}) {self.method} seed {self.seed} at {self.fidelity}"


def run_job(job: Job) -> tuple:
    """(run fields, None) or (None, failure line); never raises."""
    from procs.planner.rollout import run_episode
    t0 = time.perf_counter()
    try:
        run = run_episode(job.world, job.direction, job.method, job.seed, fidelity=job.fidelity,
                          **job.episode_kw)
    except Exception as exc:
        where = traceback.extract_tb(exc.__traceback__)[-1]
        return None, f"{job.label}: {type(exc).__name__}: {exc} (at {where.filename}:{where.lineno})"
    run.pop("demos", None)
    run["wall_s"] = round(time.perf_counter() - t0, 2)
    return run, None


def run_jobs(jobs: list, workers: int = 1, progress: bool = True, desc: str = "episodes",
             journal: Path | None = None) -> tuple:
    """Run every job; returns (runs in job order, failure lines). Each run
    is also appended to `journal` (JSON lines) as it ends, so an evaluation
    that is stopped early still leaves what it measured."""
    results = [None] * len(jobs)
    if journal is not None:
        journal.parent.mkdir(parents=True, exist_ok=True)
        journal.write_text("")
    bar = tqdm(total=len(jobs), desc=desc, unit="ep", disable=not progress)
    ok = 0

    def take(i, out):
        nonlocal ok
        results[i] = out
        if journal is not None:
            with journal.open("a") as f:
                line = {**out[0], "fidelity": jobs[i].fidelity} if out[0] is not None else {"failed": out[1]}
                f.write(json.dumps(line) + "\n")
        ok += out[0] is not None and out[0]["success"]
        bar.update(1)
        bar.set_postfix(success=f"{ok}/{bar.n}")

    for i, out in in_workers(run_job, jobs, workers):
        take(i, out)
    bar.close()
    runs = [r for r, _ in results if r is not None]
    failures = [f for _, f in results if f is not None]
    return runs, failures
