# C types for tick.py when Cython compiles it (pure-Python mode: the .py is the source).
cimport cython

from maneuver.control.road_sim cimport RoadLoadSimulator
from maneuver.driver.robot cimport DriverRobot
from maneuver.record.reading cimport all_hold
from maneuver.record.signals cimport Signals
from maneuver.sim.car cimport CarOnRollers, FourWheelCar
from maneuver.sim.powertrain cimport _Base
from maneuver.record.windows cimport observe_all
from maneuver.scheduler.modes cimport Mode

cdef extern from "Python.h":
    int PyErr_CheckSignals() except -1

cdef bint COMPILED
cdef object _RUNNING
cdef double _RPM


cdef class Tick:
    cdef public object owner, world, modes, monitors, bench
    cdef public Signals sig
    cdef public RoadLoadSimulator road
    cdef public tuple oks
    cdef public double dt, a_cmd, action_t0, step_t0
    cdef public long long k
    cdef public bint driver_on, stopping, automatic
    cdef public list checks, watchers
    cdef public object profile, write, observer, pace
    cdef public DriverRobot driver
    cdef public object car, pt
    cdef public CarOnRollers own
    cdef public long long drv_every
    cdef public Py_ssize_t decim, decim_left, publish_rows, publish_left

    @cython.locals(sig=Signals, dt=double, t=double, d=DriverRobot, monitors=object, mode=Mode, speed=double,
                   v_set=double, a_set=double, force=double)
    cpdef void step(self)

    @cython.locals(pt=_Base, pedal=double, brake=double, clutch=double, engine_w=double, gear=object)
    cdef void _car_signals(self, Signals sig)

    cpdef object run(self, object update, object ctx, long long look, object stop)
