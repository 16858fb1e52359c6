"""Bench procedures as pure analysis (docs/procedures.md): what the scheduler's procedure actions
measure goes in, figures and coefficients come out. No bench, no clock."""
