# C types for decimals.py when Cython compiles it (pure-Python mode: the .py is the source).
cimport cython
from libc cimport math  # the .py's math.floor, fmod, fabs, copysign: C functions, no Python calls

cdef double _SPLIT, _FAST_LIMIT
cdef Py_ssize_t _BUFFER


@cython.locals(c=double, a_hi=double, a_lo=double, b_hi=double, b_lo=double)
cdef double _product_error(double a, double b, double hi)


@cython.locals(hi=double, n=double, frac=double, lo=double)
cdef double _rounded(double a, double scale)


@cython.locals(n=Py_ssize_t, at=Py_ssize_t, i=Py_ssize_t, p=int, x=double, a=double, scale=double)
cpdef str _c_row(tuple values, tuple places, tuple columns, object python, bytearray buf)


@cython.locals(width=int, rest=cython.longlong, end=Py_ssize_t, i=Py_ssize_t, k=int)
cdef Py_ssize_t _digits(bytearray out, Py_ssize_t at, long long digits, int places)


@cython.locals(j=Py_ssize_t, data=bytes)
cdef Py_ssize_t _copy(bytearray out, Py_ssize_t at, str text)
