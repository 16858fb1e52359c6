"""The operator's statements: prompt, note, confirm (docs/console.md)."""

from __future__ import annotations

from maneuver.model import sequence as m
from maneuver.plan.context import Context

MAX_TEXT = 200  # a line on the console and in the report


def _text(c: Context, node, what: str) -> None:
    if not node.text.strip():
        c.error(node.span, f"{what} needs a text for the operator", f'e.g. {what} "Connect the exhaust hose"')
    elif len(node.text) > MAX_TEXT:
        c.error(node.span, f"the text of a {what} is at most {MAX_TEXT} characters, this one has {len(node.text)}")


def prompt(c: Context, node: m.Prompt) -> None:
    _text(c, node, "prompt")
    c.timeout(node.timeout)
    if node.standstill:
        c.last_speed = m.Quantity(0.0, "speed", "0 km/h", node.span)  # the bench stops the rollers first


def note(c: Context, node: m.Note) -> None:
    _text(c, node, "note")


def confirm(c: Context, node: m.Confirm) -> None:
    _text(c, node, "confirm")
    c.timeout(node.timeout)
