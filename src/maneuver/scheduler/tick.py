"""The control step (the hot loop) and the run's per-step state, compiled with tick.pxd's C types.

One control step is:

    driver robot  ->  the control mode's step (set point -> bench.step)  ->  signals  ->  monitors
    ->  active checks  ->  `when` watchers, road profile  ->  recording (decimated), snapshots  ->  pacing

`Tick.step` is that step; `Tick.run` is the statement interpreter's inner loop around it (the action's
update, then a step, until the action ends, a stop is asked for, or the interpreter wants to look at
its deadline and the operator's inbox). The runner (runner.py) owns this object and everything that is
not done every step; what the step does rarely (the watchers, the road profile, a snapshot) it asks of
the runner. Interpreted, this is the same code with the same numbers (hot_loop.py).
"""

from __future__ import annotations

from importlib.machinery import EXTENSION_SUFFIXES

from maneuver.record.reading import all_hold
from maneuver.record.windows import observe_all
from maneuver.scheduler.actions.base import Status
from maneuver.sim.car import CarOnRollers, FourWheelCar
from maneuver.sim.powertrain import RPM_PER_RAD_S

COMPILED = __file__.endswith(tuple(EXTENSION_SUFFIXES))  # this module's own binary runs (not a .py or .pyc)
_RUNNING = Status.RUNNING
_RPM = RPM_PER_RAD_S  # a C double when compiled


class Tick:
    def __init__(self, owner, world, sig, modes, monitors, dt: float, decim: int, publish_rows: int):
        self.owner = owner  # the Runner: `when` watchers, the road profile and snapshots are its
        self.world, self.sig, self.modes, self.monitors = world, sig, modes, monitors
        self.bench, self.road = world.bench, world.road
        self.oks = monitors.oks
        self.dt = dt
        self.k = 0  # control steps run: t = k * dt
        self.a_cmd = 0.0  # the set acceleration of the step before, whatever mode it came from
        self.action_t0 = 0.0  # when the running statement's action started (step_time_s)
        self.step_t0 = 0.0  # when the running step started (its checks' windows)
        self.driver_on = False  # the robot drives
        self.stopping = False  # the controlled stop at the run's end: monitors only log
        self.checks = []  # (reading, WindowStats) of the step's signal checks
        self.watchers = []  # the step's `when ... then set ...`: [condition, setting, text]
        self.profile = None  # a road profile being followed (sim/road_profile.py)
        self.decim = self.decim_left = decim  # control steps a recorded row; to the next one
        self.publish_rows = self.publish_left = publish_rows  # recorded rows a snapshot; to the next one
        self.write = self.observer = self.pace = None
        self.remount()

    def attach(self, write, observer, pace) -> None:
        """The recorder's `write(sig)`, the observer of snapshots (or None), the pacer's
        `wait_until(t)` (or None)."""
        self.write, self.observer, self.pace = write, observer, pace

    def remount(self) -> None:
        """The car and the driver robot the world has now (at the start, and after a `change car`)."""
        w = self.world
        self.driver = w.driver
        self.car = w.car
        self.pt = w.car.pt if w.car is not None else None
        # the car whose readings the step copies, where it is a simulated one (a 4x4's through its body)
        self.own = w.car if isinstance(w.car, CarOnRollers) else (w.car.inner if isinstance(w.car, FourWheelCar)
                                                                   else None)
        self.drv_every = w.drv_every
        self.automatic = w.automatic

    def step(self) -> None:
        sig = self.sig
        dt = self.dt
        if self.driver_on and self.k % self.drv_every == 0:
            d = self.driver
            d.update(self.k * dt, sig.speed_mps)
            self.road.extra_N = d.dyno_force_N
        mode = self.modes.mode
        speed, v_set, a_set, force = mode.step(self.a_cmd)
        self.a_cmd = a_set
        self.k += 1
        t = self.k * dt
        sig.t_s = t
        sig.step_time_s = t - self.action_t0
        # speed: the roller's; on a per-wheel bench in road simulation, the vehicle's (the rollers
        # under spinning wheels run faster than the car)
        sig.speed_mps = speed
        sig.set_speed_mps = v_set
        sig.load_cell_N = self.bench.load_cell_N
        sig.force_N = force
        sig.accel_mps2 = a_set
        sig.distance_m += speed * dt  # the car's distance: on a per-wheel bench wheel spin does not count
        if self.car is not None:
            self._car_signals(sig)
        # everything fine? only when something is not does each monitor get looked at
        monitors = self.monitors
        if not all_hold(self.oks):
            monitors.find_violations(t, speed, self.stopping)
        elif monitors.violating:  # (a call only when there is something to rearm)
            monitors.all_fine()
        if self.checks:
            observe_all(self.checks, t - self.step_t0, t)
        if self.watchers:
            self.owner.fire_watchers()
        if self.profile is not None:
            self.owner.track_profile()
        self.decim_left -= 1
        if self.decim_left == 0:
            self.decim_left = self.decim
            self.write(sig)
            if self.observer is not None:  # every few rows (counted: a step cut short by a stop keeps the count)
                self.publish_left -= 1
                if self.publish_left == 0:
                    self.publish_left = self.publish_rows
                    self.owner.publish()
        if self.pace is not None:
            self.pace(t)

    def _car_signals(self, sig) -> None:
        own = self.own
        if own is not None:  # a virtual bench's car: read as C doubles
            pt = own.pt
            pedal, brake, clutch, engine_w, gear = pt.pedal, own.brake, pt.clutch, pt.engine_w, own.gear
        else:  # a car reached over CAN (bench/can_car.py)
            car, generic = self.car, self.pt
            pedal, brake, clutch, engine_w, gear = generic.pedal, car.brake, generic.clutch, generic.engine_w, car.gear
        sig.pedal = pedal
        sig.brake = brake
        sig.clutch = clutch
        sig.engine_rpm = engine_w * _RPM
        sig.gear = self.pt.selected if self.automatic else gear  # an automatic: the TCU's gear
        if self.driver_on:
            sig.target_speed_mps = self.driver.v_ref

    def run(self, update, ctx, look: int, stop):
        """The action's `update(ctx)`, then a control step, until the update says anything but running,
        a stop is asked for (`stop.reason`), or `look` control steps are reached (not stepped past):
        -> the update's last status."""
        while True:
            status = update(ctx)
            if status is not _RUNNING:
                return status
            if COMPILED:  # compiled, nothing here runs Python's signal handlers: Ctrl-C must still ask
                PyErr_CheckSignals()  # noqa: F821 (declared in tick.pxd)
            if stop.reason is not None or self.k >= look:
                return status
            self.step()
