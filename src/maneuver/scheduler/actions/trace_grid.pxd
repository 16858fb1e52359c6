# C types for trace_grid.py when Cython compiles it (pure-Python mode: the .py is the source).
cimport cython

from maneuver.driver.robot cimport Reference
from maneuver.record.signals cimport Signals

cdef object _RUNNING, _SUCCEEDED
cdef double _STEP


cdef class TraceGrid:
    cdef public object record
    cdef public Reference ref
    cdef public Signals sig
    cdef public double t0, t_next, t_prev, v_prev, t_end
    cdef public long long next

    @cython.locals(sig=Signals, tr=double)
    cpdef object update(self, object ctx)

    @cython.locals(sig=Signals, t_prev=double, v_prev=double, tg=double, f=double, rec=object)
    cdef void _sample(self, double tr)
