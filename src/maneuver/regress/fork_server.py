"""The server local workers are forked from: a clean interpreter that has imported what a run needs
(regress/preload.py), as a warm cluster worker has, with no state of the command and no threads.

Kept apart from the executors, which import the run's machinery: `maneuver regress` starts the
server before it imports anything heavy of its own, so the two load side by side.
"""

from __future__ import annotations

import multiprocessing


def context():
    """Workers forked from the server, so that none spends its first second importing; spawned
    where there is no fork server (Windows)."""
    if "forkserver" not in multiprocessing.get_all_start_methods():
        return multiprocessing.get_context("spawn")
    ctx = multiprocessing.get_context("forkserver")
    ctx.set_forkserver_preload(["maneuver.regress.workers_ignore_sigint", "maneuver.regress.preload"])
    return ctx


def prestart() -> None:
    """Start the fork server now, so that its imports overlap with the batch's expansion (this
    process checks the matrix meanwhile); a batch run in this process only never needs it."""
    ctx = context()
    if ctx.get_start_method() == "forkserver":
        from multiprocessing import forkserver

        forkserver.ensure_running()
