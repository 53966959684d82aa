"""Run independent tasks in worker processes, results back by index.

    for i, out in in_workers(fn, items, workers=2):
        results[i] = out

Workers are spawned, not forked: a forked pybullet or LCM instance would
share state with its parent. Each worker takes whole tasks, so what a task
computes does not depend on the number of workers; results arrive in the
order tasks finish, each with its index. With workers <= 1 the tasks run
here, in order (tests can then pass functions that cannot be pickled).
"""
import multiprocessing


def _indexed(arg):
    fn, i, item = arg
    return i, fn(item)


def in_workers(fn, items, workers: int = 1, tasks_per_worker: int | None = 20):
    """Yield (index, fn(item)) for every item. fn must be picklable (a
    module-level function or a functools.partial of one) when workers > 1;
    tasks_per_worker restarts a worker after that many tasks, bounding the
    memory a long evaluation accumulates."""
    items = list(items)
    if workers <= 1 or len(items) <= 1:
        for i, item in enumerate(items):
            yield i, fn(item)
        return
    ctx = multiprocessing.get_context("spawn")
    with ctx.Pool(min(workers, len(items)), maxtasksperchild=tasks_per_worker) as pool:
        yield from pool.imap_unordered(_indexed, [(fn, i, item) for i, item in enumerate(items)], chunksize=1)
