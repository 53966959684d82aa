"""Every output of the committed language model on the hand-written corpus
sentences, as JSON, to show that a speed change changed none of them.

    .venv/bin/python benchmarks/language_outputs.py --out before.json
    .venv/bin/python benchmarks/language_outputs.py --compare before.json

For each hand-written sentence and both models (DCG, HDCG): the parse
(tree, complete, unused words, log probability), unknown words, the top
annotation sets and behaviours with their probabilities and the factor
counts; annotation sentences on the empty map, behaviour sentences on
their own map. Then the HDCG behaviours of every behaviour sentence on every
corpus map. Probabilities are written as repr floats, so --compare is exact.
"""
import argparse
import json
import sys

from procs.language import corpus
from procs.language.model import LanguageModel


def outputs(u) -> dict:
    p = u.parse
    return {
        "parse": None if p is None else [p.tree.to_text(), p.complete, list(p.unused_words), p.logp],
        "unknown": list(u.unknown_words),
        "refused": u.refused,
        "annotations": [[list(s), p] for s, p in u.annotations],
        "behaviours": [[list(b.steps), b.objective, list(b.constraints), p] for b, p in u.behaviours],
        "factors": u.factors,
    }


def dump(model: LanguageModel) -> dict:
    maps = corpus.load_maps()
    sents = [(e.text, "") for e in corpus.load("annotation") if e.source == "hand"]
    beh = [e for e in corpus.load("behavior") if e.source == "hand"]
    sents += [(e.text, e.map) for e in beh]
    out = {"sentences": [], "maps": {}}
    for text, name in sents:
        ctx = maps[name] if name else None
        out["sentences"].append({"text": text, "map": name,
                                 **{m: outputs(model.understand(text, ctx, m)) for m in ("dcg", "hdcg")}})
    for name in sorted(maps):
        out["maps"][name] = [[[list(b.steps), b.objective, list(b.constraints), p]
                              for b, p in model.understand(e.text, maps[name], "hdcg").behaviours]
                             for e in beh]
    return out


def differences(a, b, path=""):
    """Paths where two dumps differ, first ones first."""
    if type(a) is not type(b) or not isinstance(a, (dict, list)):
        return [] if type(a) is type(b) and a == b else [f"{path}: {a!r} != {b!r}"]
    if isinstance(a, dict):
        keys = sorted(set(a) | set(b))
        return [d for k in keys for d in differences(a.get(k), b.get(k), f"{path}.{k}")]
    if len(a) != len(b):
        return [f"{path}: {len(a)} != {len(b)} items"]
    return [d for i, (x, y) in enumerate(zip(a, b)) for d in differences(x, y, f"{path}[{i}]")]


def main():
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    group = ap.add_mutually_exclusive_group(required=True)
    group.add_argument("--out", help="write the outputs here")
    group.add_argument("--compare", help="compare the outputs with this earlier dump; exit 1 if any differ")
    args = ap.parse_args()
    now = dump(LanguageModel.load())
    if args.out:
        with open(args.out, "w") as f:
            json.dump(now, f, indent=0)
        print(f"wrote {args.out}: {len(now['sentences'])} sentences, {len(now['maps'])} maps")
        return
    with open(args.compare) as f:
        before = json.load(f)
    # the dump is compared as JSON would hold it (tuples become lists)
    diff = differences(before, json.loads(json.dumps(now)))
    for d in diff[:20]:
        print(d)
    print(f"{len(now['sentences'])} sentences, {len(now['maps'])} maps: "
          + ("identical" if not diff else f"{len(diff)} differences"))
    sys.exit(1 if diff else 0)


if __name__ == "__main__":
    main()
