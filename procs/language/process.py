"""The language process: NL_COMMAND and SEMANTIC_MAP in; LANGUAGE_ANNOTATIONS,
BEHAVIORS and NL_RESPONSE out (docs/protocol.md).

Per command: one LANGUAGE_ANNOTATIONS (the annotation distribution, for the
mapper), one BEHAVIORS on the current map, one NL_RESPONSE. Each
SEMANTIC_MAP re-grounds the current command's parse (no re-parse) and
publishes BEHAVIORS again when the behaviour distribution changed; maps are
re-grounded at most once per min_interval_s.
"""
import logging

from chairlcm import annotation_set_t, annotation_t, behavior_set_t, behavior_t, nl_response_t

from .. import channels
from ..runtime import Process, run_standalone
from .behaviors import context_from_semantic_map
from .geometry import MapContext
from .model import MODEL_DIR, LanguageModel
from .response import respond

log = logging.getLogger("chair.language")
MAX_TEXT = 100_000      # characters kept of a command; the model refuses long ones anyway


def _changed(old, new, tolerance: float) -> bool:
    if old is None or [b for b, _ in old] != [b for b, _ in new]:
        return True
    return any(abs(p - q) > tolerance for (_, p), (_, q) in zip(old, new))


class LanguageProcess(Process):
    """Grounds directions: annotations for the mapper, behaviours for the planner."""
    name = "language"

    def __init__(self, bus, clock, model: LanguageModel | None = None, model_dir=MODEL_DIR,
                 method: str = "hdcg", k: int = 5, min_interval_s: float = 1.0,
                 tolerance: float = 0.05, name: str | None = None):
        super().__init__(bus, clock, name)
        self.model = model or LanguageModel.load(model_dir)
        self.method, self.k = method, k
        self.min_interval_us = int(min_interval_s * 1e6)
        self.tolerance = tolerance
        self._ctx = MapContext()
        self._map = None             # the latest SEMANTIC_MAP, until ctx is made from it
        self.command = None          # (nl_command_t, Understanding)
        self.published = None        # last behaviour distribution sent
        self.last_ground_us = -10 ** 18
        self.grounded_on = None      # the map context of the last re-grounding
        self.map_dirty = False
        self.commands = 0
        self.subscribe(channels.NL_COMMAND, self.on_command)
        self.subscribe(channels.SEMANTIC_MAP, self.on_map, readonly=True)
        self.every(0.1, self.flush)

    @classmethod
    def add_arguments(cls, parser):
        parser.add_argument("--model-dir", default=str(MODEL_DIR), help="trained model (default: the committed one)")
        parser.add_argument("--method", choices=("dcg", "hdcg"), default="hdcg", help="grounding model")
        parser.add_argument("--top-k", type=int, default=5, help="annotation sets and behaviours to publish")
        parser.add_argument("--min-interval", type=float, default=1.0, metavar="S",
                            help="least time between BEHAVIORS updates caused by map changes")

    @classmethod
    def from_args(cls, bus, clock, args):
        return cls(bus, clock, model_dir=args.model_dir, method=args.method, k=args.top_k,
                   min_interval_s=args.min_interval, name=args.name)

    # ------------------------------------------------------------ handlers
    def on_command(self, channel, msg):
        self.commands += 1
        text = (msg.text or "")[:MAX_TEXT]
        try:
            u = self.model.understand(text, self.ctx, self.method, self.k)
        except Exception as exc:   # never let one sentence stop the process
            self.bus.stats.handler_errors += 1
            self.bus.report_error(channel, f"command {msg.id!r}: {exc!r}")
            self._say(msg.id, nl_response_t.STATUS_NOT_UNDERSTOOD, "sorry, I could not process that direction")
            return
        self.command = (msg, u)
        ann = annotation_set_t()
        ann.utime, ann.command_id = msg.utime, msg.id
        for syms, p in u.annotations:
            a = annotation_t()
            a.p, a.symbols = float(p), list(syms)
            a.nsymbols = len(a.symbols)
            ann.sets.append(a)
        ann.n = len(ann.sets)
        self.publish(channels.LANGUAGE_ANNOTATIONS, ann)
        self.published = None
        self.map_dirty = False
        self.grounded_on = None
        self._publish_behaviours(u.behaviours)
        status, text = respond(u, self.ctx)
        self._say(msg.id, status, text)

    @property
    def ctx(self) -> MapContext:
        """The latest map's context, made when first read: maps come at 2 Hz,
        re-groundings at most once per min_interval."""
        if self._map is not None:
            self._ctx, self._map = context_from_semantic_map(self._map), None
        return self._ctx

    def on_map(self, channel, msg):
        self._map = msg
        self.map_dirty = True
        self.flush()

    def flush(self):
        """Re-ground the current command on the latest map, at most once per
        min_interval (the mapper sends maps faster than behaviours change),
        and publish BEHAVIORS if the distribution changed."""
        now = self.clock.now_us()
        if not self.map_dirty or now - self.last_ground_us < self.min_interval_us:
            return
        self.map_dirty = False
        if self.command is None or self.command[1].parse is None:
            return
        self.last_ground_us = now
        if self.ctx == self.grounded_on:
            # the same behaviours as last time, which were published then if they had changed
            return
        self.grounded_on = self.ctx
        new, _ = self.model.behaviours(self.command[1].parse.tree, self.ctx, self.method, self.k)
        if _changed(self.published, new, self.tolerance):
            self.command[1].behaviours = new
            self._publish_behaviours(new)

    # ------------------------------------------------------------ output
    def _publish_behaviours(self, dist):
        cmd = self.command[0]
        out = behavior_set_t()
        out.utime, out.command_id, out.text = self.clock.now_us(), cmd.id, cmd.text[:MAX_TEXT]
        for b, p in dist:
            m = behavior_t()
            m.p, m.steps, m.objective, m.constraints = float(p), list(b.steps), b.objective, list(b.constraints)
            m.nsteps, m.nconstraints = len(m.steps), len(m.constraints)
            out.behaviors.append(m)
        out.n = len(out.behaviors)
        self.publish(channels.BEHAVIORS, out)
        self.published = list(dist)

    def _say(self, command_id, status, text):
        r = nl_response_t()
        r.utime, r.command_id, r.status, r.text = self.clock.now_us(), command_id, status, text
        self.publish(channels.NL_RESPONSE, r)


def main(argv=None) -> int:
    return run_standalone(LanguageProcess, argv, prog="python -m procs.language")
