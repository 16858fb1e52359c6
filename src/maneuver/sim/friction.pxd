# C types for friction.py when Cython compiles it (pure-Python mode: the .py is the source).
cimport cython
from libc cimport math  # the .py's math.exp, math.copysign: the same C functions, without Python calls


@cython.locals(s=double, base=double, kn=double)
cpdef double mu(double c1, double c2, double c3, double c4, double c5, double slip, double v, double fz_N)


@cython.locals(f=double, eps=double, v_min=double, df_ds=double)
cpdef (double, double) force_and_slope(double c1, double c2, double c3, double c4, double c5, double s,
                                        double v, double fz)
