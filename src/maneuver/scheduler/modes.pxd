# C types for modes.py when Cython compiles it (pure-Python mode: the .py is the source).
cimport cython

from maneuver.control.road4 cimport FourWheelRoadModel
from maneuver.control.road_sim cimport RoadLoadSimulator, tyre_force
from maneuver.record.signals cimport Signals


cdef class Mode:
    cpdef (double, double, double, double) step(self, double a_prev)


cdef class Motoring(Mode):
    cdef public object bench
    cdef public RoadLoadSimulator road
    cdef public FourWheelRoadModel road4
    cdef public Signals sig
    cdef public double dt, v_cmd, v_target, rate

    @cython.locals(v=double, step=double, tgt=double, a_set=double, force=double, dt=double)
    cpdef (double, double, double, double) step(self, double a_prev)


cdef class RoadSpeedControl(Mode):
    cdef public object bench
    cdef public RoadLoadSimulator road

    @cython.locals(v_set=double, a_set=double)
    cpdef (double, double, double, double) step(self, double a_prev)


cdef class RoadForceControl(Mode):
    cdef public object bench, rls
    cdef public RoadLoadSimulator road

    @cython.locals(a_set=double, force=double)
    cpdef (double, double, double, double) step(self, double a_prev)


cdef class ConstantBrake(Mode):
    cdef public object bench
    cdef public double force_N

    cpdef (double, double, double, double) step(self, double a_prev)


cdef class PerWheelRoad(Mode):
    cdef public object bench
    cdef public RoadLoadSimulator road
    cdef public FourWheelRoadModel road4
    cdef public Signals sig

    @cython.locals(v_set=double, a_set=double, force=double)
    cpdef (double, double, double, double) step(self, double a_prev)
