"""`set SETTING` and `when CONDITION then set SETTING`: each setting checks itself (maneuver/settings/)."""

from __future__ import annotations

from maneuver.model import sequence as m
from maneuver.plan.context import Context


def set_env(c: Context, node: m.SetEnv) -> None:
    node.setting.check(c)


def when_set(c: Context, node: m.WhenSet) -> None:
    c.condition(node.condition)
    node.setting.check(c)
