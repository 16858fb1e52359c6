# C types for virtual.py's physics steps when Cython compiles it (pure-Python mode: the .py is the
# source). VirtualBench itself stays a Python class: it implements the bench contract.
cimport cython

from maneuver.sim.car cimport CarOnRollers


@cython.locals(v_still=double, saturated=bint, f_m=double, dist=double, j=int, sp=double, e=double,
               f_drive=double, m_coupled=double, f_m_total=double, m_total=double, f0=double, fade=double, f_brake=double,
               w=double, e_drive=double, e_machine=double, e_brake=double, e_kinetic=double, m0=double,
               m1=double, m2=double)
cpdef tuple substeps(int n, double h, double v, double v_prev, double a, double integ, double sp0,
                     double dsp, double ff0, double c1, double c2, double kp, double ki, double f_max,
                     bint force_control, double force_cmd, double l0, double l1, double l2,
                     double m_static, CarOnRollers car)
