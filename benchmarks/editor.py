"""How quickly the editor tools answer: `maneuver lsp` driven over its protocol, and `maneuver fmt`.

    python benchmarks/editor.py [REPEATS]

Starts the language server as a subprocess (pygls' LanguageClient over stdio, as an editor does),
and for every shipped sequence: the time from a change to its diagnostics (the server waits
lang/server.py's CHECK_DELAY_S after the last change; that pause is subtracted), a hover and a
completion round trip; then the formatter's time per file in this process. Medians over REPEATS
(default 5). Also the server's start: from the process's launch to its answer to `initialize`.
"""

from __future__ import annotations

import asyncio
import statistics
import sys
import time
from pathlib import Path

from lsprotocol import types as lsp
from pygls.lsp.client import LanguageClient

from maneuver.lang.fmt import format_text
from maneuver.lang.server import CHECK_DELAY_S

ROOT = Path(__file__).resolve().parent.parent
SHIPPED = sorted((ROOT / "sequences").rglob("*.mnv"))


async def _server(repeats: int) -> None:
    client = LanguageClient("benchmark", "1")
    published: asyncio.Queue = asyncio.Queue()

    @client.feature(lsp.TEXT_DOCUMENT_PUBLISH_DIAGNOSTICS)
    def _published(params: lsp.PublishDiagnosticsParams) -> None:
        published.put_nowait(params)

    t0 = time.perf_counter()
    await client.start_io(sys.executable, "-m", "maneuver", "lsp")
    await client.initialize_async(lsp.InitializeParams(capabilities=lsp.ClientCapabilities()))
    print(f"server start to initialize answered: {time.perf_counter() - t0:.2f} s\n")
    client.initialized(lsp.InitializedParams())
    print("| sequence | change -> diagnostics ms | hover ms | completion ms |")
    print("|---|---|---|---|")
    for path in SHIPPED:
        text = path.read_text(encoding="utf-8")
        uri = path.as_uri()
        client.text_document_did_open(lsp.DidOpenTextDocumentParams(lsp.TextDocumentItem(uri, "mnv", 1, text)))
        await published.get()
        check, hover, complete = [], [], []
        line = next(i for i, row in enumerate(text.split("\n")) if row.startswith("    "))
        doc = lsp.TextDocumentIdentifier(uri)
        for version in range(2, 2 + repeats):
            t = time.perf_counter()
            client.text_document_did_change(lsp.DidChangeTextDocumentParams(
                lsp.VersionedTextDocumentIdentifier(uri=uri, version=version),
                [lsp.TextDocumentContentChangeWholeDocument(text=text + "\n" * (version % 2))]))
            await published.get()
            check.append(time.perf_counter() - t - CHECK_DELAY_S)
            t = time.perf_counter()
            await client.text_document_hover_async(lsp.HoverParams(doc, lsp.Position(line, 5)))
            hover.append(time.perf_counter() - t)
            t = time.perf_counter()
            await client.text_document_completion_async(lsp.CompletionParams(doc, lsp.Position(line, 4)))
            complete.append(time.perf_counter() - t)
        ms = [f"{statistics.median(x) * 1e3:.0f}" for x in (check, hover, complete)]
        print(f"| {path.relative_to(ROOT / 'sequences')} | {' | '.join(ms)} |")
    await client.shutdown_async(None)
    client.exit(None)
    await client.stop()


def _formatter(repeats: int) -> None:
    print("\n| sequence | maneuver fmt ms (format and proof) |")
    print("|---|---|")
    for path in SHIPPED:
        text = path.read_text(encoding="utf-8")
        times = []
        for _ in range(repeats):
            t = time.perf_counter()
            format_text(text, str(path))
            times.append(time.perf_counter() - t)
        print(f"| {path.relative_to(ROOT / 'sequences')} | {statistics.median(times) * 1e3:.1f} |")


def main() -> None:
    repeats = int(sys.argv[1]) if len(sys.argv) > 1 else 5
    asyncio.run(_server(repeats))
    _formatter(repeats)


if __name__ == "__main__":
    main()
