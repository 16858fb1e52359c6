# C types for reading.py when Cython compiles it (pure-Python mode: the .py is the source).
cimport cython


cdef class Reading:
    cdef public object sig
    cdef public str attr
    cdef public bint absolute, ratio
    cdef public Reading other

    @cython.locals(x=object, o=object)
    cpdef object value(self)


cdef class Bound:
    cdef public object sig
    cdef public str attr
    cdef public double limit, scale
    cdef public bint absolute

    @cython.locals(x=object)
    cpdef object value(self)

    @cython.locals(v=object, x=double)
    cpdef bint holds(self)


@cython.locals(term=object, bound=Bound)
cpdef bint all_hold(tuple terms)
