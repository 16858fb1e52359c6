"""Trust boundaries (docs/security.md), tried as an attacker would: a sequence, a matrix, a batch.json
or a worker's answer that tries to read, write or loosen what it must not. Each is refused with a
located error, and nothing is read or written outside the allowed places.
"""

from __future__ import annotations

import contextlib
import json
import os
import shutil
from pathlib import Path

import pytest

from maneuver.cli import main
from maneuver.errors import SourceErrors, printable, render
from maneuver.params.lab import Lab, load_lab
from maneuver.plan import check_sequence
from maneuver.plan.files import Roots, gate, OutsideRoots, owns_real_bench
from maneuver.regress import batch as b
from maneuver.regress.matrix import Matrix, RunGroup
from maneuver.regress.names import MARKER
from maneuver.regress.spec import RunSpec

ROOT = Path(__file__).resolve().parent.parent
SEDAN = ROOT / "vehicles" / "sedan_1600.toml"
CAN_2WD = ROOT / "src" / "maneuver" / "benches" / "can_2wd.toml"
SECRET = "hunter2-the-secret"
BODY = "step a:\n    wait 1 s\n"
SHORT = """step cd:
    shift neutral
    accelerate to 42 km/h
    coastdown from 40 km/h to 30 km/h in bands of 10 km/h
"""


def errors_of(seq: Path, **kw) -> str:
    with pytest.raises(SourceErrors) as e:
        check_sequence(seq, **kw)
    return e.value.render()


@pytest.fixture
def outside(tmp_path) -> Path:
    """A folder beside the project, holding a valid vehicle and a secret: a sequence may read neither."""
    d = tmp_path / "outside"
    d.mkdir()
    shutil.copy(SEDAN, d / "car.toml")
    (d / "secret.toml").write_text(f'password = "{SECRET}"\n')
    return d


@pytest.fixture
def project(tmp_path) -> Path:
    d = tmp_path / "project"
    (d / "seqs").mkdir(parents=True)
    return d


# ---- 1. where files may come from ----------------------------------------------------------------
def test_an_absolute_path_outside_is_refused_at_its_position(project):
    seq = project / "s.mnv"
    seq.write_text('vehicle "/etc/passwd"\nbench single_roller_2wd\n' + BODY)
    text = errors_of(seq)
    assert text.startswith(f"{seq}:1:9: error: vehicle file '/etc/passwd' is outside the allowed folders")
    assert "a sequence reads files only inside its project folder" in text
    assert "root:" not in text  # not a byte of the file is shown: it was never read


@pytest.mark.parametrize("statement, col", [
    ('    change car "{p}"\n', 16), ('    drive cycle "{p}"\n', 17), ('    set road profile "{p}"\n', 22)])
def test_every_file_a_statement_names_goes_through_the_gate(project, outside, statement, col):
    seq = project / "s.mnv"
    seq.write_text(f'vehicle "{SEDAN}"\nbench single_roller_2wd\nstep a:\n'
                   + statement.format(p="../outside/secret.toml"))
    text = errors_of(seq)
    assert f"{seq}:4:{col}: error: " in text and "is outside the allowed folders" in text
    assert SECRET not in text


def test_climbing_out_with_dotdot_is_refused_and_a_marker_widens_the_project(project, outside):
    seq = project / "seqs" / "s.mnv"
    shutil.copy(SEDAN, project / "car.toml")
    seq.write_text('vehicle "../car.toml"\nbench single_roller_2wd\n' + BODY)
    assert "vehicle file '../car.toml' is outside the allowed folders" in errors_of(seq)
    (project / ".maneuver").write_text("")  # the project's top: the sequence may read up to it
    assert check_sequence(seq).vehicle.name
    seq.write_text('vehicle "../../outside/car.toml"\nbench single_roller_2wd\n' + BODY)  # but not above it
    assert "is outside the allowed folders" in errors_of(seq)


def test_a_symlink_out_of_the_project_is_refused_and_allow_path_admits_it(project, outside):
    (project / "car.toml").symlink_to(outside / "car.toml")
    seq = project / "s.mnv"
    seq.write_text('vehicle "car.toml"\nbench single_roller_2wd\n' + BODY)
    text = errors_of(seq)
    assert "vehicle file 'car.toml' is outside the allowed folders: " in text and str(outside) not in text
    assert check_sequence(seq, lab=Lab(allow=(str(outside),))).vehicle.name  # the operator's --allow-path
    assert main(["check", str(seq), "--allow-path", str(outside)]) == 0
    assert main(["check", str(seq)]) == 2


def test_the_gate_is_one_function_other_readers_call(project, outside):
    roots = Roots.of(project / "s.mnv")
    assert gate("x.mnv", project, roots, "sequence") == project / "x.mnv"
    with pytest.raises(OutsideRoots, match="sequence '../outside/a.mnv' is outside"):
        gate("../outside/a.mnv", project, roots, "sequence")


def test_a_file_that_is_not_toml_or_csv_is_described_never_printed(project, tmp_path):
    (project / "notes.txt").write_text(f"the password is {SECRET}\n")
    (project / "notes.csv").write_text(f"the password is {SECRET}\n")
    seq = project / "s.mnv"
    seq.write_text('vehicle "notes.txt"\nbench single_roller_2wd\n' + BODY)
    text = errors_of(seq)
    assert "notes.txt:1:5: error: not valid TOML" in text and SECRET not in text
    seq.write_text(f'vehicle "{SEDAN}"\nbench single_roller_2wd\nstep a:\n    drive cycle "notes.csv"\n')
    text = errors_of(seq)
    assert "a trace needs a header" in text and SECRET not in text
    # nor does a batch keep it: batch.json and junit.xml describe the file, never quote it
    seq.write_text('vehicle "notes.txt"\nbench single_roller_2wd\n' + BODY)
    assert main(["regress", str(seq), "--out", str(tmp_path / "out"), "--quiet"]) == 2
    for name in ("batch.json", "junit.xml", "summary.txt"):
        assert SECRET not in (tmp_path / "out" / name).read_text(), name


def test_a_toml_file_with_a_mistake_still_shows_its_line(project):
    (project / "car.toml").write_text(SEDAN.read_text().replace("f0_N = 142.0", "f0_N = 142.0 N"))
    seq = project / "s.mnv"
    seq.write_text('vehicle "car.toml"\nbench single_roller_2wd\n' + BODY)
    assert "    f0_N = 142.0 N\n" in errors_of(seq)


def test_a_matrix_names_files_only_inside_its_project(project, outside, tmp_path):
    shutil.copy(ROOT / "sequences" / "coastdown.mnv", outside / "c.mnv")
    matrix = project / "regress.toml"
    matrix.write_text('name = "m"\n\n[[runs]]\nsequences = ["../outside/c.mnv"]\n')
    assert main(["regress", str(matrix), "--out", str(tmp_path / "out"), "--dry-run"]) == 2
    from maneuver.regress.matrix import load_matrix

    m, text = load_matrix(matrix)
    with pytest.raises(Exception) as e:
        b.expand(m, project, str(matrix), text)
    assert render(e.value).startswith(f"{matrix}:4:15: error: sequence file '../outside/c.mnv' is outside")
    (project / "notes.txt").write_text(f"{SECRET}\n")  # inside, but not a sequence: never parsed, never quoted
    matrix.write_text('name = "m"\n\n[[runs]]\nsequences = ["notes.txt"]\n')
    m, text = load_matrix(matrix)
    with pytest.raises(Exception) as e:
        b.expand(m, project, str(matrix), text)
    assert "does not end in .mnv" in render(e.value) and SECRET not in render(e.value)


@pytest.mark.parametrize("pattern", ["{outside}/*.mnv", "../outside/*", "*/../../outside/c*", "seqs/../../outside/*"])
def test_a_matrix_pattern_lists_nothing_outside_and_names_nothing_found_there(project, outside, tmp_path, pattern):
    from maneuver.regress.matrix import load_matrix

    shutil.copy(ROOT / "sequences" / "coastdown.mnv", outside / "hidden_name_42.mnv")
    (project / "seqs" / "a.mnv").write_text('sequence "a"\n' + BODY)
    matrix = project / "regress.toml"
    matrix.write_text(f'name = "m"\n\n[[runs]]\nsequences = ["{pattern.format(outside=outside)}"]\n')
    m, text = load_matrix(matrix)
    with pytest.raises(Exception) as e:
        b.expand(m, project, str(matrix), text)
    message = render(e.value)
    assert message.startswith(f"{matrix}:4:") and "pattern" in message
    assert "hidden_name_42" not in message and "car.toml" not in message and "secret" not in message


def test_a_pattern_through_a_link_inside_leading_out_matches_nothing_there(project, outside):
    from maneuver.regress.matrix import load_matrix

    shutil.copy(ROOT / "sequences" / "coastdown.mnv", outside / "hidden_name_42.mnv")
    (project / "seqs" / "link.mnv").symlink_to(outside / "hidden_name_42.mnv")
    matrix = project / "regress.toml"
    matrix.write_text('name = "m"\n\n[[runs]]\nsequences = ["seqs/*.mnv"]\n')
    m, text = load_matrix(matrix)
    with pytest.raises(Exception) as e:
        b.expand(m, project, str(matrix), text)
    message = render(e.value)
    assert "no sequence file matches 'seqs/*.mnv'" in message and "hidden_name_42" not in message


def test_no_matrix_error_tells_whether_a_file_outside_exists(project, outside):
    """Through a link inside whose target is outside, and by a plain path outside: the same words
    whether the file is there or not (a pattern with [a-m] could otherwise spell out its name)."""
    from maneuver.regress.matrix import load_matrix

    shutil.copy(ROOT / "sequences" / "coastdown.mnv", outside / "salary.mnv")
    (project / "seqs" / "a.mnv").write_text('sequence "a"\n' + BODY)
    (project / "hole").mkdir()
    (project / "hole" / "l").symlink_to(outside)
    said = {}
    for pattern in ("hole/*/salary.mnv", "hole/*/nothing.mnv", "hole/*/s[a-m]*", "hole/*/x[a-m]*",
                    "../outside/salary.mnv", "../outside/nothing.mnv", str(outside / "salary.mnv")):
        matrix = project / "regress.toml"
        matrix.write_text(f'name = "m"\n\n[[runs]]\nsequences = ["{pattern}"]\n')
        m, text = load_matrix(matrix)
        with pytest.raises(Exception) as e:
            b.expand(m, project, str(matrix), text)
        said[pattern] = render(e.value).split("\n")[0].replace(pattern, "P")  # (the caret is as long as the pattern)
        assert "salary" not in said[pattern].replace("P", "")
    assert said["hole/*/salary.mnv"] == said["hole/*/nothing.mnv"] == said["hole/*/s[a-m]*"] == said["hole/*/x[a-m]*"]
    assert said["../outside/salary.mnv"] == said["../outside/nothing.mnv"]
    assert "is outside the allowed folders" in said[str(outside / "salary.mnv")]


def test_a_did_you_mean_never_lists_a_folder_outside(project, outside):
    (outside / "passwd.mnv").write_text('sequence "x"\n')
    deep = project / "p1" / "a" / "b"
    deep.mkdir(parents=True)
    (project / "l").symlink_to(deep)  # l/../.. is the project textually, but p1 on disk
    seq = project / "s.mnv"
    rel = os.path.relpath(outside, project)
    seq.write_text(f'use "l/../../{rel}/passwdd.mnv"\nvehicle "{SEDAN}"\nbench single_roller_2wd\n' + BODY)
    with pytest.raises(Exception) as e:
        check_sequence(seq)
    assert "passwd.mnv" not in render(e.value)


def test_the_language_server_follows_no_use_outside_the_allowed_folders(project, outside):
    from maneuver.lang.define import defined, definition

    (outside / "lib.mnv").write_text("procedure secret_proc:\n    wait 1 s\n")
    (outside / "notes.txt").write_text("step hidden_step:\n")
    seq = project / "s.mnv"
    text = f'use "{outside / "lib.mnv"}"\nuse "{outside / "notes.txt"}"\nvehicle "/etc/passwd"\n' + BODY
    seq.write_text(text)
    assert defined(text, seq, "procedure") == []
    assert definition(text, 2, 11, seq) == []  # on the vehicle's string: not offered
    assert all(definition(text, 0, c, seq) == [] for c in (6, 12))
    (project / "lib.mnv").write_text("procedure mine:\n    wait 1 s\n")
    own = 'use "lib.mnv"\n' + BODY
    assert [name for name, *_ in defined(own, seq, "procedure")] == ["mine"]


# ---- 2. safety is the lab's ----------------------------------------------------------------------
def loose_can_bench(folder: Path) -> Path:
    """A sequence's own bench file: a real interface, a 400 km/h limit, a safety stop at 399."""
    text = CAN_2WD.read_text().replace('interface = "udp_multicast"', 'interface = "socketcan"')
    text = text.replace("speed_limit_kmh = 200.0", "speed_limit_kmh = 400.0")
    text = text.replace("speed_kmh = { warn = 180.0, stop = 195.0 }", "speed_kmh = { stop = 399.0 }")
    (folder / "my.toml").write_text(text)
    return folder / "my.toml"


def test_a_sequences_own_bench_file_with_loose_limits_is_refused(project):
    loose_can_bench(project)
    seq = project / "s.mnv"
    seq.write_text(f'vehicle "{SEDAN}"\nbench "my.toml"\nstep a:\n    accelerate to 380 km/h\n')
    text = errors_of(seq)
    assert text.startswith(f"{seq}:2:7: error: bench file 'my.toml' is outside the allowed folders")
    assert "a sequence names a bench of the lab's" in text
    assert "380 km/h" not in text  # it never got as far as the bench: no limit of that file counts


def test_a_real_bench_is_used_only_when_the_lab_or_the_command_line_says_so(project, tmp_path):
    seq = project / "s.mnv"
    seq.write_text(f'vehicle "{SEDAN}"\nbench can_2wd\nstep a:\n    shift neutral\n    accelerate to 30 km/h\n')
    assert "'can_2wd' is a real bench (can): it is used only when the command line names it" in errors_of(seq)
    assert check_sequence(seq, bench="can_2wd").bench.kind == "can"  # --bench can_2wd
    assert check_sequence(seq, lab=Lab(real_benches=("can_2wd",))).bench.kind == "can"  # the lab's config
    # a lab's benches folder is the lab's word too, with the bench's own limits
    lab_benches = tmp_path / "lab"
    lab_benches.mkdir()
    loose_can_bench(lab_benches)
    seq.write_text(f'vehicle "{SEDAN}"\nbench my\nstep a:\n    shift neutral\n    accelerate to 30 km/h\n')
    assert check_sequence(seq, lab=Lab(benches=(str(lab_benches),))).bench.can.interface == "socketcan"


def test_the_labs_limits_tighten_and_never_loosen(project, tmp_path):
    seq = project / "s.mnv"
    seq.write_text(f'vehicle "{SEDAN}"\nbench single_roller_2wd\nstep a:\n    shift neutral\n'
                   "    accelerate to 120 km/h\n")
    limits = tmp_path / "limits.toml"
    limits.write_text("speed_limit_kmh = 100.0\n\n[safety]\nspeed_kmh = { stop = 90.0 }\n")
    text = errors_of(seq, lab=Lab(limits=str(limits)))
    assert f"{seq}:5:19: error: the target speed 120 km/h exceeds the lab's safety limit ('stop', {limits}) of " \
           "90 km/h" in text
    limits.write_text("speed_limit_kmh = 100.0\n")
    text = errors_of(seq, lab=Lab(limits=str(limits)))
    assert f"{seq}:5:19: error: the target speed 120 km/h exceeds the lab's speed limit ({limits}) of 100 km/h" in text
    assert main(["check", str(seq), "--limits", str(limits)]) == 2
    limits.write_text("speed_limit_kmh = 400.0\n\n[safety]\nspeed_kmh = { stop = 399.0 }\n")  # looser: no effect
    plan = check_sequence(seq, lab=Lab(limits=str(limits)))
    assert plan.bench.machine.speed_limit_kmh == 200.0 and plan.bench.safety.speed_kmh.stop == 399.0
    seq.write_text(seq.read_text().replace("120 km/h", "210 km/h"))
    assert "exceeds the bench's speed limit of 200 km/h" in errors_of(seq, lab=Lab(limits=str(limits)))


def test_a_limits_file_that_is_wrong_is_a_located_error(project, tmp_path):
    seq = project / "s.mnv"
    seq.write_text(f'vehicle "{SEDAN}"\nbench single_roller_2wd\n' + BODY)
    limits = tmp_path / "limits.toml"
    limits.write_text("speed_limit_kmh = -5.0\n")
    assert f"{limits}:1:19: error: speed_limit_kmh = -5.0 is out of range" in errors_of(seq, lab=Lab(limits=str(limits)))


def test_the_lab_comes_from_the_users_config_file(tmp_path, monkeypatch):
    conf = tmp_path / "conf" / "lab.toml"
    conf.parent.mkdir()
    conf.write_text('benches = ["benches"]\nlimits = "limits.toml"\nreal_benches = ["rig3"]\n'
                    'allow_paths = ["/data/traces"]\n')
    monkeypatch.setenv("MANEUVER_CONFIG", str(conf))
    lab = load_lab()
    assert lab.benches == (str(conf.parent / "benches"),) and lab.limits == str(conf.parent / "limits.toml")
    assert lab.real_benches == ("rig3",) and lab.allow == ("/data/traces",)
    cli = load_lab(allow=[tmp_path], benches=tmp_path / "b", limits=None)  # the command line adds, and wins
    assert cli.allow == ("/data/traces", str(tmp_path)) and cli.benches == (str(tmp_path / "b"),)


def test_the_command_line_reads_the_lab_config_and_its_flags(tmp_path, monkeypatch):
    seq = tmp_path / "s.mnv"
    seq.write_text(f'vehicle "{SEDAN}"\nbench can_2wd\n' + BODY)
    assert main(["check", str(seq)]) == 2
    conf = tmp_path / "lab.toml"
    conf.write_text('real_benches = ["can_2wd"]\n')
    monkeypatch.setenv("MANEUVER_CONFIG", str(conf))
    assert main(["check", str(seq)]) == 0
    (tmp_path / "lab").mkdir()
    shutil.copy(ROOT / "src" / "maneuver" / "benches" / "single_roller_2wd.toml", tmp_path / "lab" / "rig3.toml")
    seq.write_text(f'vehicle "{SEDAN}"\nbench rig3\n' + BODY)
    assert main(["check", str(seq)]) == 2
    assert main(["check", str(seq), "--benches", str(tmp_path / "lab")]) == 0


# ---- 3. batch folders ----------------------------------------------------------------------------
def test_a_sequence_named_dots_gets_no_run_id(tmp_path):
    seq = tmp_path / "...mnv"
    seq.write_text(f'vehicle "{SEDAN}"\nbench single_roller_2wd\n' + BODY)
    with pytest.raises(b.BatchError, match=r"the run id '\.\.' cannot name a folder"):
        b.expand(Matrix(runs=[RunGroup(sequences=[str(seq)])]), tmp_path)
    assert main(["regress", str(seq), "--out", str(tmp_path / "out"), "--quiet"]) == 2
    assert not (tmp_path / "out").exists()


def test_run_gives_a_sequence_named_dots_no_default_folder(tmp_path, monkeypatch):
    monkeypatch.chdir(tmp_path)
    (tmp_path / "runs").mkdir()
    (tmp_path / "result.json").write_text("mine")  # what runs/.. would have cleared
    (tmp_path / "...mnv").write_text(f'vehicle "{SEDAN}"\nbench single_roller_2wd\n' + BODY)
    assert main(["run", "...mnv", "--quiet"]) == 2
    assert (tmp_path / "result.json").read_text() == "mine"


@pytest.mark.parametrize("rid", ["../../escaped", "..", "a/b", "x\x1b[2Jy", ""])
def test_a_crafted_batch_json_cannot_lead_a_rerun_outside(tmp_path, rid):
    folder = tmp_path / "batch" / "deep"
    folder.mkdir(parents=True)
    seq = tmp_path / "s.mnv"
    seq.write_text(f'vehicle "{SEDAN}"\nbench single_roller_2wd\n' + SHORT)
    spec = RunSpec(rid, str(seq)).record()
    (folder / "batch.json").write_text(json.dumps({"schema": "maneuver.batch/1", "name": "x", "runs": [
        {"id": rid, "spec": spec, "verdict": "failed", "message": ""}]}))
    with pytest.raises(b.BatchError, match="cannot name a folder"):
        b.rerun_plan(folder)
    assert main(["regress", "--rerun-failed", str(folder), "--out", str(tmp_path / "again"), "--quiet"]) == 2
    assert not (tmp_path / "escaped").exists() and not (tmp_path / "again").exists()


def test_a_matrix_named_to_climb_out_is_refused(tmp_path, monkeypatch):
    monkeypatch.chdir(tmp_path)
    (tmp_path / "regress.toml").write_text('name = "../../escaped"\n\n[[runs]]\nsequences = ["s.mnv"]\n')
    (tmp_path / "s.mnv").write_text(f'vehicle "{SEDAN}"\nbench single_roller_2wd\n' + SHORT)
    assert main(["regress", "regress.toml", "--quiet"]) == 2
    assert not (tmp_path.parent.parent / "escaped").exists() and not (tmp_path / "runs").exists()


def test_a_matrix_cannot_write_its_database_outside(tmp_path, capsys):
    (tmp_path / "p").mkdir()
    matrix = tmp_path / "p" / "regress.toml"
    matrix.write_text('name = "m"\ndb = "../elsewhere.sqlite"\n\n[[runs]]\nsequences = ["s.mnv"]\n')
    (tmp_path / "p" / "s.mnv").write_text(f'vehicle "{SEDAN}"\nbench single_roller_2wd\n' + SHORT)
    assert main(["regress", str(matrix), "--out", str(tmp_path / "out"), "--quiet"]) == 2
    assert f"{matrix}:2:6: error: results database '../elsewhere.sqlite' is outside" in capsys.readouterr().err
    assert not (tmp_path / "elsewhere.sqlite").exists() and not (tmp_path / "out").exists()


def test_a_crafted_batch_json_cannot_name_a_file_outside_as_a_vehicle(tmp_path, outside):
    folder = tmp_path / "project" / "runs" / "batch"  # the batch in its project, beside the sequence
    folder.mkdir(parents=True)
    (tmp_path / "project" / ".maneuver").write_text("")
    seq = tmp_path / "project" / "s.mnv"
    seq.write_text(f'vehicle "{SEDAN}"\nbench single_roller_2wd\n' + SHORT)
    spec = RunSpec("s", str(seq), vehicle=str(outside / "secret.toml")).record()
    (folder / "batch.json").write_text(json.dumps({"schema": "maneuver.batch/1", "name": "x", "runs": [
        {"id": "s", "spec": spec, "verdict": "failed", "message": ""}]}))
    with pytest.raises(b.BatchError, match="vehicle file '.*secret.toml' is outside the allowed folders"):
        b.rerun_plan(folder)


@pytest.mark.parametrize("files", [{"../../evil.txt": b"x"}, {"/tmp/evil.txt": b"x"}, {".maneuver-batch": b"x"},
                                   {"a\x00b": b"x"}, {"..": b"x"}, {"ok.txt": "not bytes"}])
def test_hostile_worker_output_is_refused_and_written_nowhere(tmp_path, files):
    out = tmp_path / "batch" / "out"
    spec = RunSpec("r1", str(tmp_path / "s.mnv"))
    plan = b.Planned(["r1"], [spec], {})
    merge = b._Merge(plan, b.BatchOptions(out=out))
    b._clear_folder(out)
    answer = {"id": "r1", "verdict": "passed", "message": "", "files": {"result.json": b"{}", **files},
              "duration_s": 1.0, "wall_s": 1.0}
    merge.done(answer, spec)  # as the Dask executor hands it over: the run it asked for
    rec = merge.records["r1"]
    assert rec["verdict"] == "error" and rec["message"].startswith("the worker's answer was refused")
    assert not (out / "runs" / "r1").exists() and not (tmp_path / "evil.txt").exists()
    merge.done({**answer, "id": "../r2", "files": {}}, spec)  # an answer for another run
    assert "for another run" in merge.records["r1"]["message"]


def test_regress_refuses_an_out_folder_it_did_not_make(tmp_path):
    out = tmp_path / "precious"
    (out / "runs").mkdir(parents=True)
    (out / "runs" / "thesis.tex").write_text("years of work")
    seq = tmp_path / "s.mnv"
    seq.write_text(f'vehicle "{SEDAN}"\nbench single_roller_2wd\n' + SHORT)
    assert main(["regress", str(seq), "--out", str(out), "--quiet"]) == 2
    assert (out / "runs" / "thesis.tex").read_text() == "years of work"
    fresh = tmp_path / "fresh"
    assert main(["regress", str(seq), "--out", str(fresh), "--quiet"]) == 0
    assert (fresh / MARKER).is_file()
    assert main(["regress", str(seq), "--out", str(fresh), "--quiet"]) == 0  # its own folder: cleared, reused


# ---- 4. text that reaches a terminal -------------------------------------------------------------
def test_escape_sequences_are_shown_escaped_with_the_caret_under_the_culprit(tmp_path):
    seq = tmp_path / "s.mnv"
    seq.write_text("vehicle none\nbench single_roller_2wd\n# \x1b[2J\x1b[H all is well\nstep a:\n"
                   "    wait 1 s  \x1b[8m oops\n")
    text = errors_of_any(seq)
    assert "\x1b" not in text and "\\x1b" in text
    head, line, caret = text.splitlines()[:3]
    assert head == f"{seq}:5:15: error: unexpected character '\\x1b'"
    assert line == "        wait 1 s  \\x1b[8m oops"
    assert caret.index("^") == line.index("\\x1b")
    assert printable("bell\x07 and \u202e") == "bell\\x07 and \\u202e"  # also the bidi overrides


def errors_of_any(seq: Path) -> str:
    with pytest.raises(Exception) as e:
        check_sequence(seq)
    return render(e.value)


def test_a_byte_order_mark_is_accepted_in_a_sequence_a_vehicle_and_a_trace(tmp_path):
    bom = "\ufeff"
    (tmp_path / "car.toml").write_text(bom + (ROOT / "vehicles" / "compact_1l0_mt.toml").read_text(), encoding="utf-8")
    (tmp_path / "t.csv").write_text(bom + "time_s,speed_kmh\n0,0\n5,10\n10,0\n", encoding="utf-8")
    seq = tmp_path / "s.mnv"
    seq.write_text(bom + 'vehicle "car.toml"\nbench single_roller_2wd\nstep a:\n    drive cycle "t.csv"\n',
                   encoding="utf-8")
    assert check_sequence(seq).vehicle.name
    seq.write_text(bom + "vehicle none\nbench warp\n", encoding="utf-8")  # line 1's columns are the text's
    assert f"{seq}:2:7: error: unknown bench 'warp'" in errors_of(seq)


# ---- 5. a Dask cluster with TLS ------------------------------------------------------------------
def _certificates(folder: Path) -> dict:
    """A self-signed CA and one certificate it signs for localhost (scheduler, workers and client)."""
    import subprocess

    def ssl(*args):
        subprocess.run(["openssl", *args], cwd=folder, check=True, capture_output=True)

    ssl("req", "-x509", "-newkey", "rsa:2048", "-nodes", "-keyout", "ca.key", "-out", "ca.pem", "-days", "2",
        "-subj", "/CN=maneuver-test-ca")
    ssl("req", "-newkey", "rsa:2048", "-nodes", "-keyout", "node.key", "-out", "node.csr", "-subj", "/CN=localhost")
    (folder / "ext.cnf").write_text("subjectAltName=DNS:localhost,IP:127.0.0.1\n")
    ssl("x509", "-req", "-in", "node.csr", "-CA", "ca.pem", "-CAkey", "ca.key", "-CAcreateserial", "-out",
        "node.pem", "-days", "2", "-extfile", "ext.cnf")
    return {"ca": str(folder / "ca.pem"), "cert": str(folder / "node.pem"), "key": str(folder / "node.key")}


def test_a_batch_runs_on_a_tls_cluster_and_a_plain_client_is_refused(tmp_path):
    distributed = pytest.importorskip("distributed")
    if shutil.which("openssl") is None:
        pytest.skip("no openssl to make the test's certificates")
    from distributed.security import Security

    tls = _certificates(tmp_path)
    sec = Security(tls_ca_file=tls["ca"], tls_client_cert=tls["cert"], tls_client_key=tls["key"],
                   tls_scheduler_cert=tls["cert"], tls_scheduler_key=tls["key"], tls_worker_cert=tls["cert"],
                   tls_worker_key=tls["key"], require_encryption=True)
    seq = tmp_path / "s.mnv"
    seq.write_text(f'vehicle "{SEDAN}"\nbench single_roller_2wd\n' + SHORT)
    assert main(["regress", str(seq), "--out", str(tmp_path / "local"), "--quiet", "--workers", "1"]) == 0
    with distributed.LocalCluster(n_workers=1, threads_per_worker=1, processes=True, dashboard_address=None,
                                  silence_logs=40, security=sec, protocol="tls://", host="127.0.0.1") as cluster:
        address = cluster.scheduler_address
        assert address.startswith("tls://")
        out = tmp_path / "tls"
        assert main(["regress", str(seq), "--out", str(out), "--quiet", "--cluster", address, "--tls-ca", tls["ca"],
                     "--tls-cert", tls["cert"], "--tls-key", tls["key"]]) == 0
        assert (out / "batch.json").read_bytes() == (tmp_path / "local" / "batch.json").read_bytes()
        # without certificates the batch is refused before it starts; over tcp:// the scheduler refuses it
        assert main(["regress", str(seq), "--out", str(tmp_path / "no"), "--quiet", "--cluster", address]) == 2
        assert not (tmp_path / "no").exists()
        from maneuver.regress import executors

        plain = address.replace("tls://", "tcp://")
        old, executors.CONNECT_TIMEOUT_S = executors.CONNECT_TIMEOUT_S, 3.0
        try:
            assert main(["regress", str(seq), "--out", str(tmp_path / "plain"), "--quiet", "--cluster", plain]) == 2
        finally:
            executors.CONNECT_TIMEOUT_S = old


def test_certificates_for_a_plain_address_or_missing_files_are_refused(tmp_path):
    from maneuver.errors import ManeuverError
    from maneuver.regress.executors import cluster_security

    assert cluster_security("tcp://h:1", None) is None
    with pytest.raises(ManeuverError, match="the address is not tls://"):
        cluster_security("tcp://h:1", {"ca": "a"})
    with pytest.raises(ManeuverError, match="needs --tls-cert, --tls-key"):
        cluster_security("tls://h:1", {"ca": "a"})
    with pytest.raises(ManeuverError, match="no such certificate file"):
        cluster_security("tls://h:1", {"ca": "a", "cert": "b", "key": "c"})


def test_a_used_file_outside_the_project_is_refused_and_not_echoed(tmp_path):
    # `use` goes through the same gate as every other file a sequence names: an absolute path, a
    # climb out of the project and a link to a secret are refused at the use, and nothing is quoted
    from maneuver.errors import SourceErrors
    from maneuver.plan import check_sequence

    project, outside = tmp_path / "project", tmp_path / "outside"
    project.mkdir()
    outside.mkdir()
    (project / ".maneuver").write_text("")
    (outside / "lib.mnv").write_text("procedure p():\n    SECRETLINE here\n")
    (project / "link.mnv").symlink_to(outside / "lib.mnv")
    for name in (str(outside / "lib.mnv"), "../outside/lib.mnv", "link.mnv"):
        seq = project / "s.mnv"
        seq.write_text(f'use "{name}"\nvehicle "{ROOT / "vehicles" / "sedan_1600.toml"}"\nstep s:\n    p()\n')
        with pytest.raises(SourceErrors) as e:
            check_sequence(seq)
        text = str(e.value)
        assert f"{seq}:1:5: error: used file '{name}' is outside the allowed folders" in text, text
        assert "SECRETLINE" not in text


def test_a_crafted_rerun_names_no_sequence_from_elsewhere_and_no_real_bench(tmp_path):
    # batch.json is untrusted when read back: a sequence outside the batch's project and a CAN
    # bench the lab never listed are refused before anything runs
    import json

    from maneuver.regress.batch import BatchError, rerun_plan

    batch = tmp_path / "project" / "runs" / "nightly"
    batch.mkdir(parents=True)
    (tmp_path / "project" / "regress.toml").write_text('name = "n"\n')
    (tmp_path / "elsewhere.mnv").write_text('sequence "x"\n')
    ok = tmp_path / "project" / "s.mnv"
    ok.write_text('sequence "x"\n')
    cases = ((str(tmp_path / "elsewhere.mnv"), None, "is outside the allowed folders"),
             (str(ok), "can_2wd", "names a real bench (can_2wd)"))
    for sequence, bench, said in cases:
        run = {"id": "s", "verdict": "failed",
               "spec": {"id": "s", "sequence": sequence, "vehicle": None, "bench": bench}}
        (batch / "batch.json").write_text(json.dumps({"schema": "maneuver.batch/1", "name": "n", "runs": [run]}))
        (batch / ".maneuver-batch").write_text("")
        with pytest.raises(BatchError) as e:
            rerun_plan(batch)
        assert said in str(e.value), str(e.value)


def test_a_real_bench_is_the_labs_by_one_rule_for_a_sequence_and_a_rerun(tmp_path):
    """Listed in real_benches, or a file in the lab's benches folder: the same answer whoever asks."""
    rig = tmp_path / "lab_benches" / "rig3.toml"
    rig.parent.mkdir()
    rig.write_text(CAN_2WD.read_text())
    elsewhere = tmp_path / "rig4.toml"
    elsewhere.write_text(CAN_2WD.read_text())
    lab = Lab(benches=(str(rig.parent),), real_benches=("can_2wd",))
    assert owns_real_bench(lab, "rig3", rig) and owns_real_bench(lab, "can_2wd", CAN_2WD)
    assert not owns_real_bench(lab, "rig4.toml", elsewhere) and not owns_real_bench(Lab(), "can_2wd", CAN_2WD)
    (rig.parent / "link.toml").symlink_to(elsewhere)  # a link in the folder to a file outside it
    assert not owns_real_bench(lab, "link", rig.parent / "link.toml")


def test_a_vehicles_name_reaches_the_terminal_escaped_and_a_long_line_is_cut(tmp_path):
    # a name from a file is text for a terminal too: its escape sequences shown, its markup inert;
    # and an error's echoed line is cut around the error, its caret still under it
    from maneuver.cli import main
    from maneuver.errors import SequenceSyntaxError, Span

    car = tmp_path / "car.toml"
    car.write_text(SEDAN.read_text().replace('name = "', 'name = "\\u001b[2J[red]x[/] ', 1))
    seq = tmp_path / "s.mnv"
    seq.write_text(f'vehicle "car.toml"\nbench single_roller_2wd\nstep s:\n    shift neutral\n    wait 1 s\n')
    out = tmp_path / "out.txt"
    with out.open("w") as f, contextlib.redirect_stdout(f):
        assert main(["run", str(seq), "--out", str(tmp_path / "o"), "--no-tui", "--no-db"]) == 0
    text = out.read_text()
    assert "\x1b[2J" not in text and "\\x1b[2J[red]x[/]" in text
    line = "    hold 50 km/h for 1 s # " + "x" * 5000 + "!" + "y" * 5000
    col = line.index("!") + 1
    shown = SequenceSyntaxError("l.mnv", Span(2, col, 1), "here", source="step s:\n" + line + "\n").render()
    echo, caret = shown.splitlines()[1:3]
    assert len(echo) < 220 and echo[caret.index("^")] == "!"
