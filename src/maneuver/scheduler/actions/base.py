"""What every statement's action is: a lifecycle of start, update -> status, and end (which always
runs), reading simulated time from the run's signals and never calling time.time().

Actions say what the bench should do through the narrow control interface of scheduler/context.py
(motor to a speed, simulate the road, drive a reference ...); the runner owns the loop.
"""

from __future__ import annotations

from enum import Enum

# Default timeouts, so every statement has one (docs/language.md, "Timeouts").
DEFAULT_MOTION_TIMEOUT_S = 1800.0
SPEED_REACHED_MPS = 0.2 / 3.6  # accelerate/hold count a speed as reached within 0.2 km/h
REF_STEP_S = 0.1  # the driver's references are sampled at 10 Hz


class Status(Enum):
    RUNNING = "running"
    SUCCEEDED = "succeeded"
    FAILED = "failed"
    MET = "met"  # a body ended early: its `repeat until` condition holds
    # the operator's (scheduler/console.py): the step skipped, the statement run again, the step failed
    SKIPPED = "skipped"
    REPEAT = "repeat"
    ABORTED = "aborted"


def statement_text(source: str, node) -> str:
    """The statement as written, comments dropped and continuation lines joined; in a procedure,
    with the values its call gives in place of the parameters' names."""
    lines = source.splitlines() if source else []
    origin = node.span.origin
    for line, col, length, text in sorted(origin.values if origin is not None else (), reverse=True):
        if 0 < line <= len(lines):
            row = lines[line - 1]
            lines[line - 1] = row[:col - 1] + text + row[col - 1 + length:]
    i = node.span.line - 1
    parts = []
    while 0 <= i < len(lines):
        part = lines[i].split("#")[0].strip()
        if part.endswith("\\"):
            parts.append(part[:-1].strip())
            i += 1
            continue
        parts.append(part)
        break
    return " ".join(p for p in parts if p)


class Action:
    label = "action"
    timeout_s = DEFAULT_MOTION_TIMEOUT_S
    failure = ""
    repeatable = False  # the operator may run it again (a coastdown, a drive cycle): from start_speed_mps
    start_speed_mps = 0.0

    def start(self, ctx) -> None:
        pass

    def update(self, ctx) -> Status:
        """An instant action: done, or failed if start() said why."""
        return Status.FAILED if self.failure else Status.SUCCEEDED

    def end(self, ctx, status: Status) -> None:
        pass

    def resume(self, ctx, held_s: float) -> bool:
        """After an operator's hold of `held_s`: go on where it was (True), or be run again (False)."""
        return True

    def timeout_message(self) -> str:
        return f"timeout after {self.timeout_s:g} s"
