"""Latency and factor counts of the committed language model, DCG vs HDCG.

    .venv/bin/python benchmarks/language_inference.py [--repeat 3] [--png out.png]

Parses and grounds every hand-written sentence of the corpus (annotations on
the full 3,485-symbol space; behaviours on each example's map) and prints
the median and 90th-percentile milliseconds per sentence (parse + ground,
the whole `understand` call for annotations and behaviours together), wall
clock and this process's CPU time (on a shared machine the wall clock also
counts other jobs' turns: the load average is printed), and the factors
each model evaluates. Accuracy is `chair language eval`'s job
(cross-validated); this measures speed only.
"""
import argparse
import os
import statistics
import time

import numpy as np

from procs.language import corpus
from procs.language.model import LanguageModel


def main():
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("--repeat", type=int, default=3, help="timed passes over the sentences (per sentence, best of)")
    ap.add_argument("--png", help="also plot the latency distributions here")
    args = ap.parse_args()
    model = LanguageModel.load()
    maps = corpus.load_maps()
    exs = [(e.text, None) for e in corpus.load("annotation") if e.source == "hand"]
    exs += [(e.text, maps[e.map]) for e in corpus.load("behavior") if e.source == "hand"]
    load = os.getloadavg()[0]
    results = {}
    for method in ("dcg", "hdcg"):
        wall = cpu = None
        for _ in range(args.repeat):
            ms, cpu_ms, factors = [], [], []
            for text, ctx in exs:
                t0, c0 = time.perf_counter(), time.process_time()
                u = model.understand(text, ctx, method)
                ms.append((time.perf_counter() - t0) * 1000)
                cpu_ms.append((time.process_time() - c0) * 1000)
                factors.append(u.factors["annotation"] + u.factors["behaviour"])
            wall = ms if wall is None else list(np.minimum(wall, ms))
            cpu = cpu_ms if cpu is None else list(np.minimum(cpu, cpu_ms))
        results[method] = (wall, cpu, factors)
    print(f"{len(exs)} hand-written sentences, annotation + behaviour inference per sentence "
          f"(load average {load:.1f} before, {os.getloadavg()[0]:.1f} after)")
    print(f"{'':22}{'DCG':>12}{'HDCG':>12}")
    for label, fn in (("median", statistics.median), ("p90", lambda v: float(np.percentile(v, 90))), ("max", max)):
        for clock, k in (("ms", 0), ("CPU ms", 1)):
            print(f"{label + ' ' + clock:22}{fn(results['dcg'][k]):12.1f}{fn(results['hdcg'][k]):12.1f}")
    fd, fh = np.mean(results["dcg"][2]), np.mean(results["hdcg"][2])
    print(f"{'factors / sentence':22}{fd:12,.0f}{fh:12,.0f}")
    print(f"HDCG evaluates {fd / fh:.0f}x fewer factors than DCG")
    build = []
    for ctx in maps.values():
        model._beh_spaces.clear()
        t0 = time.perf_counter()
        model.behaviour_space(ctx).feature_table(len(model.beh_g))
        build.append((time.perf_counter() - t0) * 1000)
    print(f"building the behaviour space of a new map: median {statistics.median(build):.0f} ms "
          f"({len(maps)} corpus maps; once per map change, both models)")
    if args.png:
        import matplotlib
        matplotlib.use("Agg")
        import matplotlib.pyplot as plt
        fig, ax = plt.subplots(figsize=(6, 3.5))
        ax.boxplot([results["dcg"][0], results["hdcg"][0]])
        ax.set_xticks([1, 2], ["DCG", "HDCG"])
        ax.set_ylabel("ms per sentence (parse + annotations + behaviours)")
        ax.axhline(20, ls="--", color="grey")
        fig.tight_layout()
        fig.savefig(args.png, dpi=120)
        print(f"wrote {args.png}")


if __name__ == "__main__":
    main()
