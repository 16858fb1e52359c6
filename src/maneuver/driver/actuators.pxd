# C types for actuators.py when Cython compiles it (pure-Python mode: the .py is the source).
cimport cython


cdef class Actuator:
    cdef public double position
    cdef public double _step
    cdef public list _ring
    cdef public Py_ssize_t _i

    @cython.locals(ring=list, i=Py_ssize_t, target=double, p=double, s=double)
    cpdef double follow(self, double command)


cdef class GearLever:
    cdef public int engaged, target
    cdef public double _left, _travel

    cpdef select(self, int gear)
    cpdef int step(self, double dt)
