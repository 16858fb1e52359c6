"""What one run of a batch is: a sequence, a vehicle, a bench, settings and a parameter set.

A RunSpec is plain data (it goes to worker processes and over the wire to Dask workers) and is
written into batch.json whole, so `--rerun-failed` and a baseline can name exactly the same run.
"""

from __future__ import annotations

from dataclasses import asdict, dataclass, field

from maneuver.params.lab import Lab


@dataclass(frozen=True)
class RunSpec:
    id: str  # unique in a batch; the name of the run's folder
    sequence: str
    vehicle: str | None = None  # None: the vehicle the sequence names
    bench: str | None = None  # None: the bench the sequence names
    variation: tuple[tuple[str, float], ...] = ()  # (table.key, value) of a study's run
    study: str | None = None  # the runs of one study share it
    sample: int | None = None  # the draw of a Monte Carlo study
    seed: int | None = None
    noise: bool = True
    step_s: float | None = None
    physics_step_s: float | None = None
    mdf: bool = False
    html: str = "all"  # the run's report.html: "all" runs, or only those that did not pass ("failed")
    # the operator's, for the worker's checker: never written into batch.json, never read back from it
    lab: Lab = field(default_factory=Lab, compare=False)
    answers: tuple[tuple[str, str], ...] = ()  # (question, yes | no): a batch has no operator (docs/console.md)

    def as_dict(self) -> dict:
        """What a worker is sent: the record and the lab."""
        return {**self.record(), "lab": self.lab.as_dict()}

    def record(self) -> dict:
        """What batch.json keeps of the run (the lab is not the batch's to keep)."""
        d = asdict(self)
        d.pop("lab")
        d["variation"] = [list(kv) for kv in self.variation]
        if self.answers:
            d["answers"] = [list(kv) for kv in self.answers]
        else:
            del d["answers"]  # batch.json as it was for a batch that asks nothing
        return d

    @classmethod
    def from_dict(cls, d: dict) -> "RunSpec":
        known = {k: v for k, v in d.items() if k in cls.__dataclass_fields__}
        known["variation"] = tuple((str(k), float(v)) for k, v in known.get("variation", ()))
        known["lab"] = Lab.from_dict(known.get("lab"))
        known["answers"] = tuple((str(k), str(v)) for k, v in known.get("answers", ()))
        return cls(**known)
