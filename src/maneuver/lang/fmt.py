"""`maneuver fmt`: one canonical layout for a .mnv file (docs/language.md, "Formatting").

The layout is made from the parser's own token stream (lang/tokens.py), so whatever the grammar
reads, the formatter writes: 4 spaces per block, one space between words and around operators,
none inside parentheses and brackets, before a comma or a colon, or around the dot of
`roller_speed.front_left`; a number and its unit as `80 km/h`, a unit's alias in its first spelling
(`kph` -> `km/h`); comments kept where they stand (the grammar's end-of-line token carries them);
blank lines at most one at a time, and one before every block at the top level. Lines, words and
their order are never changed, and `\\` continuations stay where they are.

The formatter proves every result before it returns it: the text it writes must parse to the same
model (spans and the quantities' spelling aside) and keep every comment, or nothing is written.
"""

from __future__ import annotations

from collections import defaultdict
from dataclasses import dataclass, fields, is_dataclass
from functools import lru_cache

from lark import Token

from maneuver import units
from maneuver.dsl.grammar import parser
from maneuver.dsl.parser import parse
from maneuver.errors import ManeuverError, SourceError, SourceErrors, Span
from maneuver.lang.tokens import indentation, literal, stream
from maneuver.model import sequence as m

INDENT = "    "
_NO_SPACE_BEFORE = frozenset({")", "]", ",", ":", "."})
_NO_SPACE_AFTER = frozenset({"(", "[", "."})
#: what a model's equality must not look at: where things stand, and how a quantity was spelt
_NOT_MEANING = {m.Sequence: frozenset({"source", "path"}), m.Quantity: frozenset({"text"})}


class FormatRefused(ManeuverError):
    """The formatter's result failed its own proof: the file is left as it is."""


def format_text(text: str, path: str = "<string>") -> str:
    """The canonical layout of a sequence's text. Raises the parser's errors for a text that does
    not parse, and FormatRefused if the layout would change what the file means or lose a comment.
    A byte-order mark at the start is read past (not part of the sequence)."""
    text = text.removeprefix("\ufeff")
    before = parse(text, path)  # the user's errors, exactly as `maneuver check` reports them
    out = _render(_Writer().run(stream(text)))
    _prove(text, out, before, path)
    return out


# ---- spacing ------------------------------------------------------------------------------------
@lru_cache(maxsize=1)
def _calls() -> frozenset[str]:
    """The terminals a '(' directly follows in some rule of the grammar, as in `abs(force)` and
    `normal(62, 6)`: no space between them. After anything else ('not', 'and') a '(' is spaced."""
    rules = parser().rules
    last: dict[str, set[str]] = defaultdict(set)  # nonterminal -> the terminals that can end it
    changed = True
    while changed:
        changed = False
        for r in rules:
            if r.expansion:
                sym = r.expansion[-1]
                new = {sym.name} if sym.is_term else last[sym.name]
                if not new <= last[r.origin.name]:
                    last[r.origin.name] |= new
                    changed = True
    out: set[str] = set()
    for r in rules:
        for a, b in zip(r.expansion, r.expansion[1:]):
            if b.is_term and literal(b.name) == "(":
                out |= {a.name} if a.is_term else last[a.name]
    return frozenset(out)


def _space(a: Token, b: Token) -> str:
    if literal(b.type) in _NO_SPACE_BEFORE or literal(a.type) in _NO_SPACE_AFTER:
        return ""
    if literal(b.type) == "(" and a.type in _calls():
        return ""
    return " "


@lru_cache(maxsize=1)
def _unit_spelling() -> dict[str, str]:
    """Each unit's canonical spelling: the first unit of units.UNITS with the same meaning."""
    first: dict[tuple, str] = {}
    out = {}
    for name, u in units.UNITS.items():
        out[name] = first.setdefault((u.dimension, u.factor, u.offset), name)
    return out


def _text(tok: Token) -> str:
    return _unit_spelling().get(str(tok), str(tok)) if tok.type == "UNIT" else str(tok)


# ---- lines --------------------------------------------------------------------------------------
@dataclass
class _Line:
    kind: str  # "code" | "comment" | "blank"
    depth: int
    text: str = ""
    opens: bool = False  # a code line whose next line is indented under it


@dataclass
class _Pending:
    """The comment and blank lines of an end-of-line token, placed once the next line's depth is
    known (the indenter's tokens come after it)."""

    rows: list[str]
    depth: int
    widths: list[int]


class _Writer:
    """Turns the token stream into lines: code lines at their depth, comment lines at the depth of
    the block they were written in, blank lines."""

    def __init__(self) -> None:
        self.lines: list[_Line] = []
        self.depth = 0
        self.widths = [0]  # the source's indentation of each open block
        self.code: list[Token] = []
        self.pending: _Pending | None = None

    def run(self, tokens: list[Token]) -> list[_Line]:
        for tok in tokens:
            if tok.type == "_NL":
                self.newline(str(tok))
            elif tok.type == "_INDENT":
                self.depth += 1
                self.widths.append(indentation(str(tok)))
                if self.pending is not None:
                    self.pending.widths.append(self.widths[-1])
                for line in reversed(self.lines):
                    if line.kind == "code":
                        line.opens = True
                        break
            elif tok.type == "_DEDENT":
                self.depth -= 1
                self.widths.pop()
            else:
                self.place_pending()
                self.code.append(tok)
        self.place_pending()
        return self.lines

    def newline(self, value: str) -> None:
        rows = value.replace("\r", "").split("\n")
        first = rows[0].strip()
        if self.code:
            self.lines.append(_Line("code", self.depth, self.statement() + (f"  {first}" if first else "")))
            self.code = []
        elif first:  # a comment on the file's first line
            self.lines.append(_Line("comment", 0, first))
        self.pending = _Pending(rows[1:-1], self.depth, list(self.widths))

    def statement(self) -> str:
        out = [_text(self.code[0])]
        for a, b in zip(self.code, self.code[1:]):
            if (b.line or 0) > (a.end_line or a.line or 0):  # a `\` continuation: kept, re-indented
                out.append(" \\\n" + _text(b))
            else:
                out.append(_space(a, b) + _text(b))
        return "".join(out)

    def place_pending(self) -> None:
        p, self.pending = self.pending, None
        if p is None:
            return
        lo, hi = min(p.depth, self.depth), max(p.depth, self.depth)
        for row in p.rows:
            if not row.strip():
                self.lines.append(_Line("blank", 0))
                continue
            width = indentation(row)
            depth = min(range(lo, hi + 1), key=lambda d: (abs(p.widths[d] - width), -d))
            self.lines.append(_Line("comment", depth, row.strip()))


def _render(lines: list[_Line]) -> str:
    out: list[_Line] = []
    for line in lines:
        if line.kind == "blank" and (not out or out[-1].kind == "blank"):
            continue
        if line.kind == "code" and line.depth == 0 and line.opens:
            j = len(out)  # a block at the top level: one blank line before it and its comments
            while j > 0 and out[j - 1].kind == "comment" and out[j - 1].depth == 0:
                j -= 1
            if j > 0 and out[j - 1].kind != "blank":
                out.insert(j, _Line("blank", 0))
        out.append(line)
    while out and out[-1].kind == "blank":
        out.pop()
    text = []
    for line in out:
        first, *rest = line.text.split("\n")
        text.append(INDENT * line.depth + first if line.kind != "blank" else "")
        text.extend(INDENT * (line.depth + 1) + r for r in rest)
    return "\n".join(text) + "\n"


# ---- the proof ----------------------------------------------------------------------------------
def _prove(text: str, out: str, before: m.Sequence, path: str) -> None:
    try:
        after = parse(out, path)
    except (SourceError, SourceErrors) as e:
        raise FormatRefused(f"{path}: the formatted text would not parse; the file is left as it is "
                            f"(this is a bug in maneuver): {e}") from e
    if meaning(after) != meaning(before):
        raise FormatRefused(f"{path}: the formatted text would mean something else; the file is left as it is "
                            "(this is a bug in maneuver)")
    kept = [body for _, body in comments(out)]
    for line, body in comments(text):
        if kept and kept[0] == body:
            kept.pop(0)
            continue
        raise FormatRefused(f"{path}:{line}: the comment '{body}' would be lost (a comment inside parentheses "
                            "cannot be kept); the file is left as it is")


def meaning(node):
    """A model as a comparable value: every field but spans, the file's text and path, and the
    spelling of quantities (their SI value and dimension stay)."""
    if isinstance(node, Span):
        return None
    if is_dataclass(node) and not isinstance(node, type):
        skip = _NOT_MEANING.get(type(node), frozenset())
        return (type(node).__name__,) + tuple(meaning(getattr(node, f.name)) for f in fields(node)
                                              if f.name not in skip)
    if isinstance(node, (tuple, list)):
        return tuple(meaning(x) for x in node)
    if isinstance(node, dict):
        return tuple(sorted((k, meaning(v)) for k, v in node.items()))
    return node


def comments(text: str) -> list[tuple[int, str]]:
    """Every comment of a text, in order, as (line, text): a '#' outside a string, to the end of
    its line (strings hold no escapes and end on their line)."""
    out = []
    for n, line in enumerate(text.split("\n"), start=1):
        quoted = False
        for i, ch in enumerate(line):
            if ch == '"':
                quoted = not quoted
            elif ch == "#" and not quoted:
                out.append((n, line[i:].rstrip()))
                break
    return out
