"""The operator's statements: a note into the event log, and a prompt or a confirm that waits for
the operator's answer while the bench holds a safe state (docs/console.md)."""

from __future__ import annotations

from maneuver.errors import RunAborted
from maneuver.model import sequence as m
from maneuver.scheduler.actions.base import SPEED_REACHED_MPS, Action, Status


class Note(Action):
    def __init__(self, node: m.Note, label: str):
        self.node, self.label = node, label

    def start(self, ctx) -> None:
        ctx.note(self.node.text)


class Ask(Action):
    """`prompt` (the operator confirms) and `confirm` (yes or no): the question waits, the bench
    holding the speed it has (or, `at standstill`, the rollers at rest). Without an operator (a
    batch) the answer is the matrix's, or the statement fails saying so: it never waits."""

    waits_for_answer = True  # the console takes an answer while this runs

    def __init__(self, node: m.Prompt | m.Confirm, label: str):
        self.node, self.label = node, label
        self.kind = "prompt" if isinstance(node, m.Prompt) else "confirm"
        self.standstill = getattr(node, "standstill", False)
        self.answer: str | None = None

    def start(self, ctx) -> None:
        node = self.node
        self.timeout_s = node.timeout.value if node.timeout else ctx.operator_wait_limit_s
        self.answer = None
        present = ctx.operator_present()
        if not present:
            self.answer = ctx.preset_answer(node.text)
            if self.answer is None:
                self.failure = (f'no operator to answer "{node.text}" (a run without a console); '
                                "give the answer in the matrix's answers")
                return
        ctx.hold_safe(self.standstill)
        if present:
            ctx.ask(f"{self.kind}: {node.text}")

    def update(self, ctx) -> Status:
        if self.failure:
            return Status.FAILED
        if self.standstill and ctx.sig.speed_mps > SPEED_REACHED_MPS:
            return Status.RUNNING  # the question stands once the rollers are at rest
        if self.answer is None:
            self.answer = ctx.take_answer()
            if self.answer is None:
                return Status.RUNNING
        if self.answer == "yes":
            return Status.SUCCEEDED
        if self.kind == "confirm" and self.node.otherwise == "stop":
            raise RunAborted(f'the operator answered no to "{self.node.text}"', ctx.sig.t_s, "stop")
        self.failure = f'the operator answered no to "{self.node.text}"'
        return Status.FAILED

    def end(self, ctx, status: Status) -> None:
        ctx.ask(None)

    def timeout_message(self) -> str:
        return f"no answer within {self.timeout_s:g} s"
