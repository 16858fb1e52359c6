"""The bench procedures' statements (docs/procedures.md): loss calibration on unloaded rollers,
the dyno setting, and another car on the rollers. Same lifecycle as every action (actions.py)."""

from __future__ import annotations

from maneuver.analysis.coastdown import band_edges
from maneuver.model import sequence as m
from maneuver.procedures import calibration as cal
from maneuver.procedures.road_load_setting import adjusted
from maneuver.model.constants import DEFAULT_BAND_WIDTH_MPS, RUN_UP_MPS
from maneuver.scheduler.actions.base import DEFAULT_MOTION_TIMEOUT_S, SPEED_REACHED_MPS, Action, Status
from maneuver.scheduler.actions.coastdown import BandTimer
from maneuver.sim.roadload import KMH_PER_MPS, Coefficients

SETTLE_S = 3.0  # after a speed change, before anything is measured


def _lab(q: m.Quantity | None, factor: float) -> float:
    """An SI coefficient as written (N, N/(km/h), N/(km/h)^2) back in the lab's units."""
    return 0.0 if q is None else q.value / factor


class CalibrateCoastdown(Action):
    """Mode 1: motor the unloaded rollers above V1, impose the constant force, time the bands."""

    def __init__(self, node: m.CalibrateCoastdown, label: str):
        self.node, self.label = node, label
        width = node.band_width.value if node.band_width else DEFAULT_BAND_WIDTH_MPS
        self.timer = BandTimer(band_edges(node.v_start.value, node.v_end.value, width))
        self.timeout_s = node.timeout.value if node.timeout else DEFAULT_MOTION_TIMEOUT_S

    def start(self, ctx) -> None:
        self._stage = "run-up"
        self._since = None
        self._cell_sum = 0.0
        self._cell_n = 0
        ctx.motor_to(self.node.v_start.value + RUN_UP_MPS, ctx.info.motoring_accel_mps2)

    def update(self, ctx) -> Status:
        sig = ctx.sig
        if self._stage == "run-up":
            if abs(sig.speed_mps - (self.node.v_start.value + RUN_UP_MPS)) <= SPEED_REACHED_MPS:
                self._since = sig.t_s if self._since is None else self._since
                if sig.t_s - self._since >= SETTLE_S:
                    self._stage = "coastdown"
                    self.timer.start(sig.speed_mps, sig.t_s)
                    ctx.brake_with(self.node.brake_force.value)
            return Status.RUNNING
        if self.timer.i > 0:  # the imposed force as the load cell measures it, over the timed bands
            self._cell_sum += sig.load_cell_N
            self._cell_n += 1
        return Status.SUCCEEDED if self.timer.observe(sig.speed_mps, sig.t_s) else Status.RUNNING

    def end(self, ctx, status: Status) -> None:
        ctx.motor_to(ctx.sig.speed_mps, ctx.info.motoring_accel_mps2)  # speed control again
        if status is not Status.SUCCEEDED:
            return
        f_b = self._cell_sum / self._cell_n
        n = self.node
        ctx.set_calibration(cal.from_coastdown(
            self.timer.edges, self.timer.band_times(), f_b, ctx.info.roller_mass_kg,
            f"mode 1: coastdown {n.v_start.text} to {n.v_end.text} against {n.brake_force.text} "
            f"(measured {f_b:.2f} N)"))


class CalibrateSpeeds(Action):
    """Mode 2: hold the unloaded rollers at each speed and average the force that keeps them there."""

    DWELL_S = 10.0

    def __init__(self, node: m.CalibrateSpeeds, label: str):
        self.node, self.label = node, label
        lo, hi, step = node.v_low.value, node.v_high.value, node.step.value
        count = int((hi - lo) / step + 1e-9)
        self.speeds = [lo + i * step for i in range(count + 1)]
        if hi - self.speeds[-1] > 1e-9:
            self.speeds.append(hi)
        self.dwell = node.dwell.value if node.dwell else self.DWELL_S
        if node.timeout:
            self.timeout_s = node.timeout.value
        else:
            self.timeout_s = len(self.speeds) * (self.dwell + SETTLE_S + 30.0) + hi / 0.5

    def start(self, ctx) -> None:
        self._i = 0
        self.points: list[tuple[float, float]] = []
        self._go(ctx)

    def _go(self, ctx) -> None:
        self._since = None
        self._sum = 0.0
        self._n = 0
        ctx.motor_to(self.speeds[self._i], ctx.info.motoring_accel_mps2)

    def update(self, ctx) -> Status:
        sig = ctx.sig
        v = self.speeds[self._i]
        if self._since is None:
            if abs(sig.speed_mps - v) <= SPEED_REACHED_MPS:
                self._since = sig.t_s
            return Status.RUNNING
        held = sig.t_s - self._since
        if held < SETTLE_S:
            return Status.RUNNING
        self._sum += sig.load_cell_N
        self._n += 1
        if held < SETTLE_S + self.dwell - 1e-9:
            return Status.RUNNING
        # the machine drives the unloaded roller against its losses: F_p = -F_cell (braking positive)
        self.points.append((v * KMH_PER_MPS, -self._sum / self._n))
        self._i += 1
        if self._i == len(self.speeds):
            return Status.SUCCEEDED
        self._go(ctx)
        return Status.RUNNING

    def end(self, ctx, status: Status) -> None:
        if status is Status.SUCCEEDED:
            n = self.node
            ctx.set_calibration(cal.from_points(
                self.points, f"mode 2: {len(self.points)} speeds from {n.v_low.text} to {n.v_high.text}, "
                             f"{self.dwell:g} s each"))


class SetDyno(Action):
    def __init__(self, node: m.SetDyno, label: str):
        self.node, self.label = node, label

    def start(self, ctx) -> None:
        node = self.node
        target = ctx.target
        q = node.coefficients
        given = Coefficients(_lab(q[0], 1.0), _lab(q[1], KMH_PER_MPS), _lab(q[2], KMH_PER_MPS ** 2))
        if node.base == "target":
            c = target
        elif node.base == "zero":
            c = Coefficients(0.0, 0.0, 0.0)
        elif node.base == "given":
            c = given
        elif node.base == "target minus":
            c = target - given
        else:  # target minus measured: the last coastdown measured the car's own losses
            fit = ctx.figures.fit
            if fit is None:
                self.failure = "no coastdown before it in the step has been fitted"
                return
            c = target - fit.coefficients
        ctx.set_dyno(c, self.label)


class AdjustDyno(Action):
    """RLS-2: set <- set - (measured - target), from the step's last coastdown."""

    def __init__(self, node: m.AdjustDyno, label: str):
        self.node, self.label = node, label

    def start(self, ctx) -> None:
        fit = ctx.figures.fit
        if fit is None:
            self.failure = "no coastdown before it in the step has been fitted"
            return
        ctx.set_dyno(adjusted(ctx.dyno, fit.coefficients, ctx.target), self.label)


class ChangeCar(Action):
    """Bring the rollers to rest, then another car stands on them."""

    def __init__(self, node: m.ChangeCar, label: str):
        self.node, self.label = node, label
        self.timeout_s = node.timeout.value if node.timeout else 300.0

    def start(self, ctx) -> None:
        ctx.shift(0)
        ctx.motor_to(0.0, ctx.info.stop_decel_mps2)

    def update(self, ctx) -> Status:
        if ctx.sig.speed_mps > 1e-3 or ctx.sig.set_speed_mps > 0.0:
            return Status.RUNNING
        ctx.change_car(ctx.car_for(self.node.path), self.node.path)
        return Status.SUCCEEDED
