"""The CAN bench adapter: the bench contract over a python-can bus, with the shipped DBC.

Each control step sends the roller's command (speed or force, the set point, an alive counter) and
waits for the dyno's answer: a measurement (load cell, encoder speed, its alive counter). The dyno's
status word comes on its own cycle (the DBC's) and at once when it changes. A receive watchdog stands
behind every answer. Any of these faults the bench at once:
- no valid measurement within `watchdog_ms`;
- no status for three of its cycles (status watchdog);
- an alive counter that stops moving;
- a status with its fault or e-stop bit;
- a value that is NaN or outside the DBC's range;
- a malformed frame of a known message.
The runner then takes the bench to a safe state: an emergency stop if the dyno still listens, and
the dyno's own watchdog if it does not. docs/can.md.
"""

from __future__ import annotations

import math
import time
from pathlib import Path

import can

from maneuver.bench import can_protocol as cp
from maneuver.bench.can_car import RemoteCar
from maneuver.bench.contract import Bench, bench_info
from maneuver.errors import BenchFault, BenchInitError
from maneuver.model.benches import BENCH_KINDS
from maneuver.params.bench import Bench as BenchParams


MAX_MEASUREMENT_LAG = 8  # commands; a dyno answers under the last one or the one before (docs/can.md)
STATUS_CYCLES = 3  # DYNO_STATUS cycles without one before the bench is faulted (the status watchdog)


class CanBench(Bench):
    KIND = BENCH_KINDS["can"]

    def __init__(self, params: BenchParams, car=None, dt: float = 0.01, seed: int = 0, noise: bool = True,
                 physics_dt: float | None = None, bus: can.BusABC | None = None, base: Path | None = None):
        if params.can is None:
            raise BenchInitError(f"the bench '{params.name}' has kind 'can' but no [can] table")
        self._layout(params)  # a single axle has one roller; a 4x4 or 4x2 bench one per wheel or per axle
        self.params = params
        self.link = params.can
        self.dt = dt
        n = self.n = self.layout.rollers
        self.proto = cp.Protocol(cp.dbc_path(self.link.dbc, base), rollers=n)
        self.info = bench_info(params)
        self.bus = bus
        self._own_bus = bus is None
        # the car on a real bench is real: the host keeps only a mirror the driver robot works on
        vehicle = getattr(car, "vehicle", None)
        self.car = RemoteCar(vehicle, n > 1) if vehicle is not None and vehicle.drivable else None
        self._alive_robot = 0
        self._brakes_sent = [0.0, 0.0, 0.0, 0.0]  # the held brake pressures the dyno has (BRAKE_HOLD)
        self._alive_vehicle: int | None = None
        self._alive_rx: list[int | None] = [None] * n
        self.speeds = [0.0] * n  # encoder speed of each roller
        self.cells = [0.0] * n  # load cell of each roller
        self.faulted: str | None = None
        self.frames = {"sent": 0, "received": 0, "unknown": 0}
        self._watchdog_s = self.link.watchdog_ms / 1000.0
        # the status watchdog: STATUS_CYCLES of the status's cycle of the run's time (commands) without one
        # faults the bench. The run's time, not the wall clock's: a dyno in lockstep lives in it, a real one
        # paced in real time lives in both, and an unpaced host would otherwise send thousands of commands
        # before the wall clock's 300 ms were over
        # (commands a cycle rounded up: never less than three cycles, whatever the timestep)
        self._status_cmds = STATUS_CYCLES * max(1, math.ceil(self.proto.status_cycle_s / dt - 1e-9))
        self._k = self._status_k = 0  # commands sent; when the last status came
        self._alive_tx = 0
        # the set accelerations sent with each alive counter: a measurement names the command it was
        # taken under (CmdCounter), and the road model pairs its load cell with that command's (XIL-1)
        self._sent_accels: list[list[float]] = [[0.0] * n for _ in range(cp.ALIVE_MOD)]
        # per roller: the set acceleration while it was measured (None: the DBC has no CmdCounter)
        self.accels_in_force = [0.0] * n if self.proto.cmd_counter else None
        self._gear = 0
        self.force_saturated = False
        self.speed_mps = 0.0
        self.load_cell_N = 0.0
        self.distance_m = 0.0

    @property
    def vehicle(self):
        """The car as the driver robot reaches it (its actuators over ROBOT_CMD), or None."""
        return self.car

    # ---- contract
    def open(self) -> None:
        if self.bus is None:
            try:
                self.bus = cp.open_bus(self.link)
            except Exception as e:  # python-can raises many kinds for a missing interface or device
                self._fault(f"cannot open the CAN bus ({self.link.interface}, {self.link.channel}): {e}")
        deadline = time.perf_counter() + self.link.startup_timeout_s
        while True:  # wait for the dyno to say it is ready
            remaining = deadline - time.perf_counter()
            if remaining <= 0.0:
                self._fault(f"no ready DYNO_STATUS within {self.link.startup_timeout_s:g} s of opening the bus")
            try:
                msg = self.bus.recv(remaining)
            except (can.CanError, OSError) as e:
                self._fault(f"the CAN bus failed while receiving: {e}")
            kind = self._known(msg) if msg is not None else None
            if kind is not None and kind[0] == cp.STATUS:
                v = kind[2].decode(msg.data)
                self._check_status(v)
                if v[0]:  # Ready
                    break
        self._heard_status()

    def set_gear(self, gear: int) -> None:
        self._gear = gear

    def step(self, set_speed_mps: float, set_accel_mps2: float) -> None:
        n = self.n
        self._exchange(cp.MODE_SPEED, [set_speed_mps] * n, [set_accel_mps2] * n, [0.0] * n)

    def step_each(self, set_speeds: list[float], set_accels: list[float]) -> None:
        """Each roller its own set point (the per-wheel road model of a 4x4 or 4x2 bench)."""
        self._exchange(cp.MODE_SPEED, set_speeds, set_accels, [0.0] * self.n)

    def step_force(self, brake_force_N: float) -> None:
        n = self.n
        self._exchange(cp.MODE_FORCE, list(self.speeds), [0.0] * n, [brake_force_N / n] * n)

    def emergency_stop(self) -> bool:
        """Ask the dyno for an emergency stop (a few frames, whatever the bus does): a dyno stops by
        itself on it, or on its own watchdog when the bus is gone."""
        for _ in range(3 if self.bus is not None else 0):
            try:
                self._send(cp.MODE_IDLE, [0.0] * self.n, [0.0] * self.n, [0.0] * self.n, estop=True)
            except (can.CanError, OSError):
                break
        return True

    def close(self) -> None:
        """Machine torque-free, and the bus released; safe to call twice."""
        if self.bus is None:
            return
        if self.faulted is None:
            try:
                self._send(cp.MODE_IDLE, [0.0] * self.n, [0.0] * self.n, [0.0] * self.n)
            except (can.CanError, OSError):
                pass
        if self._own_bus:
            self.bus.shutdown()
        self.bus = None

    # ---- the exchange of one control step
    def _send(self, mode: int, speeds: list[float], accels: list[float], forces: list[float],
              estop: bool = False) -> None:
        """One command per roller, all with this step's alive counter."""
        self._alive_tx = (self._alive_tx + 1) % cp.ALIVE_MOD
        self._sent_accels[self._alive_tx] = list(accels)
        for r in range(self.n):
            self.bus.send(self.proto.command(r, mode, speeds[r], accels[r], forces[r], self._gear, self._alive_tx,
                                             estop))
            self.frames["sent"] += 1

    def _fault(self, reason: str) -> None:
        self.faulted = reason
        raise BenchFault(f"bench fault: {reason}")

    def _known(self, msg: can.Message):
        """A received frame, counted: (what it is, its roller, its codec), or None if unknown."""
        self.frames["received"] += 1
        try:
            kind = self.proto.known(msg)
        except ValueError as e:
            self._fault(f"malformed frame: {e}")
        if kind is None:
            self.frames["unknown"] += 1
        return kind

    def _check_status(self, v: tuple) -> None:
        """A DYNO_STATUS's values (cp.STATUS_SIGNALS)."""
        _ready, fault, estop, _standstill, _mode, _alive, code = v
        if fault:
            code = int(code)
            self._fault(f"the dyno reports a fault: {cp.FAULT_TEXT.get(code, f'code {code}')}")
        if estop:
            self._fault("the dyno reports an emergency stop")

    def _heard_status(self) -> None:
        self._status_k = self._k

    def _exchange(self, mode: int, speed: list[float], accel: list[float], force: list[float]) -> None:
        if self.faulted is not None:
            raise BenchFault(f"bench fault: {self.faulted}")
        self._k += 1
        try:
            if self.car is not None:  # the robot's actuators first: the dyno steps on the command
                self._alive_robot = (self._alive_robot + 1) % cp.ALIVE_MOD
                self.bus.send(self.proto.robot_command(self.car, self._alive_robot))
                self.frames["sent"] += 1
                if self.car.extra_brake != self._brakes_sent:  # only when `set brake` changes them
                    self._brakes_sent = list(self.car.extra_brake)
                    self.bus.send(self.proto.brake_hold_frame(self._brakes_sent, self._alive_robot))
                    self.frames["sent"] += 1
            self._send(mode, speed, accel, force)
        except (can.CanError, OSError) as e:
            self._fault(f"cannot send on the CAN bus: {e}")
        self._await_answers()
        if self._k - self._status_k > self._status_cmds:
            n = self._status_cmds
            self._fault(f"no DYNO_STATUS for {n} commands, {n * self.dt * 1000:g} ms of the run (status watchdog)")
        self.load_cell_N = sum(self.cells)
        self.speed_mps = sum(self.speeds) / self.n
        self.distance_m += self.speed_mps * self.dt

    def _await_answers(self) -> None:
        """Every roller's measurement (and the car's state) of this step, fresh, within the receive
        watchdog: the dyno has watchdog_ms from the command to answer (a step longer than that is the
        host's own pace, not a silent dyno)."""
        deadline = time.perf_counter() + self._watchdog_s
        self._stale = None
        need = set(range(self.n))  # the rollers still to answer this step
        need_vehicle = self.car is not None
        while need or need_vehicle:
            msg = self._receive(deadline, need)
            kind = self._known(msg) if msg is not None else None
            if kind is None:
                continue
            tag, r, codec = kind  # only the frames this step waits for are decoded
            if tag == cp.STATUS:
                self._check_status(codec.decode(msg.data))
                self._heard_status()
            elif tag == cp.VEHICLE:
                if need_vehicle and self._vehicle_state(codec.decode(msg.data)):
                    need_vehicle = False
            elif tag == cp.MEAS and r in need and self._measurement(r, codec.decode(msg.data)):
                need.discard(r)

    def _receive(self, deadline: float, need: set[int]) -> can.Message | None:
        """The next frame before the deadline; past it, the bench is faulted (receive watchdog) for the
        first of the rollers in `need` (or, none left, the car's state)."""
        remaining = deadline - time.perf_counter()
        if remaining <= 0.0:
            awaited = f"DYNO_MEAS_{min(need)}" if need else "VEHICLE_MEAS"
            what = (f"the alive counter of {awaited} stalled at {self._stale}" if self._stale is not None else
                    f"no valid {awaited}")
            self._fault(f"{what} for {self.link.watchdog_ms:g} ms (receive watchdog)")
        try:
            return self.bus.recv(remaining)
        except (can.CanError, OSError) as e:
            self._fault(f"the CAN bus failed while receiving: {e}")

    def _vehicle_state(self, v: tuple) -> bool:
        """A VEHICLE_MEAS's values (cp.VEHICLE_SIGNALS); -> True if it is a new one (its alive counter moved)."""
        alive = int(v[4])
        if alive == self._alive_vehicle:
            self._stale = alive
            return False
        self._alive_vehicle = alive
        self.car.update(v)
        return True

    def _measurement(self, r: int, v: tuple) -> bool:
        """A roller's DYNO_MEAS values (cp.MEAS_SIGNALS); -> True if it is a new, plausible one (faulted
        if implausible)."""
        cell, v_roll, alive, saturated, *under = v
        cell, v_roll = float(cell), float(v_roll)
        lo, hi = self.proto.load_cell_range
        if not math.isfinite(cell) or not lo <= cell <= hi:
            name = self.proto.meas[r].name
            self._fault(f"implausible load-cell force {cell!r} N in {name} (the DBC allows {lo:g}..{hi:g})")
        alive = int(alive)
        if alive == self._alive_rx[r]:
            self._stale = alive  # the same frame again: not an answer
            return False
        self._alive_rx[r] = alive
        self.cells[r] = cell
        self.speeds[r] = v_roll
        self.force_saturated = bool(saturated)
        if under:
            self._pair(r, int(under[0]))
        return True

    def _pair(self, r: int, under: int) -> None:
        """The set acceleration of the command this measurement names (CmdCounter). A dyno answers
        under the command just sent or the one before (two, after a stall of its own): one naming a
        command sent MAX_MEASUREMENT_LAG or more commands ago does not fill the signal, and a wrong
        pairing would put a stale inertia force into the road model (XIL-1), so the bench faults."""
        lag = (self._alive_tx - under) % cp.ALIVE_MOD
        if lag >= MAX_MEASUREMENT_LAG:
            self._fault(f"{self.proto.meas[r].name} names command {under}, sent {lag} commands ago: the dyno does "
                        "not fill CmdCounter (docs/can.md; a DBC without the signal pairs with the last command)")
        self.accels_in_force[r] = self._sent_accels[under][r]
