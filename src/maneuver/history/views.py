"""The text `maneuver history` prints: one function per command, from query.py's data."""

from __future__ import annotations

from pathlib import Path

from maneuver.history import query as q
from maneuver.history.render import change, table, trend_png


def _n(count: int, what: str) -> str:
    return f"{count} {what}{'' if count == 1 else 's'}"


def _software(version: str, code: str) -> str:
    return f"{version} ({code[:12]})"


def _batch_line(b) -> str:
    state = "" if b.complete else "; incomplete: recording stopped before every run was in"
    matrix = f", matrix {b.matrix_path}" if b.matrix_path else ""
    return (f"batch {b.id} '{b.name}' started {q.stamp(b.started)} on {b.host}, maneuver "
            f"{_software(b.software_version, b.code_hash)}: {b.verdict}, {b.n_runs} runs{matrix}{state}\n"
            f"  folder {b.folder}\n")


def _counts(b) -> str:
    parts = [(b.n_passed, "passed"), (b.n_failed, "failed"), (b.n_aborted, "aborted"), (b.n_error, "error"),
             (b.n_not_applicable, "not applicable")]
    return ", ".join(f"{n} {v}" for n, v in parts if n)


def list_text(conn, args) -> str:
    batches, runs = q.recent(conn, args.last)
    out = [f"batches, newest first ({len(batches)} shown)\n"]
    if batches:
        out.append(table(["batch", "started", "name", "verdict", "runs", "counts", "software", "host", "complete"],
                         [[b.id, q.stamp(b.started), b.name, b.verdict, b.n_runs, _counts(b),
                           _software(b.software_version, b.code_hash), b.host, "yes" if b.complete else "no"]
                          for b in batches], right=(0, 4)))
    out.append(f"\nruns outside a batch, newest first ({len(runs)} shown)\n")
    if runs:
        out.append(table(["run", "started", "id", "verdict", "software", "host", "folder", "reason"],
                         [[r.id, q.stamp(r.started), r.run_id, r.verdict, _software(r.software_version, r.code_hash),
                           r.host, r.folder, r.reason or ""] for r in runs], right=(0,)))
    return "".join(out)


def show_text(conn, args) -> str:
    b = q.resolve_batch(conn, args.batch)
    runs = q.batch_runs(conn, b.id)
    rows = [[r.run_id, Path(r.vehicle).stem if r.vehicle else "-", r.verdict, r.duration_s,
             (r.reason or "").split("\n")[0]] for r in runs]
    text = _batch_line(b) + f"  {_counts(b)}\n\n" + table(["run", "vehicle", "verdict", "duration s", "reason"],
                                                         rows, right=(3,))
    long = [r for r in runs if r.reason and "\n" in r.reason.strip()]  # an error's message, with its source line
    return text + "".join(f"\n{r.run_id}:\n" + "".join(f"  {line}\n" for line in r.reason.rstrip().split("\n"))
                          for r in long)


def _short_names(names: list[str]) -> list[str]:
    """The figures' names without the path parts they all begin with."""
    if len(names) < 2:
        return names
    split = [n.split("/") for n in names]
    k = 0
    while all(len(s) > k + 1 and s[k] == split[0][k] for s in split):
        k += 1
    return ["/".join(s[k:]) for s in split]


def trend_text(conn, args) -> str:
    tr = q.trend(conn, args.run_id, args.figure, args.last)
    shown = _short_names(tr.figures)
    heads = ["started", "batch", "verdict", "software"] + [f"{s} [{tr.units[n]}]" if tr.units[n] else s
                                                           for s, n in zip(shown, tr.figures)]
    rows = [[q.stamp(p["started"]), p["batch"] if p["batch"] is not None else "run", p["verdict"],
             _software(*p["software"])] + [p["values"][n] for n in tr.figures] for p in tr.points]
    prefix = tr.figures[0][: len(tr.figures[0]) - len(shown[0])] if len(tr.figures) > 1 else ""
    head = (f"{tr.run_id}: {', '.join(tr.figures) if not prefix else prefix + '{' + ', '.join(shown) + '}'} "
            f"over the last {len(tr.points)} recorded runs, oldest first\n")
    text = head + table(heads, rows, right=tuple(range(4, len(heads))))
    if args.png is not None:
        text += f"plot: {trend_png(tr, args.png)}\n"
    return text


def _drift_rows(d: q.Diff) -> list[list]:
    rows = []
    for rid, ds in d.drifts.items():
        for x in ds:
            absolute, relative = change(x["old"], x["new"])
            unit = d.units.get(x["figure"], "")
            rows.append([rid, x["figure"], unit, x["old"], x["new"], absolute, relative, x["tolerance"]])
    return rows


def _indented(text: str | None) -> str:
    """A reason of several lines (an error with its source line and caret), its later lines indented."""
    return "\n    ".join((text or "").rstrip().split("\n"))


def _digest(h: str | None) -> str:
    return "unreadable" if h is None else h if h == "absent" else h[:16]


def _input_lines(d: q.Diff) -> list[str]:
    out = []
    for c in d.input_changes:
        runs = ", ".join(c["runs"][:6]) + (f" and {len(c['runs']) - 6} more" if len(c["runs"]) > 6 else "")
        out.append(f"  {c['role']} {c['path']}: sha256 {_digest(c['old'])} -> {_digest(c['new'])}  (runs: {runs})\n")
    return out


def diff_text(conn, args) -> str:
    a, b = q.resolve_batch(conn, args.batch_a), q.resolve_batch(conn, args.batch_b)
    d = q.diff(conn, a, b)
    out = ["from " + _batch_line(a), "to   " + _batch_line(b)]
    same = (a.software_version, a.code_hash) == (b.software_version, b.code_hash)
    out.append("software: the same\n" if same else
               f"software changed: {_software(a.software_version, a.code_hash)} -> "
               f"{_software(b.software_version, b.code_hash)}\n")
    out.append(f"\nnew failures ({len(d.new_failures)})\n")
    out += [f"  {rid}: {old or 'not in A'} -> {r.verdict}: {_indented(r.reason)}\n" for rid, old, r in d.new_failures]
    out.append(f"fixed ({len(d.fixed)})\n")
    out += [f"  {rid}: {ra.verdict} -> {rb.verdict}\n" for rid, ra, rb in d.fixed]
    out.append(f"still failing ({len(d.still_failing)})" + (": " + ", ".join(d.still_failing) if d.still_failing
                                                            else "") + "\n")
    if d.new_runs or d.gone_runs:
        out.append(f"runs only in B: {', '.join(d.new_runs) or '-'}; only in A: {', '.join(d.gone_runs) or '-'}\n")
    n = sum(len(x) for x in d.drifts.values())
    out.append(f"\ndrifted figures ({_n(n, 'figure')} in {_n(len(d.drifts), 'run')}, beyond batch {b.id}'s "
               f"tolerances)\n")
    if n:
        out.append(table(["run", "figure", "unit", "A", "B", "change", "change %", "tolerance"], _drift_rows(d),
                         right=(3, 4, 5, 6)))
    out.append(f"\nchanged input files ({len(d.input_changes)})\n")
    out += _input_lines(d)
    if d.run_causes:
        out.append("\nwhat changed under each drifted or newly failing run\n")
        out += [f"  {rid}: {why}\n" for rid, why in d.run_causes.items()]
    return "".join(out)

