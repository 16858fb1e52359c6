"""Worker processes on this machine, each with a pipe of its own.

Why not concurrent.futures.ProcessPoolExecutor: its workers share one result pipe, and a worker
killed while it writes a result (the OOM killer, a kill -9) leaves half a message in it; the pool's
reader then waits for the rest forever, and the batch hangs (seen in CI, reproduced with a worker
killed mid-send). Here each worker's pipe has one writer, the worker, so its death is an end of file
on that pipe alone: the run it had in hand goes again, and the other workers never notice.
"""

from __future__ import annotations

import os
import signal
import time
from collections import deque
from multiprocessing.connection import wait
from typing import Any, Callable

from maneuver.stopping import held

MAX_ATTEMPTS = 3  # a task whose worker died this many times is given up, not tried again
STOP_WAIT_S = 60.0  # on a stop, how long the runs in hand get to send back their files
EXIT_WAIT_S = 5.0  # at the end, how long a worker gets to leave before it is terminated


def _serve(conn, fn: Callable, initializer: Callable | None) -> None:
    """A worker: tasks in, answers out, until None or the pool's end of the pipe closes."""
    if initializer is not None:
        initializer()
    while True:
        try:
            task = conn.recv()
        except (EOFError, OSError):
            return
        if task is None:
            return
        try:
            answer = (True, fn(task))
        except Exception as e:  # the task's own failure goes back; the worker stays
            answer = (False, f"{type(e).__name__}: {e}")
        conn.send(answer)


class _Worker:
    def __init__(self, ctx, fn: Callable, initializer: Callable | None):
        self.conn, child = ctx.Pipe(duplex=True)
        self.proc = ctx.Process(target=_serve, args=(child, fn, initializer), name="maneuver-worker")
        self.proc.start()
        child.close()  # the worker holds the only writing end: its death is an end of file here
        self.task: int | None = None  # the number of the task in hand

    def give(self, i: int, task) -> bool:
        try:
            self.conn.send(task)
        except OSError:  # it died while idle
            return False
        self.task = i
        return True

    def leave(self) -> None:
        try:
            self.conn.send(None)
        except OSError:
            pass
        self.proc.join(EXIT_WAIT_S)
        if self.proc.is_alive():
            self.proc.kill()
            self.proc.join()
        self.conn.close()


Done = Callable[[Any, Any, "str | None"], None]  # done(task, answer, error): error is why it has no answer


class Pool:
    """`run(tasks)`: each task to a free worker, `done(task, answer, None)` as each comes back, in the
    order they finish; a task whose worker died MAX_ATTEMPTS times: `done(task, None, why)`."""

    def __init__(self, ctx, workers: int, fn: Callable, done: Done, initializer: Callable | None = None):
        self.ctx, self.n, self.fn, self.done, self.initializer = ctx, workers, fn, done, initializer
        self.tasks: list = []
        self.workers: list[_Worker] = []
        self.deaths: dict[int, int] = {}  # task number -> how many workers died running it

    def run(self, tasks: list) -> None:
        self.tasks = list(tasks)
        queue = deque(range(len(self.tasks)))
        try:
            for _ in range(min(self.n, len(self.tasks))):
                self.workers.append(self._start())
            while queue or self._busy():
                for w in self.workers:
                    if w.task is None and queue:
                        self._give(w, queue)
                self._collect(queue, timeout=None)
        except KeyboardInterrupt:  # Ctrl-C or SIGTERM: nothing more starts; the runs in hand stop
            self._stop()
            raise
        finally:
            for w in self.workers:
                w.leave()

    def _start(self) -> _Worker:
        return _Worker(self.ctx, self.fn, self.initializer)

    def _busy(self) -> list[_Worker]:
        return [w for w in self.workers if w.task is not None]

    def _give(self, w: _Worker, queue: deque) -> None:
        i = queue.popleft()
        if not w.give(i, self.tasks[i]):  # it died idle, before this task: not an attempt
            queue.appendleft(i)
            self._replace(w)

    def _collect(self, queue: deque | None, timeout: float | None) -> None:
        """Wait for answers or deaths and handle every one that is ready; `queue` None: stopping
        (a dead worker is not replaced, its task not tried again)."""
        busy = self._busy()
        ready = set(wait([w.conn for w in busy] + [w.proc.sentinel for w in busy], timeout))
        for w in busy:
            if w.conn in ready or w.proc.sentinel in ready:
                with held():  # a stop waits until the answer is read and its files are written
                    died = self._answer(w, queue)
                if died and queue is not None:
                    self._replace(w)

    def _answer(self, w: _Worker, queue: deque | None) -> bool:
        """Read `w`'s answer and deliver it; True if `w` died instead (its task queued again or given up)."""
        i, w.task = w.task, None
        try:
            ok, answer = w.conn.recv()
        except (EOFError, OSError):  # died running it (mid-answer too: the rest never comes, the pipe ends)
            deaths = self.deaths[i] = self.deaths.get(i, 0) + 1
            if queue is None:
                self.done(self.tasks[i], None, "its worker process died while the batch stopped")
            elif deaths >= MAX_ATTEMPTS:
                self.done(self.tasks[i], None, f"its worker process died {deaths} times running it; not tried again")
            else:
                queue.appendleft(i)
            return True
        self.done(self.tasks[i], answer if ok else None, None if ok else answer)
        return False

    def _replace(self, w: _Worker) -> None:
        w.leave()
        self.workers[self.workers.index(w)] = self._start()

    def _stop(self) -> None:
        """SIGINT to each worker with a task (a SIGTERM to this process alone does not reach them):
        each run takes its controlled stop and sends back its files, for up to STOP_WAIT_S."""
        for w in self._busy():
            try:
                os.kill(w.proc.pid, signal.SIGINT)
            except OSError:
                pass
        deadline = time.monotonic() + STOP_WAIT_S
        while self._busy() and time.monotonic() < deadline:
            try:
                self._collect(None, timeout=max(0.0, deadline - time.monotonic()))
            except KeyboardInterrupt:  # a second Ctrl-C: the answers on their way are still waited for
                continue
