"""Issue 15: every limit on an input is a located error that names it, and a matrix's errors are
at their place in regress.toml (docs/robustness.md). The fuzzing is in tests/test_fuzz_inputs.py.
"""

from __future__ import annotations

from pathlib import Path

import pytest

from maneuver.params.lab import Lab
from maneuver.cycles import parse_csv
from maneuver.dsl.parser import parse
from maneuver.errors import ConfigFileError, SourceError, SourceErrors, Span
from maneuver.params.vehicle import load_vehicle
from maneuver.plan import check_sequence
from maneuver.regress import batch as b
from maneuver.regress.matrix import load_matrix
from maneuver.sim import road_profile

ROOT = Path(__file__).resolve().parent.parent
SEQ = ROOT / "sequences"
VEH = ROOT / "vehicles"


def test_the_limits_are_each_a_located_error(tmp_path):
    """The example of each limit, refused at its place (the fuzzing reaches them only by chance)."""
    def nested(opener: str, depth: int, indent: str) -> str:
        return "step a:\n" + "".join(indent * (i + 1) + opener + "\n" for i in range(depth)) + \
            indent * (depth + 1) + "wait 1 s\n"

    for text, where, says in [
        # the 490 nested repeats (RecursionError) and 500 nested repeat until (VisitError):
        # at 4 spaces a level, the file is too big to read; at one space, too deep
        (nested("repeat 2:", 490, "    "), "s.mnv:1:1: error: the file has 488061 bytes", "MAX_SEQUENCE_BYTES"),
        (nested("repeat 2:", 400, " "), ":34:1: error: blocks nested more than 32 deep (limit MAX_NESTING)",
         "MAX_NESTING"),
        (nested("repeat until speed < 1 km/h at most 2:", 300, " "), ":34:1: error: blocks nested more than 32",
         "MAX_NESTING"),
        # the 100,000 '#' after a quantity (95 s): too big a file; 90,000: too long a line
        ("step a:\n    hold 50 km/h " + "#" * 100_000 + "\n", "s.mnv:1:1: error: the file has 100026 bytes",
         "MAX_SEQUENCE_BYTES"),
        ("step a:\n    hold 50 km/h " + "#" * 90_000 + "\n", ":2:10001: error: line 2 has 90017 characters",
         "MAX_LINE_CHARS"),
        ("".join(f"step s{i}:\n    wait 1 s\n" for i in range(1001)), ":2001:1: error: 1001 steps", "MAX_STEPS"),
    ]:
        with pytest.raises(SourceError) as e:
            parse(text, "s.mnv")
        assert where in str(e.value) and says in str(e.value)
    toml = tmp_path / "regress.toml"
    toml.write_text("x = " + "[" * 1000 + "]" * 1000 + "\n")
    with pytest.raises(SourceError, match=r"regress.toml:1:37: error: arrays or tables nested more than 32 deep"):
        load_matrix(toml)
    # 20,000 bad values on 20,000 lines: too many; 9,000: at most 20 errors printed, the rest counted
    toml.write_text(f'[[runs]]\nsequences = ["{SEQ}/coastdown.mnv"]\nvary = {{ cd = [\n'
                    + ",\n".join(['"x"'] * 20_000) + "] }\n")
    with pytest.raises(SourceError, match=r"an array of 20000 values: at most 10000 \(limit MAX_ARRAY_ITEMS\)"):
        load_matrix(toml)
    toml.write_text(f'[[runs]]\nsequences = ["{SEQ}/coastdown.mnv"]\nvary = {{ cd = [\n'
                    + ",\n".join(['"x"'] * 9_000) + "] }\n")
    with pytest.raises(SourceErrors) as many:
        load_matrix(toml)
    shown = str(many.value)
    assert shown.count(": error: ") == 20 and shown.endswith("8980 more errors not shown (limit MAX_ERRORS_SHOWN)")
    assert len(shown) < 10_000
    # a quoted field over csv's own limit, in a trace and in a profile
    big = '"' + "y\n" * 70_000 + '"'
    with pytest.raises(SourceError, match=r"trace.csv:\d+:1: error: "):
        parse_csv(f"time_s,speed_kmh\n0,0\n1,{big}\n", "trace.csv", "t")
    with pytest.raises(SourceError, match=r"trace.csv:3:1: error: not a finite number in this row"):
        parse_csv("time_s,speed_kmh\n0,0\ninf,5\n", "trace.csv", "t")
    with pytest.raises(SourceError, match=r"trace.csv:4:1: error: not a finite number in this row"):
        parse_csv("time_s,speed_kmh\n0,0\n1,5\nnan,5\n", "trace.csv", "t")


def test_the_same_error_is_rendered_once():
    e = ConfigFileError("f.toml", Span(1, 1, 1), "bad", source="x = 1\n")
    again = ConfigFileError("f.toml", Span(1, 1, 1), "bad", source="x = 1\n")
    assert SourceErrors([e, e, again]).render() == e.render()


def test_non_finite_numbers_are_refused_where_a_finite_one_is_meant(tmp_path):
    with pytest.raises(SourceError, match=r"s.mnv:2:10: error: the number 1e999 is too large"):
        parse("step a:\n    wait 1e999 s\n", "s.mnv")
    prof = tmp_path / "p.csv"
    prof.write_text("distance_m,bend_radius_m\n0,0\n10,inf\n")
    with pytest.raises(SourceError, match=r"p.csv:3:1: error: not a finite number in this row"):
        road_profile.load(prof)
    veh = tmp_path / "v.toml"
    veh.write_text((VEH / "sedan_1600.toml").read_text().replace("test_mass_kg = 1600.0", "test_mass_kg = nan"))
    with pytest.raises(SourceError, match=r"v.toml:\d+:\d+: error: mass.test_mass_kg: Input should be a finite number"):
        load_vehicle(veh)
    veh.write_text("x = " + "[" * 1000 + "]" * 1000 + "\n" + (VEH / "sedan_1600.toml").read_text())
    with pytest.raises(SourceError, match=r"v.toml:1:37: error: arrays or tables nested more than 32 deep"):
        load_vehicle(veh)
    matrix = tmp_path / "regress.toml"
    matrix.write_text(f'[[runs]]\nsequences = ["{SEQ}/coastdown.mnv"]\nvary = {{ cd = [0.3, inf] }}\n')
    with pytest.raises(SourceError, match=r"regress.toml:3:15: error: runs.0.vary.cd.1: Input should be a finite"):
        load_matrix(matrix)


def _lab() -> Lab:
    """The shipped sequences are outside these matrices' project folders: the lab allows them."""
    return Lab(allow=(str(SEQ),))


def _expand(path: Path):
    m, text = load_matrix(path)
    return b.expand(m, path.parent, str(path), text, lab=_lab())


def test_matrix_errors_carry_their_position(tmp_path):
    matrix = tmp_path / "regress.toml"
    matrix.write_text(f'name = "x"\n\n[[runs]]\nsequences = ["{SEQ}/coastdown.mnv"]\nvehicles = ["vehiches/*.toml"]\n')
    with pytest.raises(SourceError) as e:
        _expand(matrix)
    assert str(e.value).startswith(f"{matrix}:5:14: error: no vehicle file matches 'vehiches/*.toml' (in {tmp_path})")
    assert str(e.value).splitlines()[2] == "                 ^~~~~~~~~~~~~~~"
    twice = f'[[runs]]\nsequences = ["{SEQ}/coastdown.mnv"]\n\n[[runs]]\nsequences = ["{SEQ}/coastdown.mnv"]\n'
    matrix.write_text(twice)
    with pytest.raises(SourceError) as e:
        _expand(matrix)
    column = len('sequences = ["') + len(str(SEQ)) + 2  # at the file name in the second group's pattern
    assert str(e.value).startswith(f"{matrix}:5:{column}: error: the run 'coastdown' is in the matrix twice")
    matrix.write_text(f'[[runs]]\nsequences = ["{SEQ}/nothere.mnv"]\n')
    with pytest.raises(SourceError, match=r"regress.toml:2:15: error: no sequence file matches"):
        _expand(matrix)


def test_a_batch_of_too_many_runs_is_refused_at_the_study_that_passes_the_limit(tmp_path, monkeypatch):
    """All studies summed: each below the limit, together above it (the limit lowered to keep the
    test small: the check is the same)."""
    monkeypatch.setattr(b, "MAX_BATCH_RUNS", 10)
    matrix = tmp_path / "regress.toml"
    study = 'sample = { n = 6, seed = 1, test_mass_kg = "normal(1600, 15)" }\n'
    matrix.write_text(f'[[runs]]\nsequences = ["{SEQ}/coastdown.mnv"]\nvehicles = ["{VEH}/sedan_1600.toml"]\n{study}\n'
                      f'[[runs]]\nsequences = ["{SEQ}/coastdown.mnv"]\nvehicles = ["{VEH}/van_3300.toml"]\n{study}')
    assert len(_expand_first(matrix)) == 6
    with pytest.raises(SourceError, match=r"regress.toml:9:10: error: the batch has more than 10 runs with the 6 of "
                                          r"'coastdown__van_3300' \(limit MAX_BATCH_RUNS, all studies summed\)"):
        _expand(matrix)


def _expand_first(path: Path) -> list[str]:
    """The runs of the first group alone."""
    m, text = load_matrix(path)
    return b.expand(m.model_copy(update={"runs": m.runs[:1]}), path.parent, str(path), text, lab=_lab()).order


def test_a_fifo_a_folder_and_a_huge_file_are_refused_without_reading_them(tmp_path):
    """A FIFO would block a reader for ever and a huge file cost its size in memory: each is refused
    at once, located, for a sequence and for the files a sequence names."""
    import os
    import time

    from maneuver.limits import MAX_SEQUENCE_BYTES, MAX_TABLE_BYTES

    os.mkfifo(tmp_path / "fifo.mnv")
    (tmp_path / "folder.mnv").mkdir()
    with open(tmp_path / "huge.mnv", "wb") as f:  # sparse: 1 GB that costs nothing until read
        f.truncate(1 << 30)
    t0 = time.monotonic()
    out = {}
    for name in ("fifo.mnv", "folder.mnv", "huge.mnv"):
        with pytest.raises((SourceError, SourceErrors)) as e:
            check_sequence(tmp_path / name)
        out[name] = e.value.render()
    assert "1:1: error" in out["fifo.mnv"] and "not a regular file" in out["fifo.mnv"]
    assert "1:1: error" in out["folder.mnv"] and "not found" not in out["folder.mnv"]
    assert f"the file has {1 << 30} bytes: at most {MAX_SEQUENCE_BYTES} are read" in out["huge.mnv"]
    os.mkfifo(tmp_path / "trace.csv")
    seq = tmp_path / "s.mnv"
    seq.write_text(f'vehicle "{VEH / "compact_1l0_mt.toml"}"\nbench single_roller_2wd\nstep a:\n'
                   '    drive cycle "trace.csv"\n')
    with pytest.raises((SourceError, SourceErrors)) as e:
        check_sequence(seq)
    assert "trace.csv is not a regular file (a FIFO, a socket or a device)" in e.value.render()
    with open(tmp_path / "big.csv", "wb") as f:
        f.truncate(MAX_TABLE_BYTES + 1)
    seq.write_text(seq.read_text().replace("trace.csv", "big.csv"))
    with pytest.raises((SourceError, SourceErrors)) as e:
        check_sequence(seq)
    assert f"at most {MAX_TABLE_BYTES} are read (limit MAX_TABLE_BYTES)" in e.value.render()
    assert time.monotonic() - t0 < 60  # nothing waited for a writer (a hang would never get here)


@pytest.mark.parametrize("raw, where", [
    (b'sequence "x"\n\nstep a:\n    wait 1 s  # caf\xe9\n', "4:20: error: cannot read the file: not UTF-8 text: byte 0xe9"),
    (b'\xef\xbb\xbfsequence "x"\nstep a:\n    wait 1 s  # \xff\n',  # after a byte-order mark: counted in bytes, not columns
     "3:17: error: cannot read the file: not UTF-8 text: byte 0xff at byte 40")])
def test_invalid_utf8_is_located_at_its_line_and_column(tmp_path, raw, where):
    p = tmp_path / "bad.mnv"
    p.write_bytes(raw)
    with pytest.raises((SourceError, SourceErrors)) as e:
        check_sequence(p)
    assert e.value.render().startswith(f"{p}:{where}")


def test_crlf_line_ends_read_as_before(tmp_path):
    p = tmp_path / "crlf.mnv"
    p.write_bytes((f'vehicle "{VEH / "sedan_1600.toml"}"\nbench single_roller_2wd\nstep a:\n    wait 1 s\n')
                  .replace("\n", "\r\n").encode())
    plan = check_sequence(p)
    assert plan.sequence.steps[0].name == "a" and "\r" not in plan.sequence.source


def test_fmt_reads_within_the_limit_and_refuses_a_fifo(tmp_path):
    import os
    import subprocess
    import sys

    os.mkfifo(tmp_path / "f.mnv")
    proc = subprocess.run([sys.executable, "-m", "maneuver", "fmt", str(tmp_path / "f.mnv")], capture_output=True,
                          text=True, timeout=60)
    assert proc.returncode == 2 and "not a regular file" in proc.stderr and "Traceback" not in proc.stderr
    proc = subprocess.run([sys.executable, "-m", "maneuver", "fmt", "-"], input=b"#" * 300_000, capture_output=True,
                          timeout=60)
    assert proc.returncode == 2 and b"at most 100000 are read" in proc.stderr


def test_a_matrix_name_the_os_refuses_is_a_located_error(tmp_path):
    m = tmp_path / "regress.toml"
    m.write_text('name = "m"\n\n[[runs]]\nsequences = ["' + "x" * 300 + '.mnv"]\n')
    matrix, text = load_matrix(m)
    with pytest.raises(ConfigFileError) as e:
        b.expand(matrix, tmp_path, str(m), text)
    assert e.value.render().startswith(f"{m}:4:") and "no sequence file matches" in e.value.render()
