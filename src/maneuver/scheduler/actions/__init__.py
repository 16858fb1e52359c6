"""Every statement's action, made from its model node by a table keyed by the node's type.

A new statement is a model node, a rule in the checker (maneuver/plan) and an action class here
with one table entry (docs/architecture.md).
"""

from __future__ import annotations

from pathlib import Path

from maneuver.model import sequence as m
from maneuver.scheduler.actions import motion, operator, procedures, settings
from maneuver.scheduler.actions.base import Action, Status, statement_text
from maneuver.scheduler.actions.coastdown import Coastdown
from maneuver.scheduler.actions.cycle import DriveCycle
from maneuver.scheduler.actions.motion import ReturnTo
from maneuver.scheduler.actions.shift import ShiftManoeuvre


class Numbering:
    """The step's coastdowns and shift manoeuvres are numbered in the order they start."""

    def __init__(self) -> None:
        self.coastdowns = 0
        self.shifts = 0

    def next_coastdown(self) -> int:
        self.coastdowns += 1
        return self.coastdowns

    def next_shift(self) -> int:
        self.shifts += 1
        return self.shifts


# node type -> (node, its text, the step's numbering, the sequence's folder) -> its action
BUILDERS = {
    m.Accelerate: lambda node, label, n, base: motion.Accelerate(node, label),
    m.Hold: lambda node, label, n, base: motion.Hold(node, label),
    m.Wait: lambda node, label, n, base: motion.Wait(node, label),
    m.Coast: lambda node, label, n, base: motion.Coast(node, label),
    m.DecelerateWith: lambda node, label, n, base: motion.DecelerateWith(node, label),
    m.ShiftNeutral: lambda node, label, n, base: motion.Shift(0, label),
    m.ShiftAuto: lambda node, label, n, base: motion.Shift(None, label),  # the robot's or the TCU's choice
    m.ShiftGear: lambda node, label, n, base: motion.Shift(node.gear, label),
    m.SetEnv: lambda node, label, n, base: settings.SetEnv(node, label),
    m.WhenSet: lambda node, label, n, base: settings.WhenSet(node, label),
    m.DriveCycle: lambda node, label, n, base: DriveCycle(node, label, base),
    m.ShiftManoeuvre: lambda node, label, n, base: ShiftManoeuvre(node, label, n.next_shift()),
    m.Coastdown: lambda node, label, n, base: Coastdown(node, label, n.next_coastdown()),
    m.CalibrateCoastdown: lambda node, label, n, base: procedures.CalibrateCoastdown(node, label),
    m.CalibrateSpeeds: lambda node, label, n, base: procedures.CalibrateSpeeds(node, label),
    m.SetDyno: lambda node, label, n, base: procedures.SetDyno(node, label),
    m.AdjustDyno: lambda node, label, n, base: procedures.AdjustDyno(node, label),
    m.ChangeCar: lambda node, label, n, base: procedures.ChangeCar(node, label),
    m.Note: lambda node, label, n, base: operator.Note(node, label),
    m.Prompt: lambda node, label, n, base: operator.Ask(node, label),
    m.Confirm: lambda node, label, n, base: operator.Ask(node, label),
}


def build(node, source: str, numbering: Numbering, base: Path) -> Action:
    """The action for a statement, labelled with its text as written (in a used file, if it comes
    from a procedure there)."""
    make = BUILDERS.get(type(node))
    if make is None:
        raise TypeError(f"no action for {type(node).__name__}")
    origin = node.span.origin
    if origin is not None and origin.path is not None:
        source = origin.source or ""
    return make(node, statement_text(source, node), numbering, base)


__all__ = ["Action", "BUILDERS", "Numbering", "ReturnTo", "Status", "build"]
