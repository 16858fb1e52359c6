"""Completion: what the grammar accepts at the cursor, as the parser itself says (lark's
interactive parser, `accepts()`), after the text before it.

- a keyword the parser accepts there (a statement at the start of a line, `for` after `hold 80
  km/h`, `physical` after `road load`), with the statement's documentation (lang/docs.py);
- a UNIT after a number: the units of units.py;
- a BENCH_NAME after `bench`: the shipped benches;
- a NAME: what it would mean in the grammar (lang/tokens.meaning): a signal, metric or figure in a
  condition or check, a shipped cycle after `drive cycle`, one of its phases after `phase`, a road
  surface, a rolling-resistance model, reference conditions, a step of this file, a procedure (here
  or in a used file) where a call stands, a parameter where a quantity stands.

When the text before the cursor does not parse (an error further up), the cursor's line is read
after the lines that open its blocks only.
"""

from __future__ import annotations

import re
from pathlib import Path

from lark import Tree
from lsprotocol import types as lsp

from maneuver.lang import names
from maneuver.lang.define import Reader, defined
from maneuver.lang.docs import entry, markdown
from maneuver.lang.tokens import block_openers, indentation, meaning, pattern, state_at, words

_WORD_CHARS = frozenset("ABCDEFGHIJKLMNOPQRSTUVWXYZabcdefghijklmnopqrstuvwxyz0123456789_./^%")
_WORD_FIRST = frozenset("ABCDEFGHIJKLMNOPQRSTUVWXYZabcdefghijklmnopqrstuvwxyz_%")


def word_start(head: str) -> int | None:
    """Where the word being typed at the end of `head` starts (a letter, _ or %, then letters,
    digits and _./^%), or None; one pass from the end (a regex searched from every position would be
    quadratic on a long line)."""
    i = len(head)
    while i > 0 and head[i - 1] in _WORD_CHARS:
        i -= 1
    while i < len(head) and head[i] not in _WORD_FIRST:
        i += 1
    return i if i < len(head) else None
_KIND = {"signal": lsp.CompletionItemKind.Variable, "metric": lsp.CompletionItemKind.Variable,
         "figure": lsp.CompletionItemKind.Variable, "unit": lsp.CompletionItemKind.Unit,
         "cycle": lsp.CompletionItemKind.Constant, "phase": lsp.CompletionItemKind.EnumMember,
         "bench": lsp.CompletionItemKind.Constant, "step": lsp.CompletionItemKind.Function,
         "procedure": lsp.CompletionItemKind.Function, "param": lsp.CompletionItemKind.Variable}


def _signal_rule(rule: str) -> bool:
    return rule.startswith("sig")


#: the rule a NAME belongs to -> the names it may be (`ip`: the parser at the cursor; `doc`: the
#: text and the path of the file)
_BY_RULE = {
    "cycle_name": lambda ip, doc: names.cycle_names(),
    "phase": lambda ip, doc: names.phase_names(_cycle_of(ip)),
    "surface_spec": lambda ip, doc: names.surface_names(),
    "set_rolling_resistance": lambda ip, doc: names.rolling_models(),
    "correct_reference": lambda ip, doc: names.references(),
    "predict": lambda ip, doc: step_names(doc[0]),
    "call": lambda ip, doc: _defined(doc, "procedure"),  # `warm_up(...)`: the procedures here and used
    "param_ref": lambda ip, doc: _defined(doc, "param"),  # a parameter where a quantity stands
    "count_ref": lambda ip, doc: _defined(doc, "param"),  # ... or a count (`repeat passes:`)
}


def completions(text: str, line: int, character: int, path: Path | None = None,
                read: Reader | None = None) -> list[lsp.CompletionItem]:
    """The completion items at a 0-based line and character (code points); `path` and `read`:
    where the file is and how to read the files it uses."""
    lines = text.split("\n")
    head = (lines[line] if line < len(lines) else "")[:character]
    word = word_start(head)
    start = word if word is not None else character
    before = head[:start]
    ip = state_at("\n".join(lines[:line] + [before]))
    if ip is None:  # the text above does not parse: the line in its blocks' context alone
        context = [lines[i] for i in block_openers(lines[:line] + [before], line, width=indentation(before))]
        ip = state_at("\n".join(context + [before]))
    if ip is None:
        return []
    edit = lsp.Range(lsp.Position(line, start), lsp.Position(line, character))
    items: list[lsp.CompletionItem] = []
    for term in sorted(ip.accepts()):
        for name in _candidates(ip, term, (text, path, read)):
            items.append(_item(name, edit))
    return items


def _candidates(ip, term: str, doc: tuple) -> list[names.Name]:
    keywords = []
    for keyword in words(term):
        found = entry([keyword])
        keywords.append(names.Name(keyword, "keyword", found[1].forms.split("\n")[0] if found else "keyword",
                                   markdown(*found) if found else ""))
    if keywords:
        return keywords
    if term == "UNIT":
        return names.unit_names()
    if term == "BENCH_NAME":
        return names.bench_names()
    if term == "NAME":
        rule = meaning(ip, "NAME") or ""
        if _signal_rule(rule):
            return names.signals()
        source = _BY_RULE.get(rule)
        return source(ip, doc) if source else []
    return []


def _item(name: names.Name, edit: lsp.Range) -> lsp.CompletionItem:
    doc = lsp.MarkupContent(lsp.MarkupKind.Markdown, name.doc) if name.doc else None
    return lsp.CompletionItem(label=name.label, kind=_KIND.get(name.what, lsp.CompletionItemKind.Keyword),
                              detail=f"{name.what}: {name.detail}" if name.what != "keyword" else name.detail,
                              documentation=doc, text_edit=lsp.TextEdit(edit, name.label))


def _cycle_of(ip) -> str:
    """The shipped cycle a `drive cycle NAME phase` names (it is on the parser's stack)."""
    for item in ip.parser_state.value_stack:
        if isinstance(item, Tree) and item.data == "cycle_name" and item.children:
            return str(item.children[0])
    return ""


def _defined(doc: tuple, keyword: str) -> list[names.Name]:
    text, path, read = doc
    if path is None:
        return []
    found = defined(text, path, keyword, read) if read is not None else defined(text, path, keyword)
    return [names.Name(name, keyword, f"{file.name}, line {n + 1}") for name, file, n in found]


def step_names(text: str) -> list[names.Name]:
    """The steps of a text: every `step NAME` at the start of a line."""
    step = re.compile(r"^step\s+(" + pattern("NAME").pattern + ")")
    out = []
    for n, line in enumerate(text.split("\n"), start=1):
        found = step.match(line)
        if found:
            out.append(names.Name(found.group(1), "step", f"the step on line {n}"))
    return out
