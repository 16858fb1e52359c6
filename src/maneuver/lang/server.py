"""`maneuver lsp`: the language server (pygls, JSON-RPC over stdin and stdout).

- diagnostics: the checker's errors on the buffer's text as it is typed (lang/diagnose.py), a
  short moment after the last change, at once on open and save;
- hover (lang/hover.py), completion (lang/complete.py), go to definition (lang/define.py);
- formatting: `maneuver fmt`'s layout (lang/fmt.py) as one edit of the whole document.

Positions arrive in the client's units (UTF-16 by default) and are turned into code points, the
columns the parser counts, and back.
"""

from __future__ import annotations

import asyncio
from pathlib import Path

from lsprotocol import types as lsp
from pygls import uris
from pygls.lsp.server import LanguageServer

from maneuver import __version__
from maneuver.errors import ManeuverError
from maneuver.lang.complete import completions
from maneuver.lang.define import definition, read_disk
from maneuver.lang.diagnose import diagnostics
from maneuver.lang.fmt import format_text
from maneuver.lang.hover import hover

#: how long after the last keystroke the buffer is checked
CHECK_DELAY_S = 0.2


class MnvServer(LanguageServer):
    def __init__(self) -> None:
        super().__init__("maneuver", __version__, text_document_sync_kind=lsp.TextDocumentSyncKind.Incremental)
        self.timers: dict[str, asyncio.TimerHandle] = {}

    def path_of(self, uri: str) -> Path:
        return Path(uris.to_fs_path(uri) or "untitled.mnv").absolute()

    def publish(self, uri: str) -> None:
        self.timers.pop(uri, None)
        doc = self.workspace.get_text_document(uri)
        found = [self._to_client(doc, d) for d in diagnostics(doc.source, self.path_of(uri))]
        self.text_document_publish_diagnostics(lsp.PublishDiagnosticsParams(uri=uri, diagnostics=found,
                                                                            version=doc.version))

    def later(self, uri: str) -> None:
        old = self.timers.pop(uri, None)
        if old is not None:
            old.cancel()
        self.timers[uri] = asyncio.get_running_loop().call_later(CHECK_DELAY_S, self.publish, uri)

    def read(self, path: Path) -> str | None:
        """A file as the editor has it (an open buffer), else as on disk."""
        doc = self.workspace.text_documents.get(uris.from_fs_path(str(path)) or "")
        if doc is not None:
            return doc.source
        return read_disk(path)

    @staticmethod
    def _to_client(doc, diag: lsp.Diagnostic) -> lsp.Diagnostic:
        diag.range = doc.range_to_client_units(diag.range)
        return diag


def make_server() -> MnvServer:
    server = MnvServer()

    @server.feature(lsp.TEXT_DOCUMENT_DID_OPEN)
    def did_open(ls: MnvServer, params: lsp.DidOpenTextDocumentParams) -> None:
        ls.publish(params.text_document.uri)

    @server.feature(lsp.TEXT_DOCUMENT_DID_CHANGE)
    def did_change(ls: MnvServer, params: lsp.DidChangeTextDocumentParams) -> None:
        ls.later(params.text_document.uri)

    @server.feature(lsp.TEXT_DOCUMENT_DID_SAVE)
    def did_save(ls: MnvServer, params: lsp.DidSaveTextDocumentParams) -> None:
        ls.publish(params.text_document.uri)

    @server.feature(lsp.TEXT_DOCUMENT_DID_CLOSE)
    def did_close(ls: MnvServer, params: lsp.DidCloseTextDocumentParams) -> None:
        timer = ls.timers.pop(params.text_document.uri, None)
        if timer is not None:
            timer.cancel()
        ls.text_document_publish_diagnostics(lsp.PublishDiagnosticsParams(uri=params.text_document.uri,
                                                                         diagnostics=[]))

    @server.feature(lsp.TEXT_DOCUMENT_HOVER)
    def on_hover(ls: MnvServer, params: lsp.HoverParams) -> lsp.Hover | None:
        doc = ls.workspace.get_text_document(params.text_document.uri)
        pos = doc.position_from_client_units(params.position)
        found = hover(doc.source, pos.line, pos.character, ls.path_of(doc.uri))
        if found is not None and found.range is not None:
            found.range = doc.range_to_client_units(found.range)
        return found

    @server.feature(lsp.TEXT_DOCUMENT_COMPLETION, lsp.CompletionOptions(trigger_characters=[" ", "."]))
    def on_completion(ls: MnvServer, params: lsp.CompletionParams) -> lsp.CompletionList:
        doc = ls.workspace.get_text_document(params.text_document.uri)
        pos = doc.position_from_client_units(params.position)
        items = completions(doc.source, pos.line, pos.character, ls.path_of(doc.uri), ls.read)
        for item in items:
            if isinstance(item.text_edit, lsp.TextEdit):
                item.text_edit.range = doc.range_to_client_units(item.text_edit.range)
        return lsp.CompletionList(is_incomplete=False, items=items)

    @server.feature(lsp.TEXT_DOCUMENT_DEFINITION)
    def on_definition(ls: MnvServer, params: lsp.DefinitionParams) -> list[lsp.Location]:
        doc = ls.workspace.get_text_document(params.text_document.uri)
        pos = doc.position_from_client_units(params.position)
        return definition(doc.source, pos.line, pos.character, ls.path_of(doc.uri), ls.read)

    @server.feature(lsp.TEXT_DOCUMENT_FORMATTING)
    def on_formatting(ls: MnvServer, params: lsp.DocumentFormattingParams) -> list[lsp.TextEdit] | None:
        doc = ls.workspace.get_text_document(params.text_document.uri)
        try:
            out = format_text(doc.source, str(ls.path_of(doc.uri)))
        except ManeuverError:
            return None  # a file that does not parse is left as it is; its diagnostics say why
        if out == doc.source:
            return []
        end = doc.client_position_at_offset(len(doc.source))
        return [lsp.TextEdit(lsp.Range(lsp.Position(0, 0), end), out)]

    return server


def serve() -> None:
    """Speak LSP over stdin and stdout until the client says exit."""
    make_server().start_io()
