"""Every shipped sequence gives the pinned bytes (tests/golden_outputs.py): a refactor changes no
output, and a change that means to change outputs pins them anew, saying why."""

from __future__ import annotations

import json

from golden_outputs import PINNED, differences, measure


def test_every_shipped_sequence_gives_the_pinned_bytes():
    diff = differences(json.loads(PINNED.read_text(encoding="utf-8")), measure())
    assert not diff, "outputs changed (python tests/golden_outputs.py --keep DIR to see them):\n" + "\n".join(diff)
