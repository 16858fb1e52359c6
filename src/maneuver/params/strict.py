"""The one configuration of every model a parameter file is read into (vehicles, benches, powertrains,
the lab's files, matrices, calibrations): a value is taken as it is written, never converted.

Strict: `test_mass_kg = "2100"` (text), `= true` or a whole-number key given `2.0` is an error at its
line (pydantic's lax mode took the text as the number, and true as 1.0); a whole number for a decimal
key is a number. Extra keys are errors (a misspelt key must not go unnoticed), a number must be
finite, and a model, once read, does not change.
"""

from __future__ import annotations

from pydantic import BaseModel, ConfigDict

CONFIG = ConfigDict(extra="forbid", frozen=True, allow_inf_nan=False, strict=True)


class Strict(BaseModel):
    model_config = CONFIG
