"""What every run of a batch needs before it starts, loaded and built once a process.

A local pool's fork server imports this module, so each worker forked from it starts with it all
(executors.py); a worker of another kind calls `warm()` (a spawned one, or a Dask worker's first
run). Importing it does the work: the modules a run imports on its way (the checker, the runner, the
judges, the reports, scipy's quadrature), the language's parser (its LALR tables take a second to
build), and the judges' table with its entry points.
"""

from __future__ import annotations

import importlib

MODULES = ("maneuver.plan", "maneuver.session", "maneuver.report.reports", "maneuver.report.html",
           "maneuver.report.junit", "maneuver.bench.virtual", "maneuver.bench.load_cell", "scipy.optimize")


def warm() -> None:
    for name in MODULES:
        importlib.import_module(name)
    from maneuver.criteria import judges
    from maneuver.dsl.grammar import parser

    parser()
    judges()


warm()
