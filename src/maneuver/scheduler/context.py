"""The narrow interface statements' actions see of a run: the live signals, what the bench knows of
itself, and the few things an action may ask for. Actions never see the runner, the world or the
bench adapter themselves.
"""

from __future__ import annotations

from pathlib import Path

from maneuver.record.measurements import CoastdownRecord, ShiftRecord, TraceRecord
from maneuver.record.signals import Signals
from maneuver.scheduler.conditions import compile_condition


class RunControls:
    """What an action may read and ask for (scheduler/actions/). Implemented over the runner's
    world, modes and statement interpreter; `run` is the Runner, never handed to an action."""

    def __init__(self, run):
        self._run = run
        w = run.world
        self._world = w
        self.sig: Signals = run.sig
        self.env = w.env  # the simulated environment, mutated by settings
        self.test_mass_kg = w.plan.vehicle.mass.test_mass_kg if w.plan.vehicle is not None else 0.0

    # ---- what an action reads
    @property
    def info(self):
        """What the bench knows about itself (bench/contract.py BenchInfo)."""
        return self._world.bench.info

    @property
    def driver(self):
        """The driver robot (driver/robot.py), or None where it cannot reach the car."""
        return self._world.driver

    @property
    def dyno(self):
        """The dyno set coefficients now."""
        return self._world.dyno

    @property
    def target(self):
        """The vehicle's target road load (the original car's, whatever car is on the rollers)."""
        return self._world.plan.vehicle.road_load.coefficients()

    @property
    def figures(self):
        """The step's figures (scheduler/figures.py), recomputed after every coastdown."""
        return self._run.interpreter.figures

    def car_for(self, path: str):
        """The checked vehicle of a `change car "PATH"` statement."""
        return self._world.plan.cars[path]

    # ---- what the bench does
    def motor_to(self, v_target: float, rate: float) -> None:
        """The bench drives the rollers (and the car on them) to a speed along a ramp."""
        self._run.feet_off()
        self._run.modes.motor_to(v_target, rate)

    def simulate_road(self) -> None:
        """Speed control from the road-load model: the car rolls as it would on the road."""
        self._run.modes.simulate_road()

    def brake_with(self, force_N: float) -> None:
        """Force control with a constant braking force on the rollers (calibration mode 1)."""
        self._run.modes.brake_with(force_N)

    def coast(self) -> None:
        """Feet off the pedals, the road simulated: the car rolls in whatever gear it is in."""
        self._run.feet_off()
        self._run.modes.simulate_road()

    def drive(self, ref) -> None:
        """The driver robot follows a speed reference; the bench simulates the road."""
        self._run.modes.simulate_road()
        self._world.driver.follow(ref, self.sig.t_s)
        self._run.driver_on = True

    def driver_can_drive(self) -> bool:
        """The robot drives when there is one and the car is not left in neutral."""
        d = self._world.driver
        return d is not None and d.gear_mode != "neutral"

    def shift(self, gear: int | None) -> None:
        """Neutral (0), a fixed gear, or (None) the automatic gear choice of the robot or the TCU."""
        self._run.shift(gear)

    def vehicle_locked(self) -> bool:
        """Is the drive line closed again (clutch or lock-up locked, or a direct drive)?"""
        car = self._world.car
        pt = car.pt if car else None
        return pt is None or pt.locked or pt.kind == "automatic" and pt.shift_left_s <= 0.0

    # ---- the bench's setting and the car on it
    def set_dyno(self, c, why: str) -> None:
        """New dyno set coefficients for the road-load simulation, from here on (and later steps)."""
        w = self._world
        w.dyno = c
        w.road.s0, w.road.s1, w.road.s2 = c.si()
        self._run.interpreter.setting_changed()
        self._run.events.emit(self.sig.t_s, "dyno_set", why=why, **c.as_dict(6))

    def set_calibration(self, calibration) -> None:
        """A parasitic-loss calibration just measured: the bench and the road model use it from now on."""
        self._run.interpreter.calibrations.append(calibration)
        c = calibration.coefficients
        self._world.bench.set_calibration(c)
        self._world.road.cal = c.si()
        self._run.events.emit(self.sig.t_s, "calibration", mode=calibration.mode, **c.as_dict(6))

    def change_car(self, vehicle, path: str) -> None:
        """Another car on the rollers, at rest; the bench keeps its setting and inertia."""
        self._world.change_car(vehicle)
        self._run.car_changed()
        self.sig.gear = 0
        self._run.events.emit(self.sig.t_s, "change_car", vehicle=vehicle.name, path=path)

    # ---- settings (maneuver/settings: the SettingTarget a setting's effect acts on)
    def apply_setting(self, setting) -> None:
        """A setting of a `set` statement: the environment or a vehicle parameter, from now on."""
        self._run.apply_setting(setting)

    def watch(self, condition, setting, text: str) -> None:
        """`when CONDITION then set ...`: the setting the first time the condition holds in the step."""
        self._run.watchers.append([condition, setting, text])

    def added_mass(self, kg: float) -> None:
        self._world.road.set_added_mass(kg)

    def follow_road_profile(self, profile) -> None:
        self._run.follow_profile(profile)

    def set_road_control(self, force: bool) -> None:
        self._run.modes.set_force_control(force)

    def hold_brakes(self, wheels: tuple[int, ...], pressure: float) -> None:
        for i in wheels:
            self._world.car.extra_brake[i] = pressure

    def input_path(self, name: str) -> Path:
        """A file the sequence names, relative to its folder."""
        return Path(self._world.plan.sequence.path).parent / name

    def compile(self, condition):
        """A condition on the live signals, as a closure (scheduler/conditions.py)."""
        return compile_condition(condition, self.sig)

    # ---- the operator (scheduler/console.py)
    def operator_present(self) -> bool:
        """Someone may answer: the run has a console or a control file (not a batch's run)."""
        return self._run.console.present

    @property
    def operator_wait_limit_s(self) -> float:
        """How long a question waits at most (the bench file's operator_hold_limit_s)."""
        return self._world.plan.bench.safety.operator_hold_limit_s

    def preset_answer(self, text: str) -> str | None:
        """A batch's answer to a question, from its matrix (None: not given)."""
        return self._run.console.preset.get(text)

    def take_answer(self) -> str | None:
        """The operator's answer given since the question was asked, if any."""
        answers = self._run.console.answers
        return answers.pop(0) if answers else None

    def ask(self, question: str | None) -> None:
        """Show a question on the console (None: no longer)."""
        self._run.board.operator = question or ""
        if question:
            self._run.events.emit(self.sig.t_s, "question", text=question)

    def note(self, text: str) -> None:
        self._run.events.emit(self.sig.t_s, "note", text=text)

    def hold_safe(self, standstill: bool) -> None:
        """While a question waits: the speed held in speed control, or the rollers brought to rest."""
        info = self._world.bench.info
        self.motor_to(0.0 if standstill else self.sig.speed_mps, info.stop_decel_mps2 if standstill
                      else info.motoring_accel_mps2)

    # ---- what an action measured
    def coastdown_done(self, rec: CoastdownRecord) -> None:
        self._run.interpreter.coastdown_done(rec)

    def trace_done(self, rec: TraceRecord) -> None:
        self._run.interpreter.measured.traces.append(rec)

    def shift_done(self, rec: ShiftRecord) -> None:
        self._run.interpreter.measured.shifts.append(rec)
