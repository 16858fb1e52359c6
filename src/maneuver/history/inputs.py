"""What produced a result: the input files of a run with their SHA-256, and the software (its version
and the hash of its own source), so that a diff tells data drift from code drift.
"""

from __future__ import annotations

import hashlib
import os
from functools import lru_cache
from pathlib import Path

from maneuver import __version__

_CHUNK = 1 << 20
_ABSENT = object()
DEFAULT_BENCH = "single_roller_2wd"  # what the checker takes when a sequence names no bench
# the package's own files that decide what it computes; compiled modules are built from the .py/.pxd
_SOURCE_SUFFIXES = (".py", ".pxd", ".lark", ".toml", ".csv", ".dbc")


def sha256_of(path: Path) -> tuple[str | None, int | None]:
    """(hex digest, size in bytes), or (None, None) for a file that is not there or cannot be read."""
    h = hashlib.sha256()
    try:
        with open(path, "rb") as f:
            size = 0
            while chunk := f.read(_CHUNK):
                h.update(chunk)
                size += len(chunk)
    except OSError:
        return None, None
    return h.hexdigest(), size


@lru_cache(maxsize=1)
def code_hash() -> str:
    """SHA-256 over the package's source files (path and bytes, in path order): it changes with any
    edit to the code, whatever __version__ says."""
    root = Path(__file__).resolve().parent.parent
    h = hashlib.sha256()
    for p in sorted(root.rglob("*")):
        if p.suffix in _SOURCE_SUFFIXES and p.is_file() and "__pycache__" not in p.parts:
            h.update(p.relative_to(root).as_posix().encode() + b"\0")
            h.update(p.read_bytes() + b"\0")
    return h.hexdigest()


def software() -> tuple[str, str]:
    return __version__, code_hash()


def _abs(path: str | Path, base: Path) -> str:
    p = Path(path).expanduser()
    return os.path.abspath(p if p.is_absolute() else base / p)


def _parse(path: str):
    """The sequence's model (None if it no longer parses: its own hash says it changed); parsed once
    per file version, not once per run of a 500-run study."""
    try:
        st = os.stat(path)
    except OSError:
        return None
    return _parse_version(path, st.st_mtime_ns, st.st_size)


@lru_cache(maxsize=64)
def _parse_version(path: str, mtime_ns: int, size: int):
    from maneuver.dsl.parser import parse_file
    from maneuver.errors import ManeuverError

    try:
        return parse_file(path)
    except ManeuverError:
        return None


def _bench_file(ref: str, base: Path) -> str | None:
    from maneuver.errors import PluginNotFound
    from maneuver.params.bench import resolve_bench

    try:
        return _abs(resolve_bench(ref, base), base)
    except PluginNotFound:
        return None


def _statement_files(body, folder: Path):
    """(role, path) of every file the statements name: traces, shipped cycles, road profiles and
    'change car' vehicles, in repeats too."""
    from maneuver import cycles
    from maneuver.model import sequence as m
    from maneuver.settings.road import RoadProfileFile

    for node in body:
        if isinstance(node, (m.Repeat, m.RepeatUntil)):
            yield from _statement_files(node.body, folder)
        elif isinstance(node, m.DriveCycle) and node.is_file:
            yield "trace", _abs(node.cycle, folder)
        elif isinstance(node, m.DriveCycle) and node.cycle in cycles.SHIPPED:
            from importlib import resources

            yield "cycle", _abs(str(resources.files("maneuver.cycles").joinpath(cycles.SHIPPED[node.cycle])), folder)
        elif isinstance(node, m.ChangeCar):
            yield "change_car", _abs(node.path, folder)
        elif isinstance(node, (m.SetEnv, m.WhenSet)) and isinstance(node.setting, RoadProfileFile):
            yield "road_profile", _abs(node.setting.path, folder)


def _vehicle(result: dict, seq, folder: Path, cwd: Path) -> list[tuple[str, str]]:
    veh = result.get("vehicle", _ABSENT)
    if isinstance(veh, dict) and veh.get("path"):
        return [("vehicle", _abs(veh["path"], cwd))]
    if veh is _ABSENT and seq is not None and seq.vehicle is not None and seq.vehicle.value is not None:
        return [("vehicle", _abs(seq.vehicle.value, folder))]  # a batch's run that never started
    return []  # unloaded rollers


def _header(seq, name: str) -> str | None:
    setting = getattr(seq, name, None) if seq is not None else None
    return setting.value if setting is not None else None


def input_paths(result: dict, cwd: Path) -> list[tuple[str, str]]:
    """(role, absolute path) of the files a run read, worked out from what result.json carries:
    the sequence, the vehicle, the bench and the calibration as given (relative to `cwd`, the
    folder the run started in, or, as the sequence's header writes them, to its folder), and the
    files the sequence's statements name, relative to its folder. A record without `vehicle`
    (a batch's run that never started) takes the sequence's own."""
    seq_path = _abs(result["sequence"]["path"], cwd)
    folder = Path(seq_path).parent
    seq = _parse(seq_path)
    out = [("sequence", seq_path)] + _vehicle(result, seq, folder, cwd)
    header_bench = _header(seq, "bench")
    ref = (result.get("bench") or {}).get("ref") or header_bench or DEFAULT_BENCH
    bench = _bench_file(ref, folder if ref == header_bench else cwd)
    out += [("bench", bench)] if bench is not None else []
    cal = (result.get("settings") or {}).get("calibration")
    if cal:
        out.append(("calibration", _abs(cal, folder if cal == _header(seq, "calibration") else cwd)))
    for step in seq.steps if seq is not None else ():
        out += _statement_files(step.body, folder)
    out += _used_files(seq, folder)
    return list(dict.fromkeys(out))  # once each, in order


def _used_files(seq, folder: Path) -> list[tuple[str, str]]:
    """("use", path) of every file of procedures the sequence uses, and those they use, each once."""
    out: list[tuple[str, str]] = []
    todo = [(seq, folder)] if seq is not None else []
    while todo:
        here, base = todo.pop(0)
        for use in here.uses if here is not None else ():
            path = _abs(use.path, base)
            if ("use", path) not in out:
                out.append(("use", path))
                todo.append((_parse(path), Path(path).parent))
    return [entry for entry in out if entry[1]]


def run_inputs(result: dict, cwd: Path) -> list[dict]:
    """The input files of a run: [{role, path, sha256, size_bytes}].

    When result.json carries an `inputs` list (entries {role, path, and optionally sha256 and
    size_bytes}, hashed when the run was checked), it is taken as it is; until then the files
    are worked out by input_paths() and hashed now, when the run is recorded."""
    listed = result.get("inputs")
    if isinstance(listed, list):
        out = []
        for i in listed:
            path = _abs(i["path"], cwd)
            digest, size = (i["sha256"], i.get("size_bytes")) if i.get("sha256") else sha256_of(Path(path))
            out.append({"role": i["role"], "path": path, "sha256": digest, "size_bytes": size})
        return out
    files = []
    for role, path in input_paths(result, cwd):
        digest, size = sha256_of(Path(path))
        files.append({"role": role, "path": path, "sha256": digest, "size_bytes": size})
    return files
