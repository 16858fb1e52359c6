"""The command line's arguments (argparse only: nothing heavy is imported to parse them)."""

from __future__ import annotations

import argparse
from pathlib import Path

from maneuver import __version__
from maneuver.inbox import COMMANDS
from maneuver.units import UNITS


def _parse_duration(text: str) -> float:
    """'1ms', '10 ms', '0.001 s' -> seconds."""
    t = text.replace(" ", "")
    for unit in ("ms", "min", "s", "h"):
        if t.endswith(unit):
            try:
                return UNITS[unit].to_si(float(t[: -len(unit)]))
            except ValueError:
                break
    raise argparse.ArgumentTypeError(f"not a duration: '{text}' (write e.g. 1ms or 0.01s)")


def _positive_int(text: str) -> int:
    try:
        n = int(text)
    except ValueError:
        n = 0
    if n < 1:
        raise argparse.ArgumentTypeError(f"not a number of workers: '{text}' (1 or more)")
    return n


def add_lab_options(p: argparse.ArgumentParser) -> None:
    """What the lab, not a sequence, decides (docs/security.md); beside the user's lab config file."""
    p.add_argument("--allow-path", action="append", default=[], type=Path, metavar="DIR",
                   help="a folder the sequences may read files from, beside their project folder (repeatable)")
    p.add_argument("--benches", type=Path, metavar="DIR", help="the lab's bench files, which sequences may name")
    p.add_argument("--limits", type=Path, metavar="FILE", help="the lab's limits, tightening every bench's")


def lab_of(args):
    """The lab from the user's config file and these options (params/lab.py)."""
    from maneuver.params.lab import load_lab

    return load_lab(args.allow_path, args.benches, args.limits)


def _assignment(text: str) -> tuple[str, str]:
    """`--set NAME=VALUE`: a parameter of the sequence and its value with its unit (130km/h)."""
    name, eq, value = text.partition("=")
    if not eq or not name.strip() or not value.strip():
        raise argparse.ArgumentTypeError(f"'{text}': write NAME=VALUE, e.g. v_high=130km/h")
    return name.strip(), value.strip()


def parser() -> argparse.ArgumentParser:
    from maneuver.history.cli import add_db_options, add_parser as add_history_parser

    p = argparse.ArgumentParser(prog="maneuver", description="Test sequences for chassis dynamometers.")
    p.add_argument("--version", action="version", version=f"maneuver {__version__}")
    sub = p.add_subparsers(dest="command", required=True)

    c = sub.add_parser("check", help="parse and validate sequences without running them")
    c.add_argument("files", nargs="+", type=Path)
    c.add_argument("--vehicle", type=Path, help="vehicle file instead of the one the sequence names")
    c.add_argument("--bench", help="bench name or file instead of the one the sequence names")
    c.add_argument("--calibration", type=Path, help="a saved parasitic-loss calibration to check against the bench")
    add_lab_options(c)
    c.add_argument("--set", type=_assignment, action="append", default=[], metavar="NAME=VALUE",
                   help="a value for one of the sequence's parameters (param lines), e.g. v_high=130km/h")

    r = sub.add_parser("run", help="check, then run a sequence on its bench")
    r.add_argument("file", type=Path)
    r.add_argument("--vehicle", type=Path, help="vehicle file instead of the one the sequence names")
    r.add_argument("--bench", help="bench name or file instead of the one the sequence names")
    r.add_argument("--out", type=Path, help="output folder (default: runs/<sequence file name without .mnv>)")
    r.add_argument("--step", type=_parse_duration, help="control step, e.g. 1ms (default 10 ms)")
    r.add_argument("--physics-step", type=_parse_duration,
                   help="integration step of the virtual plant, dividing the control step (default: the same)")
    r.add_argument("--calibration", type=Path,
                   help="a saved parasitic-loss calibration (calibration.toml of a calibration run)")
    r.add_argument("--seed", type=int, help="seed of the load-cell noise")
    add_lab_options(r)
    r.add_argument("--set", type=_assignment, action="append", default=[], metavar="NAME=VALUE",
                   help="a value for one of the sequence's parameters (param lines), e.g. v_high=130km/h")
    r.add_argument("--no-noise", action="store_true", help="switch the virtual load cell's noise off")
    r.add_argument("--quiet", action="store_true", help="no progress display and no result table")
    r.add_argument("--no-tui", action="store_true", help="plain lines instead of the live display on a terminal")
    r.add_argument("--realtime", action=argparse.BooleanOptionalAction, default=None,
                   help="pace every control step to the wall clock (default: on for a CAN bench, off otherwise)")
    r.add_argument("--overrun", choices=("warn", "stop"), default="stop",
                   help="what real-time pacing does when steps overrun their period (default: stop)")
    r.add_argument("--overrun-limit", type=int, default=10, metavar="N",
                   help="with --overrun stop: this many overruns in a row stop the run safely (default 10)")

    r.add_argument("--mdf", action="store_true", help="also write recording.mf4 (ASAM MDF4) beside recording.csv")
    r.add_argument("--junit", action="store_true", help="also write junit.xml (`maneuver report DIR` writes both later)")
    add_db_options(r)

    g = sub.add_parser("regress", help="run a batch of sequences against vehicles, in parallel (docs/regression.md)")
    g.add_argument("inputs", nargs="*",
                   help="a regress.toml matrix, or sequence files and globs (default: ./regress.toml)")
    g.add_argument("--vehicles", nargs="+", metavar="FILE", default=[],
                   help="vehicle files and globs to run every sequence against (default: each sequence's own)")
    g.add_argument("--bench", help="bench name or file instead of the one each sequence names")
    g.add_argument("--out", type=Path, help="the batch's folder (default: runs/<matrix or batch name>)")
    g.add_argument("--workers", type=_positive_int,
                   help="local worker processes (default: the matrix's, else the CPU count)")
    g.add_argument("--cluster", metavar="tcp://HOST:PORT", help="run on this Dask scheduler instead of locally "
                                                                  "(tls://HOST:PORT with --tls-*)")
    g.add_argument("--tls-ca", type=Path, metavar="FILE", help="the cluster's CA certificate (docs/regression.md)")
    g.add_argument("--tls-cert", type=Path, metavar="FILE", help="this client's certificate, signed by that CA")
    g.add_argument("--tls-key", type=Path, metavar="FILE", help="this client's private key")
    add_lab_options(g)
    g.add_argument("--baseline", type=Path, metavar="DIR", help="compare key figures with DIR/baseline.json")
    g.add_argument("--update-baseline", action="store_true",
                   help="write this batch's figures as the baseline (into --baseline DIR, else the batch's folder)")
    g.add_argument("--rerun-failed", type=Path, metavar="DIR", help="run again only what did not pass in batch DIR")
    g.add_argument("--mdf", action="store_true", help="also write each run's recording.mf4")
    g.add_argument("--run-reports", choices=("all", "failed"), default="all",
                   help="each run's report.html for every run, or only for those that did not pass (a large "
                        "study's summary is in index.html either way)")
    g.add_argument("--quiet", action="store_true", help="no line per finished run")
    g.add_argument("--dry-run", action="store_true",
                   help="check every run and list them, with the pairs that do not apply; run nothing")
    add_db_options(g, matrix=True)
    add_history_parser(sub)

    rp = sub.add_parser("report", help="write a run folder's reports again (junit.xml, recording.mf4)")
    rp.add_argument("dir", type=Path)
    rp.add_argument("--no-mdf", action="store_true", help="no recording.mf4")

    pl = sub.add_parser("plot", help="PNGs of recorded channels of a run folder")
    pl.add_argument("dir", type=Path)
    pl.add_argument("channels", nargs="*", help="recording.csv columns (default: speed, set speed, force)")
    pl.add_argument("--out", type=Path, help="the PNG file (default: DIR/plot_<channels>.png)")

    d = sub.add_parser("dyno-sim", help="the virtual bench as a dyno peer on a CAN bus (docs/can.md)")
    d.add_argument("--bench", default="can_2wd", help="bench name or file with a [can] table (default can_2wd)")
    d.add_argument("--vehicle", type=Path, help="the car standing on the rollers (default: none)")
    d.add_argument("--step", type=_parse_duration, default=0.01, help="the simulated time per command (its physics in substeps of at most 1 ms)")
    d.add_argument("--seed", type=int, default=0, help="seed of the load-cell noise")
    d.add_argument("--no-noise", action="store_true", help="switch the load cell's noise off")
    d.add_argument("--fault", action="append", default=[], metavar="NAME@SECONDS",
                   help="inject a fault at a time of the peer's clock, e.g. nan_force@5; names: "
                        "silence, stall_alive, fault_bit, no_status, nan_force, range_force, garbage, exit")
    d.add_argument("--free-running", type=float, metavar="HZ",
                   help="step the physics on the peer's own clock, HZ times a second, not once per command")
    d.add_argument("--time-scale", type=float, default=1.0, metavar="X",
                   help="free-running: the peer's clock X times the wall clock's pace (tests; default 1)")
    d.add_argument("--jitter", type=float, default=0.1, metavar="FRACTION",
                   help="free-running: each period within +- this fraction of its length (default 0.1)")
    d.add_argument("--idle-exit", type=float, metavar="SECONDS",
                   help="end once the host has been silent this long (default: run until stopped)")

    f = sub.add_parser("fmt", help="rewrite sequences in the canonical layout (docs/language.md#formatting)")
    f.add_argument("files", nargs="+", type=Path, metavar="FILE", help=".mnv files or folders of them; - for stdin")
    f.add_argument("--check", action="store_true", help="write nothing; exit 1 if a file would change (for CI)")
    f.add_argument("--diff", action="store_true", help="write nothing; print what would change")

    ct = sub.add_parser("ctl", help="a command to a running run: hold, resume, skip ... (docs/console.md)")
    ct.add_argument("dir", type=Path, help="the run's output folder")
    ct.add_argument("ctl_command", metavar="command", choices=COMMANDS, help=", ".join(COMMANDS))
    ct.add_argument("value", nargs="?", default="", help="speed: km/h; answer: yes or no")
    ct.add_argument("--reason", default="", help="the operator's words, into the event log and result.json")
    ct.add_argument("--wait", type=float, default=10.0, metavar="SECONDS",
                    help="how long to wait for the run to take the command (default 10; 0: do not wait)")

    sub.add_parser("lsp", help="the language server for editors, over stdin and stdout (editors/README.md)")
    return p
