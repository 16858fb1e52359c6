"""Hover: what the token under the cursor is, by the type the parser gave it (lang/tokens.at): a
keyword shows its statement's documentation, a signal its dimension, display unit and description,
a unit or a quantity its SI value, a shipped cycle or bench what it is, a string the file it names.
"""

from __future__ import annotations

from pathlib import Path

from lark import Token
from lsprotocol import types as lsp

from maneuver import units
from maneuver.lang import names
from maneuver.lang.docs import entry, markdown
from maneuver.lang.tokens import at, literal, words


def hover(text: str, line: int, character: int, path: Path) -> lsp.Hover | None:
    """The hover at a 0-based line and character (code points)."""
    found = at(text, line + 1, character + 1)
    tok = found.token
    if tok is None:
        return None
    content = _content(tok, list(found.statement), path)
    if content is None:
        return None
    rng = lsp.Range(lsp.Position(line, tok.column - 1), lsp.Position(line, tok.column - 1 + len(tok)))
    return lsp.Hover(lsp.MarkupContent(lsp.MarkupKind.Markdown, content), rng)


def _content(tok: Token, statement: list[Token], path: Path) -> str | None:
    if words(tok.type):
        return _statement_doc(statement)
    if tok.type == "UNIT" or tok.type == "NUMBER":
        return _quantity(tok, statement)
    if tok.type == "STRING":
        named = (path.parent / str(tok)[1:-1]).resolve()
        return f"`{named}`" + ("" if named.exists() else " (not found)")
    if tok.type in ("NAME", "BENCH_NAME"):
        name = names.lookup(_dotted(tok, statement))
        if name is not None:
            return f"**{name.label}** ({name.what}): {name.detail}" + (f"\n\n{name.doc}" if name.doc else "")
    return None


def _statement_doc(statement: list[Token]) -> str | None:
    leading = []
    for t in statement:
        if not words(t.type):
            break
        leading.append(str(t))
    found = entry(leading) if leading else None
    return markdown(*found) if found else None


def _quantity(tok: Token, statement: list[Token]) -> str | None:
    i = _index(tok, statement)
    j = i + 1 if tok.type == "NUMBER" else i - 1
    if not 0 <= j < len(statement):
        return None
    number, unit = (tok, statement[j]) if tok.type == "NUMBER" else (statement[j], tok)
    if number.type != "NUMBER" or unit.type != "UNIT":
        return None
    u = units.lookup(str(unit))
    if u is None:
        close = units.suggest(str(unit))
        return f"unknown unit `{unit}`" + (f": did you mean `{close}`?" if close else "")
    value = u.to_si(float(str(number)))
    return (f"**{number} {unit}**: a {u.dimension.replace('_', ' ')}, {value:.6g} in SI units "
            f"({units.fmt(value, u.dimension)})")


def _dotted(tok: Token, statement: list[Token]) -> str:
    """`roller_speed.front_left` from either of its names."""
    i = _index(tok, statement)
    if i + 2 < len(statement) and literal(statement[i + 1].type) == "." and statement[i + 2].type == "NAME":
        return f"{tok}.{statement[i + 2]}"
    if i >= 2 and literal(statement[i - 1].type) == "." and statement[i - 2].type == "NAME":
        return f"{statement[i - 2]}.{tok}"
    return str(tok)


def _index(tok: Token, statement: list[Token]) -> int:
    return next(i for i, t in enumerate(statement) if t is tok)
