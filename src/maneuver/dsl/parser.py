"""Text -> model. Parses .mnv text with the LALR grammar in mnv.lark (dsl/grammar.py) and builds the
frozen model (dsl/transformer.py).

Parsing never starts anything and never reads a vehicle or bench; the checker does that.
Every lark error is turned into a SequenceSyntaxError with the file position and, where a keyword
or unit was misspelt, a did-you-mean (dsl/syntax.py).
"""

from __future__ import annotations

from pathlib import Path

from lark.exceptions import LarkError, UnexpectedInput, VisitError

from maneuver.dsl.grammar import IndentError, parser
from maneuver.dsl.syntax import syntax_error
from maneuver.dsl.transformer import SemanticError, ToModel
from maneuver.errors import SequenceSemanticError, SequenceSyntaxError, Span
from maneuver.limits import MAX_ARRAY_ITEMS, MAX_SEQUENCE_BYTES, MAX_STEPS, Unreadable, oversize, read_text
from maneuver.model import sequence as m

_HEADER_WORDS = {"name": "sequence", "control": "control", "calibration": "calibration", "record_rate": "record at",
                 "physics_step": "physics step", "road_load": "road load"}


def parse(text: str, path: str | Path = "<string>") -> m.Sequence:
    """Parse .mnv text into a Sequence. Raises SequenceSyntaxError / SequenceSemanticError: the
    first error; dsl/recover.py goes on to find them all."""
    path = str(path)
    text = text.removeprefix("\ufeff")  # a byte-order mark (some editors write one) is not part of the sequence
    too_big = oversize(text, MAX_SEQUENCE_BYTES)
    if too_big is not None:  # refused before anything reads it (and the line is not echoed)
        line, col, length, message = too_big
        raise SequenceSyntaxError(path, Span(line, col, length), message, source="")
    src = text if text.endswith("\n") else text + "\n"
    try:
        tree = parser().parse(src)
    except (IndentError, UnexpectedInput) as e:
        raise syntax_error(path, text, e) from None
    except LarkError as e:  # any other parser failure still gets a position
        raise SequenceSyntaxError(path, Span(1, 1, 1), f"cannot parse: {e}", source=text) from e
    try:
        items = ToModel().transform(tree).children
    except VisitError as e:
        inner = e.orig_exc
        if isinstance(inner, SemanticError):
            raise SequenceSemanticError(path, inner.span, inner.message, inner.hint, source=text) from None
        raise
    return _sequence(path, text, items)


def _sequence(path: str, text: str, items: list) -> m.Sequence:
    """The sequence from the transformed top-level items: header lines, steps and monitor blocks."""
    fields: dict[str, object] = {}
    blocks: dict[str, list] = {"step": [], "monitors": [], "vary": [], "param": [], "use": [], "procedure": []}
    for item in items:
        if isinstance(item, (m.Step, m.Procedure)):
            blocks["step" if isinstance(item, m.Step) else "procedure"].append(item)
            continue
        key, value = item
        if key == "monitors":
            blocks["monitors"].extend(value)
        elif key in ("vary", "param", "use"):
            blocks[key].append(value)
        elif key in fields:
            raise SequenceSemanticError(path, value.span, f"'{_HEADER_WORDS.get(key, key)}' is given twice",
                                        hint="a sequence's header names each setting once", source=text)
        else:
            fields[key] = value
    _within_limits(path, text, blocks)
    seed = fields.get("seed")
    return m.Sequence(
        path=path,
        name=fields["name"].value if "name" in fields else None,
        vehicle=fields.get("vehicle"),
        bench=fields.get("bench"),
        timestep=fields.get("timestep"),
        physics_step=fields.get("physics_step"),
        road_load=fields.get("road_load"),
        control=fields.get("control"),
        calibration=fields.get("calibration"),
        record_rate=fields.get("record_rate"),
        seed=seed.value if seed else None,
        steps=tuple(blocks["step"]),
        monitors=tuple(blocks["monitors"]),
        source=text,
        variations=tuple(blocks["vary"]),
        params=tuple(blocks["param"]),
        uses=tuple(blocks["use"]),
        procedures=tuple(blocks["procedure"]),
    )


def _within_limits(path: str, text: str, blocks: dict[str, list]) -> None:
    """Not more steps than MAX_STEPS, nor more values in a `vary` list than MAX_ARRAY_ITEMS."""
    if len(blocks["step"]) > MAX_STEPS:
        raise SequenceSemanticError(path, blocks["step"][MAX_STEPS].span,
                                    f"{len(blocks['step'])} steps: a sequence has at most {MAX_STEPS} "
                                    "(limit MAX_STEPS)", hint="split it into several sequences", source=text)
    for v in blocks["vary"]:
        if isinstance(v, m.Vary) and len(v.values) > MAX_ARRAY_ITEMS:
            raise SequenceSemanticError(path, v.span, f"{len(v.values)} values: a 'vary' list has at most "
                                        f"{MAX_ARRAY_ITEMS} (limit MAX_ARRAY_ITEMS)", source=text)


def read_source(path: str | Path) -> str:
    """A sequence file's text, or a located SequenceSyntaxError."""
    try:
        return read_text(path, MAX_SEQUENCE_BYTES)
    except FileNotFoundError:
        raise SequenceSyntaxError(str(path), Span(1, 1, 1), "no such file", source="") from None
    except Unreadable as e:
        raise SequenceSyntaxError(str(path), Span(e.line, e.column, 1), f"cannot read the file: {e}", source="") from None
    except OSError as e:
        raise SequenceSyntaxError(str(path), Span(1, 1, 1), f"cannot read the file: {e.strerror or e}",
                                  source="") from None


def parse_file(path: str | Path) -> m.Sequence:
    return parse(read_source(path), path)
