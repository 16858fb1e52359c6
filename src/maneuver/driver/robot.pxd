# C types for robot.py when Cython compiles it (pure-Python mode: the .py is the source).
cimport cython

from maneuver.driver.actuators cimport Actuator, GearLever
from maneuver.sim.powertrain cimport EngineMap, ShiftLines


cdef class Reference:
    cdef public list v
    cdef public double step
    cdef public Py_ssize_t n
    cdef public object gear

    @cython.locals(x=double, i=Py_ssize_t, v=list, a=double, b=double)
    cpdef double at(self, double t)


cdef class DriverRobot:
    cdef public object vehicle, car, tuning, pt, kind, roadload, decelerate_with, gear_mode
    cdef public object open_loop_pedal, _phase
    cdef public double dt, r, m_eff, brake_gain_N, dyno_force_N, ref_t0, v_ref
    cdef public double _integ, _phase_t, _last_shift_t, _preview_s, _kp, _ki
    cdef public double _eta, _motor_torque_Nm, _motor_power_W
    cdef public int fixed_gear, _next_gear
    cdef public bint full_pedal
    cdef public EngineMap engine
    cdef public ShiftLines _lines
    cdef public Actuator pedal, brake, clutch
    cdef public GearLever lever
    cdef public Reference ref
    cdef public list _ratios, _coupled

    @cython.locals(dt=double, gear_now=int, wanted=int, pedal_cmd=double, brake_cmd=double,
                   clutch_cmd=double, ref=Reference, f_req=double, v_ref=double, pedal=double)
    cpdef update(self, double t, double v)

    @cython.locals(tr=double, ref=Reference)
    cdef bint _standing(self, double t)

    @cython.locals(ref=Reference, tr=double, v_ref=double, tp=double, a_ref=double, e=double,
                   m_ff=double, a0=double, a1=double, a2=double, f_rl=double, a_cmd=double,
                   saturated=bint)
    cdef (double, double) _force_request(self, double t, double v, int gear)

    cdef double _coupled_mass(self, int gear)

    @cython.locals(f_full=double, f_zero=double, span=double, pedal=double, need=double, brake=double)
    cdef (double, double) _pedal_and_brake(self, double f_req, double v, int gear)

    @cython.locals(eta=double, n=double, w=double, t_avail=double, full=double, drag=double, k=double,
                   w_t=double, w_e=double, t_zero=double, sr=double, tr=double)
    cdef (double, double) _force_range(self, double v, int gear)

    cdef int _wanted_gear(self, double t, double v)

    cpdef int schedule_gear(self, double v)

    @cython.locals(lever=GearLever, moving_off=bint, frac=double)
    cdef (double, double) _manual(self, double t, double v, double v_ref, int wanted, double pedal)

    @cython.locals(lever=GearLever, n=double, w_in=double, idle=double, slowing=bint)
    cdef str _stopping(self, double v, double v_ref, bint moving_off)

    @cython.locals(lever=GearLever)
    cdef (double, double) _stopped(self, double t, double v, double v_ref, int wanted, bint moving_off)

    @cython.locals(lever=GearLever, slowing_to_stop=bint)
    cdef bint _shift_begins(self, double t, double v, double v_ref, int wanted)

    @cython.locals(n=double, dw=double)
    cdef (double, double) _shift_close(self, double v, double pedal)
