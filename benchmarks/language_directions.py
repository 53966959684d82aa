"""Does the language model understand the planner's directions?

    .venv/bin/python benchmarks/language_directions.py [--model-dir DIR] [--failures]

The planner's direction corpus (procs/planner/directions/*.yaml) is what the
wheelchair has to follow. For each direction this grounds the text on an
empty map (as `chair language parse` does) and checks that the most likely
behaviour's last navigate step goes to a region of the goal's type, and
that the most likely annotation set names that type at the root. A
landmark goal ("the table in the lounge") counts by the region that holds
the landmark: the symbol space has no landmark types, so the chair is to
drive to that region. Prints the counts and, with --failures, every miss.
"""
import argparse
from pathlib import Path

from procs.language import symbols as S
from procs.language.model import MODEL_DIR, LanguageModel
from procs.planner.directions import corpus_files, load_directions


def goal_region_type(direction, world) -> str:
    """The type of the region the direction ends in (a landmark's: the region holding it)."""
    if "region" in direction.goal:
        return world.region_by_id(direction.goal["region"]).type
    landmark = next(lm for lm in world.landmarks if lm.id == direction.goal["landmark"])
    return world.region_at(*landmark.at).type


def navigate_target(steps) -> str | None:
    """The object argument of the last navigate step, or None (a subspace or no navigate)."""
    for step in reversed(steps):
        p = S.parse_symbol(step)
        if p.kind == S.NAV:
            return p.a
        if p.kind == S.NAVSUB:
            return None
    return None


def annotation_types(symbols) -> set:
    """Region types the root annotations name as things (types and typed relations' heads)."""
    parts = [S.parse_symbol(s) for s in symbols]
    return {p.a for p in parts if p.kind in (S.TYPE, S.TREL)}


def main():
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("--model-dir", default=str(MODEL_DIR), help="trained model directory")
    ap.add_argument("--model", choices=("dcg", "hdcg"), default="hdcg")
    ap.add_argument("--failures", action="store_true", help="print every direction it misses")
    args = ap.parse_args()
    model = LanguageModel.load(Path(args.model_dir))
    worlds = {}
    directions = load_directions(corpus_files(), worlds)
    beh_ok = ann_ok = 0
    misses = []
    for d in directions:
        want = goal_region_type(d, worlds[d.world])
        u = model.understand(d.text, None, args.model)
        steps = u.behaviours[0][0].steps if u.behaviours else ()
        got = navigate_target(steps)
        ann = annotation_types(u.annotations[0][0]) if u.annotations else set()
        b, a = got == f"type:{want}", want in ann
        beh_ok += b
        ann_ok += a
        if not (a and b):
            misses.append((d.id, d.text, want, " -> ".join(steps), ", ".join(u.annotations[0][0]) if u.annotations else "",
                           u.unknown_words))
    n = len(directions)
    print(f"{n} planner directions ({args.model.upper()}, {args.model_dir})")
    print(f"top behaviour navigates to the goal's region type: {beh_ok}/{n}")
    print(f"top annotation set names the goal's region type:   {ann_ok}/{n}")
    if args.failures:
        for did, text, want, steps, ann, unknown in misses:
            print(f"{did}: {text!r} goal {want}\n    behaviour: {steps}\n    annotations: {ann or '(none)'}"
                  + (f"\n    unknown words: {', '.join(unknown)}" if unknown else ""))


if __name__ == "__main__":
    main()
