"""`chair sim "TEXT"`: the main job in simulation, as real processes.

    chair sim "go to the kitchen that is down the hallway"
    chair sim "go to the kitchen" --world stata_lobby --fidelity fast --log logs/kitchen.lcmlog

Brings up the simulator and the whole stack under the process manager
(deploy/sim.pmd, a sheriff and a local deputy in this process: procman's
"lone ranger"), with lcm-logger recording the bus; publishes the direction
on NL_COMMAND as a person would (as `chair say` does); shows what the chair
understands, where it is and what it believes while it drives; ends when
the planner declares arrival or gives up, or at the limits; prints the
outcome (success, distance, time, end error) and writes the LCM log and a
PNG of the true floor plan with the driven path and the final map belief.
Every process is stopped at the end, also on Ctrl-C and on failure.

The world, method, fidelity, seed, start pose and buses reach the config
through the environment, which sim.pmd expands: CHAIR_WORLD, CHAIR_METHOD,
CHAIR_FIDELITY, CHAIR_OBSERVER_MODE, CHAIR_SEED, CHAIR_SIM_ARGS (--start),
CHAIR_CAN_GROUP and LCM_DEFAULT_URL. This harness is evaluation: it reads
the simulator's ground truth (SIM_GROUND_TRUTH), which no stack process may.
"""
import argparse
import os
import random
import re
import shutil
import signal
import sys
import time
import uuid
from dataclasses import replace
from pathlib import Path

import numpy as np

from .. import channels
from ..observer.process import MODE_OF_FIDELITY
from ..runtime import Bus, Process, WallClock, run_together
from .say import make_command

CONFIG = Path(__file__).resolve().parents[2] / "deploy" / "sim.pmd"
MAX_TRAVEL_FACTOR = 10.0          # FORMATS.md: a run past 10 x shortest_m of travel is ended
RESEND_S = 3.0                    # the command is re-sent until the stack acknowledges it
MAX_RESTARTS = 3                  # a command respawned this often has failed the run


def add_arguments(parser):
    parser.description = __doc__.split("\n\n")[0].split(": ", 1)[1]
    parser.epilog = "examples:\n" + __doc__.split("\n\n")[1] + "\n\n" + __doc__.split("\n\n")[2]
    parser.formatter_class = argparse.RawDescriptionHelpFormatter
    parser.add_argument("text", help='the direction, e.g. "go to the kitchen that is down the hallway"')
    parser.add_argument("--world", default="paper_office", help="world name or file (default paper_office)")
    parser.add_argument("--method", choices=("language", "known_map", "no_language"), default="language",
                        help="how the chair follows directions (DESIGN.md; default language)")
    parser.add_argument("--fidelity", choices=("full", "fast", "kinematic"), default="full",
                        help="simulator fidelity (default full: rendered cameras and the real AprilTag detector)")
    parser.add_argument("--goal", metavar="ID",
                        help="goal region (or landmark) for the outcome (default: a shipped direction with this text in "
                             "this world, else the outcome says which region the chair stopped in)")
    parser.add_argument("--start", type=float, nargs=3, metavar=("X", "Y", "YAW_DEG"),
                        help="start pose (default: that shipped direction's, else the world's)")
    parser.add_argument("--seed", type=int, default=0, help="simulator and filter seed (default 0)")
    parser.add_argument("--timeout", type=float, default=600.0, metavar="S",
                        help="give up this many seconds after the command (default 600, as FORMATS.md)")
    parser.add_argument("--startup-timeout", type=float, default=180.0, metavar="S",
                        help="give up if the stack is not up after this long (default 180)")
    parser.add_argument("--log", help="LCM log to write (default logs/sim-<date-time>.lcmlog)")
    parser.add_argument("--png", help="picture of the run (default: the log's name with .png)")
    parser.add_argument("--config", default=str(CONFIG), help="process-manager config (default deploy/sim.pmd)")
    parser.add_argument("--lcm-url", default=os.environ.get("LCM_DEFAULT_URL"),
                        help="LCM bus of the stack (default $LCM_DEFAULT_URL, else a private port on loopback)")
    parser.add_argument("--can-group", default=None,
                        help="IPv4 multicast group of the simulated CAN bus (default: a private one)")
    parser.add_argument("--quiet", action="store_true", help="no progress lines, only the outcome")


def private_lcm_url(rng: random.Random) -> str:
    return f"udpm://239.255.76.67:{rng.randrange(20000, 60000)}?ttl=0"


def private_can_group(rng: random.Random) -> str:
    return f"239.74.{rng.randrange(1, 255)}.{rng.randrange(1, 255)}"


def find_goal(world, text: str, goal: str | None):
    """The direction to measure the run by: --goal, else the first shipped
    direction of this world with this text, else None."""
    from procs.planner.directions import Direction

    from ..evaluation.catalog import load_catalog
    from ..evaluation.experiments import shipped_direction_files
    if goal:
        regions, landmarks = [r.id for r in world.regions], [l.id for l in world.landmarks]
        if goal not in regions + landmarks:
            raise ValueError(f"--goal {goal!r} is neither a region nor a landmark of {world.name} "
                             f"(regions {', '.join(regions)}; landmarks {', '.join(landmarks) or 'none'})")
        return Direction("sim", text, world.name, {"region" if goal in regions else "landmark": goal}, None)
    cat = load_catalog(shipped_direction_files())
    for d in cat.directions:
        if d.world == world.name and d.text == text.strip():
            return d
    return None


def belief_summary(smap) -> str:
    if smap is None or not smap.nparticles:
        return "no map yet"
    best = max(smap.particles, key=lambda p: p.weight)
    seen = sorted(r.region_type for r in best.regions if r.observed)
    hyp = sorted(r.region_type for r in best.regions if not r.observed)
    return (f"{smap.nparticles} particles, best (p={best.weight:.2f}): seen {', '.join(seen) or 'nothing'}"
            + (f"; hypothesised {', '.join(hyp)}" if hyp else ""))


class SimHarness(Process):
    """Waits for the stack, gives the command, follows the run on ground
    truth, and ends it (sheriff shutdown) on arrival, failure or the limits."""
    name = "chair-sim"

    def __init__(self, bus, clock, sheriff, deputy, text: str, world, direction, frame, timeout_s: float,
                 startup_timeout_s: float, needs: list, say=print, name: str | None = None):
        super().__init__(bus, clock, name=name)
        from procs.planner.rollout import end_error
        from sim.world import shortest_path_length
        self.sheriff, self.deputy, self.text, self.world = sheriff, deputy, text, world
        self.direction, self.frame, self.say = direction, frame, say
        self.end_error = end_error
        start = np.array([frame.x, frame.y])
        self.shortest = float(shortest_path_length(world, start, direction.goal, radius=direction.radius)) \
            if direction else None
        self.timeout_s, self.startup_timeout_s = timeout_s, startup_timeout_s
        self.needs = set(needs)              # channels that must be heard before the command
        self.heard: set = set()
        self.command_id = f"sim-{uuid.uuid4().hex[:8]}"
        self.t_start = clock.now()
        self.t_command = None
        self.t_end = None
        self.last_sent = -1e9
        self.acknowledged = False
        self.truth = []                      # (t, x, y, yaw) from the command on
        self.pose = None
        self.region = ""
        self.understood = ""
        self.smap = None
        self.planner_state = None
        self.outcome = None                  # set once: why the run ended
        self.last_line = ""
        for ch in self.needs | {channels.SIM_GROUND_TRUTH, channels.REGION_OBSERVATION, channels.NL_RESPONSE,
                                channels.SEMANTIC_MAP, channels.PLANNER_STATUS}:
            self.subscribe(ch, self.on_message)
        self.every(0.2, self.check, name="check")
        self.every(2.0, self.progress, name="progress", phase_s=1.0)

    def on_message(self, channel, msg):
        self.heard.add(channel)
        if channel == channels.SIM_GROUND_TRUTH:
            w, x, y, z = msg.orientation
            self.pose = (msg.pos[0], msg.pos[1], float(np.arctan2(2 * (w * z + x * y), 1 - 2 * (y * y + z * z))))
            if self.t_command is not None and self.outcome is None:
                self.truth.append((self.clock.now(), *self.pose))
        elif channel == channels.REGION_OBSERVATION:
            self.region = msg.region_type or "?"
        elif channel == channels.SEMANTIC_MAP:
            self.smap = msg
        elif channel == channels.NL_RESPONSE and msg.command_id == self.command_id:
            self.acknowledged = True
            from chairlcm import nl_response_t
            self.say(f"stack: {msg.text}")
            if msg.status == nl_response_t.STATUS_UNDERSTOOD:
                self.understood = msg.text
            elif msg.status == nl_response_t.STATUS_NOT_UNDERSTOOD:
                self.finish(f"failed: not understood ({msg.text})")
            else:
                self.finish("arrived" if msg.status == nl_response_t.STATUS_ARRIVED else f"failed: {msg.text}")
        elif channel == channels.PLANNER_STATUS and msg.command_id == self.command_id:
            from chairlcm import planner_status_t as ps
            self.acknowledged = True
            self.planner_state = msg.state
            if msg.state == ps.STATE_ARRIVED:
                self.finish("arrived")
            elif msg.state == ps.STATE_FAILED:
                self.finish("failed: the planner gave up")

    def travelled(self) -> float:
        if len(self.truth) < 2:
            return 0.0
        xy = np.array([t[1:3] for t in self.truth])
        return float(np.linalg.norm(np.diff(xy, axis=0), axis=1).sum())

    def finish(self, why: str) -> None:
        if self.outcome is None:
            self.outcome = why
            self.t_end = self.clock.now()
            self.say(f"run ends: {why}; stopping every process")
            self.sheriff.shutdown()

    def check(self):
        try:
            self._check()
        except Exception as exc:    # a harness fault must still stop the stack
            self.finish(f"failed: harness error {exc!r}")
            raise

    def _check(self):
        if self.outcome is not None:
            return
        now = self.clock.now()
        for n, m in self.deputy.cmds.items():
            if m.restarts >= MAX_RESTARTS:
                self.finish(f"failed: {n} exited {m.restarts + 1} times (exit code {m.exit_code}); "
                            f"its output: {self.deputy.log_dir / (n + '.log')}")
                return
        if self.t_command is None:
            ready = self.sheriff.script is not None and self.sheriff.script.done and self.needs <= self.heard
            if ready:
                self.t_command = now
                self.say(f"stack up after {now - self.t_start:.1f} s; direction: {self.text!r}")
            elif now - self.t_start > self.startup_timeout_s:
                missing = ", ".join(sorted(self.needs - self.heard)) or "the start script"
                self.finish(f"failed: the stack did not come up in {self.startup_timeout_s:.0f} s "
                            f"(still waiting for {missing})")
                return
            else:
                return
        if not self.acknowledged and now - self.last_sent >= RESEND_S:
            self.last_sent = now
            self.publish(channels.NL_COMMAND, make_command(self.text, self.command_id, self.clock.now_us(), "sim"))
        if now - self.t_command > self.timeout_s:
            self.finish(f"limit: still going after {self.timeout_s:.0f} s")
        elif self.shortest is not None and self.travelled() > MAX_TRAVEL_FACTOR * max(self.shortest, 1.0):
            self.finish(f"limit: travelled more than {MAX_TRAVEL_FACTOR:g} x the shortest path")

    def progress(self):
        if self.t_command is None or self.outcome is not None or self.pose is None:
            return
        to_go = ""
        if self.direction is not None:
            to_go = f", {self.end_error(self.world, self.direction, self.pose[:2]):.1f} m from the goal"
        line = (f"[{self.clock.now() - self.t_command:6.1f} s] in {self.region or '?'}; "
                f"{self.travelled():.1f} m driven{to_go}; map: {belief_summary(self.smap)}")
        if line != self.last_line:
            self.last_line = line
            self.say(line)

    def result(self) -> dict:
        from ..tools.results import spl
        end = self.truth[-1][1:] if self.truth else self.pose or (self.frame.x, self.frame.y, self.frame.yaw)
        inside = self.world.region_at(end[0], end[1])
        elapsed = ((self.t_end or self.clock.now()) - self.t_command) if self.t_command else 0.0
        r = {"outcome": self.outcome or "interrupted", "stopped": self.outcome == "arrived",
             "distance_m": self.travelled(), "time_s": elapsed, "stop_pose": [end[0], end[1], np.degrees(end[2])],
             "stopped_in": f"{inside.id} ({inside.type})" if inside else "outside every region",
             "understood": self.understood}
        if self.direction is not None:
            err = self.end_error(self.world, self.direction, end[:2])
            ok = err <= (0.0 if "region" in self.direction.goal else self.direction.radius)
            r.update(goal=next(iter(self.direction.goal.values())), end_error_m=err, shortest_m=self.shortest,
                     success=bool(r["stopped"] and ok))
            r["spl"] = spl(r["success"], self.shortest, r["distance_m"])
        return r


def config_without(config, group: str):
    """The config minus the commands of a group (its scripts then start nothing there).
    known_map in real processes: the true map comes from this harness (the
    planner's KnownMapSource), so the config's mapping group is not run."""
    drop = set(config.commands_of("group", group))
    return replace(config, commands={n: c for n, c in config.commands.items() if n not in drop})


def config_with_module(config, module: str, replacement: str):
    """The config with `python -m module` commands running `replacement`
    instead (no_language: the language process that publishes no annotations)."""
    swapped = {n: replace(c, exec=c.exec.replace(f"-m {module}", f"-m {replacement}", 1))
               if re.search(rf"-m {re.escape(module)}(\s|$)", c.exec) else c for n, c in config.commands.items()}
    if swapped == config.commands:
        raise ValueError(f"{config.path}: no command runs `-m {module}`")
    return replace(config, commands=swapped)


def print_outcome(r: dict, say=print) -> None:
    say(f"outcome: {r['outcome']}" + (f" (understood: {r['understood']})" if r["understood"] else ""))
    if "success" in r:
        say(f"  success {r['success']}  goal {r['goal']}  end error {r['end_error_m']:.2f} m  "
            f"shortest path {r['shortest_m']:.2f} m  SPL {r['spl']:.2f}")
    say(f"  distance {r['distance_m']:.2f} m  time {r['time_s']:.1f} s  stopped in {r['stopped_in']} "
        f"at ({r['stop_pose'][0]:.2f}, {r['stop_pose'][1]:.2f}, {r['stop_pose'][2]:.0f} deg)")


def run(args) -> int:
    from procs.planner.truemap import Frame
    from procs.procman.config import ConfigError, load
    from procs.procman.environment import command_env, run_folder
    from procs.procman.lone_ranger import build
    from sim.world import WorldError, load_world

    def say(line):
        if not args.quiet or line.startswith(("outcome", "  ", "run ends", "chair sim")):
            print(f"{time.strftime('%H:%M:%S')} {line}", flush=True)

    try:
        world = load_world(args.world)
        direction = find_goal(world, args.text, args.goal)
    except (WorldError, OSError, ValueError) as exc:
        print(f"chair sim: {exc}", file=sys.stderr)
        return 2
    if args.start:
        start = np.array([args.start[0], args.start[1], np.radians(args.start[2])])
    elif direction is not None:
        start = direction.start_pose(world)
    else:
        start = np.asarray(world.start, float)
    if direction is not None and args.start:
        direction = replace(direction, start=np.asarray(args.start, float))
    rng = random.Random()
    stamp = time.strftime("%Y-%m-%d-%H-%M-%S")
    log_path = Path(args.log or f"logs/sim-{stamp}.lcmlog")
    png_path = Path(args.png or log_path.with_suffix(".png"))
    run_dir = run_folder("logs")
    env = command_env(args.lcm_url or private_lcm_url(rng), run_dir)
    env.update(CHAIR_WORLD=str(world.path), CHAIR_METHOD=args.method, CHAIR_FIDELITY=args.fidelity,
               CHAIR_OBSERVER_MODE=MODE_OF_FIDELITY[args.fidelity], CHAIR_SEED=str(args.seed),
               CHAIR_SIM_ARGS=f"--start {start[0]:.3f} {start[1]:.3f} {np.degrees(start[2]):.2f}",
               CHAIR_CAN_GROUP=args.can_group or private_can_group(rng))
    try:
        config = load(args.config, env)
    except ConfigError as exc:
        print(f"chair sim: {exc}", file=sys.stderr)
        return 2
    if args.method == "known_map":
        config = config_without(config, "mapping")
    elif args.method == "no_language":
        try:
            config = config_with_module(config, "procs.language", "procs.evaluation.language_without_annotations")
        except ValueError as exc:
            print(f"chair sim: {exc}", file=sys.stderr)
            return 2
    deputy, sheriff = build(config, "sim", env, run_dir, report=say)
    frame = Frame.of(start)
    lc = deputy.bus.lc
    procs = [deputy, sheriff]
    needs = [channels.SIM_GROUND_TRUTH, channels.POSE, channels.SEMANTIC_MAP,
             channels.status_channel("language"), channels.status_channel("planner")]
    if args.method == "known_map":
        from procs.planner.rollout import KnownMapSource
        procs.append(KnownMapSource(Bus(lc=lc), WallClock(), world, frame))
    harness = SimHarness(Bus(lc=lc), WallClock(), sheriff, deputy, args.text, world, direction, frame,
                         args.timeout, args.startup_timeout, needs, say=say)
    procs.append(harness)
    say(f"chair sim: {world.name}, method {args.method}, fidelity {args.fidelity}, bus {env['LCM_DEFAULT_URL']}, "
        f"CAN group {env['CHAIR_CAN_GROUP']}, process output in {run_dir}")
    sheriff.run_script("record" if "record" in config.scripts else "default")

    def on_signal(signum, frame_):
        if sheriff.shutting_down:
            say("stopping now")
            sheriff.stop()
        else:
            say("interrupted: stopping every process (Ctrl-C again: at once)")
            harness.finish(f"interrupted by {signal.Signals(signum).name}")

    previous = {s: signal.signal(s, on_signal) for s in (signal.SIGINT, signal.SIGTERM)}
    try:
        run_together(procs, install_signal_handlers=False)
    finally:
        for s, h in previous.items():
            signal.signal(s, h)
    left = [n for n, m in deputy.cmds.items() if m.state != "stopped"]
    say("every process stopped" if not left else f"still running: {', '.join(left)}")
    result = harness.result()
    recorded = sorted(run_dir.glob("bus.lcmlog*"))
    if recorded:
        log_path.parent.mkdir(parents=True, exist_ok=True)
        shutil.move(str(recorded[0]), log_path)
        say(f"  LCM log {log_path}")
    try:
        from ..evaluation.floorplan import draw_run
        png_path.parent.mkdir(parents=True, exist_ok=True)
        draw_run(world, [t[1:3] for t in harness.truth], harness.smap, frame, png_path,
                 title=f"{args.text!r} ({args.method}, {args.fidelity}): {result['outcome']}",
                 goal_region=result.get("goal") if direction is not None and "region" in direction.goal else None)
        say(f"  picture {png_path}")
    except Exception as exc:   # the outcome matters more than the picture
        say(f"  no picture: {exc!r}")
    print_outcome(result, say)
    if left:
        return 3
    return 0 if result.get("success", result["stopped"]) else 1
