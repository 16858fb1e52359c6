"""Lark's parse errors as a user reads them: a SequenceSyntaxError at the file position, saying what
was expected in the language's words and, where a keyword or unit was misspelt, a did-you-mean.
"""

from __future__ import annotations

import difflib
import re
from functools import lru_cache

from lark import Lark, Token
from lark.exceptions import LarkError, UnexpectedCharacters, UnexpectedEOF, UnexpectedInput, UnexpectedToken

from maneuver import units
from maneuver.dsl.grammar import IndentError, keywords, parser, token_span
from maneuver.errors import SequenceSyntaxError, Span

# Human names for the grammar's terminals, used in "expected ..." messages.
_TERMINAL_NAMES = {
    "NUMBER": "a number",
    "DECEL": "'dyno' or 'brakes'",
    "ROADLOAD": "'physical' or 'coefficients'",
    "INT": "a whole number",
    "UNIT": "a unit",
    "NAME": "a name",
    "STRING": 'a "quoted string"',
    "CMP": "a comparison (<, <=, >, >=)",
    "_NL": "end of line",
    "_INDENT": "an indented block",
    "_DEDENT": "the end of the block",
    "$END": "end of file",
    "COLON": "':'",
    "LPAR": "'('",
    "RPAR": "')'",
    "EQUAL": "'='",
    "__ANON_0": "'+-'",
}
HEADER_KEYWORDS = {"sequence", "vehicle", "bench", "timestep", "record", "seed", "vary", "sample"}


def _keywords_of(expected: set[str], lark: Lark) -> list[str]:
    """The literal keywords among the expected terminals."""
    out = []
    for name in expected:
        term = next((t for t in lark.terminals if t.name == name), None)
        if term is not None and term.pattern.type == "str" and term.pattern.value.isalpha():
            out.append(term.pattern.value)
    return sorted(out)


def _describe(expected: set[str]) -> str:
    lark = parser()
    words = []
    for name in sorted(expected):
        term = next((t for t in lark.terminals if t.name == name), None)
        if term is not None and term.pattern.type == "str":
            words.append(f"'{term.pattern.value}'")
        else:
            words.append(_TERMINAL_NAMES.get(name, name))
    words = sorted(set(words))
    if len(words) > 24:  # every statement keyword fits; long lists of anything else are cut
        words = words[:24] + ["..."]
    return ", ".join(words)


def _expected(err: UnexpectedInput) -> set[str]:
    """The terminals the parser really accepts at the error (lark's own set is the lexer state's,
    which for LALR is often far wider, or misses the indenter's tokens)."""
    ip = getattr(err, "interactive_parser", None)
    if ip is not None:
        try:
            return set(ip.accepts())
        except LarkError:
            pass
    return set(getattr(err, "expected", None) or getattr(err, "allowed", None) or ())


def missing_unit(number: Token) -> tuple[Span, str, str]:
    return (token_span(number), f"missing unit after the number {number}",
            f"write the unit after the number, e.g. {number} km/h or {number} s")


def _unit_problem(err: UnexpectedInput, expected: set[str]) -> tuple | None:
    """A parse error right after a number whose unit is missing (or is a keyword, which the lexer
    read as a unit) is reported as what it is."""
    ip = getattr(err, "interactive_parser", None)
    stack = list(ip.parser_state.value_stack) if ip is not None else []
    last = stack[-1] if stack else None
    if isinstance(err, UnexpectedToken) and isinstance(last, Token) and last.type == "NUMBER" and "UNIT" in expected:
        return missing_unit(last)
    if (isinstance(last, Token) and last.type == "UNIT" and units.lookup(str(last)) is None and len(stack) >= 2
            and isinstance(stack[-2], Token) and stack[-2].type == "NUMBER"):
        if str(last) in keywords():
            return missing_unit(stack[-2])
        return token_span(last), f"unknown unit '{last}'", unit_hint(str(last))
    return None


def syntax_error(path: str, text: str, err: UnexpectedInput | IndentError) -> SequenceSyntaxError:
    """The one error a user sees for a parse that failed."""
    if isinstance(err, IndentError):
        tok = err.token
        line = tok.end_line or tok.line or 1
        found = _tab(text, line) or (Span(line, 1, 1), err.message,
                                     "indent each block consistently (4 spaces is usual)")
    else:
        expected = _expected(err)
        found = _unit_problem(err, expected) or _describe_error(text, err, expected)
    span, message, hint = found
    return SequenceSyntaxError(path, span, message, hint=hint, source=text)


def _tab(text: str, line: int) -> tuple[Span, str, str] | None:
    """An indentation error on a line indented with a tab is most often the tab itself."""
    lines = text.split("\n")
    if not 0 < line <= len(lines):
        return None
    row = lines[line - 1]
    indent = row[:len(row) - len(row.lstrip(" \t"))]
    if "\t" not in indent:
        return None
    col = indent.index("\t") + 1
    return (Span(line, col, 1), f"tab at column {col}: indent with spaces",
            "a tab counts as 8 spaces, which rarely matches the block's indentation (4 spaces is usual)")


def enclosing(lines: list[str], n: int) -> str | None:
    """The first word of the block opener that line n (1-based) stands in, or None at the top level."""
    row = lines[n - 1] if 0 < n <= len(lines) else ""
    own = len(row) - len(row.lstrip(" \t"))
    for k in range(n - 2, -1, -1):
        prev = lines[k].expandtabs(8)
        code = prev.strip()
        if not code or code.startswith("#"):
            continue
        if len(prev) - len(prev.lstrip(" ")) < len(row[:own].expandtabs(8)):
            return code.split()[0].rstrip(":")
    return None


def _misplaced_check(text: str, tok: Token) -> tuple[Span, str, str] | None:
    """A `check` line outside a step's statements: in a monitor block, or at the top level."""
    lines = text.split("\n")
    line = tok.line or 1
    row = lines[line - 1] if 0 < line <= len(lines) else ""
    if row.split()[:1] != ["check"] or enclosing(lines, line) in ("step", "repeat"):
        return None
    col = len(row) - len(row.lstrip(" \t")) + 1
    if enclosing(lines, line) == "monitor":
        hint = "a monitor block holds conditions, 'speed < 140 km/h else stop'; move the check under a step"
    else:
        hint = "indent the check under the step whose measurements it judges"
    return Span(line, col, 5), "checks belong to a step", hint


@lru_cache(maxsize=1)
def statement_start() -> frozenset[str]:
    """The terminals a statement can start with (its keywords, and NAME: a procedure's call)."""
    ip = parser().parse_interactive("step a:\n    wait 1 s\n")
    for tok in ip.iter_parse():
        if tok.type == "_INDENT":  # yielded before it is fed
            ip.feed_token(tok)
            break
    return frozenset(ip.accepts())


def _not_a_call(text: str, err: UnexpectedInput) -> Token | None:
    """A statement that starts with a name not followed by '(' is a misspelt keyword ('hodl 80 km/h'),
    not a call: the error is the name's."""
    ip = getattr(err, "interactive_parser", None)
    stack = list(ip.parser_state.value_stack) if ip is not None else []
    last = stack[-1] if stack else None
    if not (isinstance(last, Token) and last.type == "NAME" and "LPAR" in _expected(err)):
        return None
    lines = text.split("\n")
    row = lines[last.line - 1] if last.line and 0 < last.line <= len(lines) else ""
    return last if len(row) - len(row.lstrip(" \t")) + 1 == last.column else None


def _describe_error(text: str, err: UnexpectedInput, expected: set[str]) -> tuple[Span, str, str | None]:
    name = _not_a_call(text, err)
    if name is not None:
        return _bad_token(text, name, set(statement_start()) - {"NAME"})
    if isinstance(err, UnexpectedCharacters):
        return _bad_character(text, err, expected)
    if isinstance(err, UnexpectedEOF) or (isinstance(err, UnexpectedToken) and err.token.type == "$END"):
        # point just after the last thing written, not at trailing blank or comment lines
        lines = text.split("\n")  # as lark counts lines: only '\n' ends one
        n = len(lines)
        while n > 1 and lines[n - 1].strip()[:1] in ("", "#"):
            n -= 1
        return (Span(n, _end_of_code(lines[n - 1]), 1), "unexpected end of file",
                f"expected {_describe(expected)}" if expected else None)
    assert isinstance(err, UnexpectedToken)
    return _bad_token(text, err.token, expected)


def _bad_character(text: str, err: UnexpectedCharacters, expected: set[str]) -> tuple[Span, str, str | None]:
    ch = text[err.pos_in_stream] if 0 <= err.pos_in_stream < len(text) else "?"
    word = _word_at(text, err.pos_in_stream)
    span = Span(err.line, err.column, max(1, len(word)))
    if "UNIT" in expected:
        return span, f"expected a unit after the number, found '{word or ch}'", unit_hint(word)
    if ch == '"':
        return span, "this string has no closing '\"'", "a string ends on the line it starts"
    return span, f"unexpected character '{ch}'", f"expected {_describe(expected)}" if expected else None


def _bad_token(text: str, tok: Token, expected: set[str]) -> tuple[Span, str, str | None]:
    value = str(tok)
    span = token_span(tok)
    if tok.type == "_INDENT":
        line = tok.end_line or span.line
        return _tab(text, line) or (Span(line, 1, 1), "unexpected indentation",
                                    "only the statements of a step, a repeat or a monitor block are indented")
    misplaced = _misplaced_check(text, tok)
    if misplaced is not None:
        return misplaced
    if tok.type in ("_NL", "_DEDENT"):
        line = tok.line or 1
        lines = text.split("\n")
        col = _end_of_code(lines[line - 1]) if 0 < line <= len(lines) else 1
        return Span(line, col, 1), "unexpected end of line", f"expected {_describe(expected)}"
    if expected == {"_INDENT"}:
        return (span, "expected an indented block after the line that ends in ':'",
                "indent the statements of a step, a repeat or a monitor block (4 spaces is usual)")
    if value in HEADER_KEYWORDS and tok.type != "NAME":
        return span, f"'{value}' belongs to the header, before the first step or monitor", \
            "move this line to the top of the file"
    words = _keywords_of(expected, parser())
    if words and value.replace("_", "").isalnum():
        close = difflib.get_close_matches(value, words, n=1, cutoff=0.6)
        if close:
            return span, f"unknown keyword '{value}'", f"did you mean '{close[0]}'?"
        what = "statement" if {"hold", "coastdown", "check"} & set(words) else "word"
        return span, f"unknown {what} '{value}'", f"expected {_describe(expected)}"
    return span, f"unexpected '{value}'", f"expected {_describe(expected)}"


def _end_of_code(line: str) -> int:
    """The column just after the last thing written on a line, before any comment."""
    return len(re.sub(r'#[^"]*$', "", line).rstrip()) + 1


def _word_at(text: str, pos: int) -> str:
    end = pos
    while end < len(text) and not text[end].isspace():
        end += 1
    return text[pos:end]


def unit_hint(word: str) -> str:
    close = units.suggest(word) if word else None
    return f"did you mean '{close}'?" if close else "units are written after the number, e.g. 80 km/h"
