"""The top of report.html: the answer (verdict, reason, counts), the failures with expected, actual,
unit and time, and the events that matter (abort, safety limits, monitor trips)."""

from __future__ import annotations

from maneuver.report.html.markup import _e, _num, _table, _verdict

#: events.jsonl entries shown near the top: what stopped or endangered the run
_NOTABLE = ("abort", "safety", "monitor", "overrun", "safe_state", "operator", "discarded", "note")


def criteria(result: dict):
    return [c for s in result["steps"] for c in s["criteria"]]


def counts(result: dict) -> str:
    steps = {}
    for s in result["steps"]:
        steps[s["verdict"]] = steps.get(s["verdict"], 0) + 1
    checks = {}
    for c in criteria(result):
        checks[c["verdict"]] = checks.get(c["verdict"], 0) + 1
    st = ", ".join(f"{n} {v}" for v, n in steps.items()) or "none"
    ch = ", ".join(f"{n} {v}" for v, n in checks.items())
    return f"steps: {st}; " + (f"checks: {ch}" if ch else "no checks")


def answer(result: dict, name: str) -> str:
    v = result["verdict"]
    veh = result.get("vehicle") or {}
    reason = _e(result["reason"]) if result["reason"] else "every statement completed and every check passed"
    return (f"<header class='answer {_e(v)}'><h1>{_e(name)}</h1>"
            f"<p class='verdict'>{_e(v.upper())}</p><p class='reason'>{reason}</p>"
            f"<p class='counts'>{_e(counts(result))}</p>" + _touched(result) +
            f"<p class='context'>{_e(veh.get('name', 'no vehicle (unloaded rollers)'))} &middot; "
            f"{_e(result['bench']['name'])} &middot; {result['duration_s']:.1f} s simulated &middot; "
            f"seed {_e(result['settings']['seed'])} &middot; maneuver {_e(result['maneuver_version'])}</p></header>")


def _touched(result: dict) -> str:
    """A run the operator touched says so at the top (the commands are in the events below)."""
    n = len(result.get("operator") or ())
    return f"<p class='reason'>Touched by the operator: {n} command{'s' if n != 1 else ''}.</p>" if n else ""


def _stopped_steps(result: dict) -> list[list[str]]:
    """Steps that failed or were aborted by a statement, a stop or a fault, not by their checks."""
    rows = []
    for s in result["steps"]:
        failed_checks = any(c["verdict"] == "failed" for c in s["criteria"])
        by_statement = s["message"].startswith("line ") or s["verdict"] == "aborted"
        if s["verdict"] in ("failed", "aborted") and (by_statement or not failed_checks):
            rows.append([_e(s["name"]), _verdict(s["verdict"]), _num(s["end_s"], ".2f"), _e(s["message"])])
    return rows


def _detail_rows(c: dict) -> str:
    """The failing bands or window violations of a failed check."""
    d = c.get("details") or []
    if not d:
        return ""
    if c["kind"] == "band_time":
        return "; ".join(f"{b['v_high_kmh']:g}-{b['v_low_kmh']:g} km/h: "
                         + ("not measured" if b["t_measured_s"] is None else
                            f"{b['t_measured_s']:.3f} s against {b['t_target_s']:.3f} s ({b['error_pct']:+.3f} %, "
                            f"tolerance {b['tolerance_pct']:g} %)") for b in d)
    return "; ".join(f"{v['start_s']:.1f}-{v['end_s']:.1f} s (trace time) {v['side']} by {v['worst_kmh']:.2f} km/h"
                     for v in d)


def failures(result: dict) -> str:
    out = ["<h2>Failures</h2>"]
    stopped = _stopped_steps(result)
    failed = [c for c in criteria(result) if c["verdict"] == "failed"]
    if not stopped and not failed:
        out.append("<p class='passed'>None: every statement completed and every check passed.</p>")
    if stopped:
        out.append("<h3>Steps stopped by a statement, a monitor or a fault</h3>"
                   + _table(["step", "verdict", "at s", "why"], stopped, cls="failures"))
    if failed:
        rows = [[_e(c["step"]), _e(c["name"]), _e(c["expected"]), _num(c["actual"], ".6g"), _e(c["unit"]),
                 _num(c["time_s"], ".2f"), _e(c["message"]) + (f"<br><small>{_e(_detail_rows(c))}</small>"
                                                             if c.get("details") else "")] for c in failed]
        out.append(f"<h3>Checks that failed ({len(failed)})</h3>" + _table(
            ["step", "check", "expected", "actual", "unit", "at s", "why"], rows, cls="failures"))
    skipped = [c for c in criteria(result) if c["verdict"] == "not evaluated"]
    if skipped:
        out.append(f"<h3>Checks not evaluated ({len(skipped)})</h3>" + _table(
            ["step", "check", "why"], [[_e(c["step"]), _e(c["name"]), _e(c["message"])] for c in skipped]))
    return "".join(out)


def _event_text(e: dict) -> str:
    kind = e["event"]
    if kind == "abort":
        return f"{e.get('reason', '')}" + (f" (reaction: {e['reaction']})" if e.get("reaction") else "")
    if kind == "safety":
        return f"{e.get('level')}: {e.get('quantity')} = {e.get('value')} against the limit {e.get('limit')}"
    if kind == "monitor":
        return f"{e.get('condition')} no longer holds (reaction: {e.get('reaction')})"
    if kind == "operator":  # a command of the operator's console (docs/console.md)
        return (f"{e.get('command')} {e.get('value', '')}".rstrip() + f" ({e.get('source')}): {e.get('outcome')}"
                + (f"; reason: {e['reason']}" if e.get("reason") else ""))
    if kind == "discarded":
        return f"{e.get('statement')}: {e.get('reason')}"
    if kind == "note":
        return e.get("text", "")
    if kind == "overrun":
        return f"a paced control step ended {e.get('late_ms')} ms late ({e.get('consecutive')} in a row)"
    return f"{e.get('how', '')}" + (f"; fault: {e['fault']}" if e.get("fault") else "")


def notable_events(events: list[dict]) -> list[dict]:
    return [e for e in events if e["event"] in _NOTABLE and not (e["event"] == "safe_state" and not e.get("fault"))]


def events_section(events: list[dict]) -> str:
    """The place for the events an operator acts on (an intervention list can join them here)."""
    notable = notable_events(events)
    out = ["<h2>Events that matter</h2>"]
    if not events:
        out.append("<p class='not'>No event log (events.jsonl) in the run folder.</p>")
    elif not notable:
        out.append("<p>No abort, no safety limit passed, no monitor tripped, no overrun.</p>")
    else:
        out.append(_table(["at s", "event", "what"],
                          [[f"{e['t_s']:.2f}", f"<span class='failed'>{_e(e['event'])}</span>"
                            if e["event"] in ("abort", "safety") else _e(e["event"]), _e(_event_text(e))] for e in notable], cls="events"))
    return "".join(out)
