# C types for signals.py when Cython compiles it (pure-Python mode: the .py is the source).
# The record is written every control step (scheduler/tick.py): a float signal is a C double there,
# and a Python float wherever Python reads it. A gear is an int; the ledgers are objects.


cdef class Signals:
    cdef public double t_s, step_time_s, speed_mps, set_speed_mps, force_N, load_cell_N, accel_mps2
    cdef public double distance_m, target_speed_mps, pedal, brake, clutch, engine_rpm
    cdef public object gear, plant_energy, road_energy
    cdef public double roller_speed_fl, roller_speed_fr, roller_speed_rl, roller_speed_rr
    cdef public double wheel_speed_fl, wheel_speed_fr, wheel_speed_rl, wheel_speed_rr
    cdef public double slip_fl, slip_fr, slip_rl, slip_rr
    cdef public double tyre_force_fl, tyre_force_fr, tyre_force_rl, tyre_force_rr
    cdef public double normal_load_fl, normal_load_fr, normal_load_rl, normal_load_rr
