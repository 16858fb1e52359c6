"""Judges by check kind: each turns a step's measurements (maneuver.record) into verdicts with
expected, actual, unit and time.

The table maps a kind to the module and function that judges it, imported when first used, the way
python-can maps interface names to classes; a third party adds a kind with an entry point in the
group `maneuver.criteria` (name -> a `judge(step, measured, ctx) -> Judgement`). The order of the
table is the order in which a step's criteria are reported. A new kind of check is one module with a
`judge` and one entry here (docs/architecture.md).
"""

from __future__ import annotations

import dataclasses
import importlib
from functools import lru_cache
from importlib.metadata import entry_points

from maneuver.criteria.base import JudgeContext, Judgement

JUDGES: dict[str, str] = {
    "signal": "maneuver.criteria.signal:judge",  # check SIGNAL ... during/at ...
    "coastdown": "maneuver.criteria.coastdown:judge",  # band_time, f0/f1/f2, correct to reference
    "trace": "maneuver.criteria.trace:judge",  # trace windows, J2951 ratings
    "shift": "maneuver.criteria.shift:judge",  # shift_time, peak_jerk
    "prediction": "maneuver.criteria.prediction:judge",  # check prediction
}


@lru_cache(maxsize=None)
def _load(target: str):
    module, _, attr = target.partition(":")
    return getattr(importlib.import_module(module), attr)


@lru_cache(maxsize=None)
def judges() -> tuple:
    """The judges in their order: the shipped ones, then any from entry points. Looked up once a
    process (reading the installed packages' entry points costs milliseconds: a batch's worker judges
    thousands of steps)."""
    found = [_load(target) for target in JUDGES.values()]
    found += [ep.load() for ep in entry_points(group="maneuver.criteria") if ep.name not in JUDGES]
    return tuple(found)


def judge_step(step, measured, ctx: JudgeContext) -> list[Judgement]:
    """Every judge's verdicts on a step, in the table's order, each check with a name of its own."""
    found = [judge(step, measured, ctx) for judge in judges()]
    seen: dict[str, int] = {}
    for j in found:
        j.criteria = [_own_name(c, seen) for c in j.criteria]
    return found


def _own_name(c, seen: dict[str, int]):
    """The judges name a check per coastdown and per cycle; a check written twice in a step (or a
    third party's judge) still gets a name of its own, so that CI tools (junit.xml) and the results
    database never merge two checks into one: the second `NAME` is `NAME #2`."""
    n = seen[c.name] = seen.get(c.name, 0) + 1
    return c if n == 1 else dataclasses.replace(c, name=f"{c.name} #{n}")


__all__ = ["JUDGES", "JudgeContext", "Judgement", "judge_step", "judges"]
