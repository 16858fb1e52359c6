"""The world of a run, built from its Plan: the bench with the car on it, the environment, the
host's road-load controllers and the driver robot. Nothing here owns time; the runner steps it.
"""

from __future__ import annotations

from dataclasses import dataclass

from maneuver.bench import bench_factory
from maneuver.bench.contract import Bench
from maneuver.control.rls import ForceControlLaw
from maneuver.control.road4 import FourWheelRoadModel
from maneuver.control.road_sim import RoadLoadSimulator
from maneuver.driver.robot import DriverRobot
from maneuver.errors import BenchInitError
from maneuver.model.benches import LAYOUTS, bench_kind
from maneuver.sim.car import CarOnRollers, FourWheelCar, wheel_mass_kg
from maneuver.sim.environment import Environment
from maneuver.sim.physical_load import PhysicalRoadLoad
from maneuver.sim.roadload import Coefficients


@dataclass
class World:
    plan: object  # maneuver.plan.Plan
    dt: float
    bench: Bench
    env: Environment
    road: RoadLoadSimulator  # the road model in speed control (vehicle in the loop), one body
    rls: ForceControlLaw  # the classic road-load simulation in force control
    road4: FourWheelRoadModel | None  # the per-wheel road model of a 4x4 or 4x2 bench
    dyno: Coefficients  # the dyno set coefficients now
    vehicle: object  # the Vehicle on the rollers now ('change car' replaces it), or None
    car: object = None  # the car the driver robot reaches (its actuators), or None
    driver: DriverRobot | None = None
    drv_every: int = 1  # the robot's controller runs every drv_every control steps
    automatic: bool = False  # the car's gear is the TCU's

    def mount_driver(self, vehicle) -> None:
        """The driver robot, where there is a car it can drive and actuators it can reach."""
        car = self.bench.vehicle
        self.car = car if (car is not None and car.pt is not None) else None
        # the robot's controller runs at its own period (a whole number of control steps)
        self.drv_every = max(1, round(vehicle.driver.control_period_s / self.dt)) if vehicle is not None else 1
        self.driver = (DriverRobot(vehicle, car, self.drv_every * self.dt)
                       if (vehicle is not None and vehicle.drivable and self.car) else None)
        self.automatic = self.car is not None and self.car.pt.kind == "automatic"

    def change_car(self, vehicle) -> None:
        """Another car on the rollers, at rest; the bench keeps its setting and inertia."""
        self.bench.mount(CarOnRollers(vehicle))
        self.vehicle = vehicle
        self.mount_driver(vehicle)


def build_world(plan, noise: bool, bench: Bench | None = None) -> World:
    """The bench (the plan's adapter, unless one is given), the car on it and the road controllers."""
    if not plan.checked and bench_kind(plan.bench.kind).real_time:
        raise BenchInitError("a real bench runs only a sequence that has passed 'maneuver check'")
    dt = plan.timestep_s
    vehicle = plan.vehicle
    multi = LAYOUTS[plan.bench.layout].per_axle
    if bench is None:
        car = None if vehicle is None else (FourWheelCar(vehicle) if multi else CarOnRollers(vehicle))
        bench = bench_factory(plan.bench.kind)(plan.bench, car, dt, seed=plan.seed, noise=noise,
                                               physics_dt=plan.physics_step_s)
    if plan.calibration is not None:  # a saved calibration replaces the bench file's
        bench.set_calibration(plan.calibration)
    info = bench.info
    # The bench's inertia setting: the effective mass less what turns physically on the rollers
    # (GTR 15 sets a single-axle dyno to the test mass plus the non-driven axle's share).
    inertia = (vehicle.effective_mass_kg - vehicle.neutral_inertia_on_rollers_kg) if vehicle is not None \
        else info.roller_mass_kg
    dyno = vehicle.dyno_set() if vehicle is not None else Coefficients(0.0, 0.0, 0.0)
    env = Environment()
    road = RoadLoadSimulator(dyno, inertia, info.roller_mass_kg, info.calibration, dt)
    if plan.road_load == "physical":
        road.force_fn = PhysicalRoadLoad(vehicle, env, plan.bench.roller.radius_m)
    road4 = FourWheelRoadModel(
        vehicle, env, bench.groups, info.roller_mass_kg, info.calibration, plan.bench.roller.radius_m,
        wheel_mass_kg(vehicle), inertia, dt,
        locked_axles=tuple(a in vehicle.physical.locked_differentials for a in ("front", "rear")),
        a_max=info.force_limit_N / (info.roller_mass_kg + wheel_mass_kg(vehicle))) if multi else None
    world = World(plan, dt, bench, env, road, ForceControlLaw(dt, info.roller_mass_kg), road4, dyno, vehicle)
    world.mount_driver(vehicle)
    return world
