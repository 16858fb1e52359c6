"""Where a batch's runs execute: in this process, in local worker processes, or on a Dask cluster.

Each executor calls `done(outcome)` as runs finish, in whatever order they finish; the batch puts
them back in its own order. A lost worker costs only the runs it had not finished: they run again.
"""

from __future__ import annotations

import os
import uuid
from typing import Callable

from maneuver.errors import Interrupted, ManeuverError
from maneuver.regress.fork_server import context
from maneuver.regress.local_pool import Pool
from maneuver.regress.spec import RunSpec
from maneuver.regress.worker import outcome, run_spec, stop_requested, warm

Done = Callable[..., None]  # done(outcome[, spec])
CONNECT_TIMEOUT_S = 20.0  # how long to wait for the Dask scheduler to answer


def run_here(specs: list[RunSpec], done: Done) -> None:
    """In this process, one after the other; a stop asked for during a run ends the batch after it."""
    for s in specs:
        done(run_spec(s.as_dict()))
        if stop_requested():
            raise Interrupted(stop_requested())


def run_local(specs: list[RunSpec], workers: int, done: Done) -> None:
    """`workers` processes (each a clean interpreter with maneuver imported: fork_server.context), each with a
    pipe of its own (local_pool.py). A worker that dies (killed, out of memory) costs only the run it
    had in hand: that run goes again in a fresh worker, and a run that killed its worker
    MAX_ATTEMPTS times is reported as an error; the other workers carry on."""
    if workers <= 1 or len(specs) <= 1:
        return run_here(specs, done)

    def answered(spec: RunSpec, answer, error: str | None) -> None:
        done(answer if error is None else outcome(spec, "error", error))

    Pool(context(), workers, _run, answered, initializer=warm).run(specs)


def _run(spec: RunSpec) -> dict:
    return run_spec(spec.as_dict())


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
