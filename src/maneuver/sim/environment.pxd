# C types for environment.py when Cython compiles it (pure-Python mode: the .py is the source): the
# road model (physical_load.py) calls these each control step. Environment stays a Python class.
cimport cython
from libc cimport math  # the .py's math.sin etc.: the same C functions, without Python calls

cpdef double rolling_coefficient(int model, double v)

cpdef double air_density(double temperature_K, double pressure_Pa)

cpdef double wind_along(double wind_mps, double wind_from_rad)

@cython.locals(v_rel=double)
cpdef double aero_force(double rho, double cd_area_m2, double v, double head_wind_mps)

cpdef double roller_curvature_factor(double wheel_radius_m, double roller_radius_m)

@cython.locals(f_y=double, per_axle=double)
cpdef double curve_resistance(double mass_kg, double v, double radius_m, double cornering_stiffness_N_per_rad)
