# C types for physical_load.py when Cython compiles it (pure-Python mode: the .py is the source): the
# per-wheel road model (control/road4.py) calls these five times a control step.
cimport cython


cdef class PhysicalRoadLoad:
    cdef public object ph, vehicle, env, _file_f_r
    cdef public double k_roller, driven_share, k_pressure

    @cython.locals(x=object)
    cpdef double f_r(self, double v)

    cpdef double mass_kg(self)

    @cython.locals(m=double, theta=double, cd=double, area=double, f=double, k_t=double)
    cpdef double road_force(self, double v)

    cpdef double drive_line_N(self, double v)

    @cython.locals(fz=double)
    cpdef double car_on_rollers_estimate(self, double v)
