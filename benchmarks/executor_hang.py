"""A worker killed while it sends a large answer: concurrent.futures.ProcessPoolExecutor against
maneuver's local pool (docs/regression.md, "Workers and clusters").

    python benchmarks/executor_hang.py [--mb 400] [--wait 10]

Each pool runs one task that returns `--mb` megabytes; the worker is killed (SIGKILL) a second
after the task was handed over, while the answer is on its way. Prints, for each, what came back
within `--wait` seconds: the answer, an error, or nothing (a hang).
"""

from __future__ import annotations

import argparse
import os
import signal
import threading
import time
from concurrent.futures import ProcessPoolExecutor

from maneuver.regress import fork_server
from maneuver.regress.local_pool import Pool


def answer(n: int) -> bytes:
    return b"x" * n


def _kill_later(pid: int, after_s: float) -> None:
    threading.Timer(after_s, os.kill, (pid, signal.SIGKILL)).start()


def executor(n: int, wait_s: float) -> str:
    pool = ProcessPoolExecutor(1, mp_context=fork_server.context())
    pool.submit(int, 0).result()  # its worker is up
    f = pool.submit(answer, n)
    _kill_later(next(iter(pool._processes)), 1.0)
    try:
        got = f.result(timeout=wait_s)
        return f"the answer ({len(got)} bytes): not killed in time"
    except TimeoutError:
        return f"nothing after {wait_s:.0f} s: hung (its manager thread waits for the rest of the message)"
    except Exception as e:
        return f"{type(e).__name__}"


def local_pool(n: int, wait_s: float) -> str:
    got: list = []
    pool = Pool(fork_server.context(), 1, answer, lambda t, a, e: got.append((a, e)))
    killer = threading.Thread(target=lambda: (time.sleep(0.5), _kill_later(pool.workers[0].proc.pid, 0.5)))
    killer.start()
    t0 = time.monotonic()
    pool.run([n])
    a, e = got[0]
    return (f"the answer ({len(a)} bytes) after {time.monotonic() - t0:.1f} s, its worker died "
            f"{pool.deaths.get(0, 0)} time(s) and the task went again" if a is not None else f"error: {e}")


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--mb", type=int, default=400)
    ap.add_argument("--wait", type=float, default=10.0)
    a = ap.parse_args()
    n = a.mb * 1_000_000
    print(f"ProcessPoolExecutor: {executor(n, a.wait)}", flush=True)
    print(f"maneuver local pool: {local_pool(n, a.wait)}", flush=True)
    os._exit(0)  # the hung executor's threads would hold the interpreter's exit


if __name__ == "__main__":
    main()
