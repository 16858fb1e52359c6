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
        try:
            conn.send(answer)  # (pickled whole before a byte is written)
        except OSError:  # the pool has gone (it stopped and left this answer behind)
            return
        except Exception as e:  # an answer that does not pickle: the task's failure, not a death
            try:
                conn.send((False, f"its answer could not be sent back ({type(e).__name__}: {e})"))
            except OSError:
                return


class _Worker:
    def __init__(self, ctx, fn: Callable, initializer: Callable | None):
        self.conn, child = ctx.Pipe(duplex=True)
        self.proc = ctx.Process(target=_serve, args=(child, fn, initializer), name="maneuver-worker")
        self.proc.start()
        child.close()  # the worker holds the only writing end: its death is an end of file here
        self.task: int | None = None  # the number of the task in hand

    def give(self, i: int, task) -> bool:
        self.task = i  # before the send: a stop that lands just after it still finds the task in hand
        try:
            self.conn.send(task)
        except OSError:  # it died while idle
            self.task = None
            return False
        return True

    def leave(self) -> None:
        """Asked to leave and its pipe closed: an idle worker exits at once, a busy one once its task
        ends (its answer has nowhere to go); one still there after EXIT_WAIT_S is killed."""
        try:
            self.conn.send(None)
        except OSError:
            pass
        self.conn.close()
        self.proc.join(EXIT_WAIT_S)
        if self.proc.is_alive():
            self.proc.kill()
            self.proc.join(EXIT_WAIT_S)


Done = Callable[[Any, Any, "str | None"], None]  # done(task, answer, error): error is why it has no answer


class Pool:
    """`run(tasks)`: each task to a free worker, `done(task, answer, None)` as each comes back, in the
    order they finish; a task whose worker died MAX_ATTEMPTS times: `done(task, None, why)`; the
    tasks left when no worker can be started any more: `done(task, None, why)` too."""

    def __init__(self, ctx, workers: int, fn: Callable, done: Done, initializer: Callable | None = None):
        self.ctx, self.n, self.fn, self.done, self.initializer = ctx, workers, fn, done, initializer
        self.tasks: list = []
        self.workers: list[_Worker] = []
        self.deaths: dict[int, int] = {}  # task number -> how many workers died running it
        self.lost_idle = 0  # workers found dead before they took a task
        self.start_error = ""  # why the last worker could not be started

    def run(self, tasks: list) -> None:
        self.tasks = list(tasks)
        queue = deque(range(len(self.tasks)))
        try:
            for _ in range(min(self.n, len(self.tasks))):
                self._add()
            while queue or self._busy():
                with held():  # a task is either given or still queued when a stop lands
                    for w in list(self.workers):
                        if w.task is None and queue:
                            self._give(w, queue)
                    if queue and (not self.workers or self.lost_idle > MAX_ATTEMPTS * self.n):
                        self._give_up(queue)
                if self._busy():
                    self._collect(queue, timeout=None)
        except KeyboardInterrupt:  # Ctrl-C or SIGTERM: nothing more starts; the runs in hand stop
            self._stop()
            raise
        finally:
            with held():
                for w in self.workers:
                    w.leave()

    def _start(self) -> _Worker | None:
        try:
            return _Worker(self.ctx, self.fn, self.initializer)
        except (OSError, EOFError, RuntimeError) as e:  # no process (fork failed, the fork server gone)
            self.start_error = f"{type(e).__name__}: {e}"
            return None

    def _add(self) -> None:
        w = self._start()
        if w is not None:
            self.workers.append(w)

    def _busy(self) -> list[_Worker]:
        return [w for w in self.workers if w.task is not None]

    def _give(self, w: _Worker, queue: deque) -> None:
        i = queue.popleft()
        if not w.give(i, self.tasks[i]):  # it died idle, before this task: not an attempt of the task's
            queue.appendleft(i)
            self.lost_idle += 1
            self._replace(w)

    def _give_up(self, queue: deque) -> None:
        """No worker can be had (none starts, or they die before taking a task): the tasks left are
        answered with why, so that the caller still has an answer for every task."""
        why = self.start_error or f"worker processes died {self.lost_idle} times before taking a task"
        while queue:
            self.done(self.tasks[queue.popleft()], None, f"not run: no worker process could be had ({why})")

    def _collect(self, queue: deque | None, timeout: float | None) -> None:
        """Wait for answers or deaths and handle every one that is ready; `queue` None: stopping
        (a dead worker is not replaced, its task not tried again). A worker's death is the end of
        its pipe; its process sentinel is not waited on (with the fork server gone, every sentinel
        reads ready while the workers still run)."""
        busy = self._busy()
        ready = set(wait([w.conn for w in busy], timeout))
        for w in busy:
            if w.conn in ready:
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
        new = self._start()
        if new is None:
            self.workers.remove(w)
        else:
            self.workers[self.workers.index(w)] = new

    def _stop(self) -> None:
        """SIGINT to each worker with a task (a SIGTERM to this process alone does not reach them):
        each run takes its controlled stop and sends back its files, for up to STOP_WAIT_S. A second
        Ctrl-C meanwhile changes nothing: the answers on their way are still waited for."""
        with held():
            for w in self._busy():
                try:
                    os.kill(w.proc.pid, signal.SIGINT)
                except OSError:
                    pass
        deadline = time.monotonic() + STOP_WAIT_S
        while True:
            try:
                if not self._busy() or time.monotonic() >= deadline:
                    return
                self._collect(None, timeout=max(0.0, deadline - time.monotonic()))
            except KeyboardInterrupt:
                continue
