"""The grammar's tokens as the tools need them: the whole token stream of a text (comments and
indentation included, which the parse tree drops), the parser's state at a point of an unfinished
text, the grammar rule a name at that point would belong to, and the terminals' own patterns.

Everything here asks the LALR parser of dsl/mnv.lark; nothing restates the language.
"""

from __future__ import annotations

import re
from dataclasses import dataclass
from functools import lru_cache

from lark import Token, Tree
from lark.exceptions import LarkError, UnexpectedCharacters

from maneuver.dsl.grammar import IndentError, parser

#: no terminal matches it: the lexer stops there, after every token before it has been parsed
SENTINEL = "\x00"
#: the layout tokens: ends of lines (with the comments the grammar's _NL swallows) and indentation
LAYOUT = frozenset({"_NL", "_INDENT", "_DEDENT"})
_PROBE_DEPTH = 8
#: what the probe is followed by when the parser accepts it: whatever ends a statement soonest
_CLOSING = ("_NL", "RPAR", "RSQB", "COLON")
_WORD = re.compile(r"[A-Za-z_][A-Za-z0-9_]*")


def stream(text: str) -> list[Token]:
    """Every token of a text that parses, layout tokens included, as the parser read them (the
    contextual lexer's types: UNIT after a number, BENCH_NAME after `bench`, ...). A text that does
    not parse raises the parser's error: call dsl.parser.parse first for the user's message."""
    ip = parser().parse_interactive(text if text.endswith("\n") else text + "\n")
    out = list(ip.iter_parse())
    ip.feed_eof()
    return out


def lex(text: str) -> tuple[list[Token], bool]:
    """The tokens the parser accepted, up to the first error if there is one; and whether the whole
    text parsed."""
    ip = parser().parse_interactive(text if text.endswith("\n") else text + "\n")
    out: list[Token] = []
    try:
        for tok in ip.iter_parse():
            out.append(tok)  # the one the parser refuses, if it does, is still a token as lexed
        ip.feed_eof()
    except (LarkError, IndentError):
        return out, False
    return out, True


def state_at(prefix: str):
    """The interactive parser after every token of `prefix`, an unfinished text; None when the
    prefix does not parse. `.accepts()` of it: the terminals that may come next."""
    ip = parser().parse_interactive(prefix + SENTINEL)
    try:
        for _ in ip.iter_parse():
            pass
    except UnexpectedCharacters as e:
        return ip if e.pos_in_stream == len(prefix) else None
    except (LarkError, IndentError):
        return None
    return None


def meaning(ip, terminal: str) -> str | None:
    """The grammar rule a `terminal` read next would belong to ('sig', 'cycle_name', 'phase', ...):
    a probe token is fed to a copy of the parser, then whatever it accepts, until a rule takes the
    probe in."""
    probe = Token(terminal, "")
    ip = ip.copy()
    try:
        ip.feed_token(probe)
        for _ in range(_PROBE_DEPTH):
            for item in ip.parser_state.value_stack:
                rule = _rule_holding(item, probe)
                if rule is not None:
                    return rule
            nxt = ip.accepts() - {"$END"}
            if not nxt:
                return None
            ip.feed_token(Token(next((t for t in _CLOSING if t in nxt), min(nxt)), ""))
    except LarkError:
        return None
    return None


def _rule_holding(tree, probe: Token) -> str | None:
    if not isinstance(tree, Tree):
        return None
    for child in tree.children:
        if child is probe:
            return str(tree.data)
        rule = _rule_holding(child, probe)
        if rule is not None:
            return rule
    return None


@lru_cache(maxsize=None)
def literal(terminal: str) -> str | None:
    """The text of a terminal that is a literal ('hold', '(', '+-'); None for a pattern (NAME)."""
    term = _terminals().get(terminal)
    return term.pattern.value if term is not None and term.pattern.type == "str" else None


def word_literal(terminal: str) -> str | None:
    """The keyword a terminal is ('hold', 'band_time', 'f0'), or None (punctuation, patterns)."""
    text = literal(terminal)
    return text if text is not None and _WORD.fullmatch(text) else None


_ALTERNATIVES = re.compile(r"\(\?:([A-Za-z_][A-Za-z0-9_]*(?:\|[A-Za-z_][A-Za-z0-9_]*)*)\)")


@lru_cache(maxsize=None)
def words(terminal: str) -> tuple[str, ...]:
    """The keywords a terminal may be: its own ('hold'), or those of a terminal of alternatives
    (ROADLOAD: 'coefficients', 'physical'); () for punctuation and patterns such as NAME."""
    own = word_literal(terminal)
    if own is not None:
        return (own,)
    term = _terminals().get(terminal)
    found = _ALTERNATIVES.fullmatch(term.pattern.to_regexp()) if term is not None and term.pattern.type == "re" else None
    return tuple(found.group(1).split("|")) if found else ()


@lru_cache(maxsize=None)
def pattern(terminal: str) -> re.Pattern:
    """A terminal's regular expression, as the lexer matches it (STRING, NAME, UNIT, ...)."""
    return re.compile(_terminals()[terminal].pattern.to_regexp())


@lru_cache(maxsize=1)
def _terminals() -> dict:
    return {t.name: t for t in parser().terminals}


@dataclass(frozen=True)
class Located:
    """The tokens of the statement (logical line) at a position, and the one under the cursor."""

    statement: tuple[Token, ...]
    token: Token | None


def at(text: str, line: int, column: int) -> Located:
    """The token at a 1-based line and column, with its statement: lexed in the whole text when it
    parses that far, else in the block context of its line alone (the lines that open its blocks)."""
    tokens, whole = lex(text)
    if not whole and (not tokens or _end_line(tokens[-1]) <= line):
        tokens = _in_context(text, line)
    found = None
    for i, tok in enumerate(tokens):
        if tok.type not in LAYOUT and tok.line == line and tok.column <= column < tok.column + len(tok):
            found = i
            break
    if found is None:
        return Located((), None)
    start = found
    while start > 0 and tokens[start - 1].type not in LAYOUT:
        start -= 1
    end = found
    while end + 1 < len(tokens) and tokens[end + 1].type not in LAYOUT:
        end += 1
    return Located(tuple(tokens[start:end + 1]), tokens[found])


def _end_line(tok: Token) -> int:
    return tok.end_line or tok.line or 1


def _in_context(text: str, line: int) -> list[Token]:
    """The tokens of one line (1-based), lexed after the lines that open its blocks, with their
    real positions."""
    lines = text.split("\n")
    if not 1 <= line <= len(lines):
        return []
    openers = block_openers(lines, line - 1)
    sub = "\n".join([lines[i] for i in openers] + [lines[line - 1]])
    tokens, _ = lex(sub)
    own = len(openers) + 1
    return [Token(t.type, str(t), t.start_pos, line, t.column, line, t.end_column, t.end_pos)
            for t in tokens if t.line == own and t.type not in LAYOUT]


def indentation(line: str) -> int:
    """A line's indentation as the grammar's indenter counts it (a tab is 8 spaces)."""
    lead = line[:len(line) - len(line.lstrip(" \t"))]
    return lead.count(" ") + 8 * lead.count("\t")


def block_openers(lines: list[str], index: int, width: int | None = None) -> list[int]:
    """The indices of the lines that open the blocks line `index` (0-based) stands in, outermost
    first: each nearest line above it that is less indented, up to the top level. `width`: the
    line's indentation, when the line holds nothing but it yet."""
    if width is None:
        width = indentation(lines[index]) if lines[index].strip() else 0
    out = []
    for j in range(index - 1, -1, -1):
        if width == 0:
            break
        code = lines[j].strip()
        if not code or code.startswith("#"):
            continue
        w = indentation(lines[j])
        if w < width:
            out.append(j)
            width = w
    return out[::-1]
