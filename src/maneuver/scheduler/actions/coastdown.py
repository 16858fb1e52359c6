"""A coastdown: the car rolls on the simulated road, in neutral, and the instants the falling speed
crosses each band edge are timed."""

from __future__ import annotations

from maneuver.analysis.coastdown import band_edges
from maneuver.model import sequence as m
from maneuver.model.constants import DEFAULT_BAND_WIDTH_MPS
from maneuver.record.measurements import CoastdownRecord
from maneuver.scheduler.actions.base import DEFAULT_MOTION_TIMEOUT_S, Action, Status


class BandTimer:
    """When the falling speed crosses each band edge, interpolated linearly between control steps."""

    def __init__(self, edges: list[tuple[float, float]]):
        self.edges = edges
        self.thresholds = [edges[0][0]] + [lo for _, lo in edges]
        self.crossings: list[float | None] = [None] * len(self.thresholds)
        self.i = 0

    def start(self, v: float, t: float) -> None:
        self.crossings = [None] * len(self.thresholds)
        self.i = 0
        self._v_prev, self._t_prev = v, t

    def observe(self, v: float, t: float) -> bool:
        """-> True once the last edge is crossed."""
        i = self.i
        thr = self.thresholds
        n = len(thr)
        if i < n and v > thr[i]:  # most steps: no edge crossed
            self._v_prev = v
            self._t_prev = t
            return False
        while i < n and v <= thr[i]:
            vp = self._v_prev
            frac = (vp - thr[i]) / (vp - v) if vp > v else 1.0
            self.crossings[i] = self._t_prev + frac * (t - self._t_prev)
            i += 1
        self.i = i
        self._v_prev, self._t_prev = v, t
        return i == n

    def band_times(self) -> list[float | None]:
        c = self.crossings
        return [(c[j + 1] - c[j]) if c[j] is not None and c[j + 1] is not None else None
                for j in range(len(self.edges))]


class Coastdown(Action):
    repeatable = True

    def __init__(self, node: m.Coastdown, label: str, index: int):
        self.node, self.label, self.index = node, label, index
        self.timeout_s = node.timeout.value if node.timeout else DEFAULT_MOTION_TIMEOUT_S
        width = node.band_width.value if node.band_width else DEFAULT_BAND_WIDTH_MPS
        self.timer = BandTimer(band_edges(node.v_start.value, node.v_end.value, width))
        self.record: CoastdownRecord | None = None

    def start(self, ctx) -> None:
        sig = ctx.sig
        self.start_speed_mps = sig.speed_mps
        self.timer.start(sig.speed_mps, sig.t_s)
        self.record = CoastdownRecord(self.label, self.index, sig.t_s, self.timer.edges, self.timer.crossings,
                                      self.node.fit_terms, temperature_K=ctx.env.temperature_K,
                                      pressure_Pa=ctx.env.pressure_Pa)
        if sig.speed_mps <= self.timer.thresholds[0]:
            self.failure = (f"the coastdown must start above {self.node.v_start.text}; "
                            f"the speed is {sig.speed_mps * 3.6:.1f} km/h")
        ctx.coast()

    def update(self, ctx) -> Status:
        if self.failure:
            return Status.FAILED
        sig = ctx.sig
        return Status.SUCCEEDED if self.timer.observe(sig.speed_mps, sig.t_s) else Status.RUNNING

    def end(self, ctx, status: Status) -> None:
        rec = self.record
        if rec is None or status is Status.REPEAT:  # the operator discards it: it is run again
            return
        rec.end_s = ctx.sig.t_s
        rec.complete = status is Status.SUCCEEDED
        rec.band_times_s = self.timer.band_times()
        ctx.coastdown_done(rec)

    def resume(self, ctx, held_s: float) -> bool:
        """A coastdown held on the way down times no bands: it is run again."""
        return False

    def timeout_message(self) -> str:
        return f"timeout after {self.timeout_s:g} s before the speed fell below {self.node.v_end.text}"
