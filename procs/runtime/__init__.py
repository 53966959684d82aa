"""Shared runtime of every process: the typed bus, the clock, the process base
class, the composed harness and the standalone entry point.

    bus.py         Bus: typed subscribe/publish over lcm.LCM, counting bad input
    clock.py       WallClock (standalone) and SimClock (composed)
    process.py     Process: handlers, clock-driven timers, status, clean stop
    composed.py    Composition: several processes in one Python process on an in-process queue (LocalLCM, memq://'s semantics)
    standalone.py  run one Process class as its own OS process (python -m procs.X)
"""
from .bus import Bus, BusStats
from .clock import Clock, SimClock, WallClock
from .process import Process, run_together
from .composed import Composition
from .standalone import add_lcm_url_argument, run_standalone

__all__ = ["Bus", "BusStats", "Clock", "SimClock", "WallClock", "Process",
           "Composition", "add_lcm_url_argument", "run_standalone", "run_together"]
