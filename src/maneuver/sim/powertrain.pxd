# C types for powertrain.py when Cython compiles it (pure-Python mode: the .py is the source).
cimport cython

cdef double _TABLE_STEP_RPM, _RPM


cdef class EngineMap:
    cdef public double idle_w, max_w, inertia
    cdef double[:] _full, _drag, _dfull, _ddrag
    cdef Py_ssize_t _n
    cdef double _k_gov, _stall_w

    @cython.locals(x=double, i=Py_ssize_t, f=double)
    cpdef (double, double) curves(self, double w)

    @cython.locals(full=double, drag=double, stall=double, t=double, gov=double)
    cpdef double torque(self, double w, double pedal)


cdef class ShiftLines:
    cdef public int gears
    cdef double[:] _up, _dn, _upf, _dnf

    @cython.locals(g=int)
    cpdef int gear(self, int gear, double v_kmh, double pedal)


cdef class _Base:
    cdef public object pt
    cdef public double r, eta, pedal, clutch, engine_w
    cdef public int gear
    cdef public bint locked
    cdef double[:] _n

    cpdef double ratio(self, int gear)
    cpdef (double, double) drive(self, double v, double a_prev, double dt)

    @cython.locals(f=double)
    cdef double _force(self, double torque, double n)


cdef class ManualPowertrain(_Base):
    cdef public EngineMap engine
    cdef double _it, _cap
    cdef double[:] _m_locked, _m_slip

    @cython.locals(eng=EngineMap, ie=double, gear=int, cap=double, w_e=double, n=double, r=double,
                   w_in=double, locked=bint, t_e=double, t_c=double, dw=double, w_new=double)
    cpdef (double, double) drive(self, double v, double a_prev, double dt)


cdef class AutomaticPowertrain(_Base):
    cdef public EngineMap engine
    cdef public object tc, manual_gear
    cdef public int selected
    cdef public double shift_left_s  # the torque phase of a shift still to come (PT-7)
    cdef double _it, _lu_cap, _lu_max
    cdef ShiftLines _lines

    cpdef int _tcu(self, double v_kmh)

    @cython.locals(eng=EngineMap, ie=double, w_e=double, g=int, n=double, r2=double, w_t=double,
                   v_kmh=double, on_speed=double, cap=double, t_e=double, t_t=double, t_p=double,
                   dw=double, t_lu=double, w_new=double)
    cpdef (double, double) drive(self, double v, double a_prev, double dt)

    @cython.locals(t_p=double, sr=double, c=double, tr=double)
    cpdef double converter_output_Nm(self, double w_e, double w_t)


cdef class ElectricPowertrain(_Base):
    cdef public double n, t_max, p_max, w_max, t_regen, p_regen, regen_force_N

    @cython.locals(w=double, t=double)
    cpdef double regen_available_N(self, double v)

    @cython.locals(w=double, t_avail=double, t=double)
    cpdef (double, double) drive(self, double v, double a_prev, double dt)
