# C types for windows.py when Cython compiles it (pure-Python mode: the .py is the source).
cimport cython

from maneuver.record.reading cimport Reading


@cython.locals(reading=Reading, window=WindowStats)
cpdef void observe_all(list checks, double t_rel, double t_abs)


cdef class WindowStats:
    cdef public str kind
    cdef public double duration, total, tmin, tmax, tlast
    cdef public Py_ssize_t n
    cdef bint _first
    cdef public object vmin, vmax, last, ring

    cpdef void observe(self, double t_rel, double t_abs, object value)

    cdef void _add(self, object value, double t)

    @cython.locals(t_end=double)
    cpdef void finish(self)
