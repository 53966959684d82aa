"""`chair eval`: the paper's experiments in composed simulation.

    chair eval --directions procs/planner/directions/paper_office.yaml --runs 2 --workers 2
    chair eval --paper-table                      # Table II beside the paper's numbers
    chair eval --table1 --summary --cross-validation --trials 4

Every episode runs the whole stack composed under the simulated clock with
each process's compute time (CPU time, by default) charged (procs.planner.rollout.run_episode),
measured on ground truth. Writes results.json (FORMATS.md, plus the
fidelity) per experiment and one report.md with tables and PNG plots. A
world or direction that does not load is reported, naming the file and the
entry, and skipped; the rest still run.
"""
import argparse
import json
import shlex
import sys
import time
from pathlib import Path

from .results import write_results

DEFAULT_METHODS = "known_map,language,no_language"


def add_arguments(parser):
    parser.description = __doc__.split("\n\n")[0].split(": ", 1)[1]
    parser.epilog = "examples:\n" + __doc__.split("\n\n")[1] + "\n\n" + __doc__.split("\n\n")[2]
    parser.formatter_class = argparse.RawDescriptionHelpFormatter
    what = parser.add_argument_group("what to run (at least one)")
    what.add_argument("--directions", nargs="+", metavar="FILE", default=[],
                      help="directions files (FORMATS.md); results in OUT/results.json")
    what.add_argument("--paper-table", action="store_true",
                      help="Table II: the paper's direction in paper_office, --runs (default 10) per method, "
                           "printed beside the paper's numbers")
    what.add_argument("--table1", action="store_true",
                      help="Table I setting: the paper's direction from the lobby of stata_lobby")
    what.add_argument("--summary", action="store_true",
                      help="every shipped world and direction file, every method")
    what.add_argument("--cross-validation", action="store_true",
                      help="train the policy on --train random corpus directions, test on --test others, "
                           "with and without belief-space reasoning, --trials times (kinematic)")
    parser.add_argument("--worlds", action="append", default=[], metavar="DIR",
                        help="a folder of world files to add to the shipped ones (repeatable)")
    parser.add_argument("--methods", default=DEFAULT_METHODS,
                        help=f"comma-separated methods (default {DEFAULT_METHODS})")
    parser.add_argument("--runs", type=int, default=None,
                        help="runs per direction and method, seeds S, S+1, ... (default 1; 10 for the tables)")
    parser.add_argument("--seed", type=int, default=0, help="first seed (default 0)")
    parser.add_argument("--fidelity", choices=("full", "fast", "kinematic"), default="fast",
                        help="simulator fidelity (default fast; the cross-validation always runs kinematic)")
    parser.add_argument("--out", default=None, help="output folder (default logs/eval-<date-time>)")
    parser.add_argument("--workers", type=int, default=1, help="worker processes, each running whole episodes")
    parser.add_argument("--policy", default=None, metavar="FILE",
                        help="policy weights for language/no_language (default: the planner's committed ones)")
    parser.add_argument("--language-model", default=None, metavar="DIR",
                        help="language model directory (default: the committed one)")
    parser.add_argument("--particles", type=int, default=None, help="mapper particles (default: the mapper's)")
    parser.add_argument("--charge", choices=("cpu", "wall"), default="cpu",
                        help="compute time charged to the simulated clock: each callback's CPU time (default; "
                             "the same however loaded this machine is) or its wall time")
    cv = parser.add_argument_group("cross-validation")
    cv.add_argument("--trials", type=int, default=200, help="trials (default 200, as the paper)")
    cv.add_argument("--train", type=int, default=28, help="training directions per trial (default 28)")
    cv.add_argument("--test", type=int, default=27, help="test directions per trial (default 27)")
    cv.add_argument("--dagger-iterations", type=int, default=2,
                    help="DAgger iterations per trial (default 2)")
    parser.add_argument("--merge", nargs="+", default=[], metavar="DIR",
                        help="include the results.json files under these folders (earlier chair eval --out "
                             "folders) in this report, merged with what this run adds; an evaluation stopped "
                             "early contributes the episodes its runs.jsonl holds (at --fidelity if the "
                             "journal does not say)")
    parser.add_argument("-q", "--quiet", action="store_true", help="no progress bars")


def episode_kw(args) -> dict:
    kw = {"charge_compute": "cpu" if args.charge == "cpu" else True}
    if args.policy:
        from procs.planner.policy import BeliefPolicy
        kw["policy"] = BeliefPolicy.load(args.policy)
    if args.language_model:
        kw["language_model_dir"] = args.language_model
    if args.particles:
        kw["particles"] = args.particles
    return kw


def build_experiments(args, methods, kw) -> list:
    from procs.evaluation import experiments as ex
    out = []
    common = dict(world_dirs=args.worlds, methods=methods, seed=args.seed, fidelity=args.fidelity, episode_kw=kw)
    if args.directions:
        out.append(ex.directions_experiment(args.directions, runs=args.runs or 1, **common))
    if args.paper_table:
        out.append(ex.paper_table(runs=args.runs or 10, **common))
    if args.table1:
        out.append(ex.table1(runs=args.runs or 10, **common))
    if args.summary:
        out.append(ex.summary(runs=args.runs or 1, **common))
    return out


def print_table(exp, runs) -> None:
    from procs.evaluation.metrics import method_table
    from procs.evaluation.report import method_rows
    print(f"\n{exp.title}")
    if runs:
        print("\n".join(method_rows(method_table(runs), exp.paper)))


def _journal_doc(path: Path, root: Path, fidelity: str) -> dict:
    """An interrupted evaluation's runs.jsonl as a results document: the
    experiment is its folder under root; lines written before the journal
    named the fidelity take the given one."""
    runs, failed, fids = [], [], set()
    for line in path.read_text().splitlines():
        r = json.loads(line)
        if "failed" in r:
            failed.append(r["failed"])
            continue
        fids.add(r.pop("fidelity", fidelity))
        runs.append(r)
    if len(fids) > 1:
        raise ValueError(f"{path}: runs at several fidelities {sorted(fids)}")
    folder = path.parent.relative_to(root).as_posix()
    return {"experiment": "directions" if folder == "." else folder, "runs": runs, "failed": failed,
            "fidelity": fids.pop() if fids else fidelity}


def load_done(dirs, fidelity: str = "fast") -> tuple:
    """Experiments already run: (experiment, runs, failures, wall_s, workers, fidelity) per name
    from every results.json under dirs (runs of the same experiment merged, a later episode
    of the same world, direction, method and seed replacing an earlier one), and the
    cross-validation result if any. A runs.jsonl with no results.json beside it (an
    evaluation stopped early) contributes the episodes it finished."""
    from procs.evaluation.experiments import Experiment, paper_reference
    done, cv = {}, None
    for d in dirs:
        docs = [json.loads(p.read_text()) for p in sorted(Path(d).rglob("results.json"))]
        docs += [_journal_doc(p, Path(d), fidelity) for p in sorted(Path(d).rglob("runs.jsonl"))
                 if not (p.parent / "results.json").exists()]
        for doc in docs:
            if "trials" in doc:
                cv = doc
                continue
            name = doc.get("experiment", "directions")
            paper, caption = paper_reference(name)
            exp, runs, failures, wall, workers, _ = done.get(name) or (
                Experiment(name, doc.get("title", name), [], paper, caption), {}, [], 0.0, doc.get("workers", 1), None)
            exp.problems = sorted(set(exp.problems) | set(doc.get("skipped", [])))
            for r in doc["runs"]:
                runs[(r["world"], r["direction"], r["method"], r["seed"])] = r
            done[name] = (exp, runs, failures + doc.get("failed", []), wall + doc.get("wall_s", 0.0), workers,
                          doc["fidelity"])
    return {n: (e, list(r.values()), f, w, k, fid) for n, (e, r, f, w, k, fid) in done.items()}, cv


def run(args) -> int:
    from procs.evaluation import metrics
    from procs.evaluation.report import experiment_section, targets_section, write_report
    from procs.evaluation.runner import run_jobs
    from procs.planner.follower import METHODS
    methods = [m.strip() for m in args.methods.split(",") if m.strip()]
    bad = [m for m in methods if m not in METHODS]
    if bad or not methods:
        print(f"chair eval: unknown methods {bad} (known: {', '.join(METHODS)})", file=sys.stderr)
        return 2
    if not (args.directions or args.paper_table or args.table1 or args.summary or args.cross_validation
            or args.merge):
        print("chair eval: nothing to run: give --directions FILE..., --paper-table, --table1, --summary, "
              "--cross-validation or --merge DIR...", file=sys.stderr)
        return 2
    from procs.planner.rollout import FIDELITIES
    if args.fidelity not in FIDELITIES:
        print(f"chair eval: the composed episode runner (procs.planner.rollout) runs {', '.join(FIDELITIES)}, "
              f"not {args.fidelity!r}", file=sys.stderr)
        return 2
    out_dir = Path(args.out or f"logs/eval-{time.strftime('%Y-%m-%d-%H-%M-%S')}")
    out_dir.mkdir(parents=True, exist_ok=True)
    try:
        kw = episode_kw(args)
        done, cv = load_done(args.merge, args.fidelity)
    except (ValueError, OSError, KeyError) as exc:
        print(f"chair eval: {exc!r}", file=sys.stderr)
        return 2
    failed = 0
    for exp in build_experiments(args, methods, kw):
        for p in exp.problems:
            print(f"chair eval: {p}", file=sys.stderr)
        t0 = time.perf_counter()
        runs, failures = run_jobs(exp.jobs, args.workers, progress=not args.quiet, desc=exp.name,
                                  journal=out_dir / exp.folder / "runs.jsonl")
        for f in failures:
            print(f"chair eval: episode failed: {f}", file=sys.stderr)
        failed += len(failures)
        if exp.name in done:   # merged with earlier runs of the same experiment
            old = done[exp.name]
            keyed = {(r["world"], r["direction"], r["method"], r["seed"]): r for r in old[1] + runs}
            exp.problems = sorted(set(old[0].problems) | set(exp.problems))
            runs, failures = list(keyed.values()), old[2] + failures
        done[exp.name] = (exp, runs, failures, time.perf_counter() - t0, args.workers, args.fidelity)
    sections, by_name = [], {}
    for name, (exp, runs, failures, wall, workers, fidelity) in done.items():
        path = write_results(out_dir / exp.folder, fidelity, runs, extra={
            "experiment": exp.name, "title": exp.title, "skipped": exp.problems, "failed": failures,
            "wall_s": round(wall, 1), "workers": workers})
        print_table(exp, runs)
        print(f"{len(runs)} episodes, {wall:.0f} s -> {path}")
        sections.append(experiment_section(exp, runs, failures, fidelity, wall, out_dir, workers))
        by_name[name] = runs
    if args.cross_validation:
        from procs.evaluation.crossval import CrossValParams, cross_validation
        params = CrossValParams(trials=args.trials, n_train=args.train, n_test=args.test,
                                dagger_iterations=args.dagger_iterations, seed=args.seed,
                                particles=args.particles)
        cv = cross_validation(params, args.worlds, args.workers, kw.get("language_model_dir"),
                              progress=not args.quiet)
    if cv is not None:
        from procs.evaluation.crossval import crossval_section
        (out_dir / "cross_validation").mkdir(exist_ok=True)
        (out_dir / "cross_validation" / "results.json").write_text(json.dumps(cv, indent=1))
        sections.append(crossval_section(cv, out_dir))
        print(f"\ncross-validation: {cv['summary_line']}")
    summary_runs = by_name.get("summary") or by_name.get("directions") or []
    sections.append(targets_section(metrics.targets(summary_runs, by_name.get("paper_table"))))
    header = ["# chair eval report", "", f"Command: `chair {shlex.join(sys.argv[1:])}`", "",
              f"Methods in these results: {', '.join(metrics.methods_of([r for rs in by_name.values() for r in rs]))}; "
              f"first seed {args.seed}; compute time charged: {args.charge} (of this invocation)."]
    report = write_report(out_dir, header, sections)
    print(f"report: {report}")
    return 1 if failed else 0
