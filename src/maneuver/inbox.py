"""The operator's commands to a running run, and the control file they come through.

A command comes from a key on the live display (`Inbox.put`, from the keyboard's thread) or from
`maneuver ctl RUN_DIR COMMAND` (a JSON line appended to the run folder's control file, which the
run made when it started). The runner looks at the inbox every few control steps (`poll`: a queue
and one `os.stat` of the control file), never in between, so the hot loop does not pay for it.
docs/console.md.
"""

from __future__ import annotations

import json
import os
from collections import deque
from dataclasses import dataclass
from pathlib import Path

CONTROL_FILE = ".maneuver.ctl"  # in the run folder while the run lasts
# what an operator can ask for (docs/console.md)
COMMANDS = ("hold", "resume", "skip", "repeat", "abort-step", "abort", "estop", "speed", "faster", "slower",
            "answer")
MAX_LINE = 4096  # a longer line in the control file is not a command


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

    def open(self) -> None:
        """An empty control file (a stale one's commands never reach this run)."""
        if self.path is not None:
            self.path.unlink(missing_ok=True)
            self.path.write_bytes(b"")
            self._offset = self._size = 0

    def close(self) -> None:
        """The control file goes with the run: the folder holds the run's files only."""
        if self.path is not None:
            self.path.unlink(missing_ok=True)

    def put(self, command: Command) -> None:
        self._queue.append(command)  # deque.append is atomic: the keyboard's thread may call it

    def unread(self, commands: list[Command]) -> None:
        """Commands taken but not yet applied: the next poll gives them first."""
        self._queue.extendleft(reversed(commands))

    def poll(self) -> list[Command]:
        """The commands that arrived since the last poll, in order."""
        out = []
        while self._queue:
            out.append(self._queue.popleft())
        if self.path is not None:
            out.extend(self._read_file())
        return out

    def _read_file(self) -> list[Command]:
        try:
            size = os.stat(self.path).st_size
        except OSError:
            return []
        if size == self._size:
            return []
        self._size = size
        try:
            with open(self.path, "rb") as f:
                f.seek(self._offset)
                data = f.read(max(0, size - self._offset))
        except OSError:
            return []
        self._offset += len(data)
        lines = (self._tail + data).split(b"\n")
        self._tail = lines.pop()[-MAX_LINE:]  # a line still being written
        cmds = (parse_line(raw.decode("utf-8", "replace")) for raw in lines if len(raw) <= MAX_LINE)
        return [c for c in cmds if c is not None]
