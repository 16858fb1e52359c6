"""The local worker pool (maneuver/regress/local_pool.py): a worker's death costs only its task,
whenever it happens, and never hangs the pool. Real worker processes, from the batch's fork server."""

from __future__ import annotations

import os
import signal
import time
from pathlib import Path

import pool_tasks

from maneuver.regress import fork_server
from maneuver.regress.local_pool import MAX_ATTEMPTS, Pool


def _wchan(pid: int) -> str:
    try:
        return Path(f"/proc/{pid}/wchan").read_text()
    except OSError:
        return ""


def test_a_worker_killed_halfway_through_its_answer_costs_that_task_only(tmp_path):
    """The answer is 8 MB; the pool is busy with another answer meanwhile, so the worker stops, its
    pipe full, some way in, and is killed there (docs/regression.md: the hang of a shared result
    pipe this pool replaces). The task goes again and comes back whole."""
    pidfile = tmp_path / "pid"
    big = ("big", 8_000_000, str(pidfile))
    got, killed = [], []

    def done(task, answer, error):
        got.append((task[0], len(answer) if isinstance(answer, bytes) else answer, error))
        if task[0] == "echo":  # the big one is on its way meanwhile: wait till its pipe is full, then kill
            deadline = time.monotonic() + 30
            while not pidfile.exists() and time.monotonic() < deadline:
                time.sleep(0.01)
            time.sleep(2.0)
            pid = int(pidfile.read_text())
            killed.append((pid, _wchan(pid)))
            os.kill(pid, signal.SIGKILL)

    pool = Pool(fork_server.context(), 2, pool_tasks.work, done)
    pool.run([("echo", "small"), big])
    assert got == [("echo", "small", None), ("big", 8_000_000, None)]
    assert len(killed) == 1 and pool.deaths == {1: 1}
    if killed[0][1] not in ("", "0"):  # the kernel says where it waited: sending into its full pipe
        assert any(k in killed[0][1] for k in ("sock", "unix", "pipe")), killed[0][1]


def test_a_task_that_kills_its_worker_every_time_is_given_up_and_the_rest_carry_on():
    got = []
    tasks = [("echo", 1), ("die", 0), ("echo", 2), ("echo", 3)]
    pool = Pool(fork_server.context(), 2, pool_tasks.work, lambda t, a, e: got.append((t, a, e)))
    pool.run(tasks)
    assert sorted(a for t, a, e in got if t[0] == "echo") == [1, 2, 3]
    [(_, answer, why)] = [g for g in got if g[0][0] == "die"]
    assert answer is None and f"died {MAX_ATTEMPTS} times" in why
    assert pool.deaths == {1: MAX_ATTEMPTS}


def test_a_task_that_raises_comes_back_as_its_error_and_its_worker_stays():
    got = []
    pool = Pool(fork_server.context(), 2, pool_tasks.work, lambda t, a, e: got.append((t[0], a, e)))
    pool.run([("raise", 0), ("echo", 1), ("echo", 2)])
    assert ("raise", None, "ValueError: a task that fails") in got and pool.deaths == {}
    assert sorted(a for k, a, e in got if k == "echo") == [1, 2]


def test_an_answer_that_does_not_pickle_comes_back_as_its_error_not_as_a_death():
    """(it used to kill the worker with a traceback; the task was then tried again, as for a death)"""
    got = []
    pool = Pool(fork_server.context(), 1, pool_tasks.work, lambda t, a, e: got.append((t[0], a, e)))
    pool.run([("pid", 0), ("unpicklable", 0), ("pid", 0)])
    [(_, answer, why)] = [g for g in got if g[0] == "unpicklable"]
    assert answer is None and why.startswith("its answer could not be sent back (") and pool.deaths == {}
    pids = [a for k, a, e in got if k == "pid"]
    assert len(pids) == 2 and pids[0] == pids[1]  # the same worker served on


def test_workers_that_die_at_start_answer_every_task_with_why_and_never_hang():
    """Every worker dies before its first task (a broken installation, say): each task still gets
    an answer (its workers died running it, or none could be had), and the pool returns."""
    got = []
    pool = Pool(fork_server.context(), 2, pool_tasks.work, lambda t, a, e: got.append((t, a, e)),
                initializer=pool_tasks.die_at_start)
    tasks = [("echo", i) for i in range(5)]
    pool.run(tasks)
    assert sorted(t for t, _, _ in got) == sorted(tasks) and all(a is None for _, a, _ in got)
    assert all("died" in e or "no worker process could be had" in e for _, _, e in got), got


def test_a_ctrl_c_while_a_worker_is_still_starting_does_not_kill_it(tmp_path):
    """Ctrl-C reaches the whole process group. A worker still importing (before its stop handler)
    ignores it, as its fork server does, instead of dying with a traceback and losing its run."""
    import functools
    import threading

    pidfile = tmp_path / "pid"
    got = []

    def interrupt_the_starting_worker():
        deadline = time.monotonic() + 60
        while not (pidfile.exists() and pidfile.read_text()) and time.monotonic() < deadline:
            time.sleep(0.01)
        if pidfile.exists():
            os.kill(int(pidfile.read_text().split()[0]), signal.SIGINT)  # inside its 1.5 s start

    t = threading.Thread(target=interrupt_the_starting_worker)
    t.start()
    pool = Pool(fork_server.context(), 1, pool_tasks.work, lambda task, a, e: got.append((a, e)),
                initializer=functools.partial(pool_tasks.slow_start, str(pidfile)))
    pool.run([("pid",)])
    t.join()
    started = [int(x) for x in pidfile.read_text().split()]
    assert got == [(started[0], None)] and len(started) == 1  # answered by the worker that took the Ctrl-C


def test_the_folders_of_killed_workers_are_swept_and_no_other(tmp_path):
    """A worker killed mid-run leaves its private folder (in /dev/shm, memory); the next worker that
    starts removes the folders of workers that are gone, by the process id in their names."""
    import subprocess

    from maneuver.regress.worker import SCRATCH_PREFIX, sweep_scratch

    gone = subprocess.Popen(["true"])
    gone.wait()
    dead = tmp_path / f"{SCRATCH_PREFIX}{gone.pid}-abc"
    (dead / "sub").mkdir(parents=True)
    (dead / "sub" / "recording.csv").write_text("t\n")
    live = tmp_path / f"{SCRATCH_PREFIX}{os.getpid()}-def"  # this process: alive
    live.mkdir()
    odd = tmp_path / f"{SCRATCH_PREFIX}notapid"
    odd.mkdir()
    other = tmp_path / "someone-elses"
    other.mkdir()
    sweep_scratch(str(tmp_path))
    assert sorted(p.name for p in tmp_path.iterdir()) == sorted([live.name, odd.name, other.name])
