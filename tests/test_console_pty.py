"""Issue 18 item 5: the console's keys, pressed on a real pseudo-terminal (python's pty) while
`maneuver run` shows its live display; each key's command checked in events.jsonl and result.json.
The run is paced in real time, as on a real bench, so that a person (here, the test) can press keys."""

from __future__ import annotations

import json
import os
import pty
import re
import subprocess
import sys
import threading
import time
from pathlib import Path

from test_console import VEH

ROOT = Path(__file__).resolve().parent.parent
SEQ = f'''sequence "keys"
vehicle "{VEH}"
step a:
    shift neutral
    hold 20 km/h for 600 s
step b:
    prompt "Ready for the coastdown?"
step c:
    accelerate to 32 km/h at 3 m/s^2
    coastdown from 30 km/h to 5 km/h
step d:
    hold 20 km/h for 600 s
'''


class Terminal:
    """`maneuver run` on a pseudo-terminal: keys in, the screen's bytes read (and kept) as they come."""

    def __init__(self, args: list[str], cwd: Path):
        master, slave = pty.openpty()
        env = {**os.environ, "PYTHONPATH": str(ROOT / "src"), "TERM": "xterm", "COLUMNS": "150", "LINES": "50"}
        env.pop("NO_COLOR", None)
        self.proc = subprocess.Popen([sys.executable, "-m", "maneuver", *args], stdin=slave, stdout=slave,
                                     stderr=slave, cwd=cwd, env=env, close_fds=True)
        os.close(slave)
        self.master = master
        self.screen = bytearray()
        self._reader = threading.Thread(target=self._read, daemon=True)
        self._reader.start()

    def _read(self) -> None:
        while True:
            try:
                data = os.read(self.master, 4096)
            except OSError:
                return
            if not data:
                return
            self.screen += data

    def text(self) -> str:
        """What was drawn so far, without the terminal's control sequences."""
        return re.sub(r"\x1b\[[0-9;?]*[A-Za-z]", "", self.screen.decode("utf-8", "replace"))

    def wait_for(self, text: str, seconds: float = 60.0) -> None:
        deadline = time.monotonic() + seconds
        while text not in self.text():
            assert time.monotonic() < deadline, f"never on the screen: {text!r}"
            time.sleep(0.05)

    def keys(self, text: str) -> None:
        os.write(self.master, text.encode())

    def close(self) -> int:
        try:
            code = self.proc.wait(120)
        finally:
            self.proc.kill()
            self._reader.join(5)
            os.close(self.master)
        return code


def wait_for_event(out: Path, pred, what: str, seconds: float = 90.0) -> dict:
    """The first event of events.jsonl that `pred` accepts, once it is written."""
    deadline = time.monotonic() + seconds
    while time.monotonic() < deadline:
        path = out / "events.jsonl"
        if path.exists():
            for line in path.read_text().splitlines():
                if line.endswith("}"):
                    e = json.loads(line)
                    if pred(e):
                        return e
        time.sleep(0.05)
    raise AssertionError(f"no {what} in {out / 'events.jsonl'}")


def operator(command: str, n: int = 1):
    count = [0]

    def pred(e):
        if e["event"] == "operator" and e["command"] == command:
            count[0] += 1
            return count[0] == n
        return False
    return pred


def statement(prefix: str):
    return lambda e: e["event"] == "statement" and e["text"].startswith(prefix)


def test_the_keys_on_the_live_display(tmp_path):
    (tmp_path / "s.mnv").write_text(SEQ)
    out = tmp_path / "o"
    # paced as a bench is; overruns only counted: a loaded machine's lateness is not what this tests
    term = Terminal(["run", str(tmp_path / "s.mnv"), "--out", str(out), "--realtime", "--overrun", "warn"], tmp_path)
    try:
        wait_for_event(out, statement("hold 20 km/h for 600"), "first hold")
        term.wait_for("keys: h hold  r resume  s skip")  # the footer
        term.keys("h")
        assert wait_for_event(out, operator("hold"), "hold")["outcome"].startswith("held at")
        term.wait_for("HELD")
        term.keys("+")
        assert wait_for_event(out, operator("faster"), "faster")["outcome"].startswith("held speed")
        term.keys("r")
        wait_for_event(out, operator("resume"), "resume")
        term.keys("s")
        term.wait_for("skip? reason: _   (Enter: skip, Esc: cancel)")  # it asks first
        term.keys("tyre checked\x7f\x7f\x7f\x7f\x7f\x7f\x7fwarm already\r")  # a reason, typed with corrections
        assert wait_for_event(out, operator("skip"), "skip")["reason"] == "tyre warm already"
        wait_for_event(out, lambda e: e["event"] == "question", "the prompt")
        term.keys("y")
        wait_for_event(out, statement("coastdown"), "the coastdown")
        term.keys("p\x1b")  # asked, then cancelled with Esc: nothing is sent
        term.keys("p\r")
        wait_for_event(out, lambda e: e["event"] == "discarded", "the discarded coastdown")
        wait_for_event(out, statement("coastdown", ), "the coastdown again")
        wait_for_event(out, statement("back to"), "the return to the start")
        term.keys("a gust\r")
        wait_for_event(out, operator("abort-step"), "abort step")
        wait_for_event(out, statement("hold 20 km/h for 600"), "the last hold")  # step d: the run went on
        term.keys("e")
        code = term.close()
    finally:
        term.proc.kill()
    assert code == 2
    result = json.loads((out / "result.json").read_text())
    assert result["verdict"] == "aborted" and result["reason"] == "emergency stop by the operator"
    assert [(o["command"], o["source"]) for o in result["operator"]] == [
        ("hold", "key"), ("faster", "key"), ("resume", "key"), ("skip", "key"), ("answer", "key"),
        ("repeat", "key"), ("abort-step", "key"), ("estop", "key")]
    assert [s["verdict"] for s in result["steps"]] == ["skipped", "passed", "failed", "aborted"]
    assert "aborted by the operator: gust" in result["steps"][2]["message"]
    events = [json.loads(line) for line in (out / "events.jsonl").read_text().splitlines()]
    assert next(e for e in events if e["event"] == "abort")["reaction"] == "emergency"


def test_a_run_without_a_terminal_ignores_the_keyboard(tmp_path):
    (tmp_path / "s.mnv").write_text(SEQ.replace("hold 20 km/h for 600 s", "hold 20 km/h for 2 s", 1)
                                    .split("step b:")[0])
    # keys on stdin, but no terminal: nothing is read from them
    proc = subprocess.run([sys.executable, "-m", "maneuver", "run", str(tmp_path / "s.mnv"), "--out",
                           str(tmp_path / "o")], input="hqe", capture_output=True, text=True, timeout=120,
                          env={**os.environ, "PYTHONPATH": str(ROOT / "src")})
    assert proc.returncode == 0, proc.stderr
    result = json.loads((tmp_path / "o" / "result.json").read_text())
    assert result["verdict"] == "passed" and "operator" not in result
