"""The statement interpreter: steps run their statements in order, a `repeat` runs its body N times,
a `repeat until` until its condition on the step's figures holds; each action runs its lifecycle
while the runner ticks. At a step's end its measurements go to the judges (maneuver.criteria).
"""

from __future__ import annotations

import math
from pathlib import Path

from maneuver.criteria import JudgeContext, judge_step
from maneuver.criteria.coastdown import rule_of
from maneuver.errors import Interrupted
from maneuver.model import sequence as m
from maneuver.model.signals import FIGURES
from maneuver.record.measurements import CoastdownRecord, StepMeasurements
from maneuver.record.results import StepResult
from maneuver.record.windows import WindowStats
from maneuver.scheduler import actions as act
from maneuver.scheduler.actions import Status
from maneuver.scheduler.conditions import compile_condition, describe, reader
from maneuver.scheduler.figures import Figures
from maneuver.stopping import STOP

_ENDS_STEP = (Status.FAILED, Status.SKIPPED, Status.ABORTED)  # the statement's status ends its step


class Interpreter:
    def __init__(self, run):
        self.run = run  # the Runner: its clock, its tick and its control interface
        self.plan = run.world.plan
        self.figures = Figures()
        self.measured = StepMeasurements()
        self.step: m.Step | None = None
        self.step_iterations: list[dict] = []
        self.calibrations: list = []  # calibrations measured in this run
        self.paused_k = 0  # control steps the operator held the step for
        self._untils: list = []  # the conditions of the `repeat until` blocks being run, innermost last
        self.results: dict[str, StepResult] = {}
        self.car_of_step: dict[str, object] = {}  # step name -> the Vehicle on the rollers in it
        self._source = self.plan.sequence.source
        self._base = Path(self.plan.sequence.path).parent

    # ---- what the actions report
    def coastdown_done(self, rec: CoastdownRecord) -> None:
        """A coastdown of the step has ended: keep it, and recompute the step's figures."""
        self.measured.coastdowns.append(rec)
        if self.plan.vehicle is not None:
            self.figures.update(self.measured.coastdowns, rule_of(self.step), self.plan.vehicle.road_load.coefficients(),
                                self.plan.vehicle.effective_mass_kg)

    def setting_changed(self) -> None:
        """A new dyno setting: what the step measured before it is reported, no longer judged."""
        for rec in self.measured.coastdowns:
            rec.superseded = True
        self.figures.fit = None  # nothing measured yet on the new setting

    # ---- statements
    def run_action(self, a: act.Action, step_deadline_k: int | None) -> tuple[Status, str]:
        run = self.run
        run.action_started()
        ctx = run.controls
        a.start(ctx)
        status = Status.RUNNING
        message = ""
        console = run.console
        every = console.every_k  # None: no operator, nothing to look at
        try:
            if step_deadline_k is not None:
                step_deadline_k += self.paused_k  # the operator's holds paused the step's clock
            deadline = run.k + math.ceil(a.timeout_s / run.dt - 1e-9)
            if step_deadline_k is not None:
                deadline = min(deadline, step_deadline_k)
            # one comparison per control step: the deadline, or the next look at the operator's inbox
            look = deadline if every is None else min(deadline, run.k + every)
            update, steps, running, stop = a.update, run.run_action_steps, Status.RUNNING, STOP
            while True:
                # update, step, update ... until the action ends, a stop is asked for or k reaches look
                status = steps(update, ctx, look, stop)
                if status is not running:
                    break
                if stop.reason is not None:  # Ctrl-C or SIGTERM: the controlled stop, at a safe point
                    raise Interrupted(stop.reason)
                if run.k >= look:
                    if run.k >= deadline:
                        status = Status.FAILED
                        message = a.timeout_message() if (step_deadline_k is None or deadline < step_deadline_k) \
                            else "the step's timeout ran out"
                        break
                    outcome, held_k = console.poll(a)
                    deadline += held_k
                    self.paused_k += held_k
                    if step_deadline_k is not None:
                        step_deadline_k += held_k
                    if outcome is not None:
                        status, message = outcome
                        break
                    look = min(deadline, run.k + every)
                run.tick()
            if status is Status.FAILED and not message:
                message = a.failure or "failed"
        finally:
            a.end(ctx, status)
        return status, message

    def run_statement(self, node, numbering: act.Numbering, step_deadline_k) -> tuple[Status, str, str]:
        """One statement -> its status, message and label; the operator's repeat runs it again from
        where it started."""
        run = self.run
        action = act.build(node, self._source, numbering, self._base)
        run.statement_started(action.label, node.span.line, **called(node))
        status, msg = self.run_action(action, step_deadline_k)
        while status is Status.REPEAT:
            run.events.emit(run.sig.t_s, "discarded", statement=action.label, reason=msg)
            back = act.ReturnTo(action.start_speed_mps, action.label)
            run.statement_started(back.label, node.span.line, **called(node))
            status, msg = self.run_action(back, step_deadline_k)
            if status is Status.SUCCEEDED:
                run.statement_started(action.label, node.span.line, **called(node))
                status, msg = self.run_action(action, step_deadline_k)
        return status, msg, action.label

    def run_body(self, body, step_deadline_k, numbering: act.Numbering) -> tuple[Status, str]:
        run = self.run
        for node in body:
            if isinstance(node, m.Repeat):
                for i in range(node.count):
                    run.events.emit(run.sig.t_s, "repeat", iteration=i + 1, of=node.count)
                    status, msg = self.run_body(node.body, step_deadline_k, numbering)
                    if status is not Status.SUCCEEDED:
                        return status, msg
                continue
            if isinstance(node, m.RepeatUntil):
                status, msg = self._repeat_until(node, step_deadline_k, numbering)
                if status is not Status.SUCCEEDED:
                    return status, msg
                continue
            status, msg, label = self.run_statement(node, numbering, step_deadline_k)
            if status in _ENDS_STEP:
                return status, f"{where(node)}: {label}: {msg}"
            if isinstance(node, m.Coastdown) and self._untils and self._judge_until():
                return Status.MET, ""
        return Status.SUCCEEDED, ""

    def _judge_until(self) -> bool:
        """After a coastdown in a `repeat until`: note the pass, and does the condition hold now?"""
        cond, node, passes = self._untils[-1]
        met = cond()
        fig = self.figures
        entry = {"pass": passes[0], "coastdown": fig.coastdowns, "dyno_set": self.run.world.dyno.as_dict(6),
                 "fit": None if fig.fit is None else fig.fit.coefficients.as_dict(6),
                 **fig.as_dict(), "condition": describe(node.condition), "met": met}
        self.step_iterations.append(entry)
        self.run.events.emit(self.run.sig.t_s, "until",
                             **{k: v for k, v in entry.items() if k not in ("dyno_set", "fit")})
        return met

    def _repeat_until(self, node: m.RepeatUntil, step_deadline_k, numbering) -> tuple[Status, str]:
        """Passes of the body until the condition holds (judged after every coastdown), at most N."""
        run = self.run
        passes = [0]
        sat0 = run.world.bench.saturated_steps
        self._untils.append((compile_condition(node.condition, self.figures, FIGURES), node, passes))
        try:
            for i in range(node.max_passes):
                passes[0] = i + 1
                run.events.emit(run.sig.t_s, "repeat", iteration=i + 1, of=node.max_passes, until=True)
                status, msg = self.run_body(node.body, step_deadline_k, numbering)
                if status in _ENDS_STEP:
                    return status, msg
                if status is Status.MET:
                    return Status.SUCCEEDED, ""
            f = self.figures.as_dict()
            figures = ", ".join(f"{k} {v}" for k, v in f.items() if v is not None)
            sat = run.world.bench.saturated_steps - sat0
            saturated = (f" The machine was at its force limit for {sat * run.dt:.1f} s: the setting is beyond "
                         "what the bench can apply.") if sat else ""
            return Status.FAILED, (f"line {node.span.line}: not met after {node.max_passes} passes: "
                                   f"{describe(node.condition)} (last: {figures}).{saturated}")
        finally:
            self._untils.pop()

    # ---- steps
    def run_step(self, step: m.Step, result: StepResult) -> None:
        run = self.run
        sig = run.sig
        result.start_s = sig.t_s
        run.step_started(step)
        self.step = step
        self.figures.reset()
        self.step_iterations = []
        n_cal = len(self.calibrations)
        self.paused_k = 0
        self.measured = measured = StepMeasurements()
        signal_checks = [c for c in step.checks if isinstance(c, m.SignalCheck)]
        measured.windows = [(c, WindowStats(c.window, run.dt)) for c in signal_checks]
        run.checks = [(reader(c.signal, sig), w) for c, w in measured.windows]
        deadline = run.k + math.ceil(step.timeout.value / run.dt) if step.timeout else None
        status = Status.FAILED
        msg = ""
        try:
            status, msg = self.run_body(step.body, deadline, act.Numbering())
            if status in _ENDS_STEP:
                measured.cut_short = msg  # a statement failed: the step's windows end early
        except BaseException as e:  # the run stops (a monitor, a limit, Ctrl-C, the bench): judged as far as it got
            measured.cut_short = getattr(e, "reason", None) or f"{type(e).__name__}: {e}"
            raise
        finally:
            result.end_s = sig.t_s
            measured.elapsed_s = sig.t_s - result.start_s
            run.checks = []
            run.watchers = []  # a `when` holds until the end of its step
            self.car_of_step[step.name] = run.world.vehicle
            if status is not Status.SKIPPED:  # the operator skipped it: nothing is judged
                self._judge(step, result, n_cal)
        self._conclude(step, result, status, msg)

    def _judge(self, step: m.Step, result: StepResult, n_cal: int) -> None:
        result.procedures = self._procedures_of(step, n_cal)
        ctx = JudgeContext(self.plan.vehicle, self.plan.seed, self.results, self.car_of_step)
        for j in judge_step(step, self.measured, ctx):
            result.criteria.extend(j.criteria)
            for name, value in j.fields.items():
                setattr(result, name, value)
            result.procedures.update(j.procedures)

    def _conclude(self, step: m.Step, result: StepResult, status: Status, msg: str) -> None:
        failed = [c for c in result.criteria if c.verdict == "failed"]
        if status is Status.FAILED:
            result.verdict, result.message, result.stopped = "failed", msg, True
        elif status is Status.SKIPPED:
            result.verdict, result.message = "skipped", msg
        elif status is Status.ABORTED:  # the operator's abort-step: the run goes on
            result.verdict, result.message = "failed", msg
        elif failed:
            result.verdict = "failed"
            result.message = "; ".join(c.message for c in failed[:3])
        else:
            result.verdict = "passed"
        self.run.step_ended(step.name, result)

    def _procedures_of(self, step: m.Step, n_cal: int) -> dict:
        out: dict = {}
        if len(self.calibrations) > n_cal:
            out["calibration"] = self.calibrations[-1].as_dict()
        if self.step_iterations:
            out["iterations"] = self.step_iterations
        if self.step_iterations or any(isinstance(n, (m.SetDyno, m.AdjustDyno)) for n in m.actions(step.body)):
            out["dyno_set"] = self.run.world.dyno.as_dict(6)
        if self.run.world.vehicle is not self.plan.vehicle:
            out["car"] = self.run.world.vehicle.name
        return out


def called(node) -> dict:
    """A statement of a procedure: the procedure, the file it is written in (when not the
    sequence's) and the line of the sequence's call; {} for a statement of the sequence's own."""
    origin = node.span.origin
    if origin is None or not origin.calls:
        return {}
    proc, _, _ = origin.calls[0]
    out = {"procedure": proc, "called_at": origin.calls[-1][2]}
    if origin.path is not None:
        out["file"] = origin.path
    return out


def where(node) -> str:
    """'line 12', or for a statement of a procedure 'line 4 of common/warmup.mnv (warm_up, called on
    line 12)'."""
    info = called(node)
    if not info:
        return f"line {node.span.line}"
    of = f" of {info['file']}" if "file" in info else ""
    return f"line {node.span.line}{of} ({info['procedure']}, called on line {info['called_at']})"
