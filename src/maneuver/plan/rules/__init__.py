"""The checker's rules: one function per statement type, looked up in a table by the model node's
type. A rule reports what is wrong with its statement (Context.error) and updates what the walk
carries to the next statement (the speed reached, the gear, a coastdown seen).

To check a new statement: a rule `rule(c: Context, node) -> None` in the module of its kind, and
one entry in RULES (and in UNLOADED_OK if it makes sense on rollers without a car).
"""

from __future__ import annotations

from collections.abc import Callable

from maneuver.model import sequence as m
from maneuver.plan.context import Context
from maneuver.plan.rules import driver, motion, operator, procedures, setting
from maneuver.plan.rules.coastdown import coastdown

Rule = Callable[[Context, object], None]


def check_body(c: Context, body) -> None:
    """The statements of a step, a repeat or a repeat until, in order."""
    for node in body:
        if c.unloaded and type(node) not in UNLOADED_OK:
            c.error(node.span, "with unloaded rollers ('vehicle none') the bench can motor its rollers and "
                               "calibrate their losses, nothing else",
                    "name a vehicle to drive, coast or set the road load")
            continue
        RULES[type(node)](c, node)


def repeat(c: Context, node: m.Repeat) -> None:
    if node.count < 1:
        c.error(node.span, "repeat needs a count of at least 1")
    check_body(c, node.body)


def repeat_until(c: Context, node: m.RepeatUntil) -> None:
    c.condition(node.condition, figures=True)
    if not any(isinstance(n, m.Coastdown) for n in m.actions(node.body)):
        c.error(node.span, "a 'repeat until' judges coastdowns: its body needs a coastdown")
    if c.in_until:
        c.error(node.span, "a 'repeat until' cannot stand inside another one",
                "judge both conditions in one: repeat until A and B at most N")
    c.in_until = True
    check_body(c, node.body)
    c.in_until = False


RULES: dict[type, Rule] = {
    m.Repeat: repeat,
    m.RepeatUntil: repeat_until,
    m.Accelerate: motion.accelerate,
    m.Hold: motion.hold,
    m.Wait: motion.wait,
    m.Coast: motion.coast,
    m.ShiftNeutral: motion.shift_neutral,
    m.ShiftGear: motion.shift_gear,
    m.Coastdown: coastdown,
    m.ShiftAuto: driver.shift_auto,
    m.DecelerateWith: driver.decelerate_with,
    m.DriveCycle: driver.drive_cycle,
    m.ShiftManoeuvre: driver.shift_manoeuvre,
    m.SetEnv: setting.set_env,
    m.WhenSet: setting.when_set,
    m.CalibrateCoastdown: procedures.calibrate_coastdown,
    m.CalibrateSpeeds: procedures.calibrate_speeds,
    m.SetDyno: procedures.set_dyno,
    m.AdjustDyno: procedures.adjust_dyno,
    m.ChangeCar: procedures.change_car,
    m.Prompt: operator.prompt,
    m.Note: operator.note,
    m.Confirm: operator.confirm,
}

#: what the bench can do with unloaded rollers ('vehicle none')
UNLOADED_OK = frozenset({m.Accelerate, m.Hold, m.Wait, m.Repeat, m.CalibrateCoastdown, m.CalibrateSpeeds,
                         m.Prompt, m.Note, m.Confirm})
