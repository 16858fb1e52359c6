# C types for road4.py when Cython compiles it (pure-Python mode: the .py is the source).
cimport cython

from maneuver.control.road_sim cimport tyre_force
from maneuver.record.signals cimport Signals
from maneuver.sim.friction cimport force_and_slope
from maneuver.sim.physical_load cimport PhysicalRoadLoad
from maneuver.sim.wheels cimport normal_loads, path_speeds, slip


cdef class FourWheelRoadModel:
    cdef public object vehicle, env, groups, ph, cal, locked
    cdef public PhysicalRoadLoad load
    cdef public object w, a_w, a_roll, slip, fz, f_tyre, path
    cdef public double dt, m_roller, m_w, m_body, m_tyre, a_max, V, a, extra_N, force_N
    cdef double _extra, _share, _cog_m, _wheelbase_m, _track_m
    cdef bint _locked_front, _locked_rear
    cdef int[::1] _g_first, _g_n, _g_wheels
    cdef double[::1] _w, _a_w, _a_roll, _slip, _fz, _f_tyre, _path, _drive, _slope, _new_w, _coef
    cdef list _surface

    cdef void _views(self)

    @cython.locals(i=Py_ssize_t, j=Py_ssize_t)
    cpdef void reset(self, double v)

    @cython.locals(i=Py_ssize_t, k=Py_ssize_t)
    cdef void _tyre_laws(self)

    @cython.locals(h=double, m=double, f_road=double, f_tyre="double[::1]")
    cpdef list update(self, object cells, object speeds, object accels=*)

    @cython.locals(m_roller=double, m_wheel=double, w="double[::1]", a_w="double[::1]", a_roll="double[::1]",
                   drive="double[::1]", total_fx=double, j=Py_ssize_t, v=double, fx=double, n=int,
                   q=Py_ssize_t, i=Py_ssize_t, est=double)
    cdef double _drive_forces(self, object cells, object speeds, object accels)

    @cython.locals(V=double, radius=double, left=bint, a_y=double, fz="double[::1]", path="double[::1]", w="double[::1]",
                   slips="double[::1]", coef="double[::1]", i=Py_ssize_t, s=double, k=Py_ssize_t)
    cdef void _tyres(self, double m)

    @cython.locals(w="double[::1]", new_w="double[::1]", drive="double[::1]", forces="double[::1]",
                   slopes="double[::1]", m_w=double, a=Py_ssize_t, b=Py_ssize_t, dw=double, lim=double,
                   a_w="double[::1]", i=Py_ssize_t, o=double, n=double)
    cdef void _wheels(self, double h)

    @cython.locals(w="double[::1]", a_w="double[::1]", a_roll="double[::1]", out=list, j=Py_ssize_t, n=int,
                   sp=double, acc=double, q=Py_ssize_t)
    cdef list _set_points(self)


@cython.locals(fl=double, fr=double, rl=double, rr=double, w="double[::1]", s="double[::1]", f="double[::1]",
               z="double[::1]")
cpdef void wheel_signals(Signals sig, object rollers, object roller_of, FourWheelRoadModel road4, bint road)
