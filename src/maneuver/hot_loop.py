"""The modules of the per-step path that setup.py compiles with Cython, and whether they are.

Each is written in Cython's pure-Python mode: the .py file is the one source, the .pxd file beside
it gives the C types. Compiled, a driven run at a 1 ms physics step goes about four times faster;
interpreted (no C compiler at install), the same code gives the same bytes (docs/performance.md).
This file imports nothing of maneuver: setup.py reads the list from it before anything is built.
"""

from __future__ import annotations

import importlib
import importlib.machinery
import importlib.util
import re
from pathlib import Path

MODULES = (
    "maneuver.sim.powertrain",
    "maneuver.sim.car",
    "maneuver.sim.friction",
    "maneuver.sim.wheels",
    "maneuver.sim.environment",
    "maneuver.sim.physical_load",
    "maneuver.sim.energy",
    "maneuver.bench.virtual",
    "maneuver.bench.virtual4",
    "maneuver.bench.load_cell",
    "maneuver.bench.can_codec",
    "maneuver.control.road_sim",
    "maneuver.control.road4",
    "maneuver.driver.actuators",
    "maneuver.driver.robot",
    "maneuver.record.signals",
    "maneuver.record.reading",
    "maneuver.record.windows",
    "maneuver.record.decimals",
    "maneuver.scheduler.modes",
    "maneuver.scheduler.actions.trace_grid",
    "maneuver.scheduler.tick",
)

# a source edited this long after its binary was built is newer than it (a wheel's files are written
# within the same moment; an edit in a checkout comes later)
_STALE_AFTER_S = 2.0


def is_compiled(name: str) -> bool:
    """Whether the module that imports under this name is the compiled one."""
    return _is_extension(importlib.import_module(name).__file__)


def stale() -> list[str]:
    """Source files (.py, .pxd) changed after a module was compiled: the old binary still runs until
    `pip install -e .` builds it again. A module's own .py and .pxd count, and the .pxd of every
    module of the set it cimports, directly or through another (it is built from those too)."""
    out: list[str] = []
    for name in MODULES:
        spec = importlib.util.find_spec(name)
        if spec is None or spec.origin is None or not _is_extension(spec.origin):
            continue
        binary = Path(spec.origin)
        built = binary.stat().st_mtime
        for src in [binary.with_name(binary.name.split(".")[0] + ".py"), *_pxds(name)]:
            if str(src) not in out and src.exists() and src.stat().st_mtime > built + _STALE_AFTER_S:
                out.append(str(src))
    return out


def _pxds(name: str) -> list[Path]:
    """The .pxd of `name` and of each module of the set its .pxd cimports, transitively."""
    seen, todo, out = {name}, [name], []
    while todo:
        spec = importlib.util.find_spec(todo.pop())
        if spec is None or spec.origin is None:
            continue
        origin = Path(spec.origin)
        pxd = origin.with_name(origin.name.split(".")[0] + ".pxd")
        if not pxd.exists():
            continue
        out.append(pxd)
        for dep in _CIMPORT.findall(pxd.read_text(encoding="utf-8")):
            if dep in MODULES and dep not in seen:
                seen.add(dep)
                todo.append(dep)
    return out


_CIMPORT = re.compile(r"^\s*from\s+(\w+(?:\.\w+)+)\s+cimport\b", re.M)


def _is_extension(path: str) -> bool:
    return any(path.endswith(s) for s in importlib.machinery.EXTENSION_SUFFIXES)
