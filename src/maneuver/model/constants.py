"""Constants of the language's meaning that the checker and the runner must agree on.

They live here, in the model, so that the checker never imports the scheduler to learn them.
"""

from __future__ import annotations

import math

DEFAULT_BENCH = "single_roller_2wd"  # a sequence that names no bench
DEFAULT_TIMESTEP_S = 0.01  # the control step when neither the file nor the command line gives one
# the longest physics step when neither gives one: the plant and the drive's speed loop run at 1 kHz
# or faster, as a drive's loop does inside its converter (docs/physics.md CD-3)
DEFAULT_PHYSICS_STEP_S = 0.001


def default_physics_step(dt: float) -> float:
    """The longest whole fraction of the control step dt not above DEFAULT_PHYSICS_STEP_S."""
    return dt / math.ceil(dt / DEFAULT_PHYSICS_STEP_S - 1e-9)
DEFAULT_RECORD_HZ = 10.0  # recording.csv's rate when the file gives none
DEFAULT_BAND_WIDTH_MPS = 10.0 / 3.6  # a coastdown's (and a mode-1 calibration's) bands: 10 km/h
RUN_UP_MPS = 5.0 / 3.6  # a mode-1 calibration motors this far above V1 before it lets go
