"""The LALR parser of mnv.lark, its indenter, and source spans of what it reads."""

from __future__ import annotations

import hashlib
import os
import sys
from functools import lru_cache
from importlib import resources
from pathlib import Path

import lark
from lark import Lark, Token
from lark.indenter import Indenter

from maneuver.errors import Span


class IndentError(Exception):
    def __init__(self, token: Token, message: str):
        self.token = token
        self.message = message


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


@lru_cache(maxsize=1)
def parser() -> Lark:
    grammar = resources.files("maneuver.dsl").joinpath("mnv.lark").read_text(encoding="utf-8")
    cache = _cache_file(grammar)
    # a new cache file is written under a name of its own and renamed: a second maneuver starting at
    # the same moment reads either no file or a whole one
    partial = f"{cache}.{os.getpid()}.tmp" if cache and not os.path.exists(cache) else None
    built = Lark(grammar, parser="lalr", postlex=_MnvIndenter(), propagate_positions=True,
                 maybe_placeholders=True, cache=partial or cache)
    if partial:
        try:
            os.replace(partial, cache)
        except OSError:
            pass
    return built


def _cache_file(grammar: str) -> str | bool:
    """Where lark keeps the built parser tables (building them takes a third of a second; loading them
    milliseconds): one file per grammar, lark and Python version, in which lark checks them again. The
    file is a pickle: it lives in the user's own cache folder (not /tmp, where another user could plant
    one), and is not used when that folder is writable by others."""
    try:
        root = Path(os.environ.get("XDG_CACHE_HOME") or Path.home() / ".cache") / "maneuver"
        root.mkdir(mode=0o700, parents=True, exist_ok=True)
        st = root.stat()
    except (OSError, RuntimeError):  # no home folder, or not ours to write: the tables are built each time
        return False
    getuid = getattr(os, "getuid", None)  # not on Windows, whose profile folders are the user's own
    if (getuid is not None and st.st_uid != getuid()) or st.st_mode & 0o022:
        return False
    key = f"{grammar}\0{lark.__version__}\0{sys.version_info[:2]}"
    return str(root / f"mnv-grammar-{hashlib.sha256(key.encode()).hexdigest()[:16]}.lark-cache")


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
