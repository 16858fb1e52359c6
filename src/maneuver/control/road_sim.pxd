# C types for road_sim.py when Cython compiles it (pure-Python mode: the .py is the source).
# RoadLoadSimulator stays a Python class (its force function may be any callable).

cpdef double tyre_force(tuple cal, double m_roller, double cell_N, double v_fbk, double a_prev)
