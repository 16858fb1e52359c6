"""The limits on what maneuver reads, in one place (docs/robustness.md lists them).

Every file a user writes is untrusted input: each limit here is checked where the input is read and
refused with an error at its position, so that no input costs more than linear time and memory.
Up to the limits, every parse takes well under a second.
"""

from __future__ import annotations

import os
import stat

# the sizes keep every parse under a second on the slowest reader (lark's, for sequences)
MAX_SEQUENCE_BYTES = 100_000  # a sequence (.mnv): some 4,000 lines; the shipped ones have under 100
MAX_FILE_BYTES = 500_000  # a vehicle, bench, calibration or matrix file (TOML); the shipped ones: under 10 KB
MAX_TABLE_BYTES = 2_000_000  # a trace or a road profile (CSV): some 4 h of a 10 Hz trace
MAX_LINE_CHARS = 10_000  # one line of any of them
MAX_NESTING = 32  # blocks in blocks and parentheses in a sequence; arrays and tables in TOML
MAX_STEPS = 1_000  # the steps of one sequence
MAX_ARRAY_ITEMS = 10_000  # the values of one TOML array or one `vary` list
MAX_STUDY_RUNS = 100_000  # the runs of one study (its vary grid times its samples)
MAX_BATCH_RUNS = 100_000  # the runs of one batch, all its studies summed
MAX_ERRORS_SHOWN = 20  # the errors printed for one file; the rest are counted

#: name -> (value, what it limits), for the docs and for tests that walk every limit
LIMITS = {
    "MAX_SEQUENCE_BYTES": (MAX_SEQUENCE_BYTES, "bytes of a sequence (.mnv)"),
    "MAX_FILE_BYTES": (MAX_FILE_BYTES, "bytes of a vehicle, bench, calibration or matrix file (TOML)"),
    "MAX_TABLE_BYTES": (MAX_TABLE_BYTES, "bytes of a trace or road profile (CSV)"),
    "MAX_LINE_CHARS": (MAX_LINE_CHARS, "characters of one line of any input file"),
    "MAX_NESTING": (MAX_NESTING, "nested blocks or parentheses in a sequence, nested arrays or tables in TOML"),
    "MAX_STEPS": (MAX_STEPS, "steps of one sequence"),
    "MAX_ARRAY_ITEMS": (MAX_ARRAY_ITEMS, "values of one TOML array or one `vary` list"),
    "MAX_STUDY_RUNS": (MAX_STUDY_RUNS, "runs of one study (vary grid x samples)"),
    "MAX_BATCH_RUNS": (MAX_BATCH_RUNS, "runs of one batch, all studies summed"),
    "MAX_ERRORS_SHOWN": (MAX_ERRORS_SHOWN, "errors printed for one file (the rest counted)"),
}


def oversize(text: str, max_bytes: int) -> tuple[int, int, int, str] | None:
    """-> (line, column, length, message) of the first limit of size a text breaks, or None: its
    size, then its longest line. Linear in the text."""
    size = len(text.encode("utf-8", "surrogatepass")) if len(text) * 4 > max_bytes else len(text)
    if size > max_bytes:
        return 1, 1, 1, f"the file has {size} bytes: at most {max_bytes} are read (limit {_name(max_bytes)})"
    start, line = 0, 1
    n = len(text)
    while start <= n:
        end = text.find("\n", start)
        end = n if end < 0 else end
        if end - start > MAX_LINE_CHARS:
            return (line, MAX_LINE_CHARS + 1, 1,
                    f"line {line} has {end - start} characters: at most {MAX_LINE_CHARS} (limit MAX_LINE_CHARS)")
        start, line = end + 1, line + 1
    return None


def _name(value: int) -> str:
    return next((k for k, (v, _) in LIMITS.items() if v == value and k.endswith("BYTES")), "MAX_FILE_BYTES")


class Unreadable(Exception):
    """Why a file cannot be read as text, and where: `line`, `column` (1-based) and the message."""

    def __init__(self, message: str, line: int = 1, column: int = 1):
        super().__init__(message)
        self.line, self.column = line, column


def not_regular(mode: int) -> str | None:
    """None for a regular file's mode; else what it is, for a message (a FIFO would block a reader,
    a device never end)."""
    if stat.S_ISREG(mode):
        return None
    return "a folder" if stat.S_ISDIR(mode) else "not a regular file (a FIFO, a socket or a device)"


def read_text(path, max_bytes: int) -> str:
    """A file's text (text_of), never more than `max_bytes + 1` of it read; a file that is not a
    regular file raises Unreadable. FileNotFoundError passes through."""
    # O_NONBLOCK: opening a FIFO does not wait for a writer; the check below then refuses it
    fd = os.open(path, os.O_RDONLY | os.O_NONBLOCK | getattr(os, "O_CLOEXEC", 0))
    st = os.fstat(fd)
    kind = not_regular(st.st_mode)
    if kind is not None:
        os.close(fd)
        raise Unreadable(f"it is {kind}: only a regular file is read")
    with os.fdopen(fd, "rb") as f:
        return text_of(f.read(max_bytes + 1), max_bytes, st.st_size)


def text_of(data: bytes, max_bytes: int, size: int | None = None) -> str:
    """The text of at most `max_bytes` of UTF-8 (`data` read up to one byte more; `size` the file's,
    where known): a byte-order mark dropped, line ends as Python's text files read them. Too much,
    or not UTF-8 (the first invalid byte at its line and column), raises Unreadable."""
    if len(data) > max_bytes:  # (a file that grew since its size was taken has more than the limit)
        has = f"{size}" if size is not None and size > max_bytes else f"more than {max_bytes}"
        raise Unreadable(f"the file has {has} bytes: at most {max_bytes} are read (limit {_name(max_bytes)})")
    bom = 3 if data.startswith(b"\xef\xbb\xbf") else 0  # a byte-order mark is no character of the text
    try:
        text = data[bom:].decode("utf-8")
    except UnicodeDecodeError as e:
        at = e.start + bom  # in the file's bytes
        line = data.count(b"\n", 0, at) + 1
        start = max(data.rfind(b"\n", 0, at) + 1, bom)
        column = len(data[start:at].decode("utf-8", "replace")) + 1
        raise Unreadable(f"not UTF-8 text: byte 0x{data[at]:02x} at byte {at} ({e.reason})", line, column) from None
    # universal newlines: \r\n and \r are \n
    return text.replace("\r\n", "\n").replace("\r", "\n") if "\r" in text else text
