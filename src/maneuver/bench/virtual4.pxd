# C types for virtual4.py's physics steps when Cython compiles it (pure-Python mode: the .py is the
# source). VirtualMultiRollerBench itself stays a Python class: it implements the bench contract.
cimport cython

from maneuver.bench.load_cell cimport LoadCell
from maneuver.sim.car cimport FourWheelCar
from maneuver.sim.energy cimport PlantEnergy


cdef class Rollers:
    cdef readonly Py_ssize_t n  # (readonly: the arrays' length)
    # (readonly: indexed unchecked; the layout's lengths, set by __init__)
    cdef readonly double[::1] v, v_prev, a, integ, sp_prev, set_v, set_a, f_m, wheel_v, tyre, hold
    cdef readonly int[::1] roller_of, g_first, g_n, g_wheels, g_driven
    cdef public double m_roller, p0, p1, p2, kp, ki, f_max
    cdef public double e_tractive, e_rollers, e_robot_brake, e_car_on_rollers, e_bench_parasitic, e_kinetic
    cdef public list load_cells, encoder, cells
    cdef list _last_v
    cdef public double distance_m, speed_mps, load_cell_N

    @cython.locals(v_sum=double, f_sum=double, j=Py_ssize_t, cells=list, cell=LoadCell, x=double)
    cpdef void period(self, int n_sub, double h, FourWheelCar car, object set_speeds, object set_accels,
                      double c0, double c1, double c2, PlantEnergy energy)

    cpdef void account_into(self, PlantEnergy e)

    @cython.locals(w=double)
    cdef void _account(self, double t_sum, double own, double brake, double v, double v_new, double f,
                       double loss, double held_N, double m_kg, double h)

    @cython.locals(j=Py_ssize_t)
    cpdef list speeds(self)

    @cython.locals(nr=Py_ssize_t, v="double[::1]", v_prev="double[::1]", a="double[::1]", integ="double[::1]",
                   sp_prev="double[::1]", set_v="double[::1]", set_a="double[::1]", f_m="double[::1]",
                   wheel_v="double[::1]", tyre="double[::1]", hold="double[::1]", roller_of="int[::1]",
                   g_first="int[::1]", g_n="int[::1]", g_wheels="int[::1]", g_driven="int[::1]",
                   m_roller=double, p0=double, p1=double, p2=double, kp=double, ki=double, f_max=double,
                   m_w=double, v_still=double, dist=double, k=int, i=Py_ssize_t, j=Py_ssize_t,
                   q=Py_ssize_t, a_sum=double, sp0=double, sp=double, e=double, f=double, vj=double,
                   loss=double, f0=double, t_sum=double, held=double, net=double, aj=double, v_new=double,
                   m_turning=double, v_sum=double, held_N=double, own=double, brake=double,
                   own_loss="double[::1]", braking="double[::1]")
    cpdef double advance(self, int n_sub, double h, FourWheelCar car, object set_speeds, object set_accels,
                         double c0, double c1, double c2)
