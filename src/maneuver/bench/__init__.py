"""Benches by name: a table of adapters imported lazily, plus entry points for third parties."""

from __future__ import annotations

import importlib
from importlib.metadata import entry_points

from maneuver.errors import PluginNotFound

#: adapter kind -> "module:factory"
BENCH_KINDS = {
    "virtual": "maneuver.bench.virtual:VirtualBench",
    "virtual_multi": "maneuver.bench.virtual4:VirtualMultiRollerBench",
    "can": "maneuver.bench.can_bench:CanBench",
}


def bench_factory(kind: str):
    target = BENCH_KINDS.get(kind)
    if target is None:
        for ep in entry_points(group="maneuver.benches"):
            if ep.name == kind:
                return ep.load()
        known = sorted(set(BENCH_KINDS) | {ep.name for ep in entry_points(group="maneuver.benches")})
        raise PluginNotFound(f"unknown bench kind '{kind}'; known kinds: {', '.join(known)}")
    module, _, attr = target.partition(":")
    return getattr(importlib.import_module(module), attr)
