"""Stopping on Ctrl-C or SIGTERM at a safe point.

A signal only asks (`STOP.reason`). Where code can stop at once (parsing, checking, waiting) the
request raises Interrupted there; inside a `STOP.polled()` region (a run, and the writing of its
result) it raises nothing: the statement interpreter looks at the request every control step and
takes the controlled stop, and the files that must be complete are written whatever arrives. What
comes after result.json (reports) looks at the request between one report and the next.
"""

from __future__ import annotations

import signal
from contextlib import contextmanager

from maneuver.errors import Interrupted

SIGNALS = (signal.SIGINT, signal.SIGTERM)


class StopRequest:
    def __init__(self) -> None:
        self.reason: str | None = None
        self._polled = 0

    def request(self, reason: str, raise_now: bool = True) -> None:
        """Ask for a stop; outside a polled region (and with `raise_now`) it stops here."""
        if self.reason is None:
            self.reason = reason
        if raise_now and not self._polled:
            raise Interrupted(reason)

    def clear(self) -> None:
        self.reason = None

    @contextmanager
    def polled(self):
        """A region that looks at the request itself: a signal raises nothing inside it."""
        self._polled += 1
        try:
            yield
        finally:
            self._polled -= 1


STOP = StopRequest()


def _handler(signum, frame) -> None:
    name = signal.Signals(signum).name
    STOP.request(f"interrupted by {name}" + (" (Ctrl-C)" if signum == signal.SIGINT else ""))


def install() -> None:
    """SIGINT and SIGTERM ask for a stop (the command line's handler)."""
    for s in SIGNALS:
        signal.signal(s, _handler)


@contextmanager
def held():
    """SIGINT and SIGTERM wait until the block has run: a stop never leaves half a file written."""
    blocked = signal.pthread_sigmask(signal.SIG_BLOCK, set(SIGNALS))
    try:
        yield
    finally:
        signal.pthread_sigmask(signal.SIG_SETMASK, blocked)
