"""regress.toml: which sequences run against which vehicles, their parameter sets, and the baseline
tolerances (docs/regression.md). Paths and globs are relative to the matrix file's folder.

    name = "nightly"

    [[runs]]
    sequences = ["sequences/*.mnv"]
    vehicles = ["vehicles/*.toml"]

    [[runs]]
    sequences = ["sequences/coastdown.mnv"]
    vehicles = ["vehicles/sedan_1600.toml"]
    vary = { cd = [0.28, 0.30, 0.32] }
    sample = { n = 50, seed = 7, test_mass_kg = "normal(1600, 15)" }

    [tolerances]
    default = { rel_pct = 0.01, abs = 1e-6 }
    "*/fit/f0_N" = { abs = 0.5 }
"""

from __future__ import annotations

import re
from fnmatch import fnmatchcase
from pathlib import Path
from typing import Literal

from pydantic import ConfigDict, Field

from maneuver.errors import ConfigFileError, Span, read_user_file
from maneuver.model import sequence as m
from maneuver.plan import variation
from maneuver.params import tomlfile
from maneuver.params.strict import Strict


class _Strict(Strict):
    model_config = ConfigDict(frozen=False)  # (a matrix's runs are filled in as it is read)


class Tolerance(_Strict):
    abs: float = Field(default=0.0, ge=0.0, description="absolute, in the figure's unit")
    rel_pct: float = Field(default=0.0, ge=0.0, description="relative to the baseline's value, in %")

    def allows(self, old: float, new: float) -> bool:
        return abs(new - old) <= self.abs + abs(old) * self.rel_pct / 100.0

    def text(self) -> str:
        parts = ([f"+-{self.abs:g}"] if self.abs else []) + ([f"{self.rel_pct:g} %"] if self.rel_pct else [])
        return " + ".join(parts) or "exact"


# a batch without a matrix: every figure within 0.01 % (a software change that only rounds
# differently passes; a physical change does not)
DEFAULT_TOLERANCE = Tolerance(abs=1e-6, rel_pct=0.01)


class RunGroup(_Strict):
    sequences: list[str] = Field(min_length=1)
    vehicles: list[str] = Field(default_factory=list, description="default: each sequence's own vehicle")
    bench: str | None = None
    seed: int | None = None
    noise: bool = True
    vary: dict[str, list[float]] = Field(default_factory=dict)
    sample: dict[str, str | int] = Field(default_factory=dict)
    exclude: dict[str, str] = Field(default_factory=dict, description="run id (or pattern) -> why it does not apply")
    answers: dict[str, Literal["yes", "no"]] = Field(
        default_factory=dict, description="a prompt's or confirm's text -> the answer (a batch has no operator)")

    def excluded(self, run_id: str) -> str | None:
        return next((why for pattern, why in self.exclude.items() if fnmatchcase(run_id, pattern)), None)


class ClusterTls(_Strict):
    """The certificates for a tls:// Dask scheduler (relative to the matrix's folder); the command
    line's --tls-ca, --tls-cert and --tls-key win."""

    tls_ca: str | None = None
    tls_cert: str | None = None
    tls_key: str | None = None


class Matrix(_Strict):
    name: str = "batch"
    workers: int | None = Field(default=None, ge=1, le=256)
    runs: list[RunGroup] = Field(min_length=1)
    tolerances: dict[str, Tolerance] = Field(default_factory=dict)
    db: str | None = Field(default=None, description="results database: a SQLite file (relative) or a URL")
    cluster: ClusterTls | None = Field(default=None, description="[cluster]: TLS certificates for --cluster tls://")



def tolerance_for(tolerances: dict[str, Tolerance], figure: str) -> Tolerance:
    """The first pattern (fnmatch, in the file's order) that names the figure, else `default`."""
    for pattern, tol in tolerances.items():
        if pattern != "default" and fnmatchcase(figure, pattern):
            return tol
    return tolerances.get("default", DEFAULT_TOLERANCE)


# each digit belongs to one group only: `\d+\.?\d*` split a run of digits in every way, and a
# failing match backtracked quadratically through them (1.5 s for 9,000 digits)
_NUMBER = r"([-+]?(?:\d+(?:\.\d*)?|\.\d+)(?:[eE][-+]?\d+)?)"
_DIST = re.compile(rf"^\s*(normal|uniform)\s*\(\s*{_NUMBER}\s*,\s*{_NUMBER}\s*\)\s*$")


def load_matrix(path: str | Path) -> tuple[Matrix, str]:
    text = read_user_file(path, "matrix")
    return tomlfile.loads(text, str(path), Matrix, "matrix"), text


def _locate_in_group(text: str, index: int, table: str, key: str | None = None) -> Span:
    """Where `key` of the `index`-th [[runs]] group's `table` (vary or sample) is written; without a
    key, the group's own key `table` (sequences, vehicles, bench)."""
    lines = text.split("\n")
    starts = [i for i, line in enumerate(lines) if line.strip().startswith("[[runs]]")]
    if index >= len(starts):
        return Span(1, 1, 1)
    end = next((i for i, line in enumerate(lines) if i > starts[index] and line.strip().startswith("[")), len(lines))
    keys = ("runs", table) if key is None else ("runs", table, key)
    span = tomlfile.locate("\n".join(lines[starts[index]:end]), keys)
    return Span(span.line + starts[index], span.column, span.length)


def pattern_span(text: str, index: int, key: str, pattern: str) -> Span:
    """Where a pattern (or a part of one) of the `index`-th group's `key` (sequences, vehicles) is
    written, on or after the key's value; else the value."""
    at = _locate_in_group(text, index, key)
    lines = text.split("\n")
    for i in range(at.line - 1, min(len(lines), at.line + 50)) if pattern else ():
        col = lines[i].find(pattern, at.column - 1 if i == at.line - 1 else 0)
        if col >= 0:
            return Span(i + 1, col + 1, len(pattern))
    return at


def locate_key(text: str, index: int, key: str) -> Span:
    """Where the `index`-th [[runs]] group writes `key` (sequences, vehicles, bench)."""
    return _locate_in_group(text, index, key)


def group_variations(group: RunGroup, index: int, path: str, text: str) -> tuple[m.Vary | m.Sample, ...]:
    """A run group's `vary` and `sample` tables as the statements a sequence would write; their
    parameters are resolved here, so that a wrong name is an error of the matrix, at its line."""
    def err(key: str, message: str, hint: str | None = None, table: str = "sample") -> ConfigFileError:
        return ConfigFileError(path, _locate_in_group(text, index, table, key), message, hint, source=text)

    out: list[m.Vary | m.Sample] = []
    for key, values in group.vary.items():
        if not values:
            raise err(key, f"runs[{index}].vary.{key}: give at least one value", table="vary")
        out.append(m.Vary(key, tuple(values), _locate_in_group(text, index, "vary", key)))
    sample = dict(group.sample)
    if sample:
        n, seed = sample.pop("n", None), sample.pop("seed", 0)
        if not isinstance(n, int) or n < 1:
            raise err("sample", f"runs[{index}].sample needs n, the number of draws (1 or more)")
        if not isinstance(seed, int) or seed < 0:
            raise err("seed", f"runs[{index}].sample.seed is a whole number, 0 or more")
        if not sample:
            raise err("sample", f"runs[{index}].sample names no parameter",
                      'e.g. sample = { n = 100, seed = 7, test_mass_kg = "normal(1600, 15)" }')
        for i, (key, dist) in enumerate(sample.items()):
            mt = _DIST.match(str(dist))
            if mt is None:
                raise err(key, f"runs[{index}].sample.{key} = {dist!r}: not a distribution",
                          'write "normal(mean, sd)" or "uniform(low, high)"')
            a, b = float(mt.group(2)), float(mt.group(3))
            if (mt.group(1) == "normal" and b <= 0.0) or (mt.group(1) == "uniform" and b <= a):
                raise err(key, f"runs[{index}].sample.{key} = {dist!r}: the spread must be above zero")
            # each parameter draws from its own stream: the i-th of the table from seed + 1000 i
            out.append(m.Sample(key, mt.group(1), a, b, n, seed + 1000 * i, _locate_in_group(text, index, "sample", key)))
    try:
        # names resolve (a sequence's own parameter is checked with the sequence), none twice, the samples' n agree
        variation.expand(tuple(out), params=None)
    except variation.VariationError as e:
        raise ConfigFileError(path, e.span, e.message, e.hint, source=text) from None
    return tuple(out)
