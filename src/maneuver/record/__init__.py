"""Facts: what a run produces and everything downstream reads.

The live signal record, the measurements of coastdowns, traces and shifts, the window statistics of
signal checks, criterion, step and run results, monitor states and the display's snapshot. The
runner writes them, the judges (maneuver.criteria) turn them into verdicts, and the reports, the
TUI and regress read them; none of those imports another to meet here. This room imports nothing
of maneuver but the model's tables (docs/architecture.md).
"""
