# C types for road_sim.py when Cython compiles it (pure-Python mode: the .py is the source).
# The road model's state is typed; its physical force function stays any Python object.
cimport cython

from maneuver.sim.energy cimport RoadEnergy

@cython.locals(c0=double, c1=double, c2=double)
cpdef double tyre_force(tuple cal, double m_roller, double cell_N, double v_fbk, double a_prev)


cdef class RoadLoadSimulator:
    cdef public double dt, m_sim, m_roller, s0, s1, s2, V, a, force_N, extra_N, m_base
    cdef public tuple cal
    cdef public object force_fn
    cdef public RoadEnergy energy

    cpdef void set_added_mass(self, double kg)

    cpdef void reset(self, double v_mps, double a_mps2=*)

    @cython.locals(fx=double, V=double, Vm=double, fm=double, a=double, V0=double)
    cpdef double update(self, double load_cell_N, double v_fbk, object a_cell=*)
