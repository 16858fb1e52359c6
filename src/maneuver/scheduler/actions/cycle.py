"""A drive cycle: the robot follows a speed trace while the bench simulates the road; the driven and
target speeds are kept on the trace's exact 10 Hz grid for the trace checks."""

from __future__ import annotations

from pathlib import Path

from maneuver import cycles
from maneuver.driver.robot import reference_from_trace
from maneuver.model import sequence as m
from maneuver.record.measurements import TraceRecord
from maneuver.scheduler.actions.base import REF_STEP_S, Action, Status
from maneuver.scheduler.actions.trace_grid import TraceGrid


class DriveCycle(Action):
    """The robot drives a speed trace; the driven and target speeds are kept at 10 Hz."""

    repeatable = True

    def __init__(self, node: m.DriveCycle, label: str, base: Path):
        self.node, self.label = node, label
        trace = load_trace(node, base)
        self.trace = trace
        self.duration = trace.duration_s
        self.timeout_s = node.timeout.value if node.timeout else self.duration + 60.0
        self.ref = reference_from_trace(trace.time_s, trace.speed_mps, trace.gear, REF_STEP_S)

    def start(self, ctx) -> None:
        self.record = TraceRecord(self.label, self.trace.name, ctx.sig.t_s, segments=self.segments())
        self.start_speed_mps = ctx.sig.speed_mps
        self._grid = TraceGrid(self.record, self.ref, ctx.sig, self.duration)
        # each control step's update is the grid's own (trace_grid.py, compiled): no Python frame a
        # step (the interpreter takes `update` after `start`)
        self.update = self._grid.update
        ctx.drive(self.ref)

    def update(self, ctx) -> Status:
        """Sample the driven speed on the trace's exact 10 Hz grid (trace_grid.py); done when the
        trace's time has run out."""
        return self._grid.update(ctx)

    def segments(self) -> list[tuple[str, float, float]]:
        """The parts J2951 is also reported for: each repetition, or each phase of a whole cycle."""
        node = self.node
        if node.repeat > 1:
            one = self.duration / node.repeat
            return [(f"repetition {i + 1}", i * one, (i + 1) * one) for i in range(node.repeat)]
        if node.phase is None and not node.is_file:
            return [(name, a, b) for name, (a, b) in cycles.phases_of(node.cycle).items()]
        return []

    def resume(self, ctx, held_s: float) -> bool:
        """The trace goes on where it was held (the robot's reference is shifted by the runner)."""
        self._grid.t0 += held_s
        return True

    def end(self, ctx, status: Status) -> None:
        if status is Status.REPEAT:  # the operator discards it: it is run again
            return
        self.record.complete = status is Status.SUCCEEDED
        ctx.trace_done(self.record)


def load_trace(node: m.DriveCycle, base: Path):
    trace = cycles.load(base / node.cycle) if node.is_file else cycles.shipped(node.cycle)
    if node.phase is not None:
        start, end = cycles.phases_of(node.cycle)[node.phase]
        trace = trace.phase(start, end, f"{trace.name} {node.phase}")
    return trace.repeated(node.repeat)
