"""The operator's console as the runner sees it: what each command (maneuver/inbox.py) does to the
run and the bench. docs/console.md.

The statement interpreter asks `poll(action)` every `every_k` control steps (never in between):

    hold        speed control at the speed now (the road simulation suspended, the robot's feet off),
                the step's clocks and timeouts paused; the bench file's `operator_hold_limit_s` is
                the longest hold, then the controlled stop. While held: speed / faster / slower
                move the held speed (within the bench's and the safety layer's speed limits; the
                monitors stay active); resume goes on where it was (a held coastdown is run again)
    skip        the step ends, verdict skipped, its checks not judged
    repeat      the coastdown or drive cycle running is discarded and run again from its start speed
    abort-step  the step fails, "aborted by the operator"; the run goes on with the next step
    abort       the controlled stop (verdict aborted)
    estop       the bench's emergency path, as the safety layer's emergency level takes it
    answer      yes | no to a `prompt` or `confirm` waiting for it

Every command is an `operator` event (events.jsonl) and an entry of result.json's "operator".
"""

from __future__ import annotations

import math
import time

from maneuver.errors import Interrupted, RunAborted
from maneuver.scheduler.actions import Status
from maneuver.stopping import STOP

POLL_S = 0.1  # simulated time between two looks at the inbox (10 control steps at 10 ms)
SPEED_STEP_KMH = 5.0  # faster / slower while held


def _why(what: str, reason: str) -> str:
    return f"{what} by the operator" + (f": {reason}" if reason else "")


class Console:
    def __init__(self, run, inbox, hold_limit_s: float, preset: dict | None = None):
        self.run, self.inbox, self.hold_limit_s = run, inbox, hold_limit_s
        self.preset = dict(preset or {})  # a batch's answers to questions, from its matrix
        self.every_k = None if inbox is None else max(1, round(POLL_S / run.dt))
        self.log: list[dict] = []  # every command and what it did, for result.json
        self.answers: list[str] = []  # answers given, not yet taken by a prompt

    @property
    def present(self) -> bool:
        """An operator may answer (the run has a console or a control file)."""
        return self.inbox is not None

    def record(self, cmd, outcome: str) -> None:
        run = self.run
        entry = {"t_s": round(run.sig.t_s, 6), "command": cmd.name, "source": cmd.source, "step": run.board.step_name,
                 "statement": run.board.statement, "outcome": outcome}
        for key in ("reason", "value", "id"):
            if getattr(cmd, key):
                entry[key] = getattr(cmd, key)
        self.log.append(entry)
        run.events.emit(run.sig.t_s, "operator", **{k: v for k, v in entry.items() if k != "t_s"})

    # ---- while a statement runs
    def poll(self, action) -> tuple[tuple[Status, str] | None, int]:
        """The waiting commands applied -> (a new status for the statement and its message, or None;
        the control steps it was held for)."""
        held_k = 0
        if getattr(action, "waits_for_answer", False):
            self._wall_wait()
        cmds = self.inbox.poll()
        for i, cmd in enumerate(cmds):
            if cmd.name == "hold":
                self.inbox.unread(cmds[i + 1:])  # what came after the hold is applied while held
                outcome, k = self._hold(cmd, action)
                held_k += k
                if outcome is not None:
                    return outcome, held_k
                return self.poll(action)[0], held_k
            outcome = self.apply(cmd, action)
            if outcome is not None:
                self.inbox.unread(cmds[i + 1:])  # the next statement's
                return outcome, held_k
        return None, held_k

    def apply(self, cmd, action) -> tuple[Status, str] | None:
        """Any command but hold; raises RunAborted for abort and estop."""
        name, t = cmd.name, self.run.sig.t_s
        if name == "abort":
            self.record(cmd, "the controlled stop")
            raise RunAborted(_why("aborted", cmd.reason), t, "stop")
        if name == "estop":
            self.record(cmd, "the emergency stop")
            raise RunAborted(_why("emergency stop", cmd.reason), t, "emergency")
        if name == "skip":
            self.record(cmd, "step skipped")
            return Status.SKIPPED, _why("skipped", cmd.reason)
        if name == "abort-step":
            self.record(cmd, "step failed")
            return Status.ABORTED, _why("aborted", cmd.reason)
        if name == "repeat":
            if not action.repeatable:
                self.record(cmd, "ignored: only a coastdown or a drive cycle is repeated")
                return None
            self.record(cmd, "figures discarded; run again")
            return Status.REPEAT, _why("repeated", cmd.reason)
        if name == "answer":
            if cmd.value not in ("yes", "no"):
                self.record(cmd, "ignored: the answer is yes or no")
            elif getattr(action, "waits_for_answer", False):
                self.answers.append(cmd.value)
                self.record(cmd, f"answered {cmd.value}")
            else:
                self.record(cmd, "ignored: no question is waiting")
            return None
        self.record(cmd, "ignored: not held" if name in ("resume", "speed", "faster", "slower") else "ignored")
        return None

    def _wall_wait(self) -> None:
        """Waiting for a person goes at a person's pace: an unpaced run sleeps while held or asking
        (a paced run is at the wall clock's pace already)."""
        if self.inbox.pace_waits and not self.run.paced:
            time.sleep(POLL_S)

    def estop_while_stopping(self) -> bool:
        """During the controlled stop only the emergency stop is taken (-> True); the rest is ignored."""
        estop = False
        for cmd in self.inbox.poll():
            if cmd.name == "estop" and not estop:
                self.record(cmd, "the emergency stop, during the controlled stop")
                estop = True
            else:
                self.record(cmd, "ignored: the run is stopping")
        return estop

    # ---- the hold
    def _hold(self, cmd, action) -> tuple[tuple[Status, str] | None, int]:
        run = self.run
        saved = run.hold_here()
        self.record(cmd, f"held at {run.sig.speed_mps * 3.6:.1f} km/h")
        checks, run.checks = run.checks, []
        run.board.operator = "held"
        k0 = run.k
        limit_k = k0 + math.ceil(self.hold_limit_s / run.dt)
        try:
            outcome = self._held(action, limit_k)
        finally:
            run.checks = checks
            run.board.operator = ""
        held_k = run.k - k0
        if outcome is None:  # resumed
            run.resume_after_hold(saved, held_k * run.dt)
            if not action.resume(run.controls, held_k * run.dt):
                outcome = Status.REPEAT, "held during the statement: its figures discarded, run again"
        return outcome, held_k

    def _held(self, action, limit_k: int) -> tuple[Status, str] | None:
        """Tick at the held speed until resumed (-> None) or another command ends the statement."""
        run = self.run
        every = self.every_k
        while True:
            for _ in range(every):
                if STOP.reason is not None:
                    raise Interrupted(STOP.reason)
                run.tick()
            self._wall_wait()
            if run.k >= limit_k:
                raise RunAborted(f"held by the operator longer than the bench's limit of {self.hold_limit_s:g} s",
                                 run.sig.t_s, "stop")
            cmds = self.inbox.poll()
            for i, cmd in enumerate(cmds):
                if cmd.name == "resume":
                    self.record(cmd, "resumed")
                    self.inbox.unread(cmds[i + 1:])
                    return None
                if cmd.name in ("speed", "faster", "slower"):
                    self._manual_speed(cmd)
                    continue
                if cmd.name == "hold":
                    self.record(cmd, "ignored: already held")
                    continue
                outcome = self.apply(cmd, action)
                if outcome is not None:
                    self.inbox.unread(cmds[i + 1:])
                    return outcome

    def _manual_speed(self, cmd) -> None:
        """A held speed set by hand, within the bench's speed limit and below the safety layer's
        lowest speed threshold."""
        run = self.run
        now_kmh = run.modes.motoring.v_target * 3.6
        if cmd.name == "speed":
            try:
                want = float(cmd.value)
            except ValueError:
                self.record(cmd, "ignored: the speed is a number of km/h")
                return
            if not math.isfinite(want):
                self.record(cmd, "ignored: the speed is a number of km/h")
                return
        else:
            want = now_kmh + (SPEED_STEP_KMH if cmd.name == "faster" else -SPEED_STEP_KMH)
        top = run.speed_ceiling_kmh()
        v = max(0.0, min(want, top))
        run.controls.motor_to(v / 3.6, run.world.bench.info.motoring_accel_mps2)
        self.record(cmd, f"held speed {v:.1f} km/h" + (f" (at most {top:g} km/h)" if want > top else ""))
