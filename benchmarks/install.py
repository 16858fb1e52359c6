"""The README's install, timed as a new user meets it (docs/performance.md, issue 16 item 3).

    python benchmarks/install.py [--rev REV] [--cached] [--keep DIR]

Exports the git revision REV (default HEAD; uncommitted changes are not in it) to a temporary folder,
makes a fresh venv there and runs `pip install -v -e .` in it with an empty pip cache (`--cached`: the
user's cache), so that every dependency is downloaded and every module compiled, as on a new machine.
Prints the total wall time and where it went, from pip's own lines: the build tools (setuptools,
Cython) installed in pip's build environment, Cython translating the hot loop's modules, the
dependencies downloaded and installed, and the C compiler on each module. The bare Python reference
loop of benchmarks/realtime.py is timed before and after (the machine is shared).
"""

from __future__ import annotations

import argparse
import os
import re
import subprocess
import sys
import tempfile
import time
from pathlib import Path

sys.path.insert(0, str(Path(__file__).resolve().parent))
from realtime import ROOT, bare_loop_steps_per_s  # noqa: E402

# pip's lines that start each phase, in the order pip prints them
_MARKS = (("build tools", re.compile(r"Running command pip subprocess to install build dependencies")),
          ("Cython translates the modules", re.compile(r"Running command Getting requirements to build")),
          ("metadata", re.compile(r"Running command Preparing editable metadata")),
          ("dependencies downloaded", re.compile(r"^Collecting ")),
          ("C compiler", re.compile(r"Running command Building editable")),
          ("dependencies installed", re.compile(r"^Installing collected packages")))


def run_pip(venv: Path, src: Path, env: dict) -> tuple[float, list[tuple[float, str]]]:
    """-> (wall s, [(seconds since start, line)])."""
    lines: list[tuple[float, str]] = []
    t0 = time.monotonic()
    with subprocess.Popen([str(venv / "bin" / "pip"), "install", "-v", "-e", "."], cwd=src, env=env, text=True,
                          stdout=subprocess.PIPE, stderr=subprocess.STDOUT) as proc:
        for line in proc.stdout:
            lines.append((time.monotonic() - t0, line.rstrip("\n")))
    if proc.returncode != 0:
        sys.exit("pip failed:\n" + "\n".join(text for _, text in lines[-30:]))
    return time.monotonic() - t0, lines


def phases(lines: list[tuple[float, str]], total: float) -> list[tuple[str, float]]:
    starts: list[tuple[str, float]] = []
    for name, pattern in _MARKS:
        hit = next((t for t, text in lines if pattern.search(text)), None)
        if hit is not None and name not in (n for n, _ in starts):
            starts.append((name, hit))
    starts.sort(key=lambda s: s[1])
    ends = [t for _, t in starts[1:]] + [total]
    return [(name, end - start) for (name, start), end in zip(starts, ends)]


def main() -> None:
    ap = argparse.ArgumentParser()
    ap.add_argument("--rev", default="HEAD")
    ap.add_argument("--cached", action="store_true", help="use the user's pip cache (a second install)")
    ap.add_argument("--keep", type=Path, help="make the venv here and keep it")
    args = ap.parse_args()
    print(f"reference before: a bare Python 1-D vehicle loop does {bare_loop_steps_per_s() / 1e6:.1f} M steps/s")
    with tempfile.TemporaryDirectory() as tmp:
        src = args.keep or Path(tmp) / "maneuver"
        src.mkdir(parents=True, exist_ok=False)
        archive = subprocess.run(["git", "-C", str(ROOT), "archive", args.rev], capture_output=True, check=True).stdout
        subprocess.run(["tar", "-x", "-C", str(src)], input=archive, check=True)
        env = dict(os.environ)
        env.pop("PYTHONPATH", None)
        env.pop("VIRTUAL_ENV", None)
        if not args.cached:
            env["PIP_CACHE_DIR"] = str(Path(tmp) / "pip-cache")
        t0 = time.monotonic()
        subprocess.run([sys.executable, "-m", "venv", str(src / ".venv")], check=True)
        venv_s = time.monotonic() - t0
        total, lines = run_pip(src / ".venv", src, env)
    modules = [text.strip() for _, text in lines if "maneuver: compiled" in text or "Cythonizing" in text]
    print(f"pip install -e . of {args.rev} in a fresh venv ({'user cache' if args.cached else 'empty pip cache'}, "
          f"{os.cpu_count()} cores): {total + venv_s:.0f} s wall ({venv_s:.0f} s the venv, {total:.0f} s pip)")
    for name, s in phases(lines, total):
        print(f"  {name:<32} {s:6.0f} s")
    for line in modules:
        print(f"    {line}")
    print(f"reference after: a bare Python 1-D vehicle loop does {bare_loop_steps_per_s() / 1e6:.1f} M steps/s")


if __name__ == "__main__":
    main()
