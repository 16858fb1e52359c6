"""`maneuver lsp`: the language server for .mnv files, over stdin and stdout (lang/server.py).
Editors start it themselves (editors/README.md)."""

from __future__ import annotations

from maneuver.record.verdicts import EXIT_OK


def cmd_lsp(args, err, out) -> int:
    from maneuver.lang.server import serve

    serve()
    return EXIT_OK
