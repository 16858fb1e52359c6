"""Whether the rig goes together: this car on this bench, with this road load, at this step."""

from __future__ import annotations

from maneuver.errors import Span
from maneuver.plan.context import Context

_HEADER = Span(1, 1, 1)


def controller_stability(c: Context, h: float, overridden: bool) -> None:
    """The bench's speed controller must be stable at the physics step: with the encoder one step
    late, a discrete PI on the roller's inertia needs Kp dt / m < 1 (docs/physics.md BENCH-2); keep 20 %."""
    bench, veh, seq = c.bench, c.vehicle, c.seq
    if bench is None:
        return
    m_roll = bench.roller_mass_kg + (veh.neutral_inertia_on_rollers_kg if veh is not None else 0.0)
    dt_max = 0.8 * m_roll / bench.speed_controller.kp_N_per_mps
    if h > dt_max:
        which = seq.physics_step if seq.physics_step is not None else seq.timestep
        span = which.span if (which is not None and not overridden) else _HEADER
        c.error(span, f"a physics step of {h * 1e3:g} ms is too long for the bench's speed controller: "
                      f"it is stable up to {dt_max * 1e3:.0f} ms",
                "use a shorter timestep, or a 'physics step' that divides it")


def road_load(c: Context) -> None:
    """A bench with more than one roller simulates the road in physical form, which needs the car's
    [physical] table; a car that drives both axles needs a roller under each."""
    seq, veh = c.seq, c.vehicle
    bench_span = seq.bench.span if seq.bench is not None else _HEADER
    if c.per_axle and not c.physical:
        c.error(bench_span, f"the {c.layout_name} bench simulates the road per wheel, in physical form",
                "add the header line: road load physical")
    if c.single_axle and veh is not None and veh.physical is not None and veh.physical.driven_axle == "both":
        c.error(bench_span, f"the vehicle '{veh.name}' drives both axles: it needs a 4x2 or a 4x4 bench, not a "
                            "single axle")
    if c.physical and veh is not None and veh.physical is None:
        c.error(seq.road_load.span, f"the vehicle '{veh.name}' has no [physical] table for a physical road load",
                "give cd, frontal_area_m2 and the rolling resistance in the vehicle file (docs/vehicles.md)")


def unloaded_rollers(c: Context) -> None:
    if c.unloaded and (c.physical or (c.bench is not None and not c.single_axle)):
        c.error(c.seq.vehicle.span, "unloaded rollers ('vehicle none') are calibrated on a single-axle bench with "
                                    "the road load in coefficients")


def can_watchdog(c: Context, overridden: bool) -> None:
    """A bench over CAN ramps its rollers down when the host is silent for longer than its watchdog."""
    bench, seq = c.bench, c.seq
    if bench is not None and bench.can is not None and c.dt >= bench.can.host_timeout_ms / 1000.0:
        span = seq.timestep.span if seq.timestep is not None and not overridden else _HEADER
        c.error(span, f"a timestep of {c.dt * 1e3:g} ms leaves the dyno without a command for longer than its "
                      f"watchdog ({bench.can.host_timeout_ms:g} ms, [can] host_timeout_ms)")


def control(c: Context) -> str:
    """-> 'speed' or 'force': how the bench simulates the road from the start."""
    seq = c.seq
    if seq.control is not None and seq.control.value == "force":
        c.force_control(seq.control.span)
    return seq.control.value if seq.control is not None else "speed"
