"""`maneuver fmt`: one canonical layout that never changes what a file means.

Every shipped sequence formats to a text that parses to the same model (spans aside) and keeps its
comments, formatting twice changes nothing, and any layout of a file (other indentation, spacing,
blank lines) formats to the same text. The command rewrites files in place, or with --check and
--diff writes nothing, and refuses what does not parse with the checker's own message.
"""

from __future__ import annotations

import dataclasses
import os
import re
import subprocess
import sys
from pathlib import Path

import pytest
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

from maneuver import units
from maneuver.dsl.parser import parse
from maneuver.errors import SequenceSemanticError, SequenceSyntaxError, SourceError, SourceErrors, Span
from maneuver.lang.fmt import FormatRefused, comments, format_text
from maneuver.model import sequence as m

from test_parser import ALL_STATEMENTS

ROOT = Path(__file__).resolve().parent.parent
SHIPPED = sorted((ROOT / "sequences").rglob("*.mnv"))


def model(node):
    """A model with every span and the file's own text taken out (this test's own comparison, not
    the formatter's)."""
    if isinstance(node, Span):
        return "span"
    if dataclasses.is_dataclass(node) and not isinstance(node, type):
        return (type(node).__name__,) + tuple(
            (f.name, model(getattr(node, f.name))) for f in dataclasses.fields(node)
            if not (isinstance(node, m.Sequence) and f.name == "source"))
    if isinstance(node, (tuple, list)):
        return tuple(model(x) for x in node)
    return node


@pytest.mark.parametrize("path", SHIPPED, ids=lambda p: str(p.relative_to(ROOT / "sequences")))
def test_a_shipped_sequence_keeps_its_meaning_and_comments_and_formats_once(path):
    text = path.read_text(encoding="utf-8")
    once = format_text(text, str(path))
    assert model(parse(once, str(path))) == model(parse(text, str(path)))  # quantities as written too
    assert [c for _, c in comments(once)] == [c for _, c in comments(text)]
    assert format_text(once, str(path)) == once


def test_the_shipped_sequences_are_in_the_canonical_layout():
    # so `maneuver fmt --check sequences/` passes in CI, and result.json quotes them as before
    proc = subprocess.run([sys.executable, "-m", "maneuver", "fmt", "--check", "sequences"], cwd=ROOT,
                          capture_output=True, text=True, timeout=300)
    assert proc.returncode == 0, proc.stderr
    assert f"0 of {len(SHIPPED)} file(s) would be reformatted" in proc.stderr


def test_every_statement_form_keeps_its_meaning():
    once = format_text(ALL_STATEMENTS)
    assert model(parse(once)) == model(parse(ALL_STATEMENTS))
    assert format_text(once) == once
    assert [c for _, c in comments(once)] == [c for _, c in comments(ALL_STATEMENTS)]


MESSY = """\
# title comment
sequence   "Coastdown"
vehicle "../vehicles/sedan_1600.toml"
bench single_roller_2wd
vary tyre_pressure_bar in [ 1.84 ,2.07,2.3 ]
# about warm up
step warm_up  timeout 10 min :   # trailing on opener
  shift neutral
  hold 80km/h for 5  min     # held
      # odd indented comment
  check speed=80 kph+-1km/h during last 60 s
  repeat 2 :
\taccelerate to 130 km/h
\t# in repeat
\tcoastdown from 125 km/h to 15 km/h in bands of 10 km/h \\
\t    timeout 10 min
  # back in step



  check max roller_speed . front_left-roller_speed.front_right>5 km/h
step b:
   check max abs( force ) <5kN
# before monitor
monitor:
 speed<140km/h else stop
 # end of monitor
# final"""

CANONICAL = """\
# title comment
sequence "Coastdown"
vehicle "../vehicles/sedan_1600.toml"
bench single_roller_2wd
vary tyre_pressure_bar in [1.84, 2.07, 2.3]

# about warm up
step warm_up timeout 10 min:  # trailing on opener
    shift neutral
    hold 80 km/h for 5 min  # held
    # odd indented comment
    check speed = 80 km/h +- 1 km/h during last 60 s
    repeat 2:
        accelerate to 130 km/h
        # in repeat
        coastdown from 125 km/h to 15 km/h in bands of 10 km/h \\
            timeout 10 min
    # back in step

    check max roller_speed.front_left - roller_speed.front_right > 5 km/h

step b:
    check max abs(force) < 5 kN

# before monitor
monitor:
    speed < 140 km/h else stop
    # end of monitor
# final
"""


def test_the_canonical_layout():
    assert format_text(MESSY) == CANONICAL
    assert format_text(CANONICAL) == CANONICAL


def test_a_unit_alias_is_written_in_its_first_spelling_with_the_same_value():
    text = "step s:\n    hold 80kph for 5 s\n    set dyno f0 100 N f1 1 N/kph f2 0.03 N/kph^2\n"
    out = format_text(text)
    assert out == "step s:\n    hold 80 km/h for 5 s\n    set dyno f0 100 N f1 1 N/kmh f2 0.03 N/kmh^2\n"
    a, b = parse(text).steps[0].body, parse(out).steps[0].body
    assert a[0].speed.value == b[0].speed.value and a[0].speed.dimension == b[0].speed.dimension
    assert [q.value for q in a[1].coefficients] == [q.value for q in b[1].coefficients]


def test_parentheses_are_spaced_by_the_grammar():
    # '(' follows 'abs' and a distribution's name directly in the grammar's rules: no space there
    text = 'sample tyre_pressure_bar ~ normal( 2.3 ,0.05 ) n 10 seed 1\nmonitor:\n    abs (force) < 5 kN else stop\n'
    assert format_text(text) == ("sample tyre_pressure_bar ~ normal(2.3, 0.05) n 10 seed 1\n\n"
                                 "monitor:\n    abs(force) < 5 kN else stop\n")


@pytest.mark.parametrize("text", ["", "\n\n", "# only a comment", "# a\n\n   # b\n\n"])
def test_files_without_statements(text):
    out = format_text(text)
    assert [c for _, c in comments(out)] == [c for _, c in comments(text)]
    assert format_text(out) == out


def test_a_comment_inside_parentheses_is_never_lost():
    # where the grammar lets a line end inside parentheses, its indenter drops the end of the line and
    # its comment with it: the formatter refuses; where it does not, the file does not parse
    text = "monitor:\n    abs(force # the tyre's\n    ) < 5 kN else stop\n"
    try:
        parse(text)
    except (SourceError, SourceErrors):
        with pytest.raises((SourceError, SourceErrors)):
            format_text(text, "p.mnv")
        return
    with pytest.raises(FormatRefused, match="the comment '# the tyre's' would be lost"):
        format_text(text, "p.mnv")


@pytest.mark.parametrize("text, error, where", [
    ("step s:\n    hodl 80 km/h for 5 s\n", SequenceSyntaxError, Span(2, 5, 4)),
    ("step s:\n    hold 80 kmh for 5 s\n", SequenceSemanticError, Span(2, 13, 3)),
])
def test_a_file_that_does_not_parse_gets_the_checkers_error(text, error, where):
    with pytest.raises(error) as e:
        format_text(text, "bad.mnv")
    assert e.value.span == where


# ---- any layout of a file formats to the same text ----------------------------------------------
_CANONICAL = {p: format_text(p.read_text(encoding="utf-8"), str(p)) for p in SHIPPED}
_UNITS = "|".join(re.escape(u) for u in sorted(units.UNITS, key=len, reverse=True))
_NUMBER_UNIT = re.compile(r"(\d) (?=(?:" + _UNITS + r")(?: |$))")
_PARTS = re.compile(r'("[^"]*")|(#.*)|([^"#]+)')


def _relayout(text: str, unit: str, spaces: list[int], glue: list[bool], blanks: list[int]) -> str:
    """The same file in another layout: `unit` per indentation level, runs of spaces between words,
    numbers glued to their units, more blank lines where there is one, and trailing blanks."""
    out = []
    for i, line in enumerate(text.split("\n")):
        depth = (len(line) - len(line.lstrip(" "))) // 4
        row = []
        for string, comment, code in _PARTS.findall(line.strip()):
            if code:
                if glue[i % len(glue)]:
                    code = _NUMBER_UNIT.sub(r"\1", code)
                code = re.sub(r"(?<=[^ ]) (?=[^ ])", lambda _: " " * spaces[i % len(spaces)], code)
            row.append(string or comment or code)
        out.append(unit * depth + "".join(row) + " " * (i % 3))
        if not line.strip():
            out.extend([""] * blanks[i % len(blanks)])
    return "\n".join(out)


@settings(max_examples=60, deadline=None, derandomize=True, database=None,
          suppress_health_check=[HealthCheck.too_slow])
@given(path=st.sampled_from(SHIPPED),
       unit=st.sampled_from(["  ", "   ", "    ", "\t", "      ", "        "]),
       spaces=st.lists(st.integers(1, 4), min_size=1, max_size=5),
       glue=st.lists(st.booleans(), min_size=1, max_size=5),
       blanks=st.lists(st.integers(0, 3), min_size=1, max_size=5))
def test_any_layout_of_a_shipped_file_formats_to_the_same_text(path, unit, spaces, glue, blanks):
    canonical = _CANONICAL[path]
    other = _relayout(canonical, unit, spaces, glue, blanks)
    assert model(parse(other, str(path))) == model(parse(canonical, str(path)))  # the same file, laid out anew
    assert format_text(other, str(path)) == canonical


# ---- the command --------------------------------------------------------------------------------
def _fmt(*args: str, cwd: Path, stdin: str | None = None) -> subprocess.CompletedProcess:
    return subprocess.run([sys.executable, "-m", "maneuver", "fmt", *args], cwd=cwd, capture_output=True, text=True,
                          input=stdin, timeout=300, env={**os.environ, "NO_COLOR": "1"})


def test_fmt_rewrites_checks_and_diffs(tmp_path):
    messy, tidy = tmp_path / "messy.mnv", tmp_path / "sub" / "tidy.mnv"
    tidy.parent.mkdir()
    messy.write_text(MESSY, encoding="utf-8")
    tidy.write_text(CANONICAL, encoding="utf-8")

    check = _fmt("--check", ".", cwd=tmp_path)
    assert check.returncode == 1
    assert "would reformat messy.mnv" in check.stderr and "tidy.mnv" not in check.stderr.replace("file(s)", "")
    assert "1 of 2 file(s) would be reformatted" in check.stderr
    diff = _fmt("--diff", "messy.mnv", cwd=tmp_path)
    assert diff.returncode == 0
    assert diff.stdout.startswith("--- messy.mnv\n+++ messy.mnv (formatted)\n")
    assert "\n-  hold 80km/h for 5  min     # held\n" in diff.stdout
    assert "\n+    hold 80 km/h for 5 min  # held\n" in diff.stdout
    assert "\n-# final\n\\ No newline at end of file\n" in diff.stdout
    assert messy.read_text(encoding="utf-8") == MESSY  # --check and --diff write nothing

    done = _fmt("messy.mnv", "sub", cwd=tmp_path)
    assert done.returncode == 0 and "reformatted messy.mnv" in done.stderr
    assert messy.read_text(encoding="utf-8") == CANONICAL
    assert _fmt("--check", ".", cwd=tmp_path).returncode == 0
    assert sorted(p.name for p in tmp_path.rglob("*")) == ["messy.mnv", "sub", "tidy.mnv"]  # no temporary left


def test_fmt_reads_stdin():
    proc = _fmt("-", cwd=ROOT, stdin=MESSY)
    assert proc.returncode == 0 and proc.stdout == CANONICAL


def test_fmt_refuses_a_broken_file_and_leaves_it_alone(tmp_path):
    bad = tmp_path / "bad.mnv"
    bad.write_text("step s:\n    hold 80 kmh for 5 s\n", encoding="utf-8")
    proc = _fmt("bad.mnv", "missing.mnv", cwd=tmp_path)
    assert proc.returncode == 2
    assert "bad.mnv:2:13: error: unknown unit 'kmh'\n        hold 80 kmh for 5 s\n" in proc.stderr
    assert "hint: did you mean 'km/h'?" in proc.stderr
    assert "error: missing.mnv: no such file or folder" in proc.stderr
    assert "Traceback" not in proc.stderr
    assert bad.read_text(encoding="utf-8") == "step s:\n    hold 80 kmh for 5 s\n"


def test_a_byte_order_mark_is_read_past_not_a_crash(tmp_path):
    # check accepts a file an editor saved with a BOM; fmt reads past it too (an internal error before)
    from maneuver.cli import main

    f = tmp_path / "bom.mnv"
    f.write_bytes(b'\xef\xbb\xbfsequence "x"\n')
    assert main(["fmt", "--check", str(f)]) == 0
    assert main(["fmt", str(f)]) == 0 and f.read_bytes() == b'\xef\xbb\xbfsequence "x"\n'  # already canonical
