"""The robot's actuators on pedal, brake and clutch: a dead time, then a rate-limited travel.

Each actuator follows its command with a fixed delay (a ring of past commands) and moves at most
``rate * dt`` per step (docs/driver.md). The gear lever passes through neutral for its travel time.
"""

from __future__ import annotations


class Actuator:
    def __init__(self, rate_per_s: float, delay_s: float, dt: float, position: float = 0.0):
        self.position = position
        self._step = rate_per_s * dt
        n = max(1, round(delay_s / dt) + 1)
        self._ring = [position] * n
        self._i = 0

    def follow(self, command: float) -> float:
        ring = self._ring
        i = self._i
        ring[i] = command
        i += 1
        if i == len(ring):
            i = 0
        self._i = i
        target = ring[i]  # the command of `delay` steps ago
        p = self.position
        s = self._step
        if target > p + s:
            p += s
        elif target < p - s:
            p -= s
        else:
            p = target
        self.position = p
        return p


class GearLever:
    """Moves between gears in ``travel_s``, in neutral on the way; ``engaged`` is what the gearbox sees."""

    def __init__(self, travel_s: float):
        self.engaged = 0
        self.target = 0
        self._left = 0.0
        self._travel = travel_s

    def select(self, gear: int) -> None:
        if gear != self.target:
            self.target = gear
            self._left = self._travel if (gear != 0 and self.engaged != gear) else 0.0
            self.engaged = 0 if self._left > 0.0 else gear

    def step(self, dt: float) -> int:
        if self._left > 0.0:
            self._left -= dt
            if self._left <= 1e-12:
                self._left = 0.0
                self.engaged = self.target
        return self.engaged

    @property
    def moving(self) -> bool:
        return self._left > 0.0
