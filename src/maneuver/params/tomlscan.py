"""How deep a TOML text nests its arrays and inline tables, found before tomllib reads it: tomllib
reads a nested value by recursion, and a 1000-deep array would end it in a RecursionError.

One pass over the characters that matter (brackets, braces, quotes, comments, line ends); strings
and comments are skipped as TOML writes them. It only has to find deep nesting, not to validate.
"""

from __future__ import annotations

import re

_MARKS = re.compile(r"""[\[\]{}"'#\n]""")


def too_deep(text: str, limit: int) -> tuple[int, int] | None:
    """(line, column) of the first bracket or brace nested deeper than `limit`, or None."""
    if text.count("[") + text.count("{") <= limit:
        return None  # cannot nest that deep
    depth, line, line_start, pos, n = 0, 1, 0, 0, len(text)
    while pos < n:
        m = _MARKS.search(text, pos)
        if m is None:
            return None
        ch, pos = m.group(), m.start()
        if ch == "\n":
            line, line_start = line + 1, pos + 1
        elif ch in "[{":
            depth += 1
            if depth > limit:
                return line, pos - line_start + 1
        elif ch in "]}":
            depth = max(0, depth - 1)
        elif ch == "#":
            end = text.find("\n", pos)
            pos = n if end < 0 else end
            continue
        elif ch in "\"'":
            end = _string_end(text, pos, ch)
            skipped = text.count("\n", pos, end)
            if skipped:
                line, line_start = line + skipped, text.rfind("\n", pos, end) + 1
            pos = end
            continue
        pos += 1
    return None


def _string_end(text: str, pos: int, quote: str) -> int:
    """Just past the string that starts at `pos` (basic or literal, one line or three quotes)."""
    if text.startswith(quote * 3, pos):
        end = text.find(quote * 3, pos + 3) if quote == "'" else _basic_end(text, pos + 3, '"""')
        return len(text) if end < 0 else end + 3
    end = text.find(quote, pos + 1) if quote == "'" else _basic_end(text, pos + 1, '"')
    stop = text.find("\n", pos + 1)
    if stop >= 0 and (end < 0 or end > stop):  # an unclosed one-line string ends at its line
        return stop
    return len(text) if end < 0 else end + 1


def _basic_end(text: str, pos: int, closing: str) -> int:
    """Where `closing` ends a basic string from `pos`, skipping backslash escapes; -1 if never."""
    while True:
        end = text.find(closing, pos)
        if end < 0:
            return -1
        backslashes = 0
        while end - 1 - backslashes >= pos and text[end - 1 - backslashes] == "\\":
            backslashes += 1
        if backslashes % 2 == 0:
            return end
        pos = end + 1
