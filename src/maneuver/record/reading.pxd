# C types for reading.py when Cython compiles it (pure-Python mode: the .py is the source).
cimport cython


cdef class Reading:
    cdef public object sig
    cdef public str attr
    cdef public bint absolute, ratio
    cdef public Reading other

    @cython.locals(x=object, o=object)
    cpdef object value(self)


cdef tuple _OPS


cdef class Comparison:
    cdef public object sig, limit
    cdef public str attr
    cdef public int op
    cdef public bint absolute
    cdef public double scale
    cdef bint _float_limit
    cdef double _limit

    @cython.locals(x=object)
    cpdef object value(self)

    @cython.locals(v=object, x=double, f=double, w=object, lim=object, op=int)
    cpdef bint holds(self)


cdef class Bound(Comparison):
    pass


cdef class MaxBound:
    cdef public object obj
    cdef public str attr
    cdef public double limit

    @cython.locals(values=object, x=double)
    cpdef bint holds(self)


@cython.locals(x=double, y=double, item=object, i=Py_ssize_t)
cpdef double _float_max(list values)


@cython.locals(term=object, comparison=Comparison, most=MaxBound)
cpdef bint all_hold(tuple terms)
