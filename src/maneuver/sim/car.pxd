# C types for car.py when Cython compiles it (pure-Python mode: the .py is the source).
cimport cython

from maneuver.sim.powertrain cimport ElectricPowertrain, _Base

cdef double _STILL


cdef class CarOnRollers:
    cdef public object vehicle
    cdef public int gear
    cdef public double mass_on_rollers_kg, c0, c1, c2, brake, brake_force_max_N, brake_force_N
    cdef public _Base pt
    cdef bint _electric

    @cython.locals(f=double, m=double, b=double, fb=double, regen=double, ept=ElectricPowertrain)
    cpdef (double, double) drive(self, double v, double a_prev, double dt)


cdef class FourWheelCar:
    cdef public object vehicle, driven, extra_brake
    cdef public CarOnRollers inner
    cdef public double wheel_mass_kg, coupled_mass_kg, brake_max_N, coupled_now_kg
    cdef public int n_driven
    cdef readonly double[::1] own_loss_N, brake_N  # (readonly: the car's own, four long)
    cdef double[::1] _driven, _brake_share, _extra_brake
    cdef double _l0, _l1, _l2

    @cython.locals(inner=CarOnRollers, drv="double[::1]", share="double[::1]", extra="double[::1]",
                   v_sum=double, v_carrier=double, pt=_Base, f_drive=double, m_gear=double, per=double,
                   l0=double, l1=double, l2=double, brake=double, b_max=double, i=Py_ssize_t, v=double,
                   f=double, b=double, fb=double, c0=double, loss=double, own="double[::1]",
                   braking="double[::1]")
    cpdef void wheel_forces_into(self, double[::1] speeds, double a, double dt, double[::1] out,
                                 double[::1] hold)
