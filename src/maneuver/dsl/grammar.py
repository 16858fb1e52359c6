"""The LALR parser of mnv.lark, its indenter, and source spans of what it reads."""

from __future__ import annotations

from functools import lru_cache
from importlib import resources

from lark import Lark, Token
from lark.indenter import Indenter

from maneuver.errors import Span
from maneuver.limits import MAX_NESTING


class IndentError(Exception):
    def __init__(self, token: Token, message: str, hint: str | None = None):
        self.token = token
        self.message = message
        self.hint = hint


class _MnvIndenter(Indenter):
    NL_type = "_NL"
    OPEN_PAREN_types: list[str] = ["LPAR"]
    CLOSE_PAREN_types: list[str] = ["RPAR"]
    INDENT_type = "_INDENT"
    DEDENT_type = "_DEDENT"
    tab_len = 8

    def handle_NL(self, token: Token):
        if self.paren_level > 0:
            return
        yield token
        indent_str = token.rsplit("\n", 1)[1]
        indent = indent_str.count(" ") + indent_str.count("\t") * self.tab_len
        if indent > self.indent_level[-1]:
            self.indent_level.append(indent)
            yield Token.new_borrow_pos(self.INDENT_type, indent_str, token)
        else:
            while indent < self.indent_level[-1]:
                self.indent_level.pop()
                yield Token.new_borrow_pos(self.DEDENT_type, indent_str, token)
            if indent != self.indent_level[-1]:
                raise IndentError(token, "this line's indentation matches no enclosing block")

    def _process(self, stream):
        # the nesting is bounded on the token stream, before the parser and the transformer (whose
        # recursion it would otherwise exhaust) see it
        for token in super()._process(stream):
            if len(self.indent_level) > MAX_NESTING + 1 or self.paren_level > MAX_NESTING:
                what = "blocks" if self.paren_level <= MAX_NESTING else "parentheses"
                raise IndentError(token, f"{what} nested more than {MAX_NESTING} deep (limit MAX_NESTING)",
                                  "a sequence nests at most 32 blocks (or parentheses) inside each other")
            yield token


@lru_cache(maxsize=1)
def parser() -> Lark:
    grammar = resources.files("maneuver.dsl").joinpath("mnv.lark").read_text(encoding="utf-8")
    return Lark(grammar, parser="lalr", postlex=_MnvIndenter(), propagate_positions=True,
                maybe_placeholders=True, cache=False)


@lru_cache(maxsize=1)
def keywords() -> frozenset[str]:
    """Every keyword of the language ('hold', 'for', 'timeout', ...)."""
    return frozenset(t.pattern.value for t in parser().terminals
                     if t.pattern.type == "str" and t.pattern.value.isalpha())


def token_span(tok: Token) -> Span:
    line = tok.line or 1
    col = tok.column or 1
    return Span(line, col, max(1, len(str(tok).split("\n")[0])))


def meta_span(meta) -> Span:
    """The span of a grammar rule's match (its first line)."""
    if getattr(meta, "empty", True):
        return Span(1, 1, 1)
    length = (meta.end_column - meta.column) if meta.end_line == meta.line else 1
    return Span(meta.line, meta.column, max(1, length))
