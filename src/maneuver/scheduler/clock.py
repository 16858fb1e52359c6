"""Pacing. The runner computes simulated time itself (t = k * dt); a pacer decides whether a
control step waits for the wall clock. The virtual bench runs as fast as possible; a real bench, or
`maneuver run --realtime`, is paced by RealTimePacer. docs/can.md, "Timing".
"""

from __future__ import annotations

import time
from array import array
from typing import Protocol

from maneuver.errors import RunAborted

SPIN_S = 0.0005  # the last half millisecond before a deadline is busy-waited: sleep overshoots


class Pacer(Protocol):
    def wait_until(self, t_sim_s: float) -> None: ...


class RealTimePacer:
    """Deadline scheduling: control step k is due at t0 + k dt on the wall clock.

    A step that ends before its deadline sleeps, then spins the last SPIN_S; its lateness is how late
    it woke. A step that ends after its deadline is an overrun (its lateness is how late it ended);
    the next deadlines do not move, so time does not drift. Policy on overruns: "warn" logs them; with
    `stop_after` N, N overruns in a row stop the run safely.
    """

    def __init__(self, period_s: float, policy: str = "warn", stop_after: int = 10, spin_s: float = SPIN_S,
                 time_scale: float = 1.0):
        """`time_scale`: simulated seconds per wall second (1: real time; more, to test against a
        free-running dyno peer whose clock runs as much faster, bench/dyno_sim.py)."""
        if policy not in ("warn", "stop"):
            raise ValueError(f"unknown overrun policy '{policy}'")
        self.period_s = period_s
        self.policy = policy
        self.stop_after = stop_after
        self.spin_s = spin_s
        self.time_scale = time_scale
        self.lateness = array("d")
        self.overruns = 0
        self.consecutive = 0
        self.max_consecutive = 0
        self._t0 = None
        self._events = None
        self._warned = 0

    def start(self, events=None) -> None:
        self._t0 = time.perf_counter()
        self._events = events

    def wait_until(self, t_sim_s: float) -> None:
        if self._t0 is None:
            self.start()
        deadline = self._t0 + t_sim_s / self.time_scale
        now = time.perf_counter()
        if now > deadline:  # the step's work ended after its deadline
            self.lateness.append(now - deadline)
            self.overruns += 1
            self.consecutive += 1
            self.max_consecutive = max(self.max_consecutive, self.consecutive)
            if self._events is not None and self._warned < 20:  # the first ones; the count is in result.json
                self._warned += 1
                self._events.emit(t_sim_s, "overrun", late_ms=round((now - deadline) * 1e3, 3),
                                  consecutive=self.consecutive)
            if self.policy == "stop" and self.consecutive >= self.stop_after:
                raise RunAborted(f"real time lost: {self.consecutive} control steps in a row overran their "
                                 f"{self.period_s * 1e3:g} ms period", t_sim_s)
            return
        self.consecutive = 0
        rest = deadline - now - self.spin_s
        if rest > 0.0:
            time.sleep(rest)
        while time.perf_counter() < deadline:
            pass
        self.lateness.append(time.perf_counter() - deadline)

    def statistics(self) -> dict:
        lat = sorted(self.lateness)
        n = len(lat)

        def q(p: float) -> float | None:
            return None if n == 0 else round(lat[min(n - 1, int(p * n))] * 1e6, 1)

        return {"paced": True, "period_s": self.period_s, "steps": n, "lateness_us": {
            "p50": q(0.50), "p99": q(0.99), "max": None if n == 0 else round(lat[-1] * 1e6, 1)},
            "overruns": self.overruns, "overrun_pct": round(100.0 * self.overruns / n, 4) if n else None,
            "max_consecutive_overruns": self.max_consecutive, "policy": self.policy,
            "stop_after": self.stop_after if self.policy == "stop" else None}
