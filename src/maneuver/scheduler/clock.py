"""Pacing. The runner computes simulated time itself (t = k * dt); a pacer decides whether a
control step waits for the wall clock. The virtual bench runs as fast as possible; the real-time
pacer comes with the CAN bench, and plugs in here without touching the runner.
"""

from __future__ import annotations

from typing import Protocol


class Pacer(Protocol):
    def wait_until(self, t_sim_s: float) -> None: ...


class AsFastAsPossible:
    def wait_until(self, t_sim_s: float) -> None:
        pass
