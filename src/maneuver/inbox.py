"""The operator's commands to a running run, and the control file they come through.

A command comes from a key on the live display (`Inbox.put`, from the keyboard's thread) or from
`maneuver ctl RUN_DIR COMMAND` (a JSON line appended to the run folder's control file, which the
run made when it started, and which a thread of its own watches every WATCH_S of wall time). The
runner looks at the inbox's queue every few control steps (`poll`), never in between, so the hot
loop pays next to nothing for it. docs/console.md.
"""

from __future__ import annotations

import json
import os
import threading
from collections import deque
from dataclasses import dataclass
from pathlib import Path

CONTROL_FILE = ".maneuver.ctl"  # in the run folder while the run lasts
# what an operator can ask for (docs/console.md)
COMMANDS = ("hold", "resume", "skip", "repeat", "abort-step", "abort", "estop", "speed", "faster", "slower",
            "answer")
MAX_LINE = 4096  # a longer line in the control file is not a command
WATCH_S = 0.05  # how often the control file's size is looked at (wall time)


@dataclass(frozen=True, slots=True)
class Command:
    name: str  # one of COMMANDS
    reason: str = ""  # the operator's words, if any
    value: str = ""  # speed: km/h; answer: yes | no
    source: str = "ctl"  # ctl (the control file) | key (the live display)
    id: str = ""  # the sender's, to find the run's answer in events.jsonl

    def as_json(self) -> str:
        return json.dumps({"command": self.name, "reason": self.reason, "value": self.value, "id": self.id})


def parse_line(line: str) -> Command | None:
    """A command from one line of the control file, or None for anything else (it is skipped)."""
    try:
        d = json.loads(line)
    except ValueError:
        return None
    if not isinstance(d, dict) or d.get("command") not in COMMANDS:
        return None
    fields = [d.get(k, "") for k in ("reason", "value", "id")]
    if not all(isinstance(f, str) and len(f) <= 500 for f in fields):
        return None
    return Command(d["command"], fields[0], fields[1], "ctl", fields[2])


class Inbox:
    """The commands waiting for the run: the keyboard's, and the control file's new lines."""

    def __init__(self, path: Path | None = None, pace_waits: bool = True):
        self.path = path
        self.pace_waits = pace_waits  # an unpaced run waits for a person in wall time (not a scripted one)
        self._queue: deque[Command] = deque()
        self._offset = 0
        self._size = 0
        self._tail = b""
        self._stop = threading.Event()
        self._watcher: threading.Thread | None = None

    def open(self) -> None:
        """An empty control file (a stale one's commands never reach this run), and its watcher."""
        if self.path is not None:
            self.path.unlink(missing_ok=True)
            self.path.write_bytes(b"")
            self._offset = self._size = 0
            self._stop.clear()
            self._watcher = threading.Thread(target=self._watch, name="maneuver-ctl", daemon=True)
            self._watcher.start()

    def close(self) -> None:
        """The control file goes with the run: the folder holds the run's files only."""
        if self._watcher is not None:
            self._stop.set()
            self._watcher.join(1.0)
            self._watcher = None
        if self.path is not None:
            self.path.unlink(missing_ok=True)

    def _watch(self) -> None:
        path = str(self.path)
        while not self._stop.wait(WATCH_S):
            for cmd in self.read_file(path):
                self.put(cmd)

    def put(self, command: Command) -> None:
        self._queue.append(command)  # deque.append is atomic: the keyboard's thread may call it

    def unread(self, commands: list[Command]) -> None:
        """Commands taken but not yet applied: the next poll gives them first."""
        self._queue.extendleft(reversed(commands))

    def poll(self) -> list[Command]:
        """The commands that arrived since the last poll, in order."""
        queue = self._queue
        if not queue:
            return []
        out = []
        while queue:
            out.append(queue.popleft())
        return out

    def read_file(self, path: str) -> list[Command]:
        """The control file's new whole lines as commands (the watcher's; a test may call it)."""
        try:
            size = os.stat(path).st_size
        except OSError:
            return []
        if size == self._size:
            return []
        self._size = size
        try:
            with open(path, "rb") as f:
                f.seek(self._offset)
                data = f.read(max(0, size - self._offset))
        except OSError:
            return []
        self._offset += len(data)
        lines = (self._tail + data).split(b"\n")
        self._tail = lines.pop()[-MAX_LINE:]  # a line still being written
        cmds = (parse_line(raw.decode("utf-8", "replace")) for raw in lines if len(raw) <= MAX_LINE)
        return [c for c in cmds if c is not None]
