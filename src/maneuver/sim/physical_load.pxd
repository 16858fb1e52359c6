# C types for physical_load.py when Cython compiles it (pure-Python mode: the .py is the source): the
# road models (control/road_sim.py, control/road4.py) call these each control step.
cimport cython
from libc cimport math  # the .py's math.sin etc.: the same C functions, without Python calls

from maneuver.sim.environment cimport aero_force, curve_resistance, rolling_coefficient

cdef double _G, _KMH_PER_MPS


cdef class PhysicalRoadLoad:
    cdef public object ph, vehicle, env
    cdef public double k_roller, driven_share, k_pressure
    cdef int _file_model, _model
    cdef double _file_c, _c, _drag_N, _drag_N_per_kmh, _fz_driven, _stiffness
    cdef double _m, _cos_theta, _grade_N, _k_t, _rho, _cd_area, _head_wind, _radius
    cdef long _seen
    cdef object _taken

    cdef void _current(self) except *

    @cython.locals(theta=double, m=double, cd=double, area=double)
    cdef void _take_environment(self) except *

    cpdef double f_r(self, double v)

    cdef double _rolling(self, double v)

    cpdef double mass_kg(self)

    @cython.locals(m=double, f=double)
    cpdef double road_force(self, double v)

    cpdef double aero_N(self, double v)

    cpdef double grade_N(self)

    cpdef double drive_line_N(self, double v)

    cpdef double car_on_rollers_estimate(self, double v)
