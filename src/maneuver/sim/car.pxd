# C types for car.py when Cython compiles it (pure-Python mode: the .py is the source).
cimport cython

from maneuver.sim.powertrain cimport ElectricPowertrain, _Base


cdef class CarOnRollers:
    cdef public object vehicle
    cdef public int gear
    cdef public double mass_on_rollers_kg, c0, c1, c2, brake, brake_force_max_N, brake_force_N
    cdef public _Base pt
    cdef bint _electric

    @cython.locals(f=double, m=double, b=double, fb=double, regen=double, ept=ElectricPowertrain)
    cpdef (double, double) drive(self, double v, double a_prev, double dt)
