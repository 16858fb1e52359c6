"""The runner owns time. Fixed step, t = k * dt; one control step (the hot loop) is:

    set point (motoring ramp, or the road-load simulation)  ->  bench.step
    ->  signals  ->  monitors  ->  active checks  ->  recording (decimated)

Steps run their actions in order; a repeat runs its body N times. Whatever happens, the bench is
brought to rest and the recording, the event log and the result are completed (``finally``).
"""

from __future__ import annotations

import math
import traceback
from collections.abc import Callable
from dataclasses import dataclass, field
from pathlib import Path

from maneuver.bench import bench_factory
from maneuver.bench.contract import Bench
from maneuver.criteria.signal_check import CriterionResult, WindowStats, judge_signal_check
from maneuver.criteria.step_checks import judge_coastdowns, judge_prediction, rule_of
from maneuver.model.signals import FIGURES
from maneuver.procedures.calibration import to_toml as calibration_toml
from maneuver.criteria.trace_checks import judge_shifts, judge_traces
from maneuver.driver.robot import DriverRobot
from maneuver.errors import BenchInitError, RunAborted
from maneuver.model import sequence as m
from maneuver.plan import Plan
from maneuver.report.events import EventLog
from maneuver.report.recording import CsvRecorder, NullRecorder
from maneuver.scheduler import actions as act
from maneuver.scheduler.clock import Pacer
from maneuver.scheduler.conditions import compile_condition, describe, reader
from maneuver.scheduler.signals import Signals
from maneuver.model.signals import RECORDED_PER_WHEEL
from maneuver.sim.car import CarOnRollers, FourWheelCar, wheel_mass_kg
from maneuver.sim.road4 import FourWheelRoadModel
from maneuver.sim.environment import Environment
from maneuver.sim.physical_load import PhysicalRoadLoad
from maneuver.sim.road_sim import RoadLoadSimulator, tyre_force
from maneuver.control.rls import ForceControlLaw
from maneuver.sim.roadload import Coefficients
from maneuver.scheduler.figures import Figures
from maneuver.scheduler.safety import SafetyLayer


@dataclass
class RunOptions:
    out_dir: Path | None = None
    noise: bool = True
    pacer: Pacer | None = None
    observer: Callable[["Snapshot"], None] | None = None  # gets a snapshot a few times per sim second
    publish_every_s: float = 1.0


@dataclass(frozen=True, slots=True)
class Snapshot:
    """An immutable view of the run for displays; they never read the runner itself."""

    t_s: float
    step: str
    statement: str
    speed_kmh: float
    set_speed_kmh: float
    force_N: float
    gear: int
    target_speed_kmh: float = 0.0
    pedal_pct: float = 0.0
    brake_pct: float = 0.0
    engine_rpm: float = 0.0
    rollers_kmh: tuple = ()  # a per-wheel bench's rollers
    slips: tuple = ()  # and its wheels' slip
    steps: tuple = ()  # ((name, state), ...): pending, running, passed, failed, aborted, skipped
    criteria: tuple = ()  # decided so far: ((step, name, expected, actual, verdict), ...)
    monitors: tuple = ()  # ((condition, times triggered), ...)
    step_elapsed_s: float = 0.0
    step_timeout_s: float | None = None


@dataclass
class StepResult:
    name: str
    verdict: str = "skipped"  # passed | failed | aborted | skipped
    start_s: float | None = None
    end_s: float | None = None
    message: str = ""
    criteria: list[CriterionResult] = field(default_factory=list)
    coastdowns: list[dict] = field(default_factory=list)
    statistics: dict | None = None
    traces: list[dict] = field(default_factory=list)
    shifts: dict | None = None
    procedures: dict = field(default_factory=dict)  # calibration, iterations, corrections, prediction
    stopped: bool = False  # a statement failed (a timeout, say): the run goes no further


@dataclass
class MonitorState:
    monitor: m.Monitor
    ok: object  # compiled condition
    text: str
    triggered: int = 0
    first_time_s: float | None = None
    violating: bool = False


@dataclass
class RunResult:
    plan: Plan
    verdict: str
    reason: str | None
    duration_s: float
    steps: list[StepResult]
    monitors: list[MonitorState]
    recording_rows: int
    noise: bool
    dyno_set: object = None  # the set coefficients at the end of the run (Coefficients)
    calibration: object = None  # the parasitic-loss calibration in use at the end (Coefficients)
    timing: dict | None = None  # a real-time pacer's lateness and overruns
    frames: dict | None = None  # a bus bench's frame counts


class Runner:
    def __init__(self, plan: Plan, options: RunOptions | None = None, bench: Bench | None = None):
        self.plan = plan
        self.options = options or RunOptions()
        if not plan.checked and "real_time" in getattr(bench_factory(plan.bench.kind), "CAPABILITIES", ()):
            raise BenchInitError("a real bench runs only a sequence that has passed 'maneuver check'")
        self.dt = plan.timestep_s
        vehicle = plan.vehicle
        multi = plan.bench.layout in ("4x4", "4x2")
        if bench is None:
            car = None if vehicle is None else (FourWheelCar(vehicle) if multi else CarOnRollers(vehicle))
            bench = bench_factory(plan.bench.kind)(plan.bench, car, self.dt, seed=plan.seed,
                                                   noise=self.options.noise, physics_dt=plan.physics_step_s)
        self.bench = bench
        if plan.calibration is not None:  # a saved calibration replaces the bench file's
            bench.set_calibration(plan.calibration)
        info = bench.info
        # The bench's inertia setting: the effective mass less what turns physically on the rollers
        # (GTR 15 sets a single-axle dyno to the test mass plus the non-driven axle's share).
        inertia = (vehicle.effective_mass_kg - vehicle.neutral_inertia_on_rollers_kg) if vehicle is not None \
            else info.roller_mass_kg
        self.dyno = vehicle.dyno_set() if vehicle is not None else Coefficients(0.0, 0.0, 0.0)
        self.road = RoadLoadSimulator(self.dyno, inertia, info.roller_mass_kg, info.calibration, self.dt)
        self.rls = ForceControlLaw(self.dt, info.roller_mass_kg)  # classic road-load simulation
        self._force_control = plan.control == "force"
        self._brake_N: float | None = None  # a constant force imposed on the rollers (calibration mode 1)
        self.env = Environment()
        if plan.road_load == "physical":
            self.road.force_fn = PhysicalRoadLoad(vehicle, self.env, plan.bench.roller.radius_m)
        # on a 4x4 or 4x2 bench the road is simulated per wheel (sim/road4.py)
        self.road4 = FourWheelRoadModel(
            vehicle, self.env, bench.groups, info.roller_mass_kg, info.calibration, plan.bench.roller.radius_m,
            wheel_mass_kg(vehicle), inertia, self.dt,
            locked_axles=tuple(a in vehicle.physical.locked_differentials for a in ("front", "rear")),
            a_max=info.force_limit_N / (info.roller_mass_kg + wheel_mass_kg(vehicle))) if multi else None
        self._watchers: list[list] = []
        self._profile = None  # a road profile being followed (sim/road_profile.py)
        self.sig = Signals()
        self.k = 0
        self._pace = self.options.pacer.wait_until if self.options.pacer else None
        self._observer = self.options.observer
        self._publish_k = max(1, round(self.options.publish_every_s / self.dt))
        self._step_name = ""
        self._statement = ""
        self._road_mode = False
        self._v_cmd = 0.0
        self._v_target = 0.0
        self._rate = info.motoring_accel_mps2
        self._a_cmd = 0.0
        self._action_t0 = 0.0
        self._step_t0 = 0.0
        self._decim = max(1, round(1.0 / (plan.record_hz * self.dt)))
        self._decim_left = self._decim  # control steps to the next recorded row (k % decim == 0)
        self._checks: list[tuple[object, WindowStats]] = []
        self._stopping = False
        self.step_coastdowns: list[act.CoastdownRecord] = []
        self.step_traces: list[act.TraceRecord] = []
        self.step_shifts: list[act.ShiftRecord] = []
        self.figures = Figures()
        # what a display shows besides the signals (Snapshot): the steps' states, decided criteria
        self._board_steps = [[st.name, "pending"] for st in plan.sequence.steps]
        self._board_criteria: list[tuple] = []
        self._board_timeout: float | None = None
        self.calibrations: list = []  # calibrations measured in this run
        self._untils: list = []  # the conditions of the `repeat until` blocks being run, innermost last
        self.step_iterations: list[dict] = []
        self.car_of_step: dict[str, object] = {}  # step name -> the Vehicle on the rollers in it
        self.vehicle_now = vehicle
        self._mount_driver(vehicle)
        self.monitors = [MonitorState(mon, compile_condition(mon.condition, self.sig), describe(mon.condition))
                         for mon in plan.sequence.monitors]
        # the bench's own speed limit is a monitor the sequence cannot remove
        self._v_limit = info.speed_limit_mps
        limit = [_speed_below(self.sig, self._v_limit)] if self.road4 is None else \
            [_rollers_below(self.bench, self._v_limit)]
        self.safety = SafetyLayer(plan.bench.safety, self.sig, bench, self.road4 is not None)
        # everything fine: each of these holds (looked at in order in the hot loop, the first one that
        # does not hold sends the runner to find out which monitor or limit is violated)
        self._oks = tuple(limit + self.safety.terms + [mon.ok for mon in self.monitors])
        self._violating = False
        out = self.options.out_dir
        if out is not None:
            out.mkdir(parents=True, exist_ok=True)
        self.events = EventLog(out / "events.jsonl" if out else None)
        extra = RECORDED_PER_WHEEL if plan.bench.layout in ("4x4", "4x2") else ()
        self.recorder = CsvRecorder(out / "recording.csv", extra) if out else NullRecorder()

    def _mount_driver(self, vehicle) -> None:
        """The driver robot, where there is a car it can drive and actuators it can reach."""
        car = getattr(self.bench, "vehicle", None)
        self._car = car if (car is not None and car.pt is not None) else None
        # the robot's controller runs at its own period (a whole number of control steps)
        self._drv_every = max(1, round(vehicle.driver.control_period_s / self.dt)) if vehicle is not None else 1
        self.driver = (DriverRobot(vehicle, car, self._drv_every * self.dt)
                       if (vehicle is not None and vehicle.drivable and self._car) else None)
        self._driver_on = False
        self._automatic = self._car is not None and self._car.pt.kind == "automatic"

    # ---- control API used by actions ------------------------------------------------------------
    def motor_to(self, v_target: float, rate: float) -> None:
        """The bench drives the rollers (and the car on them) to a speed along a ramp."""
        self._feet_off()
        if self._brake_N is not None or (self._road_mode and self._force_control):
            self._v_cmd = self.sig.speed_mps  # from force control: start where the rollers are
        elif self._road_mode:
            self._v_cmd = self.road4.V if self.road4 is not None else self.road.V
        self._road_mode = False
        self._brake_N = None
        self._v_target = v_target
        self._rate = rate

    def simulate_road(self) -> None:
        """Speed control from the road-load model: the car rolls as it would on the road."""
        if not self._road_mode:
            self.road.reset(self.sig.speed_mps, 0.0)
            self.rls.reset(self.sig.speed_mps)
            if self.road4 is not None:
                self.road4.reset(self.sig.speed_mps)
        self._road_mode = True
        self._brake_N = None

    def brake_with(self, force_N: float) -> None:
        """Force control with a constant braking force on the rollers (calibration mode 1)."""
        self._road_mode = False
        self._brake_N = force_N

    def set_dyno(self, c: Coefficients, why: str) -> None:
        """New dyno set coefficients for the road-load simulation, from here on (and later steps)."""
        self.dyno = c
        self.road.s0, self.road.s1, self.road.s2 = c.si()
        for rec in self.step_coastdowns:  # measured on the old setting: reported, no longer judged
            rec.superseded = True
        self.figures.fit = None  # nothing measured yet on the new setting
        self.events.emit(self.sig.t_s, "dyno_set", why=why, **c.as_dict(6))

    def set_calibration(self, calibration) -> None:
        """A parasitic-loss calibration just measured: the bench and the road model use it from now on."""
        self.calibrations.append(calibration)
        c = calibration.coefficients
        self.bench.set_calibration(c)
        self.road.cal = c.si()
        self.events.emit(self.sig.t_s, "calibration", mode=calibration.mode,
                         **c.as_dict(6))

    def change_car(self, vehicle, path: str) -> None:
        """Another car on the rollers, at rest; the bench keeps its setting and inertia."""
        self.bench.mount(CarOnRollers(vehicle))
        self.vehicle_now = vehicle
        self._mount_driver(vehicle)
        self.sig.gear = 0
        self.events.emit(self.sig.t_s, "change_car", vehicle=vehicle.name, path=path)

    def driver_can_drive(self) -> bool:
        """The robot drives when there is one and the car is not left in neutral."""
        return self.driver is not None and self.driver.gear_mode != "neutral"

    def drive(self, ref) -> None:
        """The driver robot follows a speed reference; the bench simulates the road."""
        self.simulate_road()
        self.driver.follow(ref, self.sig.t_s)
        self._driver_on = True

    def coast(self) -> None:
        """Feet off the pedals, the road simulated: the car rolls in whatever gear it is in."""
        self._feet_off()
        self.simulate_road()

    def _feet_off(self) -> None:
        """The robot stops driving: pedal and brake released, no dyno braking."""
        if self.driver is None:
            return
        self.driver.release()
        self._driver_on = False
        car = self._car
        car.brake = 0.0
        car.pt.pedal = 0.0
        self.driver.pedal.position = self.driver.brake.position = 0.0
        self.road.extra_N = 0.0

    def apply_setting(self, node) -> None:
        """A setting (maneuver/settings/) of a `set` statement or of a `when`: from now on."""
        setting = node.setting if isinstance(node, m.SetEnv) else node
        setting.apply(self)
        self.events.emit(self.sig.t_s, "set", what=setting.what, text=setting.text())

    # ---- what a setting changes (settings.SettingTarget) ----------------------------------------
    @property
    def test_mass_kg(self) -> float:
        return self.plan.vehicle.mass.test_mass_kg

    def added_mass(self, kg: float) -> None:
        """More (or less) mass for the road equation to move."""
        self.road.set_added_mass(kg)

    def follow_road_profile(self, profile) -> None:
        """From here on, the road changes with the distance driven."""
        self._profile = profile
        self._profile_d0 = self.sig.distance_m
        self._profile_i = -1

    def set_road_control(self, force: bool) -> None:
        """Speed control (vehicle in the loop) or force control (classic RLS)."""
        if force != self._force_control and self._road_mode:
            self._road_mode = False
            self._force_control = force
            self.simulate_road()  # restart the road model from the rollers' speed
        self._force_control = force

    def hold_brakes(self, wheels: tuple[int, ...], pressure: float) -> None:
        """A pressure held on some wheels' brakes (a blocked wheel)."""
        for i in wheels:
            self._car.extra_brake[i] = pressure

    def input_path(self, name: str) -> Path:
        """A file the sequence names, relative to its folder."""
        return Path(self.plan.sequence.path).parent / name

    def _follow_profile(self) -> None:
        prof = self._profile
        i = prof.index_at(self.sig.distance_m - self._profile_d0)
        if i == self._profile_i:
            return
        self._profile_i = i
        env = self.env
        if prof.grade is not None:
            env.grade = prof.grade[i]
        if prof.bend_radius_m is not None:
            r = prof.bend_radius_m[i]
            env.bend_radius_m, env.bend_left = abs(r), r > 0.0
        if prof.surface is not None:
            env.surface = [prof.surface[i]] * 4
        self.events.emit(self.sig.t_s, "road_profile", row=i, distance_m=round(prof.distance_m[i], 3))

    def watch(self, condition, setting, text: str) -> None:
        self._watchers.append([condition, setting, text])

    def _fire_watchers(self) -> None:
        for w in list(self._watchers):
            if w[0]():
                self._watchers.remove(w)
                self.events.emit(self.sig.t_s, "when", condition=w[2])
                self.apply_setting(w[1])

    def vehicle_locked(self) -> bool:
        """Is the drive line closed again (clutch or lock-up locked, or a direct drive)?"""
        pt = self._car.pt if self._car else None
        return pt is None or pt.locked or pt.kind == "automatic" and pt._shift_left <= 0.0

    def shift(self, gear: int | None) -> None:
        """Neutral (0), a fixed gear, or (None) the automatic gear choice of the robot or the TCU."""
        d = self.driver
        if d is None:
            self.bench.set_gear(gear or 0)
            self.sig.gear = gear or 0
        elif gear == 0:
            d.set_gear_mode("neutral")
            d.put_in_gear_now(0, self.sig.speed_mps)
        else:
            if gear is None:
                d.set_gear_mode("auto")
            else:
                d.set_gear_mode("fixed", gear)
            if not self._driver_on:
                v = self.sig.speed_mps
                d.put_in_gear_now(gear if gear is not None else (d._schedule_gear(v) if d.kind == "manual" else 1), v)
        if self._car is not None:
            self.sig.gear = self._car.gear
        self.events.emit(self.sig.t_s, "shift", gear="auto" if gear is None else gear)

    # ---- the hot loop -----------------------------------------------------------------------------
    def _tick(self) -> None:
        bench = self.bench
        sig = self.sig
        road = self.road
        dt = self.dt
        road4 = self.road4
        road_mode = self._road_mode
        if self._driver_on and self.k % self._drv_every == 0:
            d = self.driver
            d.update(self.k * dt, sig.speed_mps)
            road.extra_N = d.dyno_force_N
        f_brake = None
        # (road mode and a constant brake force exclude each other: simulate_road clears the force)
        if road_mode and road4 is not None:
            road4.extra_N = road.extra_N
            set_points = road4.update(bench.cells, bench.speeds)
            v_set = road4.V
            a_set = road4.a
            force = road4.force_N
        elif road_mode and self._force_control:  # classic RLS: the road's force as a brake force
            rls = self.rls
            rls.extra_N = road.extra_N
            v_set = bench.speed_mps
            f_brake = rls.update(v_set, road)
            a_set = rls.a
            force = tyre_force(road.cal, road.m_roller, bench.load_cell_N, v_set, a_set)
        elif road_mode:
            v_set = road.update(bench.load_cell_N, bench.speed_mps)
            a_set = road.a
            force = road.force_N
        elif self._brake_N is not None:  # a constant force on unloaded rollers
            f_brake = self._brake_N
            v_set = bench.speed_mps
            a_set = 0.0
            force = bench.load_cell_N
        else:
            v = self._v_cmd
            step = self._rate * dt
            tgt = self._v_target
            if v < tgt:
                v = min(tgt, v + step)
                a_set = (v - self._v_cmd) / dt
            elif v > tgt:
                v = max(tgt, v - step)
                a_set = (v - self._v_cmd) / dt
            else:
                a_set = 0.0
            # the tyre force from the load cell, as the road model would derive it
            force = tyre_force(road.cal, road.m_roller, bench.load_cell_N, bench.speed_mps, self._a_cmd)
            self._v_cmd = v_set = v
        self._a_cmd = a_set
        if f_brake is not None:
            bench.step_force(f_brake)
        elif road_mode and road4 is not None:
            bench.step_each(set_points, road4.a_roll)
            self._wheel_signals()
        else:
            bench.step(v_set, a_set)
            if road4 is not None:
                self._wheel_signals(road=False)
        k = self.k + 1
        self.k = k
        t = k * dt
        sig.t_s = t
        sig.step_time_s = t - self._action_t0
        # speed: the roller's; on a per-wheel bench in road simulation, the vehicle's (the rollers
        # under spinning wheels run faster than the car)
        sig.speed_mps = speed = road4.V if (road4 is not None and road_mode) else bench.speed_mps
        sig.set_speed_mps = v_set
        sig.load_cell_N = bench.load_cell_N
        sig.force_N = force
        sig.accel_mps2 = a_set
        sig.distance_m += speed * dt  # the car's distance: on a per-wheel bench wheel spin does not count
        car = self._car
        if car is not None:
            pt = car.pt
            sig.pedal = pt.pedal
            sig.brake = car.brake
            sig.clutch = pt.clutch
            sig.engine_rpm = pt.engine_w * 9.549296585513721
            sig.gear = pt.selected if self._automatic else car.gear  # an automatic: the TCU's gear
            if self._driver_on:
                sig.target_speed_mps = self.driver.v_ref
        # everything fine? only when something is not does each monitor get looked at
        for ok in self._oks:
            if not ok():
                self._find_violations(t, speed)
                break
        else:
            if self._violating:
                for mon in self.monitors:
                    mon.violating = False
                self.safety.rearm()
                self._violating = False
        if self._checks:
            step_t0 = self._step_t0
            for read, w in self._checks:
                w.observe(t - step_t0, t, read())
        if self._watchers:
            self._fire_watchers()
        if self._profile is not None:
            self._follow_profile()
        left = self._decim_left - 1
        if left == 0:
            left = self._decim
            self.recorder.write(sig)
            if self._observer is not None and k % self._publish_k == 0:
                self._publish()
        self._decim_left = left
        if self._pace is not None:
            self._pace(t)

    def _wheel_signals(self, road: bool = True) -> None:
        """Per-wheel signals: measured rollers, and the virtual wheels (while motoring they roll with
        the rollers, without slip)."""
        sig, r4, rollers = self.sig, self.road4, self.bench.speeds
        for i, j in enumerate(self.bench.roller_of):
            roller, wheel, slip, force, load = _WHEEL_SLOTS[i]
            setattr(sig, roller, rollers[j])
            setattr(sig, wheel, r4.w[i] if road else rollers[j])
            setattr(sig, slip, r4.slip[i] if road else 0.0)
            if road:
                setattr(sig, force, r4.f_tyre[i])
                setattr(sig, load, r4.fz[i])

    def _board_index(self, name: str) -> int:
        return next(i for i, (n, _) in enumerate(self._board_steps) if n == name)

    def _publish(self) -> None:
        s = self.sig
        multi = self.road4 is not None
        self._observer(Snapshot(
            s.t_s, self._step_name, self._statement, s.speed_mps * 3.6, s.set_speed_mps * 3.6, s.force_N, s.gear,
            s.target_speed_mps * 3.6 if self._driver_on else 0.0, s.pedal * 100.0, s.brake * 100.0, s.engine_rpm,
            tuple(v * 3.6 for v in self.bench.speeds) if multi else (),
            tuple(getattr(s, f"slip_{w}") for w in ("fl", "fr", "rl", "rr")) if multi else (),
            tuple((n, st) for n, st in self._board_steps), tuple(self._board_criteria),
            tuple((mon.text, mon.triggered) for mon in self.monitors), s.t_s - self._step_t0, self._board_timeout))

    def _find_violations(self, t: float, speed: float) -> None:
        if self.road4 is not None:  # on a per-wheel bench the fastest roller counts, not the car
            speed = max(speed, *self.bench.speeds)
        if speed > self._v_limit and not self._stopping:
            raise RunAborted(f"bench speed limit: speed {speed * 3.6:.1f} km/h above "
                             f"{self._v_limit * 3.6:.0f} km/h", t)
        if not self._stopping and not self.safety.ok() and self.safety.react(t, self.events):
            self._violating = True  # a warning stands: rearm once everything is fine again
        for mon in self.monitors:
            if not mon.ok():
                self._monitor_violated(mon, t)
            elif mon.violating:
                mon.violating = False

    def _monitor_violated(self, mon: MonitorState, t: float) -> None:
        self._violating = True
        if mon.violating:
            return
        mon.violating = True
        mon.triggered += 1
        if mon.first_time_s is None:
            mon.first_time_s = round(t, 6)
        self.events.emit(t, "monitor", condition=mon.text, reaction=mon.monitor.reaction)
        if mon.monitor.reaction == "stop" and not self._stopping:
            raise RunAborted(f"monitor: {mon.text} no longer holds at t = {t:.2f} s", t)

    # ---- statements -------------------------------------------------------------------------------
    def _run_action(self, a: act.Action, step_deadline_k: int | None) -> tuple[act.Status, str]:
        self._action_t0 = self.sig.t_s
        self.sig.step_time_s = 0.0
        a.start(self)
        status = act.Status.RUNNING
        message = ""
        try:
            deadline = self.k + math.ceil(a.timeout_s / self.dt - 1e-9)
            if step_deadline_k is not None:
                deadline = min(deadline, step_deadline_k)
            update, tick, running = a.update, self._tick, act.Status.RUNNING  # the hot loop's names, bound once
            while True:
                status = update(self)
                if status is not running:
                    break
                if self.k >= deadline:
                    status = act.Status.FAILED
                    message = a.timeout_message() if (step_deadline_k is None or deadline < step_deadline_k) \
                        else "the step's timeout ran out"
                    break
                tick()
            if status is act.Status.FAILED and not message:
                message = a.failure or "failed"
        finally:
            a.end(self, status)
        return status, message

    def coastdown_done(self, rec: act.CoastdownRecord) -> None:
        """A coastdown of the step has ended: keep it, and recompute the step's figures."""
        self.step_coastdowns.append(rec)
        if self.plan.vehicle is not None:
            self.figures.update(self.step_coastdowns, rule_of(self._step), self.plan.vehicle.road_load.coefficients(),
                                self.plan.vehicle.effective_mass_kg)

    def _run_body(self, body, step_deadline_k, counter, source) -> tuple[act.Status, str]:
        for node in body:
            if isinstance(node, m.Repeat):
                for i in range(node.count):
                    self.events.emit(self.sig.t_s, "repeat", iteration=i + 1, of=node.count)
                    status, msg = self._run_body(node.body, step_deadline_k, counter, source)
                    if status is not act.Status.SUCCEEDED:
                        return status, msg
                continue
            if isinstance(node, m.RepeatUntil):
                status, msg = self._repeat_until(node, step_deadline_k, counter, source)
                if status is not act.Status.SUCCEEDED:
                    return status, msg
                continue
            action = act.build(node, source, counter, Path(self.plan.sequence.path).parent)
            self._statement = action.label
            self.events.emit(self.sig.t_s, "statement", text=action.label, line=node.span.line)
            if self._observer is not None:
                self._publish()
            status, msg = self._run_action(action, step_deadline_k)
            if status is act.Status.FAILED:
                return status, f"line {node.span.line}: {action.label}: {msg}"
            if isinstance(node, m.Coastdown) and self._untils and self._judge_until():
                return act.Status.MET, ""
        return act.Status.SUCCEEDED, ""

    def _judge_until(self) -> bool:
        """After a coastdown in a `repeat until`: note the pass, and does the condition hold now?"""
        cond, node, passes = self._untils[-1]
        met = cond()
        entry = {"pass": passes[0], "coastdown": self.figures.coastdowns,
                 "dyno_set": self.dyno.as_dict(6),
                 "fit": None if self.figures.fit is None else
                 self.figures.fit.coefficients.as_dict(6),
                 **self.figures.as_dict(), "condition": describe(node.condition), "met": met}
        self.step_iterations.append(entry)
        self.events.emit(self.sig.t_s, "until", **{k: v for k, v in entry.items() if k not in ("dyno_set", "fit")})
        return met

    def _repeat_until(self, node: m.RepeatUntil, step_deadline_k, counter, source) -> tuple[act.Status, str]:
        """Passes of the body until the condition holds (judged after every coastdown), at most N."""
        passes = [0]
        sat0 = getattr(self.bench, "saturated_steps", 0)
        self._untils.append((compile_condition(node.condition, self.figures, FIGURES), node, passes))
        try:
            for i in range(node.max_passes):
                passes[0] = i + 1
                self.events.emit(self.sig.t_s, "repeat", iteration=i + 1, of=node.max_passes, until=True)
                status, msg = self._run_body(node.body, step_deadline_k, counter, source)
                if status is act.Status.FAILED:
                    return status, msg
                if status is act.Status.MET:
                    return act.Status.SUCCEEDED, ""
            f = self.figures.as_dict()
            figures = ", ".join(f"{k} {v}" for k, v in f.items() if v is not None)
            sat = getattr(self.bench, "saturated_steps", 0) - sat0
            saturated = (f" The machine was at its force limit for {sat * self.dt:.1f} s: the setting is beyond "
                         "what the bench can apply.") if sat else ""
            return act.Status.FAILED, (f"line {node.span.line}: not met after {node.max_passes} passes: "
                                       f"{describe(node.condition)} (last: {figures}).{saturated}")
        finally:
            self._untils.pop()

    def _run_step(self, step: m.Step, result: StepResult) -> None:
        sig = self.sig
        result.start_s = sig.t_s
        self._step_t0 = sig.t_s
        self._step_name = step.name
        self._step = step
        self.events.emit(sig.t_s, "step_start", step=step.name)
        self._board_steps[self._board_index(step.name)][1] = "running"
        self._board_timeout = step.timeout.value if step.timeout else None
        self.figures.reset()
        self.step_iterations = []
        n_cal = len(self.calibrations)
        self.step_coastdowns = []
        self.step_traces = []
        self.step_shifts = []
        signal_checks = [c for c in step.checks if isinstance(c, m.SignalCheck)]
        self._checks = [(reader(c.signal, sig), WindowStats(c.window, self.dt)) for c in signal_checks]
        deadline = self.k + math.ceil(step.timeout.value / self.dt) if step.timeout else None
        status = act.Status.FAILED
        msg = ""
        try:
            status, msg = self._run_body(step.body, deadline, [0, 0], self.plan.sequence.source)
        finally:
            result.end_s = sig.t_s
            windows = [w for _, w in self._checks]
            self._checks = []
            self._watchers = []  # a `when` holds until the end of its step
            result.criteria.extend(judge_signal_check(c, w, step.name) for c, w in zip(signal_checks, windows))
            self.car_of_step[step.name] = self.vehicle_now
            crit, tables, stats = judge_coastdowns(step, self.step_coastdowns, self.plan.vehicle, self.plan.seed)
            result.criteria.extend(crit)
            result.coastdowns = tables
            result.statistics = stats
            crit, traces = judge_traces(step, self.step_traces, self.plan.vehicle)
            result.criteria.extend(crit)
            result.traces = traces
            crit, shifts = judge_shifts(step, self.step_shifts)
            result.criteria.extend(crit)
            result.shifts = shifts
            result.procedures = self._procedures_of(step, n_cal)
            crit, prediction = judge_prediction(step, self._results, self.car_of_step, self.plan.vehicle)
            result.criteria.extend(crit)
            if prediction is not None:
                result.procedures["prediction"] = prediction
        failed = [c for c in result.criteria if c.verdict == "failed"]
        if status is act.Status.FAILED:
            result.verdict, result.message, result.stopped = "failed", msg, True
        elif failed:
            result.verdict = "failed"
            result.message = "; ".join(c.message for c in failed[:3])
        else:
            result.verdict = "passed"
        self.events.emit(sig.t_s, "step_end", step=step.name, verdict=result.verdict)
        self._board_steps[self._board_index(step.name)][1] = result.verdict
        self._board_criteria.extend((step.name, c.name, c.expected, "" if c.actual is None else
                                     f"{c.actual:.4g} {c.unit}".strip(), c.verdict) for c in result.criteria)
        if self._observer is not None:
            self._publish()

    def _procedures_of(self, step: m.Step, n_cal: int) -> dict:
        out: dict = {}
        if len(self.calibrations) > n_cal:
            out["calibration"] = self.calibrations[-1].as_dict()
        if self.step_iterations:
            out["iterations"] = self.step_iterations
        if self.step_iterations or any(isinstance(n, (m.SetDyno, m.AdjustDyno)) for n in m.actions(step.body)):
            out["dyno_set"] = self.dyno.as_dict(6)
        if self.vehicle_now is not self.plan.vehicle:
            out["car"] = self.vehicle_now.name
        return out

    def _controlled_stop(self, reaction: str = "stop") -> None:
        """Bring the rollers to rest: hold the speed first ('hold'), ramp at the bench's stop
        deceleration, or at the safety layer's emergency deceleration ('emergency'). No sequence
        monitor can stop it; a faulted bench is left to its own safe state."""
        if self.bench.faulted:
            self.bench.emergency_stop()
            self.events.emit(self.sig.t_s, "safe_state", how="emergency stop requested; the dyno's own "
                             "watchdog ramps the rollers down", fault=self.bench.faulted)
            return
        if self.driver is not None:
            self.coast()
            self.driver.set_gear_mode("neutral")
            self.driver.put_in_gear_now(0, self.sig.speed_mps)
        self._stopping = True
        self._checks = []
        self._step_name, self._statement = "(end)", "controlled stop"
        if reaction == "hold":
            self.motor_to(self.sig.speed_mps, self.bench.info.stop_decel_mps2)
            self._v_cmd = self.sig.speed_mps
            for _ in range(math.ceil(self.plan.bench.safety.hold_s / self.dt)):
                self._tick()
        if reaction == "emergency" and self.bench.emergency_stop():  # a real bench stops by itself
            self.events.emit(self.sig.t_s, "safe_state", how="emergency stop sent to the bench")
            return
        decel = self.plan.bench.safety.emergency_decel_mps2 if reaction == "emergency" else \
            self.bench.info.stop_decel_mps2
        self.motor_to(0.0, decel)
        self._action_t0 = self.sig.t_s
        limit = self.k + math.ceil((self.sig.speed_mps / decel + 30.0) / self.dt)
        while (self.sig.speed_mps > 1e-3 or self._v_cmd > 0.0) and self.k < limit:
            self._tick()
        self.events.emit(self.sig.t_s, "safe_state", how=f"rollers at rest ({reaction})")

    def run(self) -> RunResult:
        steps = [StepResult(s.name) for s in self.plan.sequence.steps]
        self._results = {s.name: r for s, r in zip(self.plan.sequence.steps, steps)}
        verdict, reason = "passed", None
        reaction = "stop"
        current: StepResult | None = None
        self.events.emit(0.0, "run_start", sequence=self.plan.sequence.name or self.plan.sequence.path)
        try:
            self.bench.open()
            if hasattr(self.options.pacer, "start"):
                self.options.pacer.start(self.events)
            for step, res in zip(self.plan.sequence.steps, steps):
                current = res
                self._run_step(step, res)
                current = None
                if res.verdict == "failed":
                    verdict = "failed"
                    if res.stopped:
                        reason = f"step {res.name}: {res.message}"
                        break
                    if reason is None:
                        n = sum(c.verdict == "failed" for c in res.criteria)
                        reason = f"step {res.name}: {n} criterion failed" if n == 1 else \
                            f"step {res.name}: {n} criteria failed"
        except RunAborted as e:
            verdict, reason, reaction = "aborted", e.reason, e.reaction
            self.events.emit(self.sig.t_s, "abort", reason=e.reason, reaction=e.reaction)
        except KeyboardInterrupt as e:
            verdict, reason = "aborted", getattr(e, "reason", "interrupted by the user (Ctrl-C)")
            self.events.emit(self.sig.t_s, "abort", reason=reason)
        except Exception as e:  # a bench fault or a bug: still stop safely and leave a result
            verdict, reason = "aborted", f"{type(e).__name__}: {e}"
            self.events.emit(self.sig.t_s, "abort", reason=reason, traceback=traceback.format_exc())
        finally:
            if current is not None and verdict == "aborted":
                current.verdict = "aborted"
                current.message = reason or ""
                self.events.emit(self.sig.t_s, "step_end", step=current.name, verdict="aborted")
            try:
                self._controlled_stop(reaction)
            except Exception as e:  # the bench's own limit, or the bench lost during the stop
                why = e.reason if isinstance(e, RunAborted) else f"{type(e).__name__}: {e}"
                verdict, reason = "aborted", reason or why
                self.events.emit(self.sig.t_s, "abort", reason=why)
                try:
                    self._controlled_stop("emergency")
                except Exception:
                    pass  # nothing more this side can do: the bench's own protection takes over
            finally:
                self.bench.close()
                self.events.emit(self.sig.t_s, "run_end", verdict=verdict)
                self.recorder.close()
                self.events.close()
                self._write_calibration()
        timing = self.options.pacer.statistics() if hasattr(self.options.pacer, "statistics") else None
        return RunResult(self.plan, verdict, reason, self.sig.t_s, steps, self.monitors,
                         self.recorder.rows, self.options.noise, self.dyno, self.bench.info.calibration, timing,
                         getattr(self.bench, "frames", None))

    def _write_calibration(self) -> None:
        """The last calibration measured, as a file a later run names (procedures/calibration.py)."""
        out = self.options.out_dir
        if out is None or not self.calibrations:
            return
        (out / "calibration.toml").write_text(calibration_toml(self.calibrations[-1], self.bench.info.name),
                                              encoding="utf-8")


_WHEEL_SLOTS = tuple(tuple(f"{name}_{w}" for name in ("roller_speed", "wheel_speed", "slip", "tyre_force",
                                                       "normal_load")) for w in ("fl", "fr", "rl", "rr"))


def _rollers_below(bench, limit: float):
    return lambda: max(bench.speeds) <= limit


def _speed_below(sig: Signals, limit: float):
    return lambda: sig.speed_mps <= limit


__all__ = ["Runner", "RunOptions", "RunResult"]
