"""Build and load the simulator's C inner loops (sim/*.c) with the system C
compiler, once per source version: the shared library is cached under
sim.scene.cache_dir() by its sources' hash, so editing a .c rebuilds it
and concurrent processes share one build (each writes its own temporary
file and renames it into place).

Why C: a LIDAR scan is a few dozen numpy calls whatever its size, 150-230 us
here, most of it per-call overhead; at the chair's two 1081-beam scanners at
40 Hz that alone was more than the whole CPU budget of `fast` at 30x
real time (benchmarks/sim_rtf.py). The loops in C take 10-30 us a scan.
"""
from __future__ import annotations

import ctypes
import hashlib
import os
import shutil
import subprocess
from pathlib import Path

from .scene import cache_dir

CFLAGS = ("-O2", "-shared", "-fPIC", "-std=c99", "-D_DEFAULT_SOURCE")


class NativeBuildError(RuntimeError):
    pass


def load_library(*sources: Path) -> ctypes.CDLL:
    """The shared library compiled from the C sources (named after the
    first), building it if needed."""
    sources = [Path(s) for s in sources]
    digest = hashlib.sha256(b"".join(s.read_bytes() for s in sources) + " ".join(CFLAGS).encode()).hexdigest()[:16]
    lib = cache_dir() / f"{sources[0].stem}-{digest}.so"
    if not lib.exists():
        names = ", ".join(str(s) for s in sources)
        compiler = os.environ.get("CC") or shutil.which("cc") or shutil.which("gcc")
        if compiler is None:
            raise NativeBuildError(f"{names}: no C compiler to build them (install gcc; deploy/setup.sh does)")
        lib.parent.mkdir(parents=True, exist_ok=True)
        tmp = lib.with_suffix(f".{os.getpid()}.tmp")
        done = subprocess.run([compiler, *CFLAGS, "-o", str(tmp), *map(str, sources), "-lm"],
                              capture_output=True, text=True)
        if done.returncode != 0:
            tmp.unlink(missing_ok=True)
            raise NativeBuildError(f"{names}: {compiler} failed:\n{done.stderr.strip()}")
        os.replace(tmp, lib)
    return ctypes.CDLL(str(lib))
