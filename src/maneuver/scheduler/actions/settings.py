"""`set ...` and `when CONDITION then set ...`: a setting applied at once, or the first time a condition
holds in the rest of the step (maneuver/settings: each setting's effect)."""

from __future__ import annotations

from maneuver.model import sequence as m
from maneuver.scheduler.actions.base import Action
from maneuver.scheduler.conditions import compile_condition, describe


class SetEnv(Action):
    """Change the environment or a vehicle parameter at once (zero time)."""

    def __init__(self, node: m.SetEnv, label: str):
        self.node, self.label = node, label

    def start(self, ctx) -> None:
        ctx.apply_setting(self.node.setting)


class WhenSet(Action):
    """Watch a condition for the rest of the step; the first time it holds, apply the setting."""

    def __init__(self, node: m.WhenSet, label: str):
        self.node, self.label = node, label

    def start(self, ctx) -> None:
        ctx.watch(compile_condition(self.node.condition, ctx.sig), self.node.setting, describe(self.node.condition))
