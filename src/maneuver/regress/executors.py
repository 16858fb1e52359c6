"""Where a batch's runs execute: in this process, in local worker processes, or on a Dask cluster.

Each executor calls `done(outcome)` as runs finish, in whatever order they finish; the batch puts
them back in its own order. A lost worker costs only the runs it had not finished: they run again.
"""

from __future__ import annotations

import multiprocessing
import os
import signal
import uuid
from concurrent.futures import ProcessPoolExecutor, as_completed
from concurrent.futures.process import BrokenProcessPool
from typing import Callable

from maneuver.errors import ManeuverError
from maneuver.regress.spec import RunSpec
from maneuver.regress.worker import install_stop_handler, outcome, run_spec

Done = Callable[[dict], None]
MAX_ATTEMPTS = 3  # a run whose worker died this many times is reported as an error, not retried again
CONNECT_TIMEOUT_S = 20.0  # how long to wait for the Dask scheduler to answer


def run_here(specs: list[RunSpec], done: Done) -> None:
    for s in specs:
        done(run_spec(s.as_dict()))


def run_local(specs: list[RunSpec], workers: int, done: Done) -> None:
    """A pool of `workers` processes (spawned: a clean interpreter each, as a cluster worker has)."""
    if workers <= 1 or len(specs) <= 1:
        return run_here(specs, done)
    pending = {s.id: s for s in specs}
    attempts = dict.fromkeys(pending, 0)
    ctx = multiprocessing.get_context("spawn")
    while pending:
        pool = ProcessPoolExecutor(max_workers=min(workers, len(pending)), mp_context=ctx, initializer=install_stop_handler)
        futures = {}
        try:
            futures = {pool.submit(run_spec, s.as_dict()): rid for rid, s in pending.items()}
            for f in as_completed(futures):
                res = f.result()
                del pending[futures[f]]
                done(res)
        except BrokenProcessPool:
            # a worker process died (killed, out of memory): which run it held is unknown, so
            # every unfinished run counts an attempt and goes again in a fresh pool
            for rid in list(pending):
                attempts[rid] += 1
                if attempts[rid] >= MAX_ATTEMPTS:
                    done(outcome(pending.pop(rid), "error",
                                 f"its worker process died {MAX_ATTEMPTS} times; not retried"))
        except KeyboardInterrupt:
            _stop(pool, futures, pending, done)
            raise
        finally:
            pool.shutdown(wait=True, cancel_futures=True)


def _stop(pool: ProcessPoolExecutor, futures: dict, pending: dict, done: Done) -> None:
    """Ctrl-C or SIGTERM: queued runs are dropped; running ones get SIGINT, so that each runner
    takes its controlled stop and sends back its files (a terminal's Ctrl-C reaches them anyway,
    a SIGTERM to this process alone would not)."""
    for f in futures:
        f.cancel()
    for pid in list(getattr(pool, "_processes", None) or {}):  # the pool keeps its workers by pid
        try:
            os.kill(pid, signal.SIGINT)
        except OSError:
            pass
    for f, rid in futures.items():
        if f.cancelled() or rid not in pending:
            continue
        try:
            res = f.result(timeout=60)
        except BaseException:  # the worker died or was interrupted outside the run
            continue
        del pending[rid]
        done(res)


def run_dask(specs: list[RunSpec], address: str, done: Done) -> None:
    """Submit every run to the Dask scheduler at `address`; results stream back as they finish.

    A worker lost mid-run is Dask's to handle: the scheduler gives its unfinished tasks to other
    workers (up to distributed.scheduler.allowed-failures times); a run that still fails comes
    back as an error outcome, and the rest of the batch carries on.
    """
    try:
        from distributed import Client, as_completed as dask_completed
    except ImportError:
        raise ManeuverError("--cluster needs Dask's distributed: pip install 'maneuver[cluster]'") from None
    try:
        client = Client(address, timeout=f"{CONNECT_TIMEOUT_S}s")
    except (OSError, TimeoutError) as e:
        raise ManeuverError(f"cannot reach the Dask scheduler at {address}: {e}") from None
    token = uuid.uuid4().hex[:8]  # task keys unique to this batch: nothing is taken from another's cache
    try:
        futures = {}
        for s in specs:
            f = client.submit(run_spec, s.as_dict(), key=f"maneuver-{token}-{s.id}", pure=False)
            futures[f.key] = (f, s)
        try:
            for f in dask_completed([f for f, _ in futures.values()]):
                spec = futures[f.key][1]
                try:
                    done(f.result())
                except Exception as e:  # KilledWorker, a lost scheduler connection, ...
                    done(outcome(spec, "error", f"lost on the cluster: {type(e).__name__}: {e}"))
        except KeyboardInterrupt:
            # a task running on a worker cannot be stopped from here: its result is dropped
            client.cancel([f for f, _ in futures.values()])
            raise
    finally:
        client.close()
