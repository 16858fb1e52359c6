"""Stopping on Ctrl-C or SIGTERM at a safe point.

A signal only asks (`STOP.reason`). Where code can stop at once (parsing, checking, waiting) the
request raises Interrupted there; inside a `STOP.polled()` region (a run, and the writing of its
result) it raises nothing: the statement interpreter looks at the request every control step and
takes the controlled stop, and the files that must be complete are written whatever arrives. What
comes after result.json (reports) looks at the request between one report and the next.
"""

from __future__ import annotations

import os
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

    def is_polled(self) -> bool:
        return self._polled > 0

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
def held(then_stop: bool = True):
    """SIGINT and SIGTERM wait until the block has run: a stop never leaves half a file written (also
    as a decorator: `held()(fn)`). A stop asked for during the block takes effect at its end
    (`then_stop`), or only counts (`STOP.reason`) for a block after which nothing is left to stop.

    Blocking the signals is not enough where the process has other threads (numpy's BLAS starts
    some): the kernel hands a signal sent to the process to a thread that does not block it, and
    Python runs the handler in the main thread whenever that thread has taken it, inside the block
    or well after it. So the block is a polled region, and at its end a signal still waiting for a
    thread is taken here."""
    before = STOP.reason
    blocked = signal.pthread_sigmask(signal.SIG_BLOCK, set(SIGNALS))
    again = []
    try:
        with STOP.polled():
            yield
            again = _take_pending()
    finally:
        signal.pthread_sigmask(signal.SIG_SETMASK, blocked)
    for signum in again:  # taken while no Python handler stood for it: its default action, now
        os.kill(os.getpid(), signum)
    if then_stop and before is None and STOP.reason is not None and not STOP.is_polled():
        raise Interrupted(STOP.reason)


def _take_pending() -> list[int]:
    """The stop signals sent to the process and not yet taken by a thread, handled here by their
    Python handlers; -> those that have none (to be sent again)."""
    if not hasattr(signal, "sigtimedwait"):
        return []
    again = []
    while (info := signal.sigtimedwait(set(SIGNALS), 0)) is not None:
        handler = signal.getsignal(info.si_signo)
        if callable(handler):
            handler(info.si_signo, None)
        elif handler != signal.SIG_IGN:
            again.append(info.si_signo)
    return again
