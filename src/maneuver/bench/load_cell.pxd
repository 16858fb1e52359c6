# C types for load_cell.py when Cython compiles it (pure-Python mode: the .py is the source).
cimport cython
from libc cimport math  # the .py's math.floor: C's, on a double

cdef Py_ssize_t _BLOCK  # draws at a time (a C integer: compared every reading)


cdef class _Cell:
    cdef public double sigma, res, limit
    cdef public object rng
    cdef public list noise
    cdef public Py_ssize_t i

    @cython.locals(i=Py_ssize_t, x=double, lim=double, res=double, y=double)
    cpdef double read(self, double f)


cdef class LoadCell:
    cdef public _Cell low, high
    cdef public double f_from, f_span

    @cython.locals(high=_Cell, fh=double, fl=double, w=double)
    cpdef double read(self, double f)


@cython.locals(f=double, d=double)
cpdef double _round_even(double y)
