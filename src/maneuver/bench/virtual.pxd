# C types for virtual.py's physics steps when Cython compiles it (pure-Python mode: the .py is the
# source). VirtualBench itself stays a Python class: it implements the bench contract; its Roller
# holds the state and advances it in one typed call a control period.
cimport cython

from maneuver.bench.load_cell cimport LoadCell
from maneuver.sim.car cimport CarOnRollers
from maneuver.sim.energy cimport PlantEnergy


cdef class Roller:
    cdef public double m_roller, p0, p1, p2, kp, ki, f_max, c0, c1, c2
    cdef public LoadCell cell
    cdef public double v, v_prev, sp_prev, a, integ, speed_mps, load_cell_N, distance_m
    cdef readonly double[::1] history  # (readonly: indexed unchecked, hn long)
    cdef readonly Py_ssize_t hn, hi  # (readonly: history's length and index)
    cdef public bint saturated
    cdef public long saturated_steps
    cdef public int n  # physics steps a control period, of h s; the car (or None) and the ledger (period)
    cdef public double h
    cdef public CarOnRollers car
    cdef public PlantEnergy energy

    cpdef void calibrate(self, double c0, double c1, double c2)

    @cython.locals(i=Py_ssize_t)
    cpdef void stop(self)

    @cython.locals(sp0=double, dsp=double, ff0=double, l0=double, l1=double, l2=double, m_static=double,
                   mounted=CarOnRollers, c1=double, c2=double, kp=double, ki=double, f_max=double, v=double,
                   v_prev=double, a=double, integ=double, v_still=double, saturated=bint, f_m=double,
                   dist=double, e_drive=double, e_machine=double, e_brake=double, e_kinetic=double, m0=double,
                   m1=double, m2=double, f_brake=double, j=int, sp=double, e=double, f_drive=double,
                   m_coupled=double, f_m_total=double, m_total=double, fade=double, f0=double, w=double,
                   hi=Py_ssize_t, n=int, h=double, car=CarOnRollers, energy=PlantEnergy)
    cpdef void period(self, double set_speed_mps, double set_accel_mps2, bint force_control, double force_cmd)


cdef void _period(object bench, Roller r, double set_speed_mps, double set_accel_mps2, bint force_control,
                  double force_cmd)
