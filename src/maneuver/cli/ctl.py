"""`maneuver ctl RUN_DIR COMMAND`: a command to a running run, through its control file, and the
run's answer from its event log (docs/console.md)."""

from __future__ import annotations

import fcntl
import json
import os
import time
import uuid
from pathlib import Path

from maneuver.inbox import CONTROL_FILE, Command
from maneuver.record.verdicts import EXIT_BAD
from maneuver.report.folder import LOCK


def running(run_dir: Path) -> bool:
    """A run holds the folder's lock (report/folder.py) and has its control file."""
    if not (run_dir / CONTROL_FILE).is_file():
        return False
    try:
        fd = os.open(run_dir / LOCK, os.O_RDONLY)
    except OSError:
        return False
    try:
        fcntl.flock(fd, fcntl.LOCK_SH | fcntl.LOCK_NB)
    except BlockingIOError:
        return True  # locked: the run is writing into it
    finally:
        os.close(fd)
    return False


def send(run_dir: Path, command: str, reason: str = "", value: str = "") -> str:
    """Append the command to the control file (one write: whole lines only); -> its id."""
    cmd = Command(command, reason, value, "ctl", uuid.uuid4().hex[:12])
    fd = os.open(run_dir / CONTROL_FILE, os.O_WRONLY | os.O_APPEND)
    try:
        os.write(fd, (cmd.as_json() + "\n").encode("utf-8"))
    finally:
        os.close(fd)
    return cmd.id


def wait_for(run_dir: Path, cmd_id: str, seconds: float) -> dict | None:
    """The run's `operator` event for the command, once it is in events.jsonl (None: not in time)."""
    deadline = time.monotonic() + seconds
    offset = 0
    path = run_dir / "events.jsonl"
    while True:
        try:
            with open(path, "rb") as f:
                f.seek(offset)
                data = f.read()
        except OSError:
            data = b""
        end = data.rfind(b"\n") + 1
        offset += end
        for line in data[:end].splitlines():
            if cmd_id.encode() in line:
                event = json.loads(line)
                if event.get("id") == cmd_id:
                    return event
        if time.monotonic() >= deadline or not running(run_dir):
            return None
        time.sleep(0.02)


def cmd_ctl(args, err, out) -> int:
    run_dir = args.dir
    if args.ctl_command in ("speed", "answer") and not args.value:
        err.file.write(f"maneuver ctl: {args.ctl_command} needs a value ("
                       + ("km/h" if args.ctl_command == "speed" else "yes or no") + ")\n")
        return EXIT_BAD
    if not running(run_dir):
        err.file.write(f"{run_dir}: no run is running in this folder\n")
        return EXIT_BAD
    try:
        cmd_id = send(run_dir, args.ctl_command, args.reason, args.value)
    except OSError as e:
        err.file.write(f"{run_dir}: cannot write the command: {e.strerror or e}\n")
        return EXIT_BAD
    if args.wait <= 0:
        return 0
    event = wait_for(run_dir, cmd_id, args.wait)
    if event is None:
        err.file.write(f"{run_dir}: the run did not take the command within {args.wait:g} s "
                       "(it may have ended, or be between two statements)\n")
        return EXIT_BAD
    out.file.write(f"t = {event['t_s']:.2f} s  {args.ctl_command}: {event.get('outcome', '')}\n")
    return 1 if str(event.get("outcome", "")).startswith("ignored") else 0
