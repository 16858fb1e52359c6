"""Tasks for tests/test_local_pool.py, in a module of their own so that a worker process can import them."""

import os
import time


def work(task):
    """("echo", x): x. ("big", n, pidfile): its pid into pidfile, then n bytes, half a second later.
    ("die", _): the worker process dies. ("raise", _): an exception. ("unpicklable", _): an answer
    that cannot go back through the pipe."""
    kind, *args = task
    if kind == "echo":
        return args[0]
    if kind == "pid":
        return os.getpid()
    if kind == "big":
        n, pidfile = args
        with open(pidfile, "w") as f:
            f.write(str(os.getpid()))
        time.sleep(0.5)
        return b"x" * n
    if kind == "die":
        os._exit(3)
    if kind == "unpicklable":
        return lambda: None
    raise ValueError("a task that fails")


def die_at_start():
    """An initializer after which no worker lives: each dies before it can take a task."""
    os._exit(5)


def slow_start(pidfile):
    """An initializer that takes its time (as importing and warming does), its pid added to a file first."""
    with open(pidfile, "a") as f:
        f.write(f"{os.getpid()}\n")
    time.sleep(1.5)
