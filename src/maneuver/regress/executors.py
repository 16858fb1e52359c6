"""Where a batch's runs execute: in this process, in local worker processes, or on a Dask cluster.

Each executor calls `done(outcome)` as runs finish, in whatever order they finish; the batch puts
them back in its own order. A lost worker costs only the runs it had not finished: they run again.
"""

from __future__ import annotations

import multiprocessing
import os
import signal
import uuid
from concurrent.futures import FIRST_COMPLETED, ProcessPoolExecutor, wait
from concurrent.futures.process import BrokenProcessPool
from typing import Callable

from maneuver.errors import Interrupted, ManeuverError
from maneuver.regress.spec import RunSpec
from maneuver.regress.worker import outcome, run_spec, stop_requested, warm

Done = Callable[..., None]  # done(outcome[, spec])
MAX_ATTEMPTS = 3  # a run whose worker died this many times is reported as an error, not retried again
CONNECT_TIMEOUT_S = 20.0  # how long to wait for the Dask scheduler to answer


def run_here(specs: list[RunSpec], done: Done) -> None:
    """In this process, one after the other; a stop asked for during a run ends the batch after it."""
    for s in specs:
        done(run_spec(s.as_dict()))
        if stop_requested():
            raise Interrupted(stop_requested())


def _context():
    """Workers forked from a server process that has imported what a run needs (a clean interpreter
    with maneuver loaded, as a warm cluster worker is: no state of this process, no threads), so no
    worker spends its first second importing; spawned where there is no fork server (Windows)."""
    if "forkserver" not in multiprocessing.get_all_start_methods():
        return multiprocessing.get_context("spawn")
    ctx = multiprocessing.get_context("forkserver")
    ctx.set_forkserver_preload(["maneuver.regress.preload"])
    return ctx


def prestart() -> None:
    """Start the fork server now, so that its imports overlap with the batch's expansion (this
    process checks the matrix meanwhile); a batch run in this process only never needs it."""
    ctx = _context()
    if ctx.get_start_method() == "forkserver":
        from multiprocessing import forkserver

        forkserver.ensure_running()


def _pool(workers: int) -> ProcessPoolExecutor:
    return ProcessPoolExecutor(max_workers=workers, mp_context=_context(), initializer=warm)


def run_local(specs: list[RunSpec], workers: int, done: Done) -> None:
    """A pool of `workers` processes (each a clean interpreter with maneuver imported: _context).

    If a worker process dies (killed, out of memory), the pool breaks. The runs that were in the
    workers' hands then go again one at a time, each in a pool of its own, so that a run that kills
    its worker every time is found and reported (after MAX_ATTEMPTS) without taking the others with
    it; the runs that had not started go back to a fresh pool.
    """
    if workers <= 1 or len(specs) <= 1:
        return run_here(specs, done)
    pending = list(specs)
    while pending:
        suspects, pending = _pool_run(pending, workers, done)
        for spec in suspects:
            _isolated(spec, done)


def _pool_run(specs: list[RunSpec], workers: int, done: Done) -> tuple[list[RunSpec], list[RunSpec]]:
    """Run in one pool until it ends or breaks: ([], []) or (runs in hand, runs not started)."""
    pool = _pool(min(workers, len(specs)))
    futures: dict = {}
    started: set = set()
    delivered: set = set()
    try:
        futures = {pool.submit(run_spec, s.as_dict()): s for s in specs}
        waiting = set(futures)
        while waiting:
            finished, waiting = wait(waiting, timeout=0.2, return_when=FIRST_COMPLETED)
            started |= {f for f in waiting if f.running()}  # handed to a worker (or its one-slot queue)
            for f in finished:
                done(f.result())
                delivered.add(f)
        return [], []
    except BrokenProcessPool:
        # a run that came back before the pool broke is kept, even if the break was found first
        for f in futures:
            if f not in delivered and f.done() and not f.cancelled() and f.exception() is None:
                done(f.result())
                delivered.add(f)
        unfinished = [f for f in futures if f not in delivered]
        return ([futures[f] for f in unfinished if f in started],
                [futures[f] for f in unfinished if f not in started])
    except KeyboardInterrupt:
        _stop(pool, futures, done)
        raise
    finally:
        pool.shutdown(wait=True, cancel_futures=True)


def _isolated(spec: RunSpec, done: Done) -> None:
    for _ in range(MAX_ATTEMPTS):
        pool = _pool(1)
        try:
            done(pool.submit(run_spec, spec.as_dict()).result())
            return
        except BrokenProcessPool:
            continue
        finally:
            pool.shutdown(wait=True, cancel_futures=True)
    done(outcome(spec, "error", f"its worker process died {MAX_ATTEMPTS} times running it alone; not retried"))


def _stop(pool: ProcessPoolExecutor, futures: dict, done: Done) -> None:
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
    for f in futures:
        if f.cancelled():
            continue
        try:
            res = f.result(timeout=60)
        except BaseException:  # the worker died or was interrupted outside the run
            continue
        done(res)


TLS_KEYS = ("ca", "cert", "key")  # the CA certificate, this client's certificate and its private key


def cluster_security(address: str, tls: dict | None):
    """distributed's Security for a tls:// address, from the certificate files (`tls`: ca, cert,
    key); None for tcp:// (which trusts every machine that can reach the scheduler: docs/regression.md)."""
    tls = {k: v for k, v in (tls or {}).items() if v}
    if not address.startswith("tls://"):
        if tls:
            raise ManeuverError(f"--cluster {address}: certificates are given, but the address is not tls://; "
                                "give the scheduler's tls://HOST:PORT")
        return None
    missing = [f"--tls-{k}" for k in TLS_KEYS if k not in tls]
    if missing:
        raise ManeuverError(f"--cluster {address} needs {', '.join(missing)} (or tls_{missing[0][6:]} in the "
                            "matrix's [cluster] table)")
    absent = [str(tls[k]) for k in TLS_KEYS if not os.path.isfile(tls[k])]
    if absent:
        raise ManeuverError(f"--cluster {address}: no such certificate file: {', '.join(absent)}")
    from distributed.security import Security

    return Security(tls_ca_file=str(tls["ca"]), tls_client_cert=str(tls["cert"]), tls_client_key=str(tls["key"]),
                    require_encryption=True)


def run_dask(specs: list[RunSpec], address: str, done: Done, tls: dict | None = None) -> None:
    """Submit every run to the Dask scheduler at `address`; results stream back as they finish.

    A worker lost mid-run is Dask's to handle: the scheduler gives its unfinished tasks to other
    workers (up to distributed.scheduler.allowed-failures times); a run that still fails comes
    back as an error outcome, and the rest of the batch carries on.
    """
    try:
        from distributed import Client, as_completed as dask_completed
    except ImportError:
        raise ManeuverError("--cluster needs Dask's distributed: pip install 'maneuver[cluster]'") from None
    security = cluster_security(address, tls)
    try:
        client = Client(address, timeout=f"{CONNECT_TIMEOUT_S}s", security=security)
    except (OSError, TimeoutError, ValueError) as e:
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
                    res = f.result()
                except Exception as e:  # KilledWorker, a lost scheduler connection, ...
                    res = outcome(spec, "error", f"lost on the cluster: {type(e).__name__}: {e}")
                done(res, spec)  # the answer is checked against the run it was asked for (regress/names.py)
        except KeyboardInterrupt:
            # a task running on a worker cannot be stopped from here: its result is dropped
            client.cancel([f for f, _ in futures.values()])
            raise
    finally:
        client.close()
