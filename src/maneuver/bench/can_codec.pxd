# C types for can_codec.py when Cython compiles it (pure-Python mode: the .py is the source).
cimport cython
from libc cimport math  # the .py's math.floor: the C function, without a Python call
from libc.stdint cimport int64_t, uint64_t

cdef int _IDENTITY, _INTEGER, _LINEAR
cdef double _FAST_X
cdef Py_ssize_t _MAX_SIGNALS


@cython.locals(r=double, d=double)
cdef double _round_half_even(double x)


cdef class FrameCodec:
    cdef readonly object message
    cdef readonly tuple names
    cdef readonly object frame_id
    cdef readonly Py_ssize_t length
    cdef object _word
    cdef tuple _signals
    cdef readonly bint fast
    cdef Py_ssize_t _n
    # the fast path's table, one entry a signal (at most 64 in a classic frame)
    cdef int _start[64]
    cdef int _kind[64]
    cdef uint64_t _mask[64]
    cdef int64_t _hi_i[64]
    cdef bint _signed[64]
    cdef bint _float[64]
    cdef bint _int_scale[64]
    cdef double _scale[64]
    cdef double _offset[64]
    cdef double _lo[64]
    cdef double _hi[64]

    @cython.locals(n=Py_ssize_t, i=Py_ssize_t, word=uint64_t, x=double, bits=int64_t, kind=int)
    cpdef bytes encode_values(self, tuple values)

    @cython.locals(n=Py_ssize_t, i=Py_ssize_t, word=uint64_t, bits=uint64_t, raw=int64_t, out=list)
    cpdef tuple decode(self, object data)
