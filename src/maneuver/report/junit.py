"""JUnit XML from result.json, so CI systems (Jenkins, GitLab, GitHub, Azure) show a run's steps and
criteria as test cases. docs/reports.md.

One testsuite per run; one testcase per step (failed: its message; aborted: an error; skipped)
and one per criterion, named as written, with its expected and actual values, unit and time in
the failure. No timestamp or host name: the same result.json gives the same bytes.
"""

from __future__ import annotations

import xml.etree.ElementTree as ET


def _fmt(x) -> str:
    return "" if x is None else (f"{x:.6g}" if isinstance(x, float) else str(x))


def junit_xml(result: dict) -> str:
    seq = result["sequence"]
    suite_name = seq.get("name") or seq["path"]
    cases: list[ET.Element] = []
    counts = {"failures": 0, "errors": 0, "skipped": 0}
    for step in result["steps"]:
        cls = f"{suite_name}.{step['name']}"
        t = 0.0 if step["start_s"] is None or step["end_s"] is None else step["end_s"] - step["start_s"]
        case = ET.Element("testcase", classname=cls, name=f"step {step['name']}", time=f"{t:.3f}")
        if step["verdict"] == "failed":
            ET.SubElement(case, "failure", message=step["message"], type="step").text = step["message"]
            counts["failures"] += 1
        elif step["verdict"] == "aborted":
            ET.SubElement(case, "error", message=step["message"], type="aborted").text = result.get("reason") or ""
            counts["errors"] += 1
        elif step["verdict"] == "skipped":
            ET.SubElement(case, "skipped", message="not run: the run stopped before this step")
            counts["skipped"] += 1
        cases.append(case)
        for c in step["criteria"]:
            case = ET.Element("testcase", classname=cls, name=c["name"], time="0")
            detail = (f"expected {c['expected']}; actual {_fmt(c['actual'])} {c['unit']}".rstrip()
                      + (f" at t = {_fmt(c['time_s'])} s" if c.get("time_s") is not None else "")
                      + f"\n{c['message']}")
            if c["verdict"] == "failed":
                ET.SubElement(case, "failure", message=c["message"], type=c["kind"]).text = detail
                counts["failures"] += 1
            elif c["verdict"] != "passed":
                ET.SubElement(case, "skipped", message=c["message"] or c["verdict"])
                counts["skipped"] += 1
            else:
                ET.SubElement(case, "system-out").text = detail
            cases.append(case)
    total = {"tests": str(len(cases)), **{k: str(v) for k, v in counts.items()}, "time": f"{result['duration_s']:.3f}"}
    suites = ET.Element("testsuites", name="maneuver", **total)
    suite = ET.SubElement(suites, "testsuite", name=suite_name, **total)
    props = ET.SubElement(suite, "properties")
    veh = result.get("vehicle") or {}
    for name, value in (("sequence", seq["path"]), ("vehicle", veh.get("path", "none")),
                        ("bench", result["bench"]["ref"]), ("seed", result["settings"]["seed"]),
                        ("verdict", result["verdict"]), ("reason", result.get("reason") or "")):
        ET.SubElement(props, "property", name=name, value=str(value))
    suite.extend(cases)
    ET.indent(suites)
    return '<?xml version="1.0" encoding="UTF-8"?>\n' + ET.tostring(suites, encoding="unicode") + "\n"
