"""`maneuver lsp`, driven over its protocol: pygls' own LanguageClient starts the server as a
subprocess and speaks JSON-RPC to it over stdin and stdout, as an editor does. Nothing is mocked.

Diagnostics follow the unsaved buffer and say what `maneuver check` says, at the same places;
hover, completion, go-to-definition and formatting answer from the grammar and the checker's tables.
"""

from __future__ import annotations

import asyncio
import os
import re
import subprocess
import sys
from pathlib import Path

import pytest
from lsprotocol import types as lsp
from pygls.lsp.client import LanguageClient

from maneuver import cycles, units
from maneuver.dsl.grammar import keywords
from maneuver.lang.docs import entry
from maneuver.lang.tokens import state_at, word_literal
from maneuver.model.signals import METRICS, SIGNALS
from maneuver.params.bench import shipped_benches

from test_fmt import CANONICAL, MESSY

ROOT = Path(__file__).resolve().parent.parent
SEQUENCES = ROOT / "sequences"
SEDAN = ROOT / "vehicles" / "sedan_1600.toml"
WAIT_S = 120.0  # a bound on waiting for the server, so that a broken one fails instead of hanging


class Editor:
    """What an editor does with the server: open and change buffers, ask, and wait for diagnostics."""

    def __init__(self, client: LanguageClient, published: asyncio.Queue):
        self.client = client
        self.published = published
        self.versions: dict[str, int] = {}

    def open(self, path: Path, text: str) -> str:
        uri = path.absolute().as_uri()
        self.versions[uri] = 1
        self.client.text_document_did_open(lsp.DidOpenTextDocumentParams(lsp.TextDocumentItem(uri, "mnv", 1, text)))
        return uri

    def type(self, uri: str, start: tuple[int, int], end: tuple[int, int], text: str) -> None:
        """An incremental change: the range replaced by the text."""
        self.versions[uri] += 1
        change = lsp.TextDocumentContentChangePartial(range=lsp.Range(lsp.Position(*start), lsp.Position(*end)),
                                                      text=text)
        self.client.text_document_did_change(lsp.DidChangeTextDocumentParams(
            lsp.VersionedTextDocumentIdentifier(uri=uri, version=self.versions[uri]), [change]))

    def replace(self, uri: str, text: str) -> None:
        self.versions[uri] += 1
        self.client.text_document_did_change(lsp.DidChangeTextDocumentParams(
            lsp.VersionedTextDocumentIdentifier(uri=uri, version=self.versions[uri]),
            [lsp.TextDocumentContentChangeWholeDocument(text=text)]))

    async def diagnostics(self, uri: str) -> list[lsp.Diagnostic]:
        """The diagnostics published for the buffer's latest version (earlier ones are passed over)."""
        while True:
            params = await asyncio.wait_for(self.published.get(), WAIT_S)
            if params.uri == uri and params.version in (self.versions.get(uri), None):
                return list(params.diagnostics)

    async def hover(self, uri: str, line: int, character: int) -> str | None:
        found = await asyncio.wait_for(self.client.text_document_hover_async(
            lsp.HoverParams(lsp.TextDocumentIdentifier(uri), lsp.Position(line, character))), WAIT_S)
        return found.contents.value if found is not None else None

    async def complete(self, uri: str, line: int, character: int) -> list[lsp.CompletionItem]:
        found = await asyncio.wait_for(self.client.text_document_completion_async(
            lsp.CompletionParams(lsp.TextDocumentIdentifier(uri), lsp.Position(line, character))), WAIT_S)
        return list(found.items if isinstance(found, lsp.CompletionList) else found or [])

    async def define(self, uri: str, line: int, character: int) -> list[lsp.Location]:
        found = await asyncio.wait_for(self.client.text_document_definition_async(
            lsp.DefinitionParams(lsp.TextDocumentIdentifier(uri), lsp.Position(line, character))), WAIT_S)
        return list(found) if isinstance(found, (list, tuple)) else ([found] if found else [])

    async def format(self, uri: str):
        return await asyncio.wait_for(self.client.text_document_formatting_async(lsp.DocumentFormattingParams(
            lsp.TextDocumentIdentifier(uri), lsp.FormattingOptions(tab_size=4, insert_spaces=True))), WAIT_S)


def session(body) -> None:
    """Start `maneuver lsp` in a subprocess, initialise it, run `body(editor)`, shut it down."""

    async def main():
        client = LanguageClient("maneuver-tests", "1")
        published: asyncio.Queue = asyncio.Queue()

        @client.feature(lsp.TEXT_DOCUMENT_PUBLISH_DIAGNOSTICS)
        def _published(params: lsp.PublishDiagnosticsParams) -> None:
            published.put_nowait(params)

        await client.start_io(sys.executable, "-m", "maneuver", "lsp", env={**os.environ, "NO_COLOR": "1"})
        try:
            await asyncio.wait_for(client.initialize_async(lsp.InitializeParams(
                capabilities=lsp.ClientCapabilities(), root_uri=ROOT.as_uri())), WAIT_S)
            client.initialized(lsp.InitializedParams())
            await body(Editor(client, published))
        finally:
            try:  # after a failed assertion too: the server must end, not be left behind
                await asyncio.wait_for(client.shutdown_async(None), WAIT_S)
                client.exit(None)
            finally:
                await asyncio.wait_for(client.stop(), WAIT_S)

    asyncio.run(main())


def _range(d: lsp.Diagnostic) -> tuple[int, int, int, int]:
    return d.range.start.line, d.range.start.character, d.range.end.line, d.range.end.character


# ---- diagnostics --------------------------------------------------------------------------------
BAD = f"""\
sequence "bad"
vehicle "{SEDAN}"

step s:
    shift to gear 2
    accelerate to 250 km/h
    hold 80 km/h for 5 km/h
    check sped < 135 km/h

monitor:
    force < 5 km/h else stop
"""


def _check_cli(path: Path) -> list[tuple[int, int, str]]:
    """(line, column, message) of every error `maneuver check` prints for a file."""
    proc = subprocess.run([sys.executable, "-m", "maneuver", "check", str(path)], capture_output=True, text=True,
                          timeout=300, env={**os.environ, "NO_COLOR": "1"})
    assert proc.returncode == 2, proc.stdout + proc.stderr
    return [(int(a), int(b), msg) for a, b, msg in re.findall(r"^.*?:(\d+):(\d+): error: (.*)$", proc.stderr, re.M)]


def test_diagnostics_follow_the_buffer_and_say_what_check_says(tmp_path):
    coastdown = SEQUENCES / "coastdown.mnv"
    on_disk = coastdown.read_text(encoding="utf-8")
    bad_file = tmp_path / "bad.mnv"
    bad_file.write_text(BAD, encoding="utf-8")
    expected = _check_cli(bad_file)
    assert len(expected) >= 5  # the gear, the speed limit, the duration, the signal, the monitor

    broken_vehicle = tmp_path / "car.toml"
    broken_vehicle.write_text(SEDAN.read_text(encoding="utf-8").replace("[dyno]", "colour = 3\n[dyno]", 1),
                              encoding="utf-8")
    in_named = 'sequence "named"\nvehicle "car.toml"\n\nstep s:\n    shift neutral\n'
    named = _check_cli_text(tmp_path, in_named)
    assert len(named) == 1

    async def body(ed: Editor):
        uri = ed.open(coastdown, on_disk)
        assert await ed.diagnostics(uri) == []
        ed.type(uri, (9, 12), (9, 16), "kmh")  # `hold 80 km/h` -> `hold 80 kmh`, not saved
        (unit,) = await ed.diagnostics(uri)
        assert _range(unit) == (9, 12, 9, 15)
        assert unit.message == "unknown unit 'kmh'\nhint: did you mean 'km/h'?"
        assert unit.severity == lsp.DiagnosticSeverity.Error and unit.source == "maneuver"
        ed.type(uri, (9, 12), (9, 15), "km/h")
        assert await ed.diagnostics(uri) == []

        other = ed.open(bad_file, BAD)
        found = await ed.diagnostics(other)
        assert [(d.range.start.line + 1, d.range.start.character + 1) for d in found] == [e[:2] for e in expected]
        assert [d.message.split("\n")[0] for d in found] == [e[2] for e in expected]

        ed.replace(other, in_named)  # an error in the file it names
        (in_car,) = await ed.diagnostics(other)
        assert _range(in_car) == (1, 8, 1, 18)  # on the string that names the file
        assert in_car.message.startswith(f"{broken_vehicle}:{named[0][0]}:{named[0][1]}: {named[0][2]}")
        (where,) = in_car.related_information
        assert where.location.uri == broken_vehicle.resolve().as_uri()
        assert (where.location.range.start.line + 1, where.location.range.start.character + 1) == named[0][:2]

        ed.client.text_document_did_close(lsp.DidCloseTextDocumentParams(lsp.TextDocumentIdentifier(other)))
        assert await ed.diagnostics(other) == []

    session(body)
    assert coastdown.read_text(encoding="utf-8") == on_disk


def _check_cli_text(folder: Path, text: str) -> list[tuple[int, int, str]]:
    probe = folder / "probe.mnv"
    probe.write_text(text, encoding="utf-8")
    try:
        return _check_cli(probe)
    finally:
        probe.unlink()


# ---- hover --------------------------------------------------------------------------------------
def test_hover_tells_statements_signals_units_and_benches():
    coastdown = (SEQUENCES / "coastdown.mnv").read_text(encoding="utf-8")
    mu_split = (SEQUENCES / "mu_split.mnv").read_text(encoding="utf-8")

    async def body(ed: Editor):
        uri = ed.open(SEQUENCES / "coastdown.mnv", coastdown)
        hold = await ed.hover(uri, 9, 5)  # `hold` in `hold 80 km/h for 5 min`
        assert "hold V for D [until CONDITION] [timeout T]" in hold
        assert await ed.hover(uri, 9, 19) == hold  # `for`: the same statement
        assert await ed.hover(uri, 10, 12) == f"**speed** (signal): speed, in km/h\n\n{SIGNALS['speed'].description}"
        assert await ed.hover(uri, 9, 10) == "**80 km/h**: a speed, 22.2222 in SI units (80 km/h)"
        assert "2WD single-axle roller bench, 48 in" in await ed.hover(uri, 5, 10)
        assert str(SEDAN) in await ed.hover(uri, 4, 12)  # the file a string names

        wheels = ed.open(SEQUENCES / "mu_split.mnv", mu_split)
        row = next(i for i, line in enumerate(mu_split.split("\n")) if "check max slip.front_left >" in line)
        col = mu_split.split("\n")[row].index("front_left")
        assert "slip of this wheel" in await ed.hover(wheels, row, col)

        ed.type(uri, (8, 4), (8, 9), "shfit")  # an error above: what stands below still has its hover
        assert await ed.hover(uri, 10, 12) == f"**speed** (signal): speed, in km/h\n\n{SIGNALS['speed'].description}"

    session(body)


# ---- completion ---------------------------------------------------------------------------------
def test_completion_offers_what_the_grammar_accepts_there(tmp_path):
    draft = tmp_path / "draft.mnv"

    async def body(ed: Editor):
        uri = ed.open(draft, "bench ")
        assert {i.label for i in await ed.complete(uri, 0, 6)} == set(shipped_benches())

        ed.replace(uri, "step a:\n    ")
        statements = {i.label for i in await ed.complete(uri, 1, 4)}
        assert {"accelerate", "hold", "coastdown", "drive", "shift", "check", "repeat", "wait", "set"} <= statements
        assert not statements & set(SIGNALS)
        hold = next(i for i in await ed.complete(uri, 1, 4) if i.label == "hold")
        assert "hold V for D" in hold.documentation.value

        ed.replace(uri, "step a:\n    check ")
        after_check = {i.label for i in await ed.complete(uri, 1, 10)}
        assert set(SIGNALS) | set(METRICS) <= after_check and {"max", "band_time", "trace"} <= after_check
        assert "hold" not in after_check

        ed.replace(uri, "step a:\n    hold 80 ")
        assert {i.label for i in await ed.complete(uri, 1, 12)} == set(units.UNITS)

        ed.replace(uri, "step a:\n    drive cycle ")
        assert {i.label for i in await ed.complete(uri, 1, 16)} == set(cycles.SHIPPED)
        ed.replace(uri, "step a:\n    drive cycle WLTC3b phase ")
        assert {i.label for i in await ed.complete(uri, 1, 29)} == set(cycles.phases_of("WLTC3b"))

        # an error further up: the line is read in its block's context, and the edit replaces the word
        ed.replace(uri, "step a:\n    hodl 80 km/h\n    check roller_speed.fr")
        items = await ed.complete(uri, 2, 25)
        wheel = next(i for i in items if i.label == "roller_speed.front_left")
        assert wheel.text_edit.range == lsp.Range(lsp.Position(2, 10), lsp.Position(2, 25))
        assert "speed" in wheel.detail

        ed.replace(uri, "monitor:\n    speed < 140 km/h else ")
        assert {i.label for i in await ed.complete(uri, 1, 26)} == {"stop", "warn"}

    session(body)


def test_every_keyword_that_starts_a_line_has_its_documentation():
    for prefix in ("", "step a:\n    "):
        for term in state_at(prefix).accepts():
            word = word_literal(term)
            if word is not None:
                assert entry([word]) is not None, f"lang/docs.py has no entry for '{word}'"


# ---- definition and formatting ------------------------------------------------------------------
def test_definition_of_files_and_steps():
    text = (SEQUENCES / "variant_prediction.mnv").read_text(encoding="utf-8")
    lines = text.split("\n")

    async def body(ed: Editor):
        uri = ed.open(SEQUENCES / "variant_prediction.mnv", text)
        vrow = next(i for i, line in enumerate(lines) if line.startswith('vehicle "'))
        (car,) = await ed.define(uri, vrow, 12)
        assert car.uri == (ROOT / "vehicles" / "compact_1l0_mt.toml").resolve().as_uri()
        row = next(i for i, line in enumerate(lines) if line.strip().startswith("predict variant"))
        (step,) = await ed.define(uri, row, lines[row].index("reference") + 2)
        target = next(i for i, line in enumerate(lines) if line.startswith("step reference:"))
        assert (step.uri, step.range.start.line, step.range.start.character) == (uri, target, 5)
        assert await ed.define(uri, row, 6) == []  # a keyword is defined nowhere

    session(body)


needs_lang = pytest.mark.skipif(
    not {"use", "procedure", "param"} <= keywords(),
    reason="`use`, `procedure` and `param` come with the lang branch (issue 19, items 1 and 2); this test runs "
           "once the grammar has them")


@needs_lang
def test_definition_and_completion_of_a_used_file_its_procedures_and_parameters(tmp_path):
    (tmp_path / "common").mkdir()
    shared = tmp_path / "common" / "warmup.mnv"
    shared.write_text("procedure warm_up(speed = 80 km/h, time = 5 min):\n    shift neutral\n"
                      "    hold 80 km/h for 5 min\n", encoding="utf-8")
    text = (f'use "common/warmup.mnv"\nvehicle "{SEDAN}"\nparam v_high = 125 km/h\n\n'
            "step a:\n    warm_up(speed = 100 km/h)\n    accelerate to v_high\n")

    async def body(ed: Editor):
        uri = ed.open(tmp_path / "main.mnv", text)
        assert await ed.diagnostics(uri) == []
        (used,) = await ed.define(uri, 0, 8)
        assert used.uri == shared.resolve().as_uri()
        (proc,) = await ed.define(uri, 5, 6)
        assert (proc.uri, proc.range.start.line, proc.range.start.character) == (shared.resolve().as_uri(), 0, 10)
        (param,) = await ed.define(uri, 6, 20)
        assert (param.uri, param.range.start.line, param.range.start.character) == (uri, 2, 6)

        ed.replace(uri, text + "    \n")
        assert "warm_up" in {i.label for i in await ed.complete(uri, 7, 4)}  # a call where a statement stands
        ed.replace(uri, text + "    hold \n")
        assert "v_high" in {i.label for i in await ed.complete(uri, 7, 9)}  # a parameter where a quantity stands

    session(body)


def test_formatting_through_the_server(tmp_path):
    async def body(ed: Editor):
        uri = ed.open(tmp_path / "messy.mnv", MESSY)
        (edit,) = await ed.format(uri)
        assert edit.new_text == CANONICAL and edit.range.start == lsp.Position(0, 0)
        broken = ed.open(tmp_path / "broken.mnv", "step s:\n    hodl 80 km/h for 5 s\n")
        assert await ed.format(broken) is None  # left as it is; its diagnostics say why
        messages = [d.message for d in await ed.diagnostics(broken)]  # every error at once, by position
        assert any(msg.startswith("unknown keyword 'hodl'") for msg in messages), messages

    session(body)


def test_the_editor_checks_with_the_labs_config(tmp_path, monkeypatch):
    # a real bench a sequence names is refused unless the lab lists it: the editor says what check says
    from maneuver.lang.diagnose import check_text

    seq = tmp_path / "s.mnv"
    text = f'vehicle "{ROOT / "vehicles" / "sedan_1600.toml"}"\nbench can_2wd\nstep s:\n    hold 50 km/h for 10 s\n'
    monkeypatch.setenv("MANEUVER_CONFIG", str(tmp_path / "none.toml"))
    assert any("real bench" in str(e) for e in check_text(text, seq))
    lab = tmp_path / "lab.toml"
    lab.write_text('real_benches = ["can_2wd"]\nallow_paths = ["' + str(ROOT / "vehicles") + '"]\n')
    monkeypatch.setenv("MANEUVER_CONFIG", str(lab))
    assert not [e for e in check_text(text, seq) if "bench" in str(e)]


def test_the_word_being_typed_is_found_in_one_pass():
    # the completion's word at the cursor, as the regex [A-Za-z_%][A-Za-z0-9_./^%]*$ finds it (which,
    # searched from every position, is quadratic on a long line)
    import random
    import re

    from maneuver.lang.complete import word_start

    regex = re.compile(r"[A-Za-z_%][A-Za-z0-9_./^%]*$")
    rnd = random.Random(7)
    for _ in range(5000):
        s = "".join(rnd.choice("aZ_%9./^ -#(") for _ in range(rnd.randint(0, 12)))
        m = regex.search(s)
        assert word_start(s) == (m.start() if m else None), s
    assert word_start("a" * 10000 + " ") is None and word_start("x " + "b" * 10000) == 2
