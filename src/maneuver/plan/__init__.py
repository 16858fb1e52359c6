"""The checker: a parsed sequence (maneuver.model) -> a Plan, with every file it names resolved,
the bench read as data (model/benches.py) and every statement checked by its rule (plan/rules/).
"""

from __future__ import annotations

from maneuver.plan.check import check_model, check_sequence, check_source
from maneuver.plan.plan import Plan

__all__ = ["Plan", "check_sequence", "check_model", "check_source"]
