"""One run of a batch, as a worker process (or a Dask worker) does it.

The run happens in a private temporary folder and its files come back as bytes with the outcome,
so a worker needs no write access to the batch's folder (a Dask worker on another machine has
none). Inputs are read by path: the workers must see the batch's files at the same paths.
"""

from __future__ import annotations

import os
import signal
import tempfile
import time
from pathlib import Path

from maneuver.errors import ManeuverError, render
from maneuver.regress.spec import RunSpec
from maneuver.stopping import STOP


def outcome(spec: RunSpec, verdict: str, message: str = "", files: dict | None = None, duration_s: float = 0.0,
            wall_s: float = 0.0) -> dict:
    """What a run sends back. verdict: passed, failed, aborted, or error (the run could not start)."""
    return {"id": spec.id, "verdict": verdict, "message": message, "files": files or {},
            "duration_s": duration_s, "wall_s": wall_s}


def stop_requested() -> str:
    """Why the batch is to stop (a signal asked), or ''."""
    return STOP.reason or ""


def install_stop_handler() -> None:
    """For a pool's worker process: SIGINT or SIGTERM (the pool's, a terminal's Ctrl-C, a CI job
    cancelled: a signal to the whole process group) means the batch stops. A run in hand takes its
    controlled stop (the run looks at the request every control step, and writes its files); every
    run after it is not started. The handler never raises: the worker must go on to send results."""
    def stop(signum, frame):
        STOP.request("interrupted: the batch was stopped", raise_now=False)

    for s in (signal.SIGINT, signal.SIGTERM):
        signal.signal(s, stop)
    # a fork server started while its parent held these signals back (stopping.held) passes the
    # mask on to every worker: a stop would never reach them
    signal.pthread_sigmask(signal.SIG_UNBLOCK, {signal.SIGINT, signal.SIGTERM})


def warm() -> None:
    """A pool worker's start: the stop handler, what every run needs loaded (preload.py), and the
    folders that workers killed before it left behind."""
    install_stop_handler()
    sweep_scratch(_scratch())
    import maneuver.regress.preload  # noqa: F401  (its import does the work, once a process)


def _scratch() -> str | None:
    """Where a run's private folder goes: memory (tmpfs) where there is one. Its files only go back
    to the batch as bytes, so the run's fsync of result.json (milliseconds on a disk, up to 100 ms on
    a busy one) buys nothing there; None: the system's temporary folder."""
    shm = "/dev/shm"
    return shm if os.path.isdir(shm) and os.access(shm, os.W_OK | os.X_OK) else None


SCRATCH_PREFIX = "maneuver-run-"


def sweep_scratch(folder: str | None) -> None:
    """Remove the private folders of runs whose worker process is gone: a worker killed (SIGKILL, the
    kernel's OOM killer) leaves its folder behind, in memory where it is tmpfs. A folder is named for
    its worker's process id; one whose process lives (in this batch or another) is left alone."""
    import shutil

    root = Path(folder or tempfile.gettempdir())
    try:
        entries = [e for e in root.iterdir() if e.name.startswith(SCRATCH_PREFIX)]
    except OSError:
        return
    for e in entries:
        pid = e.name[len(SCRATCH_PREFIX):].split("-", 1)[0]
        if not pid.isdigit() or _alive(int(pid)):
            continue
        try:
            if e.is_dir() and not e.is_symlink() and e.stat().st_uid == os.getuid():
                shutil.rmtree(e, ignore_errors=True)
        except OSError:
            pass


def _alive(pid: int) -> bool:
    try:
        os.kill(pid, 0)
    except ProcessLookupError:
        return False
    except OSError:  # another user's process: alive
        return True
    return True


_PARSED: dict[tuple, object] = {}  # (path, mtime, size) -> the parsed sequence, in this process


def _parsed(path: str):
    """A sequence file parsed once a process (the samples of a study share it; the model is frozen).
    A file changed on disk since is parsed again."""
    from maneuver.dsl.parser import parse_file

    try:
        st = os.stat(path)
    except OSError:
        return parse_file(path)  # its own located error
    key = (path, st.st_mtime_ns, st.st_size)
    if key not in _PARSED:
        _PARSED.clear()  # one sequence at a time is what a batch's worker mostly sees
        _PARSED[key] = parse_file(path)
    return _PARSED[key]


def run_spec(spec_dict: dict) -> dict:
    """Check and run one spec; never raises for anything the run itself does."""
    from maneuver.plan import check_model
    from maneuver.report.reports import write_reports
    from maneuver.session import RunOptions, run_plan

    spec = RunSpec.from_dict(spec_dict)
    if STOP.reason is not None:
        return outcome(spec, "aborted", "not run: the batch was stopped")
    wall0 = time.perf_counter()
    try:
        plan = check_model(_parsed(spec.sequence), spec.vehicle, spec.bench, spec.step_s, spec.seed,
                           spec.physics_step_s, variation=dict(spec.variation) or None, lab=spec.lab)
    except ManeuverError as e:
        return outcome(spec, "error", render(e))
    scratch = _scratch()
    with tempfile.TemporaryDirectory(prefix=f"{SCRATCH_PREFIX}{os.getpid()}-", dir=scratch) as tmp:
        out = Path(tmp)
        try:
            result = run_plan(plan, out, RunOptions(noise=spec.noise, answers=dict(spec.answers)))
            html = spec.html == "all" or result.verdict != "passed"
            write_reports(out, (("report.html",) if html else ()) + ("junit.xml",) + (("recording.mf4",) if spec.mdf else ()))
            verdict, message, duration = result.verdict, result.reason or "", result.duration_s
        except ManeuverError as e:
            verdict, message, duration = "error", render(e), 0.0
        except Exception as e:  # a bug; the files written so far still come back
            verdict, message, duration = "error", f"internal error: {type(e).__name__}: {e}", 0.0
        files = {p.name: p.read_bytes() for p in sorted(out.iterdir()) if p.is_file()}
    return outcome(spec, verdict, message, files, duration, time.perf_counter() - wall0)
