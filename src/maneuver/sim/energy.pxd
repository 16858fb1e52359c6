# C types for energy.py when Cython compiles it (pure-Python mode: the .py is the source): the
# ledgers' components are doubles, so the compiled benches and road models add to them in C.
cimport cython


cdef class PlantEnergy:
    cdef public double tractive, rollers, robot_brake, car_on_rollers, bench_parasitic, kinetic


cdef class RoadEnergy:
    cdef public double tyre, aerodynamic, rolling, grade, bench_brake, inertial

    @cython.locals(w=double)
    cpdef void add(self, double V0, double V1, double dt, double tyre_N, double road_N, double aero_N,
                   double grade_N, double extra_N, double m_sim_kg)
