"""A drive cycle's work every control step (actions/cycle.py), compiled with trace_grid.pxd's C types:
the driven speed sampled on the trace's exact 10 Hz grid, interpolating between control steps (only
when a grid point is due: the other steps compare), and whether the trace's time has run out.
Interpreted, the same code gives the same numbers (hot_loop.py).
"""

from __future__ import annotations

from maneuver.scheduler.actions.base import REF_STEP_S, Status

_RUNNING, _SUCCEEDED = Status.RUNNING, Status.SUCCEEDED
_STEP = REF_STEP_S  # a C double when compiled


class TraceGrid:
    def __init__(self, record, ref, sig, duration_s: float):
        """`record` (record/measurements.py TraceRecord) gets the grid's points; `ref` (driver/robot.py
        Reference) is the target; `sig` the live signals, the trace starting at their time now."""
        self.record, self.ref, self.sig = record, ref, sig
        self.t0 = sig.t_s  # the trace's start in the run's time (moved on by an operator's hold)
        self.next = 0  # index of the next 10 Hz grid point, and its time
        self.t_next = 0.0
        self.t_prev, self.v_prev = 0.0, sig.speed_mps  # the step before
        self.t_end = duration_s - 1e-9

    def update(self, ctx) -> Status:
        """(the action's update, every control step; `ctx` is not needed) -> running, or succeeded
        once the trace's time has run out."""
        sig = self.sig
        tr = sig.t_s - self.t0
        if self.t_next <= tr + 1e-9:
            self._sample(tr)
        self.t_prev, self.v_prev = tr, sig.speed_mps
        return _SUCCEEDED if tr >= self.t_end else _RUNNING

    def _sample(self, tr: float) -> None:
        sig = self.sig
        t_prev, v_prev = self.t_prev, self.v_prev
        rec = self.record
        while self.next * _STEP <= tr + 1e-9:
            tg = self.next * _STEP
            f = (tg - t_prev) / (tr - t_prev) if tr > t_prev else 1.0
            rec.t.append(tg)
            rec.target.append(self.ref.at(tg))
            rec.driven.append(v_prev + f * (sig.speed_mps - v_prev))
            rec.full_pedal.append(sig.pedal >= 0.99)
            self.next += 1
        self.t_next = self.next * _STEP
