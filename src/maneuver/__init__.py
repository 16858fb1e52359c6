"""maneuver: declarative test sequences for chassis dynamometers (roller test benches)."""

__version__ = "0.1.0"
