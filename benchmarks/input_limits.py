"""How long a parse takes at the size limits (docs/robustness.md, "Linear time").

    python benchmarks/input_limits.py

Each kind of input, in its densest shapes, filled to just under its byte limit, through the code
that reads it; the figure is the CPU time of the parse (process time: on a shared machine the wall
time measures the other jobs too). Every one must stay under a second.
"""

from __future__ import annotations

import time

from maneuver.cycles import parse_csv
from maneuver.dsl.grammar import parser
from maneuver.dsl.parser import parse
from maneuver.limits import MAX_FILE_BYTES, MAX_LINE_CHARS, MAX_SEQUENCE_BYTES, MAX_TABLE_BYTES
from maneuver.params import tomlfile
from maneuver.regress.matrix import Matrix


def fill(unit: str, limit: int, head: str = "", tail: str = "") -> str:
    return head + unit * ((limit - len(head) - len(tail)) // len(unit)) + tail


def cpu(name: str, text: str, read) -> None:
    t0 = time.process_time()
    try:
        read(text)
        outcome = "accepted"
    except Exception as e:  # noqa: BLE001 - what it gave is printed
        outcome = f"{type(e).__name__}: " + str(e).split("\n")[0].split(": error: ")[-1][:70]
    print(f"{name:<40}{len(text):>10,} B{time.process_time() - t0:>9.3f} s   {outcome}")


def time_line(line: str) -> float:
    t0 = time.process_time()
    try:
        parse("step a:\n" + line + "\n", "x.mnv")
    except Exception:  # noqa: BLE001 - only the time counts here
        pass
    return time.process_time() - t0


def main() -> None:
    parser()  # the grammar is built once, at the first parse of a process
    seq = MAX_SEQUENCE_BYTES - 100
    sequences = {
        "holds": fill("    hold 50 km/h for 1 s\n", seq, "step a:\n"),
        "checks": fill("    check mean speed between 1 km/h and 2 km/h during last 1 s\n", seq,
                       "step a:\n    wait 1 s\n"),
        "conditions": fill("    coast until speed < 5 km/h and accel > 1 m/s^2 or time >= 2 min\n", seq, "step a:\n"),
        "1000 steps": "".join(f"step s{i}:\n    wait 1 s\n" for i in range(1000)),
        "vary of 10,000 values": "vary test_mass_kg in [" + ", \\\n".join(["1500"] * 10_000)
                                 + "]\nstep a:\n    wait 1 s\n",
        "comments": fill("# " + "x" * 9990 + "\n", seq, "step a:\n    wait 1 s\n"),
    }
    for name, text in sequences.items():
        cpu(f"sequence: {name}", text, lambda t: parse(t, "x.mnv"))
    # one line at MAX_LINE_CHARS of each character a regular expression could trip on, after each
    # place in a statement; the slowest of them
    worst = max(((time_line(pre + (fill * MAX_LINE_CHARS)[:MAX_LINE_CHARS - len(pre) - len(post)] + post), pre, fill)
                 for pre in ("    hold 50 km/h ", "    hold 50 km/h", "    hold 50 ", "    coast until speed < ",
                             "# ", '    hold 50 km/h "')
                 for fill in ("#", " ", "a", '"', "(", "1", "1e", "# \"", "km/h ", "[", "\\")
                 for post in ("", '"', " x")), key=lambda x: x[0])
    print(f"{'sequence: the slowest line of 10,000':<40}{MAX_LINE_CHARS:>10,} B{worst[0]:>9.3f} s   "
          f"({worst[1].strip()!r} then {worst[2]!r})")
    rows = "".join(f"{i / 10:.1f},{i % 1000 / 10:.1f}\n" for i in range((MAX_TABLE_BYTES - 100) // 14))
    cpu("trace: time_s,speed_kmh rows", "time_s,speed_kmh\n" + rows, lambda t: parse_csv(t, "t.csv", "t"))
    toml = MAX_FILE_BYTES - 100
    matrices = {
        "8,000 [[runs]] groups": "".join(
            f'[[runs]]\nsequences = ["s{i}.mnv"]\nvary = {{ cd = [0.3] }}\n' for i in range(8_000)),
        "unknown keys": "".join(f"k{i} = {i}\n" for i in range(toml // 12)),
        "inline tables": "".join(f'x{i} = {{ a = [1, 2, [3, 4]], b = "s" }}\n' for i in range(toml // 45)),
        "an array of 10,000 bad values": '[[runs]]\nsequences = ["a.mnv"]\nvary = { cd = [\n'
                                         + ",\n".join(['"x"'] * 10_000) + "] }\n",
    }
    for name, text in matrices.items():
        cpu(f"matrix: {name}", text[:toml], lambda t: tomlfile.loads(t, "m.toml", Matrix, "matrix"))


if __name__ == "__main__":
    main()
