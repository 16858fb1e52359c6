# C types for reading.py when Cython compiles it (pure-Python mode: the .py is the source).
cimport cython


cdef class Reading:
    cdef public object sig
    cdef public str attr
    cdef public bint absolute, ratio
    cdef public Reading other

    @cython.locals(x=object, o=object)
    cpdef object value(self)
