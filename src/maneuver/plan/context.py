"""The checker's state as it walks a sequence, and the checks every rule shares.

One Context is made per check and handed to every rule: it collects the errors (all of them, in
the order the sequence reads), knows the vehicle, the bench and the road load, and carries what one
statement leaves for the next (the speed the car was brought to, its gear, a coastdown seen). It is
also what a setting's check sees (maneuver.settings.CheckContext).
"""

from __future__ import annotations

import difflib
from collections.abc import Callable
from pathlib import Path
from typing import TypeVar

from maneuver import units
from maneuver.control.rls import max_inertia_ratio
from maneuver.errors import SourceError, SourceErrors, Span, located
from maneuver.model import sequence as m
from maneuver.model.benches import Layout
from maneuver.model.constants import DEFAULT_TIMESTEP_S
from maneuver.model.signals import FIGURES, PER_WHEEL, SIGNALS
from maneuver.params.bench import Bench as BenchParams
from maneuver.params.lab import Lab, Limits
from maneuver.params.vehicle import Vehicle
from maneuver.plan.files import OutsideRoots, Roots, gate, missing_hint, not_a_file, shown, wrong_kind
from maneuver.sim import road_profile

T = TypeVar("T")
_CAR_SIGNALS = frozenset({"gear", "target_speed", "pedal", "brake", "clutch", "engine_speed"})


def a(dimension: str) -> str:
    """'a speed', 'an acceleration', 'a rotational speed': a dimension's name in a message."""
    words = dimension.replace("_", " ")
    return f"an {words}" if words[:1] in "aeiou" else f"a {words}"


class Context:
    def __init__(self, seq: m.Sequence, lab: Lab | None = None):
        self.seq = seq
        self.base = Path(seq.path).parent  # what the sequence names is relative to its folder
        self.lab = lab or Lab()  # the operator's: allowed folders, benches, limits (params/lab.py)
        self.roots = Roots.of(seq.path, self.lab.allow)  # where the files it names may lie
        self.lab_limits: Limits | None = None  # the lab's limits file, once read
        self.errors: list[SourceError] = []
        self.dt = DEFAULT_TIMESTEP_S
        # the rig
        self.physical = False  # the road load in physical form
        self.unloaded = False  # 'vehicle none': the rollers turn without a car
        self.vehicle: Vehicle | None = None  # the plan's (a study's run's parameters applied)
        self.bench: BenchParams | None = None
        self.bench_name = ""
        self.layout_name: str | None = None  # as the bench file writes it
        self.layout: Layout | None = None  # its rollers (None: a layout no bench kind offers)
        self.capabilities: frozenset[str] = frozenset()
        # the walk through the steps
        self.car: Vehicle | None = None  # the car on the rollers at this point of the sequence
        self.cars: dict[str, Vehicle] = {}  # 'change car' paths as written
        self.step_car: dict[str, Vehicle | None] = {}
        self.step_coastdowns: dict[str, int] = {}
        self.last_speed: m.Quantity | None = None  # what the car is brought to before this statement
        self.gear = "neutral"  # "neutral" | "in gear": the robot's gear choice carries across steps
        self.coastdown_seen = False  # in this step, before this statement
        self.in_until = False

    # ---- reporting ------------------------------------------------------------------------------
    def error(self, span: Span, message: str, hint: str | None = None) -> None:
        """An error at a span: in the sequence's file, or where the span's origin says (a used file),
        with the origin's notes (the call, where a parameter's value was given)."""
        self.errors.append(located(span, self.seq.path, self.seq.source, message, hint))

    def collect(self, load: Callable[..., T], *args) -> T | None:
        """load(*args), or None with its errors (in a file the sequence names) kept."""
        try:
            return load(*args)
        except SourceErrors as e:
            self.errors.extend(e.errors)
        except SourceError as e:
            self.errors.append(e)
        return None

    # ---- the rig --------------------------------------------------------------------------------
    @property
    def single_axle(self) -> bool:
        """One roller under the driven axle."""
        return self.layout is not None and not self.layout.per_axle

    @property
    def per_axle(self) -> bool:
        """A roller per axle or per wheel: the road is simulated per wheel."""
        return self.layout is not None and self.layout.per_axle

    # ---- quantities -----------------------------------------------------------------------------
    def dim(self, q: m.Quantity | None, dimension: str, role: str) -> bool:
        if q is None or q.dimension == "same":  # the 0 of a comparison of two signals
            return True
        if q.dimension != dimension:
            examples = units.DIMENSION_EXAMPLES.get(dimension)
            want, got = a(dimension), a(q.dimension)
            if examples is None:  # 'gear' is a count: a number without a unit, which the language cannot write
                self.error(q.span, f"{role} must be {want}, got {q.text} ({got})",
                           f"{want} has no unit, so this comparison cannot be written yet")
            else:
                self.error(q.span, f"{role} must be {want} ({examples}), got {q.text} ({got})")
            return False
        return True

    def positive(self, q: m.Quantity | None, role: str) -> None:
        if q is not None and q.value <= 0.0:
            self.error(q.span, f"{role} must be greater than zero, got {q.text}")

    def duration(self, q: m.Quantity | None, role: str) -> None:
        """q, if given, is a time above zero."""
        if q is not None and self.dim(q, "time", role):
            self.positive(q, role)

    def timeout(self, q: m.Quantity | None) -> None:
        if self.dim(q, "time", "a timeout"):
            self.positive(q, "a timeout")

    def speed_ok(self, q: m.Quantity, role: str) -> None:
        """A speed the bench can reach."""
        if not self.dim(q, "speed", role):
            return
        limit_kmh, whose = self.speed_limit()
        if q.value < 0.0:
            self.error(q.span, f"{role} cannot be negative, got {q.text}")
        elif limit_kmh is not None and q.value > limit_kmh / 3.6 + 1e-9:
            self.error(q.span, f"{role} {q.text} exceeds {whose} of {limit_kmh:g} km/h")

    def speed_limit(self) -> tuple[float | None, str]:
        """The highest speed a set point may ask for, and whose limit it is: the bench's speed limit
        (the lab's, if lower), or a speed threshold of the lab's limits file that would stop the run
        below it. The bench file's own [safety] thresholds stay the run's backstop, not checked here."""
        if self.bench is None:
            return None, ""
        machine = self.bench.machine.speed_limit_kmh  # the lab's limits already applied (params/lab.py)
        lab = self.lab_limits
        if lab is None:
            return machine, "the bench's speed limit"
        whose = f"the lab's speed limit ({self.lab.limits})" if lab.speed_limit_kmh == machine else \
            "the bench's speed limit"
        levels = [(v, f"the lab's safety limit ('{name}', {self.lab.limits})") for name in ("hold", "stop", "emergency")
                  if (v := getattr(lab.safety.speed_kmh, name)) is not None]
        return min([(machine, whose)] + levels, key=lambda x: x[0])

    # ---- signals and conditions -----------------------------------------------------------------
    def signal(self, ref: m.SignalRef) -> str | None:
        """The dimension of a signal (a difference keeps it, a ratio has none), or None after an error."""
        if ref.op is not None:
            own = self.signal(m.SignalRef(ref.name, ref.absolute, ref.span))
            other = self.signal(ref.other)
            if own is None or other is None:
                return None
            if ref.op == "-" and own != other:
                self.error(ref.span, f"'{ref.label()}' subtracts {a(other)} from {a(own)}")
                return None
            return own if ref.op == "-" else "count"
        if "." in ref.name and ref.name.split(".")[0] in PER_WHEEL and not self.per_axle:
            self.error(ref.span, f"'{ref.name}' is a per-wheel signal: it needs a 4x4 or 4x2 bench; "
                                 f"'{self.bench_name}' is a {self.layout_name} bench")
            return None
        if self.unloaded and ref.name in _CAR_SIGNALS:
            self.error(ref.span, f"'{ref.name}' is a signal of the car, and with 'vehicle none' there is no car "
                                 "on the rollers")
            return None
        info = SIGNALS.get(ref.name)
        if info is None:
            close = difflib.get_close_matches(ref.name, list(SIGNALS), n=1, cutoff=0.5)
            self.error(ref.span, f"unknown signal '{ref.name}'",
                       f"did you mean '{close[0]}'?" if close else "known signals: " + ", ".join(SIGNALS))
            return None
        return info.dimension

    def figure(self, ref: m.SignalRef) -> str | None:
        info = FIGURES.get(ref.name)
        if info is None or ref.op is not None or ref.absolute:
            close = difflib.get_close_matches(ref.name, list(FIGURES), n=1, cutoff=0.5)
            self.error(ref.span, f"a 'repeat until' judges the step's figures; '{ref.label()}' is not one",
                       f"did you mean '{close[0]}'?" if close else
                       "figures: " + ", ".join(FIGURES) + ", and 'band_time within tolerance'")
            return None
        return info.dimension

    def condition(self, cond: m.Condition, figures: bool = False) -> None:
        """A condition on live signals, or (figures=True, a `repeat until`) on the step's figures."""
        if isinstance(cond, (m.AllOf, m.AnyOf)):
            for t in cond.terms:
                self.condition(t, figures)
            return
        if isinstance(cond, m.Not):
            self.condition(cond.term, figures)
            return
        if isinstance(cond, m.InTolerance):
            if not figures:
                self.error(cond.span, "'band_time within tolerance' is judged on coastdowns: it ends a "
                                      "'repeat until', not a statement")
            return
        dim = self.figure(cond.signal) if figures else self.signal(cond.signal)
        if dim is None:
            return
        qs = [cond.value] if isinstance(cond, m.Compare) else [cond.low, cond.high]
        for q in qs:
            self.dim(q, dim, f"'{cond.signal.name}' is {a(dim)}; the value it is compared with")
        if isinstance(cond, m.Between) and cond.low.value > cond.high.value:
            self.error(cond.span, f"between {cond.low.text} and {cond.high.text}: the first bound is the larger")

    # ---- what statements need of the rig --------------------------------------------------------
    def needs_driver(self, node, what: str) -> bool:
        """The driver robot can drive the car on the rollers (and there is one)."""
        veh = self.car
        if self.capabilities and "driver_robot" not in self.capabilities:
            self.error(node.span, f"{what} needs the driver robot, which the bench '{self.bench_name}' cannot "
                                  "reach: over CAN the bench drives the rollers, not the car",
                       "run it on a virtual bench; on this bench the car is motored and coasts (docs/can.md)")
            return False
        if veh is not None and not veh.drivable:
            self.error(node.span, f"{what} needs the driver robot, but the vehicle '{veh.name}' has no "
                                  f"[powertrain] and [brakes] in its file",
                       "the driver robot drives only a car whose powertrain is described (docs/vehicles.md)")
            return False
        return veh is not None

    def force_control(self, span: Span) -> None:
        """Force control needs a bench that offers it, a single axle, and an inertia it can simulate."""
        if "force_control" not in self.capabilities:
            self.error(span, f"the bench '{self.bench_name}' has no force control")
            return
        if not self.single_axle:
            self.error(span, f"force control is built for a single-axle bench; '{self.bench_name}' is a "
                             f"{self.layout_name} bench")
            return
        veh = self.car
        if veh is None or self.bench is None:
            return
        m_roll = self.bench.roller_mass_kg
        m_sim = veh.effective_mass_kg - veh.neutral_inertia_on_rollers_kg
        ratio = (m_sim - m_roll) / (m_roll + veh.neutral_inertia_on_rollers_kg)
        limit = max_inertia_ratio(self.dt)
        if ratio > limit:
            self.error(span, f"force control cannot simulate the inertia of '{veh.name}': {m_sim - m_roll:.0f} kg "
                             f"electrically on {m_roll:.0f} kg of rollers is {ratio:.2f} times their mass, above "
                             f"the stable limit of {limit:.2g} at this timestep (docs/physics.md RLS-1)",
                       "use speed control (the vehicle-in-the-loop simulation) for this car")

    # ---- files the sequence names ---------------------------------------------------------------
    def input_file(self, name: str, span: Span, what: str) -> Path | None:
        """A file named relative to the sequence's folder, inside the allowed roots (plan/files.py
        gate), or None after saying it is not there or not allowed."""
        try:
            path = gate(name, self.base, self.roots, what)
        except OutsideRoots as e:
            self.error(span, str(e), "give the folder with --allow-path DIR, or put the file in the project")
            return None
        problem = not_a_file(path)
        if problem == "not found":
            self.error(span, f"{what} not found: {shown(path)}",
                       missing_hint(path, "paths are relative to the sequence file's folder"))
            return None
        if problem is not None:
            self.error(span, wrong_kind(what, path, problem))
            return None
        return path

    def road_profile(self, name: str, span: Span) -> road_profile.RoadProfile | None:
        path = self.input_file(name, span, "road profile")
        return self.collect(road_profile.load, path) if path is not None else None
