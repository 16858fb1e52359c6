"""What keeps `maneuver check` quick (docs/performance.md, issue 16 item 1), asserted without a clock:
the check imports none of the heavy libraries, and lark's parser tables come from the user's own
cache folder, never from one another user could write to."""

from __future__ import annotations

import os
import subprocess
import sys
from pathlib import Path

from lark import Lark

from maneuver.dsl import grammar

ROOT = Path(__file__).resolve().parent.parent
COASTDOWN = ROOT / "sequences" / "coastdown.mnv"


def _env(cache: Path) -> dict:
    return dict(os.environ, XDG_CACHE_HOME=str(cache), PYTHONPATH=str(ROOT / "src"))


def test_check_imports_no_heavy_library(tmp_path):
    code = ("import sys\nfrom maneuver.cli import main\n"
            "try:\n    main(['check', sys.argv[1]])\nexcept SystemExit:\n    pass\n"
            "print(sorted(m for m in ('numpy', 'scipy', 'matplotlib', 'sqlalchemy', 'asammdf', 'pandas', 'cantools')"
            " if m in sys.modules))")
    done = subprocess.run([sys.executable, "-c", code, str(COASTDOWN)], capture_output=True, text=True,
                          env=_env(tmp_path), check=True)
    assert done.stdout.splitlines()[-1] == "[]", done.stdout + done.stderr
    assert "coastdown.mnv: ok" in done.stdout


def test_parser_tables_cached_per_grammar_in_the_user_cache(tmp_path, monkeypatch):
    monkeypatch.setenv("XDG_CACHE_HOME", str(tmp_path))
    text = (ROOT / "src" / "maneuver" / "dsl" / "mnv.lark").read_text(encoding="utf-8")
    path = Path(grammar._cache_file(text))
    assert path.parent == tmp_path / "maneuver" and (path.parent.stat().st_mode & 0o077) == 0
    assert path != Path(grammar._cache_file(text + "\n// another grammar\n"))  # one file per grammar
    built = grammar.parser.__wrapped__()  # builds the tables and writes the file
    assert path.is_file()
    loaded = grammar.parser.__wrapped__()  # reads them back
    source = COASTDOWN.read_text(encoding="utf-8")
    assert loaded.parse(source) == built.parse(source)
    assert isinstance(loaded, Lark) and [t.name for t in loaded.terminals] == [t.name for t in built.terminals]


def test_no_cache_in_a_folder_others_can_write(tmp_path, monkeypatch):
    monkeypatch.setenv("XDG_CACHE_HOME", str(tmp_path))
    (tmp_path / "maneuver").mkdir(mode=0o700)
    os.chmod(tmp_path / "maneuver", 0o777)
    assert grammar._cache_file("start: NAME") is False
    os.chmod(tmp_path / "maneuver", 0o700)
    assert grammar._cache_file("start: NAME")


def test_check_same_output_with_and_without_cache(tmp_path):
    """The first check (tables built and written) and the second (read back) print the same, errors too."""
    bad = tmp_path / "bad.mnv"
    bad.write_text('sequence "x"\nvehicle "v.toml"\n\nstep a:\n    hodl 80 km/h for 5 s\n', encoding="utf-8")
    cmd = [sys.executable, "-m", "maneuver", "check", str(COASTDOWN), str(bad)]
    runs = [subprocess.run(cmd, capture_output=True, text=True, env=_env(tmp_path / "cache")) for _ in range(2)]
    assert list((tmp_path / "cache" / "maneuver").glob("mnv-grammar-*.lark-cache"))
    assert "error:" in runs[0].stderr + runs[0].stdout and runs[0].returncode != 0
    assert (runs[0].returncode, runs[0].stdout, runs[0].stderr) == (runs[1].returncode, runs[1].stdout, runs[1].stderr)


def test_target_band_times_need_no_scipy():
    """CD-2 is in closed form: a coastdown's targets import no scipy (scipy.optimize stays, for the fit)."""
    code = ("import sys\nfrom maneuver.analysis import coastdown as cd\nfrom maneuver.sim.roadload import Coefficients\n"
            "t = cd.target_band_times(Coefficients(142.0, -0.407, 0.0289), 1648.0, cd.band_edges(125/3.6, 15/3.6, 10/3.6))\n"
            "print(len(t), sorted(m for m in sys.modules if m.split('.')[0] in ('scipy', 'numpy')))")
    done = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, check=True,
                          env=dict(os.environ, PYTHONPATH=str(ROOT / "src")))
    assert done.stdout.split() == ["11", "[]"], done.stdout + done.stderr
