# C types for wheels.py when Cython compiles it (pure-Python mode: the .py is the source).
cimport cython

cdef double _V_MIN, _G


@cython.locals(fz_front=double, fz_rear=double, lat=double)
cpdef (double, double, double, double) normal_loads(double m, double share_front, double a_x, double a_y_left, double h, double wheelbase,
                        double track)

@cython.locals(inner=double, outer=double)
cpdef (double, double, double, double) path_speeds(double v, double radius, bint left, double track)

cpdef double slip(double wheel_speed, double path_speed)
