"""editors/: the TextMate grammar is the one the language's tables make (so a new keyword shows up
in it), and VS Code's own TextMate engine (vscode-textmate with Oniguruma, from npm, as the editor
runs it) colours the shipped sequences as intended. The extension's manifest names files that exist.
"""

from __future__ import annotations

import json
import os
import re
import shutil
import subprocess
from pathlib import Path

import pytest

from maneuver.lang import textmate

ROOT = Path(__file__).resolve().parent.parent
EDITORS = ROOT / "editors"
GRAMMAR = EDITORS / "mnv.tmLanguage.json"
SHIPPED = sorted((ROOT / "sequences").rglob("*.mnv"))


def test_the_grammar_file_is_the_generated_one():
    assert GRAMMAR.read_text(encoding="utf-8") == textmate.text(), \
        "run: python -m maneuver.lang.textmate > editors/mnv.tmLanguage.json"


def test_the_extension_manifest_names_its_files():
    manifest = json.loads((EDITORS / "package.json").read_text(encoding="utf-8"))
    (grammar,) = manifest["contributes"]["grammars"]
    (language,) = manifest["contributes"]["languages"]
    assert (EDITORS / grammar["path"]).resolve() == GRAMMAR
    assert grammar["scopeName"] == json.loads(GRAMMAR.read_text(encoding="utf-8"))["scopeName"]
    assert language["extensions"] == [".mnv"] and grammar["language"] == language["id"]
    json.loads((EDITORS / language["configuration"]).read_text(encoding="utf-8"))
    assert (EDITORS / manifest["main"]).is_file()
    assert manifest["contributes"]["configuration"]["properties"]["maneuver.command"]["default"] == ["maneuver", "lsp"]


_TOKENIZE = r"""
const fs = require("fs"), path = require("path");
const vsctm = require("vscode-textmate"), onig = require("vscode-oniguruma");
const [grammarPath, ...files] = process.argv.slice(2);
(async () => {
  const wasm = fs.readFileSync(path.join(path.dirname(require.resolve("vscode-oniguruma")), "onig.wasm"));
  await onig.loadWASM(wasm.buffer.slice(wasm.byteOffset, wasm.byteOffset + wasm.byteLength));
  const registry = new vsctm.Registry({
    onigLib: Promise.resolve({ createOnigScanner: (p) => new onig.OnigScanner(p),
                               createOnigString: (s) => new onig.OnigString(s) }),
    loadGrammar: async () => vsctm.parseRawGrammar(fs.readFileSync(grammarPath, "utf8"), grammarPath),
  });
  const grammar = await registry.loadGrammar("source.mnv");
  const out = {};
  for (const f of files) {
    let stack = vsctm.INITIAL;
    out[f] = [];
    fs.readFileSync(f, "utf8").split("\n").forEach((line, i) => {
      const r = grammar.tokenizeLine(line, stack);
      for (const t of r.tokens) out[f].push([i, line.slice(t.startIndex, t.endIndex), t.scopes[t.scopes.length - 1]]);
      stack = r.ruleStack;
    });
  }
  process.stdout.write(JSON.stringify(out));
})().catch((e) => { console.error(e); process.exit(1); });
"""


@pytest.fixture(scope="module")
def textmate_engine(tmp_path_factory) -> Path:
    """node_modules with vscode-textmate and vscode-oniguruma, installed from npm (Node.js from Debian
    if it is missing); skipped only if they cannot be installed."""
    if shutil.which("node") is None or shutil.which("npm") is None:
        if shutil.which("apt-get") is None or os.geteuid() != 0:
            pytest.skip("no Node.js, and no apt-get run as root to install it")
        env = {**os.environ, "DEBIAN_FRONTEND": "noninteractive"}
        subprocess.run(["apt-get", "update", "-qq"], check=True, capture_output=True, timeout=300, env=env)
        subprocess.run(["apt-get", "install", "-y", "-qq", "nodejs", "npm"], check=True, capture_output=True,
                       timeout=900, env=env)
    folder = tmp_path_factory.mktemp("textmate")
    proc = subprocess.run(["npm", "install", "--no-audit", "--no-fund", "--silent", "vscode-textmate@9",
                           "vscode-oniguruma@2"], cwd=folder, capture_output=True, text=True, timeout=600)
    if proc.returncode != 0:
        pytest.skip(f"npm could not install vscode-textmate: {proc.stderr[-500:]}")
    (folder / "tokenize.js").write_text(_TOKENIZE, encoding="utf-8")
    return folder


def _colour(engine: Path, files: list[Path]) -> dict[str, list[tuple[int, str, str]]]:
    proc = subprocess.run(["node", str(engine / "tokenize.js"), str(GRAMMAR), *map(str, files)], cwd=engine,
                          capture_output=True, text=True, timeout=300)
    assert proc.returncode == 0, proc.stderr
    return {f: [tuple(t) for t in toks] for f, toks in json.loads(proc.stdout).items()}


def test_vs_codes_engine_colours_the_shipped_sequences(textmate_engine, tmp_path):
    sample = tmp_path / "sample.mnv"
    sample.write_text('step s:\n    check min force >= -2 kN during last 5 s  # worst\n'
                      '    coast until speed < 20 km/h or time >= 2 min\n    drive cycle WLTC3b phase low\n'
                      "    check max roller_speed.front_left - roller_speed.front_right > 5 km/h\n", encoding="utf-8")
    coloured = _colour(textmate_engine, [*SHIPPED, sample])
    for f, toks in coloured.items():
        assert not [t for t in toks if "invalid" in t[2]], f
    coastdown = coloured[str(ROOT / "sequences" / "coastdown.mnv")]
    scopes = {(word.strip(), scope) for _, word, scope in coastdown}
    for expected in [("step", "keyword.control.mnv"), ("warm_up", "entity.name.function.mnv"),
                     ("hold", "keyword.other.mnv"), ("80", "constant.numeric.mnv"), ("km/h", "keyword.other.unit.mnv"),
                     ("min", "keyword.other.unit.mnv"), ("speed", "variable.other.signal.mnv"),
                     ('"../vehicles/sedan_1600.toml"', "string.quoted.double.mnv"),
                     ("single_roller_2wd", "support.constant.bench.mnv"), ("<", "keyword.operator.mnv"),
                     ("monitor", "keyword.control.mnv"), ("repeat", "keyword.control.mnv")]:
        assert expected in scopes, expected
    assert all(scope == "comment.line.number-sign.mnv" for line, word, scope in coastdown if line < 3 and word.strip())
    mine = {(line, word.strip()): scope for line, word, scope in coloured[str(sample)] if word.strip()}
    assert mine[(1, "min")] == "keyword.other.mnv" and mine[(2, "min")] == "keyword.other.unit.mnv"
    assert mine[(1, "-2")] == "constant.numeric.mnv" and mine[(1, "kN")] == "keyword.other.unit.mnv"
    assert mine[(1, "# worst")] == "comment.line.number-sign.mnv"
    assert mine[(3, "WLTC3b")] == "support.constant.cycle.mnv"
    assert mine[(4, "roller_speed.front_left")] == "variable.other.signal.mnv"


def test_every_pattern_is_a_regular_expression():
    for rule in json.loads(GRAMMAR.read_text(encoding="utf-8"))["patterns"]:
        re.compile(rule["match"])
