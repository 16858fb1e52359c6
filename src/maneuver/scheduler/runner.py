"""The runner owns time. Fixed step, t = k * dt; one control step (the hot loop) is:

    driver robot  ->  the control mode's step (set point -> bench.step)  ->  signals  ->  monitors
    ->  active checks  ->  recording (decimated)

That step and the run's per-step state are tick.py's (compiled); the runner owns them and what is done
less often. The statement interpreter (interpreter.py) runs the steps; the world (world.py) is what is driven;
the sinks (event log, recorder, observer) are the caller's. Whatever happens, the bench is brought
to rest and the event log gets the run's end (``finally``).
"""

from __future__ import annotations

import math
import traceback
from dataclasses import dataclass

from maneuver.analysis import coastdown as cd
from maneuver.errors import RunAborted
from maneuver.model import sequence as m
from maneuver.record.results import RunResult, StepResult
from maneuver.record.signals import Signals
from maneuver.record.sinks import Sinks
from maneuver.scheduler.board import Board
from maneuver.scheduler.clock import Pacer
from maneuver.scheduler.console import Console
from maneuver.scheduler.context import RunControls
from maneuver.scheduler.interpreter import Interpreter
from maneuver.scheduler.modes import Modes
from maneuver.scheduler.monitors import Monitors
from maneuver.scheduler.tick import Tick
from maneuver.scheduler.world import build_world
from maneuver.sim.energy import energy_dict, since


K_NEVER = 2 ** 62  # a control step no run reaches (146,000 years at 1 us): a timeout beyond it never comes
MONITOR_MARGIN_KMH = 1.0  # a speed set by hand stays this far below a monitor's `speed < V`


@dataclass
class RunOptions:
    noise: bool = True
    pacer: Pacer | None = None
    publish_every_s: float = 1.0  # how often the observer gets a snapshot, in simulated time
    inbox: object = None  # the operator's commands (maneuver/inbox.py Inbox); None: no operator (a batch)
    answers: dict | None = None  # without an operator: question text -> yes | no (a batch's matrix)


def _preload(plan) -> None:
    """What the run's steps import on their way, imported before the bench opens (coastdown.preload)."""
    if any(isinstance(a, m.Coastdown) for s in plan.sequence.steps for a in m.actions(s.body)):
        cd.preload()


def _whole_steps(steps: float) -> int:
    """A number of control steps, whole, at least one, at most K_NEVER (as many as a run has or more:
    never)."""
    return max(1, round(min(steps, K_NEVER)))


def _on_tick(name: str, doc: str, settable: bool = True) -> property:
    """A field of the run's Tick (tick.py) as the runner's attribute."""
    def setter(run, value) -> None:
        setattr(run._tick, name, value)
    return property(lambda run: getattr(run._tick, name), setter if settable else None, doc=doc)


class Runner:
    def __init__(self, plan, options: RunOptions | None = None, bench=None):
        self.plan = plan
        self.options = options = options or RunOptions()
        sinks = Sinks()
        self.events = sinks.events
        self.world = world = build_world(plan, options.noise, bench)
        self.dt = plan.timestep_s
        self.sig = Signals()
        self.sig.plant_energy = getattr(world.bench, "energy", None)  # the recorder reads the ledgers
        self.sig.road_energy = world.road.energy
        self.modes = Modes(world, self.sig, plan.control == "force")
        self.monitors = Monitors(plan, self.sig, world.bench, self.events, world.road4 is not None)
        pacer = options.pacer
        self._pace = pacer.wait_until if pacer else None
        self.paced = self._pace is not None
        # control steps a recorded row, and a snapshot (a rate so low that no row comes: never)
        decim = _whole_steps(1.0 / (plan.record_hz * self.dt))
        publish_k = _whole_steps(options.publish_every_s / self.dt)
        # the per-step state and the control step (tick.py); rows counted to a snapshot
        self._tick = Tick(self, world, self.sig, self.modes, self.monitors, self.dt, decim,
                          max(1, round(publish_k / decim)))
        self._attach(sinks)
        self.controls = RunControls(self)
        self.board = Board([st.name for st in plan.sequence.steps])
        self.console = Console(self, options.inbox, plan.bench.safety.operator_hold_limit_s, options.answers)
        self.interpreter = Interpreter(self)
        self._energy_t0: tuple = (None, None)  # the ledgers' totals at the running step's start

    def _attach(self, sinks: Sinks) -> None:
        self.events, self.recorder, self._observer = sinks.events, sinks.recorder, sinks.observer
        self._tick.attach(sinks.recorder.write, sinks.observer, self._pace)

    # ---- the run's per-step state (tick.py), as the interpreter, the console and the controls see it
    k = _on_tick("k", "Control steps run: t = k * dt.", settable=False)
    driver_on = _on_tick("driver_on", "The robot drives.")
    checks = _on_tick("checks", "(reading, WindowStats) of the step's signal checks.")
    watchers = _on_tick("watchers", "The step's `when ... then set ...`: [condition, setting, text].")
    stopping = _on_tick("stopping", "The controlled stop at the run's end is under way.", settable=False)

    # ---- what the interpreter and the controls tell the runner
    def action_started(self) -> None:
        self._tick.action_t0 = self.sig.t_s
        self.sig.step_time_s = 0.0

    def statement_started(self, label: str, line: int, **procedure) -> None:
        """`procedure`: for a statement of a procedure, its name, file and the call's line."""
        self.board.statement = label
        self.events.emit(self.sig.t_s, "statement", text=label, line=line, **procedure)
        if self._observer is not None:
            self.publish()

    def energy_totals(self) -> tuple[dict | None, dict | None]:
        """The ledgers' totals now (EN-1..EN-4): the plant's, if the bench models its physics, and the
        simulated road's."""
        plant = getattr(self.world.bench, "energy", None)
        road = None if self.world.road4 is not None else self.world.road.energy  # not yet per wheel
        return (None if plant is None else plant.totals()), (None if road is None else road.totals())

    def step_started(self, step) -> None:
        t = self.sig.t_s
        self._energy_t0 = self.energy_totals()
        self._tick.step_t0 = t
        self.board.step_name = step.name
        self.events.emit(t, "step_start", step=step.name)
        self.board.step_state(step.name, "running")
        self.board.step_timeout_s = step.timeout.value if step.timeout else None

    def step_ended(self, name: str, result: StepResult) -> None:
        result.energy = _energy_since(self.energy_totals(), self._energy_t0)
        self.events.emit(self.sig.t_s, "step_end", step=name, verdict=result.verdict)
        self.board.step_state(name, result.verdict)
        self.board.decided(name, result.criteria)
        if self._observer is not None:
            self.publish()

    def feet_off(self) -> None:
        """The robot stops driving: pedal and brake released, no dyno braking."""
        w = self.world
        if w.driver is None:
            return
        w.driver.release()
        self.driver_on = False
        car = w.car
        car.brake = 0.0
        car.pt.pedal = 0.0
        w.driver.pedal.position = w.driver.brake.position = 0.0
        w.road.extra_N = 0.0

    def car_changed(self) -> None:
        """Another car is on the rollers (World.change_car): the step drives it, the robot not yet."""
        self._tick.remount()
        self.driver_on = False

    def hold_here(self) -> tuple:
        """The operator's hold: speed control at the speed now, the robot's feet off. -> what to
        go back to (resume_after_hold)."""
        m, d = self.modes, self.world.driver
        saved = (m.road_mode, m.braking, m.motoring.v_target, m.motoring.rate, m.constant_brake.force_N,
                 (d.ref, d.ref_t0) if self.driver_on else None)
        self.feet_off()
        m.motor_to(self.sig.speed_mps, self.world.bench.info.motoring_accel_mps2)
        m.motoring.v_target = m.motoring.v_cmd  # hold where the set point is: no ramp
        return saved

    def resume_after_hold(self, saved: tuple, held_s: float) -> None:
        """Back to the mode before the hold, the step's clocks moved on by the time held."""
        road, braking, v_target, rate, brake_N, driving = saved
        self._tick.action_t0 += held_s
        self._tick.step_t0 += held_s
        m = self.modes
        if road:
            m.simulate_road()
        elif braking:
            m.brake_with(brake_N)
        else:
            m.motor_to(v_target, rate)
        if driving is not None:  # the robot drives on along its reference, from where it was
            ref, t0 = driving
            self.world.driver.follow(ref, t0 + held_s)
            self.driver_on = True

    def speed_ceiling_kmh(self) -> float:
        """The highest speed the operator may set by hand: the bench's limit, and below the safety
        layer's lowest speed threshold and the sequence's monitors of `speed < V`."""
        top = self.world.bench.info.speed_limit_mps * 3.6
        lim = self.plan.bench.safety.speed_kmh
        levels = [x for x in (lim.warn, lim.hold, lim.stop, lim.emergency) if x is not None]
        monitors = [mon.condition.value.value * 3.6 - MONITOR_MARGIN_KMH for mon in self.plan.sequence.monitors
                    if getattr(mon.condition, "op", None) in ("<", "<=") and not mon.condition.signal.absolute
                    and mon.condition.signal.name == "speed" and mon.condition.signal.op is None]
        return min([top] + levels + monitors)

    def shift(self, gear: int | None) -> None:
        """Neutral (0), a fixed gear, or (None) the automatic gear choice of the robot or the TCU."""
        d, w = self.world.driver, self.world
        if d is None:
            w.bench.set_gear(gear or 0)
            self.sig.gear = gear or 0
        elif gear == 0:
            d.set_gear_mode("neutral")
            d.put_in_gear_now(0, self.sig.speed_mps)
        else:
            if gear is None:
                d.set_gear_mode("auto")
            else:
                d.set_gear_mode("fixed", gear)
            if not self.driver_on:
                v = self.sig.speed_mps
                d.put_in_gear_now(gear if gear is not None else (d.schedule_gear(v) if d.kind == "manual" else 1), v)
        if w.car is not None:
            self.sig.gear = w.car.gear
        self.events.emit(self.sig.t_s, "shift", gear="auto" if gear is None else gear)

    def apply_setting(self, setting) -> None:
        """A setting (maneuver/settings) of a `set` or a `when`: its effect from now on, and its event."""
        setting.apply(self.controls)
        self.events.emit(self.sig.t_s, "set", what=setting.what, text=setting.text())

    def follow_profile(self, profile) -> None:
        """From here on, the road changes with the distance driven (sim/road_profile.py)."""
        self._profile_d0 = self.sig.distance_m
        self._profile_i = -1
        self._tick.profile = profile

    def track_profile(self) -> None:
        """(every control step while a profile is followed) The road's row at the distance driven now."""
        prof = self._tick.profile
        i = prof.index_at(self.sig.distance_m - self._profile_d0)
        if i == self._profile_i:
            return
        self._profile_i = i
        env = self.world.env
        if prof.grade is not None:
            env.grade = prof.grade[i]
        if prof.bend_radius_m is not None:
            r = prof.bend_radius_m[i]
            env.bend_radius_m, env.bend_left = abs(r), r > 0.0
        if prof.surface is not None:
            env.surface = [prof.surface[i]] * 4
        self.events.emit(self.sig.t_s, "road_profile", row=i, distance_m=round(prof.distance_m[i], 3))

    def fire_watchers(self) -> None:
        """(every control step while the step has a `when`) Apply the setting of each that holds now."""
        for w in list(self.watchers):
            if w[0]():
                self.watchers.remove(w)
                self.events.emit(self.sig.t_s, "when", condition=w[2])
                self.apply_setting(w[1])

    # ---- the hot loop (tick.py) ------------------------------------------------------------------
    def tick(self) -> None:
        """One control step (outside a statement: the operator's hold, the controlled stop)."""
        self._tick.step()

    def run_action_steps(self, update, ctx, look: int, stop):
        """The statement interpreter's inner loop (tick.py Tick.run)."""
        return self._tick.run(update, ctx, min(look, K_NEVER), stop)

    def publish(self) -> None:
        """A snapshot of the run to the observer (the live display)."""
        self._observer(self.board.snapshot(self.sig, self._tick.step_t0, self.driver_on, self.world.bench,
                                           self.world.road4 is not None, self.monitors.records))

    # ---- the end of a run -------------------------------------------------------------------------
    def _controlled_stop(self, reaction: str = "stop") -> None:
        """Bring the rollers to rest: hold the speed first ('hold'), ramp at the bench's stop
        deceleration, or at the safety layer's emergency deceleration ('emergency'). No sequence
        monitor can stop it; a faulted bench is left to its own safe state."""
        bench = self.world.bench
        if bench.faulted:
            bench.emergency_stop()
            self.events.emit(self.sig.t_s, "safe_state", how="emergency stop requested; the dyno's own "
                             "watchdog ramps the rollers down", fault=bench.faulted)
            return
        if self.world.driver is not None:
            self.controls.coast()
            self.world.driver.set_gear_mode("neutral")
            self.world.driver.put_in_gear_now(0, self.sig.speed_mps)
        self._tick.stopping = True
        self.checks = []
        self.board.step_name, self.board.statement = "(end)", "controlled stop"
        mot = self.modes.motoring
        if reaction == "hold":
            self.controls.motor_to(self.sig.speed_mps, bench.info.stop_decel_mps2)
            mot.v_cmd = self.sig.speed_mps
            for _ in range(math.ceil(self.plan.bench.safety.hold_s / self.dt)):
                self.tick()
        if reaction == "emergency" and bench.emergency_stop():  # a real bench stops by itself
            self.events.emit(self.sig.t_s, "safe_state", how="emergency stop sent to the bench")
            return
        decel = self.plan.bench.safety.emergency_decel_mps2 if reaction == "emergency" else \
            bench.info.stop_decel_mps2
        self.controls.motor_to(0.0, decel)
        self._tick.action_t0 = self.sig.t_s
        # bounded by the bench's top speed: a speed beyond it (or not a number: a model gone wrong) must
        # not make the stop endless
        top = 1.5 * bench.info.speed_limit_mps
        v0 = self.sig.speed_mps if math.isfinite(self.sig.speed_mps) else top
        limit = self.k + math.ceil((min(v0, top) / decel + 30.0) / self.dt)
        every = self.console.every_k or limit  # the operator's emergency stop still counts while stopping
        look = self.k + every
        while (self.sig.speed_mps > 1e-3 or mot.v_cmd > 0.0) and self.k < limit:
            self.tick()
            if self.k >= look:
                look = self.k + every
                if reaction != "emergency" and self.console.estop_while_stopping():
                    return self._controlled_stop("emergency")
        v = self.sig.speed_mps
        if 0.0 <= v <= 1e-3:
            self.events.emit(self.sig.t_s, "safe_state", how=f"rollers at rest ({reaction})")
        else:  # not at rest when the time was up, or the speed is no number: said so, never "at rest"
            self.events.emit(self.sig.t_s, "safe_state", how=f"the rollers were not at rest at the end of the "
                             f"{reaction} (speed {v:.6g} m/s): the bench's own safety must stop them")

    def _steps(self, steps: list[StepResult]) -> tuple[str, str | None]:
        """Run the steps until one stops the run; -> (verdict, reason). `_running` is the step
        running, for the abort path."""
        verdict, reason = "passed", None
        for step, res in zip(self.plan.sequence.steps, steps):
            self._running = res
            self.interpreter.run_step(step, res)
            self._running = None
            if res.verdict != "failed":
                continue
            verdict = "failed"
            if res.stopped:
                return verdict, f"step {res.name}: {res.message}"
            if reason is None:
                n = sum(c.verdict == "failed" for c in res.criteria)
                reason = f"step {res.name}: {n} criterion failed" if n == 1 else \
                    f"step {res.name}: {n} criteria failed" if n else f"step {res.name}: {res.message}"
        return verdict, reason

    def run(self, sinks: Sinks | None = None) -> RunResult:
        """Run the sequence, its facts going to `sinks` (the caller's: it opens and closes them)."""
        if sinks is not None:
            self._attach(sinks)
            self.monitors.events = sinks.events
        steps = [StepResult(s.name) for s in self.plan.sequence.steps]
        self.interpreter.results = {s.name: r for s, r in zip(self.plan.sequence.steps, steps)}
        verdict, reason, reaction = "passed", None, "stop"
        self._running: StepResult | None = None
        bench = self.world.bench
        _preload(self.plan)
        self.events.emit(0.0, "run_start", sequence=self.plan.sequence.name or self.plan.sequence.path)
        try:
            bench.open()
            if hasattr(self.options.pacer, "start"):
                self.options.pacer.start(self.events)
            verdict, reason = self._steps(steps)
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
            running = self._running
            if running is not None and verdict == "aborted":
                running.verdict = "aborted"
                running.message = reason or ""
                running.energy = _energy_since(self.energy_totals(), self._energy_t0)
                self.events.emit(self.sig.t_s, "step_end", step=running.name, verdict="aborted")
                self.board.step_state(running.name, "stopping")  # the display: the controlled stop is under way
            try:
                verdict, reason = self._stop_safely(reaction, verdict, reason)
            finally:
                bench.close()
                self.events.emit(self.sig.t_s, "run_end", verdict=verdict)
                self._final_snapshot(running)
        timing = self.options.pacer.statistics() if hasattr(self.options.pacer, "statistics") else None
        return RunResult(self.plan, verdict, reason, self.sig.t_s, steps, self.monitors.records,
                         self.recorder.rows, self.options.noise, self.world.dyno, bench.info.calibration, timing,
                         bench.frames, list(self.interpreter.calibrations), operator=self.console.log,
                         energy=_energy_since(self.energy_totals(), (None, None)))

    def _final_snapshot(self, running: StepResult | None) -> None:
        """The display's last picture: the stopped step with its verdict, the rollers at rest."""
        if running is not None and running.verdict == "aborted":
            self.board.step_state(running.name, "aborted")
        self.board.statement = "rollers at rest"
        if self._observer is not None:
            self.publish()

    def _stop_safely(self, reaction: str, verdict: str, reason: str | None) -> tuple[str, str | None]:
        """The controlled stop; if it fails (the bench's own limit, or the bench lost during it), the
        run is aborted and the emergency stop is tried."""
        try:
            self._controlled_stop(reaction)
        except Exception as e:
            why = e.reason if isinstance(e, RunAborted) else f"{type(e).__name__}: {e}"
            verdict, reason = "aborted", reason or why
            self.events.emit(self.sig.t_s, "abort", reason=why)
            try:
                self._controlled_stop("emergency")
            except Exception:
                pass  # nothing more this side can do: the bench's own protection takes over
        return verdict, reason


__all__ = ["Runner", "RunOptions", "RunResult"]


def _energy_since(now: tuple, then: tuple) -> dict | None:
    """result.json's energy between two moments (a step's start and end; (None, None): the run's start)."""
    return energy_dict(*(None if n is None else since(n, t) for n, t in zip(now, then)))
