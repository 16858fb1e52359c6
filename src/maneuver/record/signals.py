"""The live signal values of a run: one mutable record, updated in place every control step.

Slots, not a dict, so conditions and monitors read a value with one attribute access. Compiled
(signals.pxd), each float signal is a C double the control step (scheduler/tick.py) writes directly.
A new signal has its slot in both files (tests/test_compiled.py holds them to model/signals.py).
"""

from __future__ import annotations


from maneuver.model.signals import PER_WHEEL_SLOTS


class Signals:
    __slots__ = PER_WHEEL_SLOTS + ("t_s", "step_time_s", "speed_mps", "set_speed_mps", "force_N", "load_cell_N",
                 "accel_mps2", "gear", "distance_m", "target_speed_mps", "pedal", "brake", "clutch",
                 "engine_rpm", "plant_energy", "road_energy")

    def __init__(self) -> None:
        self.t_s = 0.0
        self.step_time_s = 0.0
        self.speed_mps = 0.0
        self.set_speed_mps = 0.0
        self.force_N = 0.0
        self.load_cell_N = 0.0
        self.accel_mps2 = 0.0
        self.gear = 0
        self.distance_m = 0.0
        self.target_speed_mps = 0.0
        self.pedal = 0.0
        self.brake = 0.0
        self.clutch = 1.0
        self.engine_rpm = 0.0
        self.plant_energy = None  # the energy ledgers (sim/energy.py), read by the recorder
        self.road_energy = None
        for name in PER_WHEEL_SLOTS:
            setattr(self, name, 0.0)
