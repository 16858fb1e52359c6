"""What a sequence shares with others: parameters (`param`), procedures and their calls, `use` lines.

The checker replaces them before its rules run (plan/library.py, plan/parameters.py): a Plan's
sequence holds none of them. maneuver.model.sequence re-exports every class.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import TYPE_CHECKING

from maneuver.errors import Span

if TYPE_CHECKING:
    from maneuver.model.sequence import Quantity


@dataclass(frozen=True, slots=True)
class ParamRef:
    """A parameter's name where a quantity (kind 'quantity') or a count (kind 'count') stands; the
    checker puts the parameter's value in its place (plan/parameters.py)."""

    name: str
    span: Span
    kind: str = "quantity"


@dataclass(frozen=True, slots=True)
class Param:
    """`param NAME = DEFAULT`: a quantity (or a plain number, dimension 'count') a run may set."""

    name: str
    default: Quantity
    span: Span  # the name


@dataclass(frozen=True, slots=True)
class Argument:
    """`NAME = VALUE` in a call."""

    name: str
    value: Quantity
    span: Span  # the name


@dataclass(frozen=True, slots=True)
class Call:
    """`warm_up(speed = 100 km/h)`: a procedure's statements in place of the call (plan/library.py)."""

    name: str
    arguments: tuple[Argument, ...]
    span: Span
    name_span: Span
    timeout: None = None


@dataclass(frozen=True, slots=True)
class Formal:
    """A procedure's parameter, with its default (None: the call must give it)."""

    name: str
    default: Quantity | None
    span: Span


@dataclass(frozen=True, slots=True)
class Procedure:
    """`procedure NAME(ARG = DEFAULT, ...):` and its statements; its checks join the calling step's."""

    name: str
    formals: tuple[Formal, ...]
    body: tuple
    checks: tuple
    span: Span
    name_span: Span


@dataclass(frozen=True, slots=True)
class Use:
    """`use "PATH"`: the procedures of another .mnv file, relative to this one."""

    path: str
    span: Span
