"""Check everything before anything moves: resolve the vehicle and the bench, and validate every
statement's units, ranges and meaning. Returns a Plan, or raises every error found at once.
"""

from __future__ import annotations

import difflib
from dataclasses import dataclass, field
from pathlib import Path

from maneuver import cycles, units
from maneuver.dsl.parser import parse_file
from maneuver.bench import bench_factory
from maneuver.errors import ManeuverError, PluginNotFound, SequenceSemanticError, SourceError, SourceErrors, Span
from maneuver.model import sequence as m
from maneuver.model import variation as variation_m
from maneuver.model.signals import FIGURES, METRICS, PER_WHEEL, SIGNALS
from maneuver.params.bench import Bench as BenchParams
from maneuver.params import overrides
from maneuver.params.bench import load_bench, resolve_bench
from maneuver.params.vehicle import Vehicle, load_vehicle
from maneuver.sim import road_profile
from maneuver.sim.environment import ROLLING_MODELS
from maneuver.sim.powertrain import engine_rpm_at, road_speed_at
from maneuver.sim.tyre import SURFACES
from maneuver.control.rls import max_inertia_ratio
from maneuver.sim.roadload import Coefficients
from maneuver.procedures import calibration as calibration_file
from maneuver.procedures.corrections import REFERENCES
from maneuver.scheduler.procedure_actions import RUN_UP_MPS

DEFAULT_BENCH = "single_roller_2wd"
_CAR_SIGNALS = frozenset({"gear", "target_speed", "pedal", "brake", "clutch", "engine_speed"})
DEFAULT_TIMESTEP_S = 0.01
DEFAULT_RECORD_HZ = 10.0


@dataclass(frozen=True)
class Plan:
    """A checked sequence with everything it names resolved; what the runner executes."""

    sequence: m.Sequence
    vehicle: Vehicle | None  # None: unloaded rollers ('vehicle none')
    vehicle_path: str
    bench: BenchParams
    bench_ref: str
    timestep_s: float
    record_hz: float
    seed: int
    physics_step_s: float
    road_load: str = "coefficients"  # or "physical" (docs/physics.md PHY)
    control: str = "speed"  # or "force": classic road-load simulation (docs/physics.md RLS-1)
    calibration: Coefficients | None = None  # a saved parasitic-loss calibration, replacing the bench file's
    cars: dict = field(default_factory=dict)  # 'change car' paths (as written) -> Vehicle
    calibration_path: str | None = None  # as written (header or command line)
    checked: bool = False  # made by check_model: a real bench runs nothing else
    variation: dict = field(default_factory=dict)  # the varied vehicle parameters of this run of a study


class _Checker:
    def __init__(self, seq: m.Sequence):
        self.seq = seq
        self.errors: list[SourceError] = []
        self.physical = False
        self.layout: str | None = None
        self.bench_name = ""
        self.unloaded = False  # 'vehicle none': the rollers turn without a car
        self.car: Vehicle | None = None  # the car on the rollers at this point of the sequence
        self.cars: dict[str, Vehicle] = {}
        self.capabilities: frozenset[str] = frozenset()
        self.bench: BenchParams | None = None
        self.step_car: dict[str, Vehicle | None] = {}
        self.step_coastdowns: dict[str, int] = {}
        self.coastdown_seen = False
        self.in_until = False
        self.dt = DEFAULT_TIMESTEP_S

    def error(self, span: Span, message: str, hint: str | None = None) -> None:
        self.errors.append(SequenceSemanticError(self.seq.path, span, message, hint, source=self.seq.source))

    def dim(self, q: m.Quantity | None, dimension: str, role: str) -> bool:
        if q is None or q.dimension == "same":  # the 0 of a comparison of two signals
            return True
        if q.dimension != dimension:
            examples = units.DIMENSION_EXAMPLES.get(dimension)
            want, got = _a(dimension), _a(q.dimension)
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

    def signal(self, ref: m.SignalRef) -> str | None:
        """The dimension of a signal (a difference keeps it, a ratio has none), or None after an error."""
        if ref.op is not None:
            own = self.signal(m.SignalRef(ref.name, ref.absolute, ref.span))
            other = self.signal(ref.other)
            if own is None or other is None:
                return None
            if ref.op == "-" and own != other:
                self.error(ref.span, f"'{ref.label()}' subtracts {_a(other)} from {_a(own)}")
                return None
            return own if ref.op == "-" else "count"
        if "." in ref.name and ref.name.split(".")[0] in PER_WHEEL and self.layout not in ("4x4", "4x2"):
            self.error(ref.span, f"'{ref.name}' is a per-wheel signal: it needs a 4x4 or 4x2 bench; "
                                 f"'{self.bench_name}' is a {self.layout} bench")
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
            self.dim(q, dim, f"'{cond.signal.name}' is {_a(dim)}; the value it is compared with")
        if isinstance(cond, m.Between) and cond.low.value > cond.high.value:
            self.error(cond.span, f"between {cond.low.text} and {cond.high.text}: the first bound is the larger")


def check_sequence(path: str | Path, vehicle: str | Path | None = None, bench: str | None = None,
                   timestep_s: float | None = None, seed: int | None = None,
                   physics_step_s: float | None = None, calibration: str | Path | None = None,
                   variation: dict[str, float] | None = None) -> Plan:
    """Parse and check a sequence file; overrides come from the command line (or a batch)."""
    seq = parse_file(path)
    return check_model(seq, vehicle, bench, timestep_s, seed, physics_step_s, calibration, variation)


def _step_setting(c: "_Checker", q: m.Quantity | None, override: float | None, default: float, what: str) -> float:
    """A step from the file or the command line (which wins), between 0.1 ms and 100 ms."""
    value = default
    if q is not None and c.dim(q, "time", f"the {what}"):
        if not 1e-4 <= q.value <= 0.1:
            c.error(q.span, f"the {what} must lie between 0.1 ms and 100 ms, got {q.text}")
        else:
            value = q.value
    if override is not None:
        if not 1e-4 <= override <= 0.1:
            c.error(Span(1, 1, 1), f"the {what} must lie between 0.1 ms and 100 ms, got {override * 1e3:g} ms "
                                   "(from the command line)")
        else:
            value = override
    return value


def check_model(seq: m.Sequence, vehicle_override: str | Path | None = None, bench_override: str | None = None,
                timestep_s: float | None = None, seed: int | None = None,
                physics_step_s: float | None = None, calibration_override: str | Path | None = None,
                variation: dict[str, float] | None = None) -> Plan:
    """`variation`: vehicle parameters (table.key -> value) of one run of a study; without it, a
    study's own parameter sets are all checked."""
    c = _Checker(seq)
    base = Path(seq.path).parent

    # ---- settings: the control step, and the physics step of the plant (a whole fraction of it)
    dt = _step_setting(c, seq.timestep, timestep_s, DEFAULT_TIMESTEP_S, "timestep")
    c.dt = dt
    h = _step_setting(c, seq.physics_step, physics_step_s, dt, "physics step")
    if h > dt + 1e-12 or abs(dt / h - round(dt / h)) > 1e-6:
        span = seq.physics_step.span if (seq.physics_step is not None and physics_step_s is None) else Span(1, 1, 1)
        c.error(span, f"the physics step ({h * 1e3:g} ms) must divide the timestep ({dt * 1e3:g} ms) a whole "
                      "number of times")
        h = dt
    record_hz = DEFAULT_RECORD_HZ
    if seq.record_rate is not None and c.dim(seq.record_rate, "frequency", "the recording rate"):
        if not 0.0 < seq.record_rate.value <= 1.0 / dt + 1e-9:
            c.error(seq.record_rate.span, f"the recording rate must lie in (0, {1.0 / dt:g} Hz], "
                                          f"the control rate; got {seq.record_rate.text}")
        else:
            record_hz = seq.record_rate.value

    # ---- vehicle and bench
    veh: Vehicle | None = None
    vehicle_path = None
    if vehicle_override is not None:
        vehicle_path = str(vehicle_override)
    elif seq.vehicle is not None and seq.vehicle.value is None:
        c.unloaded = True  # 'vehicle none'
    elif seq.vehicle is not None:
        vehicle_path = str(base / seq.vehicle.value) if not Path(seq.vehicle.value).is_absolute() else seq.vehicle.value
    else:
        c.error(Span(1, 1, 1), "the sequence names no vehicle",
                'add a line such as: vehicle "../vehicles/sedan_1600.toml", or pass --vehicle FILE')
    if vehicle_path is not None:
        if not _is_file(vehicle_path) and vehicle_override is None and seq.vehicle is not None:
            c.error(seq.vehicle.span, f"vehicle file not found: {vehicle_path}",
                    "paths are relative to the sequence file's folder")
        else:
            try:
                veh = load_vehicle(vehicle_path)
            except SourceErrors as e:
                c.errors.extend(e.errors)
            except SourceError as e:
                c.errors.append(e)
    veh = _check_variation(c, veh, variation)

    bench_ref = bench_override or (seq.bench.value if seq.bench is not None else DEFAULT_BENCH)
    bench_params: BenchParams | None = None
    try:
        bench_path = resolve_bench(bench_ref, None if bench_override else base)
        if not _is_file(bench_path):
            raise PluginNotFound(f"bench file not found: {bench_path}")
        bench_params = load_bench(bench_path)
        layouts = getattr(bench_factory(bench_params.kind), "LAYOUTS", None)
        if layouts is not None and bench_params.layout not in layouts:
            raise PluginNotFound(f"the {bench_params.kind} bench has no layout '{bench_params.layout}'; "
                                 f"it offers: {', '.join(sorted(layouts))}")
    except PluginNotFound as e:
        span = seq.bench.span if (seq.bench is not None and not bench_override) else Span(1, 1, 1)
        c.error(span, str(e))
    except SourceErrors as e:
        c.errors.extend(e.errors)
    except SourceError as e:
        c.errors.append(e)

    # ---- the bench's speed controller must be stable at this step: with the encoder one step late,
    # a discrete PI on the roller's inertia needs Kp dt / m < 1 (docs/physics.md BENCH-2); keep 20 %
    if bench_params is not None:
        m_roll = bench_params.roller_mass_kg + (veh.neutral_inertia_on_rollers_kg if veh is not None else 0.0)
        dt_max = 0.8 * m_roll / bench_params.speed_controller.kp_N_per_mps
        if h > dt_max:
            which = seq.physics_step if seq.physics_step is not None else seq.timestep
            span = which.span if (which is not None and timestep_s is None and physics_step_s is None) \
                else Span(1, 1, 1)
            c.error(span, f"a physics step of {h * 1e3:g} ms is too long for the bench's speed controller: "
                          f"it is stable up to {dt_max * 1e3:.0f} ms",
                    "use a shorter timestep, or a 'physics step' that divides it")

    physical = seq.road_load is not None and seq.road_load.value == "physical"
    if not physical:
        _refuse_idle_parameters(c, variation)
    if bench_params is not None and bench_params.layout in ("4x4", "4x2") and not physical:
        c.error(seq.bench.span if seq.bench is not None else Span(1, 1, 1),
                f"the {bench_params.layout} bench simulates the road per wheel, in physical form",
                "add the header line: road load physical")
    if (bench_params is not None and bench_params.layout == "2wd_single_axle" and veh is not None
            and veh.physical is not None and veh.physical.driven_axle == "both"):
        c.error(seq.bench.span if seq.bench is not None else Span(1, 1, 1),
                f"the vehicle '{veh.name}' drives both axles: it needs a 4x2 or a 4x4 bench, not a single axle")
    if physical and veh is not None and veh.physical is None:
        c.error(seq.road_load.span, f"the vehicle '{veh.name}' has no [physical] table for a physical road load",
                "give cd, frontal_area_m2 and the rolling resistance in the vehicle file (docs/vehicles.md)")
    c.physical = physical
    c.layout = bench_params.layout if bench_params is not None else None
    c.bench_name = bench_params.name if bench_params is not None else ""
    c.bench = bench_params
    c.car = veh
    if bench_params is not None:
        c.capabilities = getattr(bench_factory(bench_params.kind), "CAPABILITIES", frozenset())
    if c.unloaded and (physical or (bench_params is not None and bench_params.layout != "2wd_single_axle")):
        c.error(seq.vehicle.span, "unloaded rollers ('vehicle none') are calibrated on a single-axle bench with "
                                  "the road load in coefficients")
    if bench_params is not None and bench_params.can is not None and dt >= bench_params.can.host_timeout_ms / 1000.0:
        which = seq.timestep.span if seq.timestep is not None and timestep_s is None else Span(1, 1, 1)
        c.error(which, f"a timestep of {dt * 1e3:g} ms leaves the dyno without a command for longer than its "
                       f"watchdog ({bench_params.can.host_timeout_ms:g} ms, [can] host_timeout_ms)")
    control = seq.control.value if seq.control is not None else "speed"
    if seq.control is not None and control == "force":
        _check_force_control(c, seq.control.span)
    cal = None
    cal_name = str(calibration_override) if calibration_override is not None else \
        (seq.calibration.value if seq.calibration is not None else None)
    if cal_name is not None and bench_params is not None:
        cal_path = Path(calibration_override) if calibration_override is not None else base / seq.calibration.value
        if not _is_file(cal_path):
            span = seq.calibration.span if calibration_override is None else Span(1, 1, 1)
            c.error(span, f"calibration file not found: {cal_path}" +
                    (" (from the command line)" if calibration_override is not None else ""),
                    "paths are relative to the sequence file's folder (on the command line: to the current "
                    "folder); a calibration run writes calibration.toml")
        else:
            try:
                cal = calibration_file.load(cal_path, bench_params.name)
            except SourceErrors as e:
                c.errors.extend(e.errors)
            except SourceError as e:
                c.errors.append(e)

    # ---- steps
    names: set[str] = set()
    gear_state = ["neutral"]  # the car starts in neutral; the robot's gear choice carries across steps
    for step in seq.steps:
        if step.name in names:
            c.error(step.span, f"a step named '{step.name}' already exists")
        names.add(step.name)
        if c.dim(step.timeout, "time", "a timeout"):
            c.positive(step.timeout, "a timeout")
        c.coastdown_seen = False
        _check_body(c, step.body, veh, bench_params, last_speed=[None], gear=gear_state)
        coastdowns = list(_coastdowns(step.body))
        kinds = {type(n) for n in m.actions(step.body)}
        for chk in step.checks:
            _check_criterion(c, chk, coastdowns, kinds, step)
            if isinstance(chk, m.CoefCheck) and veh is not None:
                target = getattr(veh.road_load, {"f0": "f0_N", "f1": "f1_N_per_kmh", "f2": "f2_N_per_kmh2"}[chk.coef])
                if target == 0.0:
                    c.error(chk.span, f"the target's {chk.coef} is 0: a tolerance in % of it means nothing")
        c.step_car[step.name] = c.car
        c.step_coastdowns[step.name] = len(coastdowns)
    for mon in seq.monitors:
        c.condition(mon.condition)

    if c.errors:
        raise SourceErrors(c.errors)
    assert (veh is not None or c.unloaded) and bench_params is not None
    return Plan(seq, veh, vehicle_path or "none", bench_params, bench_ref, dt, record_hz,
                seed if seed is not None else (seq.seed if seq.seed is not None else 0), h,
                seq.road_load.value if seq.road_load is not None else "coefficients",
                control, cal, dict(c.cars), cal_name if cal is not None else None, checked=True,
                variation=dict(variation or {}))


def _check_variation(c: _Checker, veh: Vehicle | None, variation: dict[str, float] | None) -> Vehicle | None:
    """A study's parameter sets (docs/regression.md): every one must leave a valid vehicle. With
    `variation` (one run of a study, from maneuver regress), the vehicle of that run."""
    seq = c.seq
    try:
        sets = variation_m.expand(seq.variations)
    except variation_m.VariationError as e:
        c.error(e.span, e.message, e.hint)
        return veh
    if seq.variations and veh is None:
        c.error(seq.variations[0].span, "a study varies the car's parameters: it needs a vehicle")
        return veh
    if veh is None:
        return veh
    if variation is not None:
        try:
            return overrides.apply(veh, variation)
        except overrides.OverrideError as e:
            c.error(Span(1, 1, 1), f"{e.message} (a varied parameter of this run)", e.hint)
            return veh
    where = variation_m.spans(seq.variations)
    for ps in sets:
        try:
            overrides.apply(veh, ps.as_dict())
        except overrides.OverrideError as e:
            n = next((v.n for v in seq.variations if isinstance(v, m.Sample)), 0)
            which = f"sample {ps.sample + 1} of {n}: " if ps.sample is not None else ""
            c.error(where.get(e.key, seq.variations[0].span), which + e.message, e.hint)
            break  # one bad set is enough to see the problem
    return veh


def _refuse_idle_parameters(c: _Checker, variation: dict[str, float] | None) -> None:
    """A [physical] parameter does nothing to a road simulated from coefficients: a study of it
    would run all night to show no effect."""
    declared = [(v.key, v.span) for v in c.seq.variations] + [(k, Span(1, 1, 1)) for k in (variation or {})]
    for key, span in declared:
        try:
            full = overrides.resolve(key)
        except overrides.OverrideError:
            continue  # reported where the study is expanded
        if full.startswith("physical."):
            c.error(span, f"{key} acts only on a road load in physical form; this sequence simulates the road "
                          "from the vehicle's coefficients", "add the header line: road load physical")
            return


def _check_force_control(c: _Checker, span: Span) -> None:
    """Force control needs a bench that offers it, a single axle, and an inertia it can simulate."""
    if "force_control" not in c.capabilities:
        c.error(span, f"the bench '{c.bench_name}' has no force control")
        return
    if c.layout != "2wd_single_axle":
        c.error(span, f"force control is built for a single-axle bench; '{c.bench_name}' is a {c.layout} bench")
        return
    veh = c.car
    if veh is None or c.bench is None:
        return
    m_roll = c.bench.roller_mass_kg
    m_sim = veh.effective_mass_kg - veh.neutral_inertia_on_rollers_kg
    ratio = (m_sim - m_roll) / (m_roll + veh.neutral_inertia_on_rollers_kg)
    limit = max_inertia_ratio(c.dt)
    if ratio > limit:
        c.error(span, f"force control cannot simulate the inertia of '{veh.name}': {m_sim - m_roll:.0f} kg "
                      f"electrically on {m_roll:.0f} kg of rollers is {ratio:.2f} times their mass, above the "
                      f"stable limit of {limit:.2g} at this timestep (docs/physics.md RLS-1)",
                "use speed control (the vehicle-in-the-loop simulation) for this car")


def _a(dimension: str) -> str:
    """'a speed', 'an acceleration', 'a rotational speed': a dimension's name in a message."""
    words = dimension.replace("_", " ")
    return f"an {words}" if words[:1] in "aeiou" else f"a {words}"


def _check_shift_manoeuvre(c, node: m.ShiftManoeuvre, veh: Vehicle | None, speed_ok) -> m.Quantity | None:
    """`shift from A to B at V|N rpm pedal P`: the gears, the engine speeds in both gears, the start
    speed (given, or from the engine speed in gear A, DRV-4) within the bench's limit. Returns the
    start speed, or None when it cannot be known."""
    at = node.speed
    by_rpm = at.dimension == "rotational_speed"
    start = None if by_rpm else at
    if not by_rpm and at.dimension != "speed":
        c.error(at.span, f"the shift point must be a speed (km/h, mph, m/s) or an engine speed (rpm), got "
                         f"{at.text} ({_a(at.dimension)})")
        start = None
    if _needs_driver(c, node, veh, "a shift manoeuvre"):
        pt = veh.powertrain
        if pt.type == "electric":
            c.error(node.span, "an electric drive with a single ratio has no gears to shift")
        else:
            start = _check_shift_gears(c, node, veh, start)
    if start is not None:
        speed_ok(start, "the start speed" if by_rpm else "the shift speed")
    if c.dim(node.pedal, "ratio", "the pedal") and not 0.0 < node.pedal.value <= 1.0:
        c.error(node.pedal.span, f"the pedal lies between 0 and 100 %, got {node.pedal.text}")
    if c.dim(node.timeout, "time", "a timeout"):
        c.positive(node.timeout, "a timeout")
    return start


def _check_shift_gears(c, node: m.ShiftManoeuvre, veh: Vehicle, start: m.Quantity | None) -> m.Quantity | None:
    """Both gears exist and differ by one; the engine turns between idle and max_rpm in both at the
    start speed, which an engine speed in gear A gives (DRV-4)."""
    pt, r, at = veh.powertrain, veh.wheels.radius_m, node.speed
    missing = [g for g in (node.gear_from, node.gear_to) if not 1 <= g <= pt.gears]
    for g in missing:
        c.error(node.span, f"gear {g} does not exist: the vehicle has gears 1 to {pt.gears}")
    if abs(node.gear_from - node.gear_to) != 1:
        c.error(node.span, "a shift manoeuvre changes one gear up or down")
        return start
    if missing or pt.engine is None or at.dimension not in ("speed", "rotational_speed"):
        return start
    idle, top = pt.engine.idle_rpm, pt.engine.max_rpm
    gears = (node.gear_from, node.gear_to)
    if at.dimension == "rotational_speed":
        if not idle <= at.value <= top:
            c.error(at.span, f"the engine cannot run at {at.text}: it turns between {idle:g} and {top:g} rpm")
            return None
        v = road_speed_at(at.value, pt, node.gear_from, r)
        start = m.Quantity(v, "speed", f"{v * 3.6:.4g} km/h ({at.text} in gear {node.gear_from})", at.span)
        gears = (node.gear_to,)  # gear A turns the engine at the given speed
    for g in gears:
        rpm = engine_rpm_at(start.value, pt, g, r)
        if not idle <= rpm <= top:
            c.error(at.span, f"at {start.text} in gear {g} the engine would turn at {rpm:.0f} rpm, "
                             f"outside {idle:g}..{top:g} rpm")
    return start


def _is_file(path: str | Path) -> bool:
    """Path.is_file, but False (not an OSError) for a name the OS refuses, e.g. one too long."""
    try:
        return Path(path).is_file()
    except (OSError, ValueError):
        return False


def _coastdowns(body):
    return (n for n in m.actions(body) if isinstance(n, m.Coastdown))


def _needs_driver(c: _Checker, node, veh: Vehicle | None, what: str) -> bool:
    if c.capabilities and "driver_robot" not in c.capabilities:
        c.error(node.span, f"{what} needs the driver robot, which the bench '{c.bench_name}' cannot reach: "
                           "over CAN the bench drives the rollers, not the car",
                "run it on a virtual bench; on this bench the car is motored and coasts (docs/can.md)")
        return False
    if veh is not None and not veh.drivable:
        c.error(node.span, f"{what} needs the driver robot, but the vehicle '{veh.name}' has no "
                           f"[powertrain] and [brakes] in its file",
                "the driver robot drives only a car whose powertrain is described (docs/vehicles.md)")
        return False
    return veh is not None


def _check_cycle(c: _Checker, node: m.DriveCycle, veh: Vehicle | None, bench: BenchParams | None,
                 base: Path) -> float | None:
    """-> the trace's last speed, for what follows it."""
    _needs_driver(c, node, veh, "drive cycle")
    if node.repeat < 1:
        c.error(node.span, "repeat needs a count of at least 1")
    try:
        if node.is_file:
            path = base / node.cycle
            if not _is_file(path):
                c.error(node.cycle_span, f"trace file not found: {path}",
                        "paths are relative to the sequence file's folder")
                return None
            trace = cycles.load(path)
        elif node.cycle not in cycles.SHIPPED:
            close = difflib.get_close_matches(node.cycle, list(cycles.SHIPPED), n=1, cutoff=0.4)
            c.error(node.cycle_span, f"unknown drive cycle '{node.cycle}'",
                    f"did you mean '{close[0]}'?" if close else "shipped cycles: " + ", ".join(cycles.SHIPPED))
            return None
        else:
            trace = cycles.shipped(node.cycle)
    except SourceError as e:
        c.errors.append(e)
        return None
    if node.phase is not None:
        phases = cycles.phases_of(node.cycle) if not node.is_file else {}
        if node.phase not in phases:
            close = difflib.get_close_matches(node.phase, list(phases), n=1, cutoff=0.5)
            c.error(node.span, f"the cycle '{node.cycle}' has no phase '{node.phase}'",
                    f"did you mean '{close[0]}'?" if close else
                    ("its phases: " + ", ".join(phases) if phases else "this cycle has no named phases"))
            return None
    if trace.gear is not None and veh is not None and veh.powertrain is not None:
        bad = sorted({int(g) for g in trace.gear if not 0 <= g <= veh.gears})
        if bad:
            c.error(node.cycle_span, f"the trace's gear column uses gear(s) {', '.join(map(str, bad))}, "
                                     f"but the vehicle has gears 1 to {veh.gears} (0 is neutral)")
    if bench is not None and trace.max_kmh > bench.machine.speed_limit_kmh:
        c.error(node.cycle_span, f"the trace reaches {trace.max_kmh:.1f} km/h, above the bench's speed limit")
    return float(trace.speed_mps[-1])


def _check_body(c: _Checker, body, veh: Vehicle | None, bench: BenchParams | None, last_speed: list,
                gear: list) -> None:
    v_max = bench.machine.speed_limit_kmh / 3.6 if bench else None

    def speed_ok(q: m.Quantity, role: str) -> None:
        if not c.dim(q, "speed", role):
            return
        if q.value < 0.0:
            c.error(q.span, f"{role} cannot be negative, got {q.text}")
        elif v_max is not None and q.value > v_max + 1e-9:
            c.error(q.span, f"{role} {q.text} exceeds the bench's speed limit of {bench.machine.speed_limit_kmh:g} km/h")

    for node in body:
        veh = c.car  # a 'change car' puts another car on the rollers for what follows
        if c.unloaded and not isinstance(node, _UNLOADED_OK):
            c.error(node.span, "with unloaded rollers ('vehicle none') the bench can motor its rollers and "
                               "calibrate their losses, nothing else",
                    "name a vehicle to drive, coast or set the road load")
            continue
        if isinstance(node, m.Repeat):
            if node.count < 1:
                c.error(node.span, "repeat needs a count of at least 1")
            _check_body(c, node.body, veh, bench, last_speed, gear)
            continue
        if isinstance(node, m.RepeatUntil):
            c.condition(node.condition, figures=True)
            if not any(isinstance(n, m.Coastdown) for n in m.actions(node.body)):
                c.error(node.span, "a 'repeat until' judges coastdowns: its body needs a coastdown")
            if c.in_until:
                c.error(node.span, "a 'repeat until' cannot stand inside another one",
                        "judge both conditions in one: repeat until A and B at most N")
            c.in_until = True
            _check_body(c, node.body, veh, bench, last_speed, gear)
            c.in_until = False
            continue
        if isinstance(node, (m.CalibrateCoastdown, m.CalibrateSpeeds)):
            _check_calibration(c, node, speed_ok)
            last_speed[0] = None
            continue
        if isinstance(node, (m.SetDyno, m.AdjustDyno)) and c.physical:
            c.error(node.span, "with 'road load physical' the bench simulates the road from physics, not from "
                               "dyno set coefficients: a dyno setting would do nothing",
                    "set the road load in coefficients (the default) for a road-load setting")
            continue
        if isinstance(node, m.SetDyno):
            for q, dim, name in zip(node.coefficients, ("force", "force_per_speed", "force_per_speed2"),
                                    ("f0", "f1", "f2")):
                if q is not None:
                    c.dim(q, dim, f"the dyno's {name}")
            if node.base == "target minus measured" and not c.coastdown_seen:
                c.error(node.span, "'set dyno target minus measured' takes the car's losses from a coastdown "
                                   "before it in the step", "coast down with 'set dyno zero' first")
            continue
        if isinstance(node, m.AdjustDyno):
            if not c.coastdown_seen:
                c.error(node.span, "'adjust dyno' corrects the setting from a coastdown before it in the step")
            continue
        if isinstance(node, m.ChangeCar):
            _check_change_car(c, node)
            last_speed[0] = m.Quantity(0.0, "speed", "0 km/h", node.span)
            gear[0] = "neutral"
            continue
        if isinstance(node, m.DriveCycle):
            end = _check_cycle(c, node, veh, bench, Path(c.seq.path).parent)
            last_speed[0] = None if end is None else m.Quantity(end, "speed", f"{end * 3.6:g} km/h", node.span)
            gear[0] = "in gear"  # the robot puts the car in gear to drive a trace
            continue
        if isinstance(node, (m.ShiftAuto, m.DecelerateWith)):
            _needs_driver(c, node, veh, "'shift auto'" if isinstance(node, m.ShiftAuto) else "'decelerate with'")
            if isinstance(node, m.ShiftAuto):
                gear[0] = "in gear"
            continue
        if isinstance(node, (m.SetEnv, m.WhenSet)):
            if isinstance(node, m.WhenSet):
                c.condition(node.condition)
            _check_setting(c, node.setting if isinstance(node, m.WhenSet) else node, veh)
            continue
        if isinstance(node, m.ShiftNeutral):
            gear[0] = "neutral"
        elif isinstance(node, m.ShiftGear):
            gear[0] = "in gear"

        if isinstance(node, m.ShiftManoeuvre):
            last_speed[0] = _check_shift_manoeuvre(c, node, veh, speed_ok)
            gear[0] = "in gear"
            continue
        timeout = getattr(node, "timeout", None)
        if timeout is not None:
            if c.dim(timeout, "time", "a timeout"):
                c.positive(timeout, "a timeout")
        if isinstance(node, m.Accelerate):
            speed_ok(node.speed, "the target speed")
            if c.dim(node.rate, "acceleration", "the acceleration"):
                c.positive(node.rate, "the acceleration")
            last_speed[0] = node.speed
        elif isinstance(node, m.Hold):
            speed_ok(node.speed, "the hold speed")
            if c.dim(node.duration, "time", "the hold duration"):
                c.positive(node.duration, "the hold duration")
            last_speed[0] = node.speed
        elif isinstance(node, m.Wait):
            if c.dim(node.duration, "time", "the wait"):
                c.positive(node.duration, "the wait")
        elif isinstance(node, m.ShiftGear):
            if veh is not None and veh.gears == 0:
                what = ("has a single-ratio electric drive: use 'shift auto' to drive, 'shift neutral' to coast"
                        if veh.powertrain is not None else "has no gearbox in its file; only 'shift neutral' is possible")
                c.error(node.span, f"the vehicle '{veh.name}' {what}")
            elif veh is not None and not 1 <= node.gear <= veh.gears:
                c.error(node.span, f"gear {node.gear} does not exist: the vehicle has gears 1 to {veh.gears}")
        elif isinstance(node, m.Coast):
            c.condition(node.until)
            last_speed[0] = None  # where a coast ends is known only at run time
        elif isinstance(node, m.Coastdown):
            c.coastdown_seen = True
            if veh is not None and veh.powertrain is not None and gear[0] != "neutral":
                c.error(node.span, "a coastdown is made in neutral, but the car is in gear here",
                        "put 'shift neutral' before the coastdown")
            ok1 = c.dim(node.v_start, "speed", "the coastdown start speed V1")
            ok2 = c.dim(node.v_end, "speed", "the coastdown end speed V2")
            if ok1:
                speed_ok(node.v_start, "the coastdown start speed V1")
            if ok1 and ok2:
                if node.v_end.value >= node.v_start.value:
                    c.error(node.v_end.span, f"a coastdown runs downwards: V2 ({node.v_end.text}) must be below "
                                             f"V1 ({node.v_start.text})")
                elif node.v_end.value <= 0.0:
                    c.error(node.v_end.span, "the coastdown end speed V2 must be above 0")
                prev = last_speed[0]
                if prev is not None and prev.dimension == "speed" and prev.value < node.v_start.value:
                    c.error(node.v_start.span, f"the coastdown starts at {node.v_start.text} but the car is only "
                                               f"brought to {prev.text} before it",
                            "accelerate above V1 first, e.g. 'accelerate to 130 km/h'")
            if node.band_width is not None and c.dim(node.band_width, "speed", "the band width"):
                c.positive(node.band_width, "the band width")
                if ok1 and ok2 and node.band_width.value > node.v_start.value - node.v_end.value + 1e-9:
                    c.error(node.band_width.span, f"bands of {node.band_width.text} are wider than the whole "
                                                  f"coastdown from {node.v_start.text} to {node.v_end.text}")
            if "f0" not in node.fit_terms or "f2" not in node.fit_terms or len(set(node.fit_terms)) != len(node.fit_terms):
                c.error(node.span, "the fit takes 'fit f0 f1 f2' or 'fit f0 f2'")
            last_speed[0] = node.v_end


_UNLOADED_OK = (m.Accelerate, m.Hold, m.Wait, m.Repeat, m.CalibrateCoastdown, m.CalibrateSpeeds)


def _check_calibration(c: _Checker, node, speed_ok) -> None:
    if not c.unloaded:
        c.error(node.span, "a loss calibration runs on unloaded rollers: the sequence needs 'vehicle none'",
                "calibrate in a sequence of its own, then name its calibration.toml with 'calibration \"FILE\"'")
    if isinstance(node, m.CalibrateCoastdown):
        hi, lo = node.v_start, node.v_end
        if "force_control" not in c.capabilities:
            c.error(node.span, f"mode 1 imposes a force: the bench '{c.bench_name}' has no force control",
                    "use 'calibrate losses at speeds ...' (mode 2)")
        if c.dim(node.brake_force, "force", "the imposed force"):
            c.positive(node.brake_force, "the imposed force")
            if c.bench is not None and node.brake_force.value > c.bench.machine.force_limit_N:
                c.error(node.brake_force.span, f"{node.brake_force.text} is above the machine's force limit")
        if node.band_width is not None and c.dim(node.band_width, "speed", "the band width"):
            c.positive(node.band_width, "the band width")
    else:
        hi, lo = node.v_high, node.v_low
        if c.dim(node.step, "speed", "the speed step"):
            c.positive(node.step, "the speed step")
        if node.dwell is not None and c.dim(node.dwell, "time", "the hold time"):
            c.positive(node.dwell, "the hold time")
    ok = c.dim(hi, "speed", "the highest speed") & c.dim(lo, "speed", "the lowest speed")
    if ok:
        speed_ok(hi, "the highest speed")
        if isinstance(node, m.CalibrateCoastdown):
            run_up = m.Quantity(hi.value + RUN_UP_MPS, "speed", f"{(hi.value + RUN_UP_MPS) * 3.6:g} km/h", hi.span)
            speed_ok(run_up, "mode 1 motors 5 km/h above V1, to")
            width = node.band_width.value if node.band_width is not None and node.band_width.dimension == "speed" \
                else 10.0 / 3.6
            if width > 0 and (hi.value - lo.value) / width < 3.0 - 1e-9:
                c.error(node.span, "a quadratic loss curve needs at least three bands",
                        "widen the speed range or narrow the bands ('in bands of 5 km/h')")
        if lo.value <= 0.0 or lo.value >= hi.value:
            c.error(lo.span, f"the calibration runs between two speeds above zero: {lo.text} must be below {hi.text}")
        elif isinstance(node, m.CalibrateSpeeds) and node.step.dimension == "speed" and node.step.value > 0 \
                and (hi.value - lo.value) / node.step.value < 2.0 - 1e-9:
            c.error(node.step.span, "a quadratic loss curve needs at least three speeds")
    if node.timeout is not None and c.dim(node.timeout, "time", "a timeout"):
        c.positive(node.timeout, "a timeout")


def _check_change_car(c: _Checker, node: m.ChangeCar) -> None:
    path = Path(c.seq.path).parent / node.path
    if not _is_file(path):
        c.error(node.path_span, f"vehicle file not found: {path}", "paths are relative to the sequence file's folder")
        return
    if c.physical:
        c.error(node.span, "'change car' keeps the bench's setting, which 'road load physical' does not use: "
                           "the road physics would stay the first car's")
        return
    if c.layout != "2wd_single_axle" or "change_car" not in c.capabilities:
        c.error(node.span, f"'change car' is built for the virtual single-axle bench; '{c.bench_name}' is not one",
                "on a real bench, put the other car on the rollers between two runs")
        return
    try:
        car = load_vehicle(path)
    except SourceErrors as e:
        c.errors.extend(e.errors)
        return
    except SourceError as e:
        c.errors.append(e)
        return
    if car.physical is not None and car.physical.driven_axle == "both":
        c.error(node.path_span, f"the vehicle '{car.name}' drives both axles: not on a single-axle bench")
    c.cars[node.path] = car
    c.car = car


_SETTING_DIMS = {"brake": ("ratio",), "wind": ("speed", "angle"), "grade": ("ratio",), "bend": ("length",), "temperature": ("temperature",),
                 "pressure": ("pressure",), "cd": ("count",), "frontal_area": ("area",), "mass": ("mass",),
                 "trailer": ("mass",)}
_PHYSICAL_ONLY = {"wind", "grade", "bend", "temperature", "pressure", "cd", "frontal_area"}
_PER_WHEEL = {"bend", "surface", "brake"}
_RANGES = {"brake": (0.0, 1.0), "temperature": (223.15, 333.15), "pressure": (50e3, 120e3), "cd": (0.05, 2.0), "frontal_area": (0.5, 15.0),
           "mass": (100.0, 60000.0), "trailer": (0.0, 20000.0), "grade": (-0.3, 0.3), "wind": (0.0, 60.0),
           "bend": (5.0, 100000.0)}


def _check_setting(c: _Checker, node: m.SetEnv, veh: Vehicle | None) -> None:
    """Units and ranges of a `set` statement, and whether the road load and the bench can do it."""
    what = node.what
    if what == "control":
        if node.values[0] == "force":
            _check_force_control(c, node.span)
        return
    for q, dim in zip(node.values, _SETTING_DIMS.get(what, ())):
        if isinstance(q, m.Quantity) and c.dim(q, dim, f"the {what.replace('_', ' ')}"):
            lo, hi = _RANGES[what] if dim != "angle" else (-7.0, 7.0)
            if not lo <= q.value <= hi:
                c.error(q.span, f"the {what.replace('_', ' ')} {q.text} lies outside its physical range")
    if what in _PHYSICAL_ONLY and not c.physical:
        c.error(node.span, f"'set {what}' changes the physical road load: the sequence needs 'road load physical'",
                "add the header line: road load physical")
    if what in _PER_WHEEL and c.layout is not None:
        if what == "surface":
            axles_only = all(w in ("all", "front", "rear") for w, _, _ in node.values)
        elif what == "brake":
            axles_only = node.values[1] in ("all", "front", "rear")
        else:
            axles_only = False
        if c.layout == "2wd_single_axle" or (c.layout == "4x2" and not axles_only):
            need = "independent left and right rollers (a 4x4 bench)" if not axles_only else "a roller per axle"
            c.error(node.span, f"'set {what}' needs a bench with {need}; '{c.bench_name}' is a {c.layout} bench")
    if what == "brake" and c.capabilities and "wheel_brakes" not in c.capabilities:
        c.error(node.span, f"'set brake' holds a pressure on some wheels' brakes: the bench '{c.bench_name}' has "
                           "no such actuator")
    if what == "road_profile":
        path = Path(c.seq.path).parent / node.values[0]
        if not _is_file(path):
            c.error(node.values[1], f"road profile not found: {path}", "paths are relative to the sequence file's folder")
            return
        try:
            prof = road_profile.load(path)
        except SourceError as e:
            c.errors.append(e)
            return
        if prof.grade is not None and not c.physical:
            c.error(node.span, "a road profile with grades needs 'road load physical'", "add: road load physical")
        if prof.bend_radius_m is not None and any(prof.bend_radius_m) and c.layout != "4x4":
            c.error(node.span, f"a road profile with bends needs a 4x4 bench; '{c.bench_name}' is a {c.layout} bench")
        if prof.surface is not None and c.layout == "2wd_single_axle":
            c.error(node.span, "a road profile with surfaces needs a 4x2 or 4x4 bench")
    if what == "rolling_resistance":
        x = node.values[0]
        if isinstance(x, m.Quantity):
            if c.dim(x, "count", "a rolling-resistance coefficient") and not 0.0 < x.value <= 0.1:
                c.error(x.span, f"a rolling-resistance coefficient lies in (0, 0.1], got {x.text}")
        elif x not in ROLLING_MODELS:
            close = difflib.get_close_matches(x, list(ROLLING_MODELS), n=1, cutoff=0.5)
            c.error(node.values[1], f"unknown rolling-resistance model '{x}'",
                    f"did you mean '{close[0]}'?" if close else "models: " + ", ".join(ROLLING_MODELS))
        if not c.physical:
            c.error(node.span, "'set rolling_resistance' changes the physical road load: the sequence needs "
                               "'road load physical'", "add the header line: road load physical")
    if what == "surface":
        for wheels, name, span in node.values:
            if isinstance(name, tuple):  # raw c1..c5
                for q in name[1:]:
                    if q is not None:
                        c.dim(q, "count", "a tyre-law coefficient")
                if name[1].value <= 0.0 or name[2].value <= 0.0 or name[3].value < 0.0:
                    c.error(span, "the tyre law needs c1 > 0, c2 > 0 and c3 >= 0")
                continue
            if name not in SURFACES:
                close = difflib.get_close_matches(name, list(SURFACES), n=1, cutoff=0.5)
                c.error(span, f"unknown road surface '{name}'",
                        f"did you mean '{close[0]}'?" if close else "surfaces: " + ", ".join(SURFACES))


def _check_criterion(c: _Checker, chk: m.Criterion, coastdowns: list[m.Coastdown], kinds: set,
                     step: m.Step | None = None) -> None:
    if isinstance(chk, m.CorrectToReference):
        if chk.reference not in REFERENCES:
            close = difflib.get_close_matches(chk.reference, list(REFERENCES), n=1, cutoff=0.4)
            c.error(chk.ref_span, f"unknown reference conditions '{chk.reference}'",
                    f"did you mean '{close[0]}'?" if close else "references: " + ", ".join(REFERENCES))
        if not coastdowns:
            c.error(chk.span, "'correct to reference' corrects coastdown results: the step needs a coastdown")
        if chk.k0_per_K is not None and not 0.0 <= chk.k0_per_K <= 0.05:
            c.error(chk.span, f"k0 is a rolling-resistance change per kelvin, between 0 and 0.05; got {chk.k0_per_K:g}")
        return
    if isinstance(chk, m.Predict):
        for name, span in ((chk.reference_step, chk.reference_span), (chk.variant_step, chk.variant_span)):
            if name not in c.step_car:
                c.error(span, f"no step '{name}' before this one",
                        "a prediction names two earlier steps with coastdowns: the reference and the variant")
            elif not c.step_coastdowns.get(name):
                c.error(span, f"the step '{name}' has no coastdown to predict from")
        if chk.reference_step in c.step_car and chk.variant_step in c.step_car and \
                c.step_car[chk.reference_step] is c.step_car[chk.variant_step]:
            c.error(chk.variant_span, f"the steps '{chk.reference_step}' and '{chk.variant_step}' measure the same car",
                    "put the variant on the rollers with 'change car \"FILE\"' in the variant step")
        return
    if isinstance(chk, m.PredictionCheck):
        if step is None or not any(isinstance(x, m.Predict) for x in step.checks):
            c.error(chk.span, "check prediction needs a 'predict variant from ...' line in the same step")
        if c.dim(chk.tolerance, "ratio", "a prediction tolerance"):
            c.positive(chk.tolerance, "a prediction tolerance")
        if c.dim(chk.v_low, "speed", "the lowest speed") and c.dim(chk.v_high, "speed", "the highest speed") \
                and not 0.0 < chk.v_low.value < chk.v_high.value:
            c.error(chk.span, "the prediction is judged from a lower to a higher speed, both above zero")
        return
    if isinstance(chk, m.BandTimeCheck):
        if not coastdowns:
            c.error(chk.span, "check band_time needs a coastdown in the same step")
        if c.dim(chk.tolerance, "ratio", "a band-time tolerance"):
            c.positive(chk.tolerance, "a band-time tolerance")
        if chk.band_range is not None:
            c.dim(chk.band_range.speed, "speed", "the band's speed bound")
    elif isinstance(chk, m.CoefCheck):
        if not coastdowns:
            c.error(chk.span, f"check {chk.coef} needs a coastdown in the same step")
        elif any(chk.coef not in cd.fit_terms for cd in coastdowns):
            c.error(chk.span, f"{chk.coef} is not fitted by this step's coastdown ('fit f0 f2')")
        if c.dim(chk.tolerance, "ratio", "a coefficient tolerance"):
            c.positive(chk.tolerance, "a coefficient tolerance")
    elif isinstance(chk, m.TraceWindowCheck):
        if chk.kind not in ("epa", "wltp"):
            close = difflib.get_close_matches(chk.kind, ["epa", "wltp"], n=1, cutoff=0.3)
            c.error(chk.kind_span, f"unknown speed window '{chk.kind}'",
                    f"did you mean '{close[0]}'?" if close else "the windows are 'epa' and 'wltp'")
        if m.DriveCycle not in kinds:
            c.error(chk.span, "check trace needs a drive cycle in the same step")
    elif isinstance(chk, m.MetricCheck):
        info = METRICS[chk.metric.name]
        if info.source == "trace" and m.DriveCycle not in kinds:
            c.error(chk.span, f"check {chk.metric.name} needs a drive cycle in the same step")
        if info.source == "shift" and m.ShiftManoeuvre not in kinds:
            c.error(chk.span, f"check {chk.metric.name} needs a shift manoeuvre in the same step")
        if info.source == "trace" and chk.agg is not None:
            c.error(chk.span, f"{chk.metric.name} is one figure per drive cycle; it takes no {chk.agg}")
        _check_values(c, chk, chk.metric.name, info.dimension)
    else:
        dim = c.signal(chk.signal)
        if chk.window.duration is not None:
            if c.dim(chk.window.duration, "time", "the window"):
                c.positive(chk.window.duration, "the window")
        if dim is None:
            return
        _check_values(c, chk, chk.signal.name, dim)


def _check_values(c: _Checker, chk, name: str, dim: str) -> None:
    """The value, bounds and tolerance of a signal or metric check against its dimension."""
    c.dim(chk.value, dim, f"'{name}' is {_a(dim)}; the value")
    if chk.high is not None:
        c.dim(chk.high, dim, f"'{name}' is {_a(dim)}; the value")
        if chk.value.dimension == chk.high.dimension and chk.value.value > chk.high.value:
            c.error(chk.span, "between A and B needs A <= B")
    if chk.tol is not None:
        if chk.tol_relative:
            c.dim(chk.tol, "ratio", "a relative tolerance ('within')")
        else:
            c.dim(chk.tol, dim, f"'{name}' is {_a(dim)}; its tolerance")
        if chk.tol.value < 0:
            c.error(chk.tol.span, "a tolerance cannot be negative")


__all__ = ["Plan", "check_sequence", "check_model", "ManeuverError"]
