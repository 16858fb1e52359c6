"""The dyno peer: the virtual bench's physics behind the shipped DBC, answering on a python-can bus.

`maneuver dyno-sim` runs it as its own process, so the CAN adapter is tested against a real peer
over a real bus. It steps its physics once per host command (so a host that is paced in real time
paces the peer too), answers with a measurement (and with a status frame on the status's DBC cycle, or
at once when it changes), and keeps its own watchdog: if the host falls silent for `host_timeout_ms`,
or asks for an emergency stop, it ramps the rollers down at `emergency_decel_mps2` on its own clock and
reports the fault. docs/can.md.

Free-running (`--free-running HZ`): the peer steps its physics on its own clock instead, HZ times
a second of wall time (times `time_scale`, to test faster than real time), each period drawn with
its own jitter; a host command only sets the set points the next steps use, and is answered at once
with the latest measurement. A host that falls behind finds the rollers where the dyno's clock took
them, as on a real bench.

Faults can be injected for tests and for playing the peer by hand: each at a time of the peer's
simulated clock (see FAULTS).
"""

from __future__ import annotations

import math
import os
import random
import threading
import time

import can

from maneuver.bench import can_protocol as cp
from maneuver.bench.virtual import VirtualBench
from maneuver.bench.virtual4 import VirtualMultiRollerBench
from maneuver.model.benches import LAYOUTS
from maneuver.model.constants import default_physics_step
from maneuver.params.bench import Bench as BenchParams
from maneuver.sim.car import CarOnRollers, FourWheelCar

#: fault name -> what the peer does from its time on
FAULTS = {
    "silence": "stop sending (frames lost)",
    "stall_alive": "keep sending measurements with a frozen alive counter",
    "fault_bit": "report a drive fault in DYNO_STATUS",
    "no_status": "stop sending DYNO_STATUS (the measurements go on)",
    "nan_force": "send NaN as the load-cell force",
    "range_force": "send a load-cell force beyond the DBC's range",
    "garbage": "send a burst of random frames, some with the measurement's identifier and a wrong length",
    "exit": "end the peer's process at once, as if killed",
}

#: before the first command, 'ready' is said this often, whatever the host watchdog's length
READY_EVERY_S = 0.1


class DynoPeer:
    def __init__(self, params: BenchParams, vehicle, bus: can.BusABC, dt: float, seed: int = 0, noise: bool = True,
                 faults: dict[str, float] | None = None, dbc=None):
        """`dt`: the physics step per command served (lockstep), or of the peer's own clock (FreeRunning)."""
        link = params.can
        h = default_physics_step(dt)  # the rig's drive loop and plant, as the virtual bench's by default
        multi = LAYOUTS[params.layout].per_axle
        self.n = LAYOUTS[params.layout].rollers
        self.proto = cp.Protocol(dbc or cp.dbc_path(link.dbc), rollers=self.n)
        if multi:  # a 4x4 or 4x2 bench: the multi-roller rig with the car's four wheels on it
            self.vb = VirtualMultiRollerBench(params, FourWheelCar(vehicle), dt, seed, noise, physics_dt=h)
        else:
            self.vb = VirtualBench(params, CarOnRollers(vehicle) if vehicle is not None else None, dt, seed, noise,
                                   physics_dt=h)
        self._pending: dict[int, tuple] = {}  # roller -> its HOST_CMD values of this step
        self.bus = bus
        self.dt = dt
        self.host_timeout_s = link.host_timeout_ms / 1000.0
        self.decel = link.emergency_decel_mps2
        self.faults = dict(faults or {})
        self.t = 0.0  # the peer's simulated time: one dt per command served (or per step of its own ramp)
        self.alive = 0
        self.fault = cp.FAULT_NONE
        self.estop = False
        self.mode = cp.MODE_IDLE
        self.commands = 0
        self._rng = random.Random(seed)
        self._garbage_sent = False
        self._robot = False  # a driver robot on the bus (ROBOT_CMD) works the car's actuators
        self.measured_under = 0  # the AliveCounter of the command the next measurement was taken under
        # DYNO_STATUS goes out every status_cycle_s of the peer's time, and at once when what it says changes
        self._status_said: tuple | None = None
        self._status_due = 0.0

    def _due(self, name: str) -> bool:
        at = self.faults.get(name)
        return at is not None and self.t >= at

    def _send(self, msg: can.Message) -> None:
        if self.faults and self._due("silence"):
            return
        try:
            self.bus.send(msg)
        except can.CanError:
            pass  # a full or broken bus: the host's watchdog will say so

    def _reply(self) -> None:
        vb = self.vb
        cells, speeds = self._measured_cells(), vb.speeds
        fault = self.fault
        if self.faults:  # (only asked for in tests and by hand: each looked at, on each reply)
            fault = self._injected(cells)
        else:
            self.alive = (self.alive + 1) % cp.ALIVE_MOD
        saturated = vb.force_saturated
        proto, alive = self.proto, self.alive
        for r in range(self.n):
            self._send(proto.measurement(r, cells[r], speeds[r], alive, saturated, self.measured_under))
        car = vb.car
        if car is not None and car.pt is not None:
            self._send(proto.vehicle_state(car.pt, alive))
        self._status(fault, alive)

    def _status(self, fault: int, alive: int) -> None:
        """DYNO_STATUS if it is due (its DBC cycle) or says something new: the host hears a fault at once."""
        standstill = self._top_speed() <= 1e-3
        said = (fault, self.estop, standstill, self.mode)
        if said == self._status_said and self.t < self._status_due - 1e-9:
            return
        if self.faults and self._due("no_status"):
            return
        self._status_said, self._status_due = said, self.t + self.proto.status_cycle_s
        self._send(self.proto.status_frame(True, fault, self.estop, standstill, self.mode, alive))

    def _injected(self, cells: list[float]) -> int:
        """The faults due by now, on the reply being made (its load cells); moves the alive counter
        unless it is to stall; -> the fault code to report."""
        if self._due("exit"):
            os._exit(3)
        if self._due("garbage") and not self._garbage_sent:
            self._garbage_sent = True
            for _ in range(50):
                ident = self._rng.choice([self.proto.meas[0].frame_id, self._rng.randrange(0, 0x800)])
                data = bytes(self._rng.randrange(256) for _ in range(self._rng.randrange(0, 9)))
                self._send(can.Message(arbitration_id=ident, data=data, is_extended_id=False))
        if self._due("nan_force"):
            cells[0] = math.nan
        elif self._due("range_force"):
            cells[0] = 40000.0
        if not self._due("stall_alive"):
            self.alive = (self.alive + 1) % cp.ALIVE_MOD
        return cp.FAULT_DRIVE if self._due("fault_bit") else self.fault

    def _measured_cells(self) -> list[float]:
        return list(self.vb.cells)

    def _top_speed(self) -> float:
        return max(self.vb.v) if self.n > 1 else self.vb.true_speed_mps

    def _apply(self, cmds: list[tuple]) -> None:
        """Every roller's HOST_CMD values (cp.CMD_SIGNALS: set speed, set acceleration, set force, ...)."""
        vb = self.vb
        if self.n > 1:  # per-roller speed control (the multi-roller rig has no force control)
            if self.mode == cp.MODE_SPEED:
                vb.step_each([float(c[0]) for c in cmds], [float(c[1]) for c in cmds])
            else:
                vb.step_each(list(vb.v), [0.0] * self.n)
            return
        v = cmds[0]
        if self.mode == cp.MODE_SPEED:
            vb.step(float(v[0]), float(v[1]))
        elif self.mode == cp.MODE_FORCE:
            vb.step_force(float(v[2]))
        else:  # idle: the machine is torque-free
            vb.step_force(0.0)

    def _actuate(self, v: tuple) -> None:
        """The driver robot's actuators on the simulated car (ROBOT_CMD's values, cp.ROBOT_SIGNALS)."""
        car = self.vb.car
        if car is None or car.pt is None:
            return
        pedal, brake, clutch, gear, manual_gear, _alive = v
        pt = car.pt
        pt.pedal = float(pedal)
        pt.clutch = float(clutch)
        car.brake = float(brake)
        car.set_gear(int(gear))
        if hasattr(pt, "manual_gear"):
            pt.manual_gear = int(manual_gear) or None

    def _hold_brakes(self, v: dict) -> None:
        """BRAKE_HOLD: a pressure held on each wheel's brake (`set brake`), where the car has four
        wheels on rollers."""
        car = self.vb.car
        if car is not None and hasattr(car, "extra_brake"):
            for i, w in enumerate(("FL", "FR", "RL", "RR")):  # in place: the car's array of doubles
                car.extra_brake[i] = float(v[f"Pressure{w}"])

    def _safe_step(self) -> None:
        """One step of the peer's own ramp to rest (emergency stop, or a host gone silent)."""
        if self.n > 1:
            targets = [max(0.0, v - self.decel * self.dt) for v in self.vb.v]
            self.vb.step_each(targets, [-self.decel if x > 0.0 else 0.0 for x in targets])
        else:
            target = max(0.0, self.vb.true_speed_mps - self.decel * self.dt)
            self.vb.step(target, -self.decel if target > 0.0 else 0.0)
        self.t += self.dt

    def serve(self, stop: threading.Event | None = None, idle_exit_s: float | None = None) -> None:
        """Answer the host until `stop` is set, or (idle_exit_s) the host has been gone that long."""
        self.vb.open()
        silent_since = time.perf_counter()
        while stop is None or not stop.is_set():
            # the watchdog counts from the last command, so polling more often than it does not shorten it
            msg = self.bus.recv(self.dt if (self.estop or self.fault) else min(self.host_timeout_s, READY_EVERY_S))
            now = time.perf_counter()
            if msg is None:
                self._on_silence(now - silent_since)
                if idle_exit_s is not None and now - silent_since > idle_exit_s:
                    break
            elif self._on_frame(msg):
                silent_since = now
        self.vb.close()

    def _on_silence(self, silent_s: float) -> None:
        """No frame within the wait: the host's watchdog, the ramp to rest, or 'ready' before a host."""
        if self.commands and not self.fault and silent_s >= self.host_timeout_s:
            self.fault = cp.FAULT_HOST_WATCHDOG  # the host is gone: bring the rollers to rest
        if self.fault or self.estop:
            self._safe_step()
            self._reply()
        elif not self.commands:
            self._send(self.proto.status_frame(True, cp.FAULT_NONE, False, True, cp.MODE_IDLE, self.alive))

    def _on_frame(self, msg: can.Message) -> bool:
        """A frame from the bus; -> True if it was a roller command (the host is alive)."""
        try:
            kind = self.proto.known(msg)
        except ValueError:
            return False
        if kind is None:
            return False
        tag, r, codec = kind
        if tag == cp.ROBOT:
            self._robot = True
            self._actuate(codec.decode(msg.data))
            return False
        if tag == cp.OTHER and msg.arbitration_id == self.proto.brake_hold.frame_id:
            self._hold_brakes(self.proto.decode(msg)[1])  # not a fixed frame of every step: cantools
            return False
        if tag != cp.CMD:
            return False
        self._pending[r] = codec.decode(msg.data)
        if len(self._pending) == self.n:  # every roller's command of this step first
            self._serve_step()
        return True

    def _serve_step(self) -> None:
        """Every roller's command of a step is in: step the rig (or its ramp to rest) and answer."""
        cmds = [self._pending[j] for j in range(self.n)]
        self._pending = {}
        self.commands += 1
        v = cmds[0]
        if any(c[6] for c in cmds):  # EStop
            self.estop = True
        if not self._robot:
            self.vb.set_gear(int(v[4]))  # no robot on the bus: the command's gear actuator
        if self.estop or self.fault:
            self._safe_step()
        else:
            self.mode = int(v[3])
            self._apply(cmds)
            self.t += self.dt
        self.measured_under = int(v[5])  # stepped under this command, then measured
        self._reply()


class FreeRunningPeer(DynoPeer):
    """The dyno on its own clock: physics every 1/rate_hz s of the peer's time, each period of the
    wall clock drawn within +-jitter of its nominal length; host commands set the set points, and
    each step's set of commands is answered at once with the latest measurement."""

    def __init__(self, params: BenchParams, vehicle, bus: can.BusABC, rate_hz: float, seed: int = 0,
                 noise: bool = True, faults: dict[str, float] | None = None, time_scale: float = 1.0,
                 jitter: float = 0.1, dbc=None):
        super().__init__(params, vehicle, bus, 1.0 / rate_hz, seed, noise, faults, dbc)
        self.time_scale, self.jitter = time_scale, jitter
        self._clock = random.Random(seed + 1)  # the peer's own jitter, apart from the load cell's noise
        self._cmds: list[tuple] | None = None  # the set points in force (HOST_CMD values, cp.CMD_SIGNALS)
        self._cmd_t = 0.0  # the peer's time of the last command, and the period between commands
        self._cmd_period = 0.01
        self.steps = 0
        self.late = 0  # times the clock fell 100 periods behind the wall clock (a loaded machine)
        self._latest = 0  # the AliveCounter of the latest command received
        self._cell_sum = [0.0] * self.n  # each load cell summed over the steps since the last answer
        self._cell_n = 0

    def serve(self, stop: threading.Event | None = None, idle_exit_s: float | None = None) -> None:
        self.vb.open()
        period = self.dt / self.time_scale  # wall seconds per physics step
        next_step = last_cmd = self.wall0 = time.perf_counter()
        while stop is None or not stop.is_set():
            now = time.perf_counter()
            if now >= next_step:
                self._own_step(now - last_cmd)
                next_step += period * (1.0 + self.jitter * (2.0 * self._clock.random() - 1.0))
                if now - next_step > 100 * period:  # far behind (a loaded machine): do not race to catch up
                    next_step = now
                    self.late += 1
                continue
            msg = self.bus.recv(min(next_step - now, 0.05))
            if msg is not None and self._on_frame(msg):
                last_cmd = time.perf_counter()
            elif idle_exit_s is not None and time.perf_counter() - last_cmd > idle_exit_s:
                break
        self.vb.close()

    def clock_report(self) -> str:
        wall = time.perf_counter() - self.wall0
        return (f"free-running: {self.steps} steps of {self.dt * 1e3:g} ms in {wall:.2f} s of wall time "
                f"({self.steps / wall / self.time_scale if wall > 0 else 0:.0f} Hz of its clock, asked "
                f"{1.0 / self.dt:g}); fell behind {self.late} times")

    def _own_step(self, silent_wall_s: float) -> None:
        """One period of the dyno's clock: its watchdog, then the ramp to rest or the set points."""
        self.measured_under = self._latest  # this step's measurement is taken under the latest command
        if self.commands and not self.fault and silent_wall_s * self.time_scale >= self.host_timeout_s:
            self.fault = cp.FAULT_HOST_WATCHDOG
        self.steps += 1
        if self.estop or self.fault:
            self._safe_step()
            if self.steps % max(1, round(0.01 / self.dt)) == 0:
                self._reply()  # the host, if it still listens, hears why (every 10 ms of the peer's time)
            return
        if self._cmds is not None:
            self._apply(self._ramped(self._cmds))
            for r, f in enumerate(self.vb.cells):
                self._cell_sum[r] += f
            self._cell_n += 1
        elif self.steps % max(1, round(0.01 / self.dt)) == 0:  # no host yet: ready, every 10 ms
            self._send(self.proto.status_frame(True, cp.FAULT_NONE, False, True, cp.MODE_IDLE, self.alive))
        self.t += self.dt

    def _ramped(self, cmds: list[tuple]) -> list[tuple]:
        """In speed control the set point moves between two commands along SetAccel, as a dyno's
        set-point interpolation does: it reaches SetSpeed one command period after the command came
        (where the host's road model has it), and stays there if the next one is late."""
        if self.mode != cp.MODE_SPEED:
            return cmds
        since = self.t - self._cmd_t - self._cmd_period
        if since >= 0.0:  # there, and the next command late: held, without the ramp's feedforward
            return [(float(c[0]), 0.0) + tuple(c[2:]) for c in cmds]
        return [(max(0.0, float(c[0]) + float(c[1]) * since),) + tuple(c[1:]) for c in cmds]  # SetSpeed, SetAccel

    def _measured_cells(self) -> list[float]:
        """Each load cell's mean over the dyno's steps since its last answer (its measuring chain
        averages between two frames, as an anti-aliasing filter does), or the latest if none."""
        if not self._cell_n:
            return list(self.vb.cells)
        cells = [f / self._cell_n for f in self._cell_sum]
        self._cell_sum = [0.0] * self.n
        self._cell_n = 0
        return cells

    def _serve_step(self) -> None:
        """A host's set of commands: the set points from now on, answered with the state now."""
        cmds = [self._pending[j] for j in range(self.n)]
        self._pending = {}
        if self.commands:  # the host's period, as the dyno's clock measures it
            self._cmd_period = min(max(self.t - self._cmd_t, self.dt), 0.1)
        self._cmd_t = self.t
        self.commands += 1
        if any(c[6] for c in cmds):  # EStop
            self.estop = True
        if not self._robot:
            self.vb.set_gear(int(cmds[0][4]))  # Gear
        if not (self.estop or self.fault):
            self.mode = int(cmds[0][3])  # Mode
            self._cmds = cmds
        self._reply()  # what its steps since the last command measured, under the one then in force
        self._latest = int(cmds[0][5])  # AliveCounter: the command in force from the next step on
