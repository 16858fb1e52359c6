"""A run that kills its worker process, as a crash in C code would: for the executors' tests."""

import os

from maneuver.regress.worker import run_spec


def poisoned(spec: dict) -> dict:
    if spec["id"].endswith("__0001"):
        os._exit(3)
    return run_spec(spec)
