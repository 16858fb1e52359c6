"""HTML pieces shared by report.html and the batch index (regress/outputs.py): escaping, numbers,
verdicts, tables, the base style."""

from __future__ import annotations

import html

_CSS = """body{font-family:system-ui,sans-serif;margin:2em;max-width:1150px;color:#222}
table{border-collapse:collapse;margin:.6em 0 1.2em}td,th{border:1px solid #ccc;padding:.25em .6em;font-size:.9em}
th{background:#f3f3f3}.passed{color:#17702a;font-weight:600}.failed,.aborted,.missing{color:#b00020;font-weight:600}
.skipped,.not{color:#777}img{max-width:100%;border:1px solid #ddd;margin:.4em 0}h2{border-bottom:1px solid #ddd}"""


def _e(x) -> str:
    return html.escape("" if x is None else str(x))


def _num(x, fmt: str = ".4g") -> str:
    return "-" if x is None else format(x, fmt)


def _verdict(v: str) -> str:
    return f'<span class="{_e(v.split()[0])}">{_e(v)}</span>'


def _table(head: list[str], rows: list[list[str]], cls: str = "") -> str:
    """A table; `head` is escaped here, the cells are HTML already."""
    attr = f' class="{cls}"' if cls else ""
    out = [f"<table{attr}><tr>" + "".join(f"<th>{_e(h)}</th>" for h in head) + "</tr>"]
    out += ["<tr>" + "".join(f"<td>{c}</td>" for c in r) + "</tr>" for r in rows]
    return "".join(out) + "</table>"


def pct(x, fmt: str = "+.2f") -> str:
    return "-" if x is None else f"{format(x, fmt)} %"


def details(summary: str, body: str, open_: bool = False) -> str:
    """A collapsible block; `summary` is HTML."""
    return f"<details{' open' if open_ else ''}><summary>{summary}</summary>{body}</details>"
