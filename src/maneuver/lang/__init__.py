"""Tools for the people who write .mnv files: the formatter (`fmt.py`, `maneuver fmt`) and the
language server (`server.py`, `maneuver lsp`: diagnostics, hover, completion, go-to-definition).

Both read the language from the grammar itself (dsl/mnv.lark through dsl/grammar.py: its tokens,
its rules, the parser's own idea of what may come next) and the checker's API (maneuver.plan), so a
new statement needs no change here beyond a line of documentation in `docs.py`.
"""
