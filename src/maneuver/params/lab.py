"""The lab's configuration: what the operator, not a sequence, decides (docs/security.md).

- `benches`: folders of bench files a sequence may name (by name or by a path inside them), beside
  the shipped benches. A sequence never names a bench file of its own.
- `limits`: a limits file that tightens every bench's limits (the bench's and the lab's, the lower
  of each applies); a sequence may tighten further with monitors, never loosen.
- `real_benches`: the names of real-time (CAN) benches a sequence may name; any other real bench is
  used only when the command line names it (`--bench`) or it lies in the lab's benches folder.
- `allow_paths`: folders a sequence may read files from, beside its project folder and the
  shipped data.

It comes from the user's config file ($MANEUVER_CONFIG, else $XDG_CONFIG_HOME/maneuver/lab.toml,
else ~/.config/maneuver/lab.toml; relative paths there are relative to the file) and from the
command line (--allow-path adds, --benches and --limits replace).
"""

from __future__ import annotations

import os
from dataclasses import asdict, dataclass, field
from pathlib import Path

from pydantic import Field

from maneuver.params import tomlfile
from maneuver.params.bench import Bench, Limit, Safety
from maneuver.params.strict import Strict


class LabFile(Strict):
    benches: list[str] = Field(default_factory=list, description="folders of the lab's bench files")
    limits: str | None = Field(default=None, description="the lab's limits file")
    real_benches: list[str] = Field(default_factory=list, description="real (CAN) benches a sequence may name")
    allow_paths: list[str] = Field(default_factory=list, description="folders a sequence may read from")


class Limits(Strict):
    """The lab's limits: each, where given, caps the bench's own (the lower applies)."""

    speed_limit_kmh: float | None = Field(default=None, gt=0.0, le=400.0)
    force_limit_N: float | None = Field(default=None, gt=0.0, le=100000.0)
    safety: Safety = Safety()  # its graded thresholds (speed_kmh, force_N, ...); hold_s and the ramps are the bench's


@dataclass(frozen=True)
class Lab:
    """The lab's decisions as plain data (it travels in a batch's RunSpec to the workers)."""

    allow: tuple[str, ...] = ()
    benches: tuple[str, ...] = ()
    limits: str | None = None
    real_benches: tuple[str, ...] = ()
    sources: tuple[str, ...] = field(default=(), compare=False)  # where it came from, for messages

    def as_dict(self) -> dict:
        return {k: list(v) if isinstance(v, tuple) else v for k, v in asdict(self).items()}

    @classmethod
    def from_dict(cls, d: dict | None) -> "Lab":
        d = d or {}
        return cls(tuple(map(str, d.get("allow", ()))), tuple(map(str, d.get("benches", ()))),
                   d.get("limits"), tuple(map(str, d.get("real_benches", ()))), tuple(d.get("sources", ())))


def config_path() -> Path:
    """The user's lab config file (it need not exist)."""
    explicit = os.environ.get("MANEUVER_CONFIG", "")
    if explicit:
        return Path(explicit)
    xdg = os.environ.get("XDG_CONFIG_HOME", "")
    base = Path(xdg) if xdg and Path(xdg).is_absolute() else Path.home() / ".config"
    return base / "maneuver" / "lab.toml"


def load_lab(allow: list | tuple = (), benches: str | Path | None = None, limits: str | Path | None = None,
             config: Path | None = None) -> Lab:
    """The lab from its config file (if there is one) and the command line's flags, which win.
    A config file that is wrong raises its located ConfigFileError."""
    path = config if config is not None else config_path()
    conf, sources = LabFile(), []
    if path.is_file():
        conf = tomlfile.load(path, LabFile, "lab config")
        sources.append(str(path))
    here = path.parent

    def near(p: str) -> str:
        return str((here / p).absolute())

    return Lab(allow=tuple(near(p) for p in conf.allow_paths) + tuple(str(Path(a).absolute()) for a in allow),
               benches=(str(Path(benches).absolute()),) if benches else tuple(near(p) for p in conf.benches),
               limits=str(Path(limits).absolute()) if limits else (near(conf.limits) if conf.limits else None),
               real_benches=tuple(conf.real_benches), sources=tuple(sources))


def load_limits(path: str | Path) -> Limits:
    return tomlfile.load(path, Limits, "limits")


def _lower(a: float | None, b: float | None) -> float | None:
    return b if a is None else a if b is None else min(a, b)


def _tighter(own: Limit, lab: Limit) -> Limit:
    levels = {k: _lower(getattr(own, k), getattr(lab, k)) for k in ("warn", "hold", "stop", "emergency")}
    # a lab threshold below a higher level of the bench's: the higher levels come down with it
    order = ("warn", "hold", "stop", "emergency")
    for i in range(len(order) - 1, 0, -1):
        for lower in order[:i]:
            if levels[lower] is not None and levels[order[i]] is not None and levels[lower] > levels[order[i]]:
                levels[lower] = levels[order[i]]
    return Limit(**levels)


def tighten(bench: Bench, limits: Limits) -> Bench:
    """The bench with the lab's limits applied: each the lower of the bench's and the lab's."""
    machine = bench.machine.model_copy(update={
        "speed_limit_kmh": _lower(bench.machine.speed_limit_kmh, limits.speed_limit_kmh),
        "force_limit_N": _lower(bench.machine.force_limit_N, limits.force_limit_N)})
    safety = bench.safety.model_copy(update={
        name: _tighter(getattr(bench.safety, name), getattr(limits.safety, name))
        for name in ("speed_kmh", "force_N", "accel_mps2", "roller_speed_difference_kmh")})
    return bench.model_copy(update={"machine": machine, "safety": safety})
