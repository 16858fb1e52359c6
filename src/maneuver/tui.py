"""The live terminal display of `maneuver run` (rich), and its plain-line form for pipes and logs.

Both only read the immutable Snapshots the runner publishes a few times per simulated second
(scheduler/runner.py); they never touch the runner. rich's Live renders the dashboard from its
own thread at 4 Hz, so the run does not wait for the terminal. docs/reports.md.
"""

from __future__ import annotations

import os
import select
import threading
import time
from collections import deque

from rich.console import Console
from rich.panel import Panel
from rich.text import Text

_STYLE = {"passed": "green", "failed": "red", "aborted": "bold red", "skipped": "dim", "pending": "dim",
          "running": "bold cyan", "not evaluated": "yellow", "stopping": "bold yellow"}
_MARK = {"passed": "✔", "failed": "✘", "aborted": "✘", "skipped": "·", "pending": "·", "running": "▶", "stopping": "■"}
CHART_W, CHART_H = 72, 9


def chart(speeds: list[float], targets: list[float] | None, band: float = 2.0) -> Text:
    """A text chart of the last speeds (●), against the target (─) and its +-band (░) when driven."""
    data = speeds[-CHART_W:]
    tgt = targets[-CHART_W:] if targets and any(targets) else None
    values = data + ([x + band for x in tgt] + [x - band for x in tgt] if tgt else [])
    lo, hi = (min(values), max(values)) if values else (0.0, 1.0)
    if hi - lo < 1.0:
        lo, hi = lo - 0.5, hi + 0.5
    rows = [[" "] * CHART_W for _ in range(CHART_H)]

    def row(v: float) -> int:
        return max(0, min(CHART_H - 1, round((hi - v) / (hi - lo) * (CHART_H - 1))))

    for x in range(len(data)):
        if tgt is not None and x < len(tgt):
            for r in range(row(tgt[x] + band), row(tgt[x] - band) + 1):
                rows[r][x] = "░"
            rows[row(tgt[x])][x] = "─"
        rows[row(data[x])][x] = "●"
    text = Text()
    for i, r in enumerate(rows):
        label = f"{hi - (hi - lo) * i / (CHART_H - 1):7.1f} │" if i in (0, CHART_H - 1) else "        │"
        text.append(label, style="dim")
        text.append("".join(r) + "\n")
    text.highlight_regex("●+", "bold yellow")
    text.highlight_regex("─+", "cyan")
    text.highlight_regex("░+", "blue")
    return text


class Dashboard:
    """The live view: steps, the current step and its progress, a speed chart, key channels, the
    criteria as they are decided, the monitors, and the real-time factor or the loop's lateness."""

    def __init__(self, title: str, bench: str, pacer=None, keys=None):
        self.title, self.bench, self.pacer, self.keys = title, bench, pacer, keys
        self.snap = None
        self.speeds: deque[float] = deque(maxlen=CHART_W)
        self.targets: deque[float] = deque(maxlen=CHART_W)
        self.wall0 = time.perf_counter()

    def observe(self, snap) -> None:
        self.snap = snap
        self.speeds.append(snap.speed_kmh)
        self.targets.append(snap.target_speed_kmh)

    def __rich__(self):
        """One Text in one Panel: a few milliseconds a frame (nested tables cost ten times that)."""
        s = self.snap
        if s is None:
            return Panel(Text("starting ..."), title=self.title)
        t = Text()
        left = "" if s.step_timeout_s is None else \
            f" of at most {s.step_timeout_s:.0f} s ({max(0.0, s.step_timeout_s - s.step_elapsed_s):.0f} s left)"
        t.append("steps  ", style="dim")
        for name, state in s.steps:
            t.append(f"{_MARK.get(state, '·')} {name} ", style=_STYLE.get(state, ""))
            t.append(f"{state}   ", style=_STYLE.get(state, "dim"))
        t.append("\nstep   ", style="dim")
        t.append(s.step, style="bold")
        t.append(f"   {s.step_elapsed_s:.1f} s in it{left}, run time {s.t_s:.1f} s\ndoing  ", style="dim")
        t.append(s.statement + "\n\n")
        t.append(f"speed {s.speed_kmh:6.1f} km/h   set {s.set_speed_kmh:6.1f}   target {s.target_speed_kmh:6.1f}   "
                 f"force {s.force_N:7.0f} N   gear {s.gear}   pedal {s.pedal_pct:3.0f} %   brake {s.brake_pct:3.0f} %   "
                 f"engine {s.engine_rpm:5.0f} rpm\n")
        if s.rollers_kmh:
            t.append("roller km/h  " + "  ".join(f"{w} {v:6.1f}" for w, v in zip(("FL", "FR", "RL", "RR"), s.rollers_kmh))
                     + "\nslip         " + "  ".join(f"{w} {x:6.3f}" for w, x in zip(("FL", "FR", "RL", "RR"), s.slips))
                     + "\n")
        t.append("\n")
        t.append_text(chart(list(self.speeds), list(self.targets)))
        t.append("\ncriteria decided\n", style="bold")
        for step, name, expected, actual, verdict in s.criteria[-8:]:
            t.append(f"  {step}: {name.removeprefix('check ')}  expected {expected}  actual {actual}  ")
            t.append(verdict + "\n", style=_STYLE.get(verdict, ""))
        mons = ", ".join(f"{text}: {n}x" for text, n in s.monitors if n) or "none triggered"
        wall = time.perf_counter() - self.wall0
        if self.pacer is not None and self.pacer.lateness:
            timing = f"paced: last lateness {self.pacer.lateness[-1] * 1e6:.0f} us, {self.pacer.overruns} overruns"
        else:
            timing = f"{s.t_s / wall:.0f}x real time" if wall > 0 else ""
        t.append(f"\nmonitors: {mons}   {timing}", style="dim")
        if s.operator:
            t.append(f"\n{s.operator.upper() if s.operator == 'held' else s.operator}", style="bold yellow")
        if self.keys is not None:
            t.append("\n" + self.keys.footer(s.operator), style="reverse" if self.keys.asking else "dim")
        return Panel(t, title=f"{self.title}  [dim]{self.bench}[/]")


class PlainLines:
    """For a pipe or a log: one line when a step starts and one when it ends, with its verdict."""

    def __init__(self, console: Console):
        self.console = console
        self.states: dict[str, str] = {}

    def observe(self, snap) -> None:
        for name, state in snap.steps:
            if self.states.get(name) != state and state != "pending":
                what = "started" if state == "running" else state
                self.console.print(f"t = {snap.t_s:9.2f} s  step {name} {what}", markup=False, highlight=False,
                                   soft_wrap=True)
            self.states[name] = state


class Keys:
    """The live display's keys, mapped to the operator's commands (docs/console.md). Skip, repeat,
    abort step and abort run ask first: the operator types a reason (or nothing) and Enter, or Esc."""

    NOW = {"h": "hold", "r": "resume", "e": "estop", "+": "faster", "-": "slower"}
    ASK = {"s": "skip", "p": "repeat", "a": "abort-step", "q": "abort"}
    FOOTER = ("keys: h hold  r resume  s skip  p repeat  a abort step  q abort run  e EMERGENCY STOP"
              "  +/- speed while held  y/n answer")

    def __init__(self, send):
        self.send = send  # (command, reason, value) -> None: into the run's inbox
        self.asking: str | None = None  # the command waiting for its confirmation
        self.typed = ""

    def press(self, ch: str) -> None:
        if self.asking is not None:
            self._confirming(ch)
        elif ch in self.NOW:
            self.send(self.NOW[ch], "", "")
        elif ch in self.ASK:
            self.asking, self.typed = self.ASK[ch], ""
        elif ch in "yn":
            self.send("answer", "", "yes" if ch == "y" else "no")

    def _confirming(self, ch: str) -> None:
        if ch in ("\r", "\n"):
            self.send(self.asking, self.typed.strip(), "")
            self.asking = None
        elif ch == "\x1b":  # Esc: nothing is sent
            self.asking = None
        elif ch in ("\x7f", "\b"):
            self.typed = self.typed[:-1]
        elif ch.isprintable() and len(self.typed) < 200:
            self.typed += ch

    def footer(self, operator: str = "") -> str:
        if self.asking is not None:
            return f"{self.asking}? reason: {self.typed}_   (Enter: {self.asking}, Esc: cancel)"
        return self.FOOTER


class Keyboard:
    """Reads the terminal's keys in a thread while the run goes on (only on a terminal: a run
    without one ignores the keyboard). The terminal is put back as it was, whatever happens."""

    def __init__(self, keys: Keys, fd: int = 0):
        self.keys, self.fd = keys, fd
        self._stop = threading.Event()
        self._thread: threading.Thread | None = None
        self._saved = None

    def __enter__(self) -> "Keyboard":
        import termios
        import tty

        self._saved = termios.tcgetattr(self.fd)
        tty.setcbreak(self.fd)
        self._thread = threading.Thread(target=self._read, name="maneuver-keys", daemon=True)
        self._thread.start()
        return self

    def __exit__(self, *exc) -> None:
        import termios

        self._stop.set()
        if self._thread is not None:
            self._thread.join(1.0)
        termios.tcsetattr(self.fd, termios.TCSADRAIN, self._saved)

    def _read(self) -> None:
        while not self._stop.is_set():
            ready, _, _ = select.select([self.fd], [], [], 0.1)
            if not ready:
                continue
            data = os.read(self.fd, 64)
            if not data:
                return
            for ch in data.decode("utf-8", "replace"):
                self.keys.press(ch)
