"""One line of documentation per statement, for the language server's hover and completion: the
forms and what they do, in the words of docs/language.md (which has the whole story).

Keyed by the statement's first keywords ('hold', 'drive cycle', 'check band_time'); `entry` finds
the longest key a statement starts with. tests/test_lsp.py holds every keyword that can start a
line in the grammar to having an entry here.
"""

from __future__ import annotations

from dataclasses import dataclass


@dataclass(frozen=True, slots=True)
class Doc:
    forms: str  # the statement's syntax, one form per line
    text: str  # what it does


def _doc(forms: str, text: str) -> Doc:
    return Doc(forms, text)


STATEMENTS: dict[str, Doc] = {
    # ---- header lines
    "sequence": _doc('sequence "NAME"', "The sequence's display name in results and events."),
    "vehicle": _doc('vehicle "PATH"\nvehicle none',
                    "The vehicle file, relative to this file's folder (required, or --vehicle FILE); "
                    "`vehicle none`: no car on the rollers, for a parasitic-loss calibration."),
    "bench": _doc('bench NAME\nbench "PATH"',
                  "A shipped bench by name, or a bench file relative to this file's folder. "
                  "Default: single_roller_2wd."),
    "timestep": _doc("timestep Q", "The control step, a time from 0.1 ms to 100 ms. Default 10 ms."),
    "physics step": _doc("physics step Q",
                         "The virtual plant's integration step: divides the timestep a whole number of times. "
                         "Default: the timestep."),
    "road load": _doc("road load physical\nroad load coefficients",
                      "The road-load simulation's resistance: from the vehicle's dyno set coefficients, or "
                      "computed from its [physical] table and the environment. Default: coefficients."),
    "record at": _doc("record at Q", "The recording rate, a frequency up to the control rate. Default 10 Hz."),
    "seed": _doc("seed N", "Seed of the virtual load cell's noise. Default 0."),
    "control": _doc("control speed\ncontrol force",
                    "How the bench simulates the road: speed control (vehicle in the loop) or force control "
                    "(classic road-load simulation). Default: speed."),
    "calibration": _doc('calibration "PATH"', "A saved parasitic-loss calibration, measured on this bench."),
    "vary": _doc("vary KEY in [A, B, ...]",
                 "A study: one run per value of a vehicle parameter; several vary lines make a grid. "
                 "Run with `maneuver regress`."),
    "sample": _doc("sample KEY ~ normal(M, SD) n N seed S\nsample KEY ~ uniform(LO, HI) n N seed S",
                   "A Monte Carlo study: N draws of a vehicle parameter. Run with `maneuver regress`."),
    "param": _doc("param NAME = Q\nparam NAME = N",
                  "A parameter with its default, used wherever a quantity or a count stands; "
                  "`--set NAME=VALUE` on the command line, a regress matrix or vary/sample give it other values."),
    "use": _doc('use "PATH"', "Makes the procedures of another .mnv file (relative to this one) callable here."),
    # ---- blocks
    "step": _doc("step NAME [timeout Q]:",
                 "A step: its indented statements run in order, then its checks are judged over the whole step. "
                 "The timeout caps the whole step."),
    "monitor": _doc("monitor:\n    CONDITION else stop|warn",
                    "Conditions that must hold during the whole run: `stop` aborts the run, `warn` logs an event."),
    "procedure": _doc("procedure NAME(ARG = DEFAULT, ...):",
                      "A procedure of statements with arguments, called as NAME(ARG = VALUE, ...)."),
    "repeat": _doc("repeat N:", "Runs its indented body N times (N >= 1); checks may not stand inside."),
    "repeat until": _doc("repeat until CONDITION at most N:",
                         "Repeats its body (with a coastdown) until the condition on the step's figures holds "
                         "(precision, force_error, band_error, coastdowns, band_time within tolerance), "
                         "at most N times."),
    # ---- actions
    "accelerate": _doc("accelerate to V [at A] [until CONDITION] [timeout T]",
                       "Ramps to V at A (default: the bench's motoring acceleration), motored or driven by the robot; "
                       "done within 0.2 km/h of V (or when the condition holds), then holds V. Default timeout "
                       "60 s + 2 |V - v| / A."),
    "hold": _doc("hold V for D [until CONDITION] [timeout T]",
                 "Reaches V at the bench's motoring acceleration, then holds it for D (counted once within "
                 "0.2 km/h), or until the condition holds. Default timeout 60 s + D + 2 |V - v| / a."),
    "shift": _doc("shift [to] neutral\nshift [to] gear N\nshift [to] auto",
                  "Neutral (accelerate and hold are then motored), a fixed gear, or the robot's own gear choice. "
                  "Takes no time."),
    "shift from": _doc("shift from A to B at V pedal P [timeout T]\nshift from A to B at N rpm pedal P [timeout T]",
                       "One shift under set conditions: reach V (or engine speed N) in gear A, apply pedal P, "
                       "shift to B = A +- 1. Records shift time and peak jerk. Default timeout 120 s."),
    "coast": _doc("coast until CONDITION [timeout T]",
                  "Road-load simulation with the feet off until the condition holds. Default timeout 1800 s."),
    "coastdown": _doc("coastdown from V1 to V2 [in bands of W] [fit f0 f1 f2 | fit f0 f2] [timeout T]",
                      "Road-load simulation, feet off, from above V1 to V2, timed in bands of W (10 km/h); the step "
                      "judges the band times and fits the road-load coefficients. Default timeout 1800 s."),
    "wait": _doc("wait T", "Lets T pass; the bench and the robot keep doing what they were doing."),
    "drive cycle": _doc('drive cycle NAME [phase P] [repeat N] [timeout T]\ndrive cycle "FILE" [repeat N] [timeout T]',
                        "The robot drives a shipped speed trace (or a CSV file) while the bench simulates the road. "
                        "Default timeout: the trace's duration + 60 s."),
    "decelerate": _doc("decelerate with dyno\ndecelerate with brakes",
                       "How the robot slows the car from now on: by the dyno's braking force or with the brakes."),
    "set": _doc("set wind V [from ANGLE] | grade G | bend R left|right | straight | temperature T | pressure P\n"
                "set surface [WHEELS] NAME, ... | brake WHEELS P | cd N | frontal_area A | mass M | trailer M\n"
                'set rolling_resistance MODEL | road profile "FILE" | control speed|force',
                "Changes the environment or a vehicle parameter from now on (most need `road load physical`). "
                "Takes no time."),
    "set dyno": _doc("set dyno target | zero | f0 Q [f1 Q] f2 Q | target minus f0 Q [f1 Q] f2 Q | "
                     "target minus measured",
                     "The bench's dyno set coefficients."),
    "adjust dyno": _doc("adjust dyno", "Road-load setting: set <- set - (measured - target), from the step's last "
                                       "coastdown."),
    "when": _doc("when CONDITION then set SETTING",
                 "Applies the setting once, the first time the condition holds before the step ends."),
    "calibrate": _doc("calibrate losses by coastdown from V1 to V2 against F [in bands of W] [timeout T]\n"
                      "calibrate losses at speeds from V1 to V2 every DV [hold T] [timeout T]",
                      "Parasitic-loss calibration of the unloaded rollers (`vehicle none`): mode 1 against a "
                      "constant force, mode 2 at stationary speeds."),
    "change": _doc('change car "PATH" [timeout T]', "Another car on the rollers; the bench keeps its setting."),
    "note": _doc('note "TEXT"', "A line in the event log and the report. Takes no time."),
    "prompt": _doc('prompt "TEXT" [at standstill] [timeout T]',
                   "Waits for the operator's yes (a key, or `maneuver ctl DIR answer yes`) while the bench holds the "
                   "speed (or the rollers at rest); no fails the step. A batch answers from its matrix or fails."),
    "confirm": _doc('confirm "TEXT" [timeout T] else fail|stop',
                    "A yes-or-no question to the operator: yes goes on, no fails the step or stops the run."),
    # ---- checks
    "check": _doc("check [max|min|mean] SIGNAL OP V [WINDOW]\ncheck [max|min|mean] SIGNAL between A and B [WINDOW]\n"
                  "check [max|min|mean] SIGNAL = Q +- TOL | within TOL [WINDOW]",
                  "A criterion judged over the whole step after its statements end; WINDOW: during step, at end, "
                  "during last T, during first T. A failed check fails the step and the run."),
    "check band_time": _doc("check band_time within TOL [above V | below V | at or above V | at or below V]",
                            "The coastdown's band times against the target's, within TOL (the first check whose "
                            "range covers a band's mid speed applies)."),
    "check trace": _doc("check trace within epa window\ncheck trace within wltp window",
                        "The driven speed never left the speed window around the drive cycle's trace."),
    "check f0": _doc("check f0 within TOL of target", "The fitted f0 of each coastdown against the vehicle's target."),
    "check f1": _doc("check f1 within TOL of target", "The fitted f1 of each coastdown against the vehicle's target."),
    "check f2": _doc("check f2 within TOL of target", "The fitted f2 of each coastdown against the vehicle's target."),
    "check prediction": _doc("check prediction within TOL from V1 to V2",
                             "The predicted variant's road load against its own target over V1..V2."),
    "correct": _doc("correct to reference NAME [k0 K]",
                    "The step's coastdown results corrected to a reference set of ambient conditions."),
    "predict": _doc("predict variant from step A and step B",
                    "The road load of a variant predicted from a reference step and a variant step."),
}


def entry(words: list[str]) -> tuple[str, Doc] | None:
    """The documentation of a statement that starts with `words` (its first keywords), and its key:
    the longest key they start with, else the first key that starts with them ('record' -> 'record
    at')."""
    for n in (3, 2, 1):
        key = " ".join(words[:n])
        if len(words) >= n and key in STATEMENTS:
            return key, STATEMENTS[key]
    for key, doc in STATEMENTS.items():
        if words and key.split()[:len(words)] == words:
            return key, doc
    return None


def markdown(key: str, doc: Doc) -> str:
    return f"```mnv\n{doc.forms}\n```\n{doc.text}"
