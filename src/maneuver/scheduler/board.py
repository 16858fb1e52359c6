"""What a display shows besides the signals: the steps' states and the criteria decided so far, and
the immutable Snapshot a display is handed (record/snapshot.py); displays never read the runner."""

from __future__ import annotations

from maneuver.record.snapshot import Snapshot


class Board:
    def __init__(self, step_names):
        self.steps = [[name, "pending"] for name in step_names]
        self._index = {name: i for i, name in enumerate(step_names)}
        self.criteria: list[tuple] = []
        self.step_name = ""
        self.statement = ""
        self.step_timeout_s: float | None = None
        self.operator = ""  # what the operator's console shows: "held", a question waiting

    def step_state(self, name: str, state: str) -> None:
        self.steps[self._index[name]][1] = state

    def decided(self, step: str, criteria) -> None:
        self.criteria.extend((step, c.name, c.expected, "" if c.actual is None else
                              f"{c.actual:.4g} {c.unit}".strip(), c.verdict) for c in criteria)

    def snapshot(self, s, step_t0: float, driving: bool, bench, per_roller: bool, monitors) -> Snapshot:
        """The run now: `s` the live signals, `driving` whether the robot follows a reference."""
        return Snapshot(
            s.t_s, self.step_name, self.statement, s.speed_mps * 3.6, s.set_speed_mps * 3.6, s.force_N, s.gear,
            s.target_speed_mps * 3.6 if driving else 0.0, s.pedal * 100.0, s.brake * 100.0, s.engine_rpm,
            tuple(v * 3.6 for v in bench.speeds) if per_roller else (),
            tuple(getattr(s, f"slip_{w}") for w in ("fl", "fr", "rl", "rr")) if per_roller else (),
            tuple((n, st) for n, st in self.steps), tuple(self.criteria),
            tuple((mon.text, mon.triggered) for mon in monitors), s.t_s - step_t0, self.step_timeout_s,
            self.operator)
