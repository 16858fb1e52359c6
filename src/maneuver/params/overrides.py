"""Vehicle parameters changed for one run of a study: `vary cd in [...]`, `sample test_mass_kg ~ ...`,
or a regress.toml matrix (docs/regression.md).

A parameter is named as in the vehicle file, by its key (`test_mass_kg`) when that is unique, or by
table and key (`mass.test_mass_kg`). The changed vehicle is validated by the same pydantic model as
the file, so a varied value out of physical range is refused as the file's own value would be.
"""

from __future__ import annotations

import difflib
import types
import typing

from pydantic import BaseModel, ValidationError

from maneuver.params.vehicle import Vehicle


class OverrideError(ValueError):
    """A varied parameter that does not exist, is ambiguous, or leaves the vehicle invalid."""

    def __init__(self, message: str, hint: str | None = None, key: str | None = None):
        super().__init__(message)
        self.message, self.hint, self.key = message, hint, key  # key: the parameter at fault, when known


def _submodel(annotation) -> type[BaseModel] | None:
    if isinstance(annotation, str):  # a forward reference, as "DynoSetting | None"
        annotation = typing.get_type_hints(Vehicle)["dyno"]
    cands = [annotation, *typing.get_args(annotation)] if isinstance(annotation, types.UnionType) or \
        typing.get_origin(annotation) is typing.Union else [annotation]
    return next((c for c in cands if isinstance(c, type) and issubclass(c, BaseModel)), None)


def _numeric(annotation) -> bool:
    if typing.get_origin(annotation) in (list, tuple):  # a gear-ratio list or a torque curve: not one number
        return False
    args = typing.get_args(annotation) or (annotation,)
    return any(a in (float, int) for a in args)


def numeric_parameters(model: type[BaseModel] = Vehicle, prefix: str = "") -> list[str]:
    """Every numeric parameter of the vehicle model, as table.key (nested tables joined by dots)."""
    out: list[str] = []
    for name, f in model.model_fields.items():
        sub = _submodel(f.annotation)
        if sub is not None:
            out += numeric_parameters(sub, f"{prefix}{name}.")
        elif _numeric(f.annotation):
            out.append(prefix + name)
    return out


_PARAMETERS = numeric_parameters()


def resolve(key: str) -> str:
    """`test_mass_kg` or `mass.test_mass_kg` -> `mass.test_mass_kg`."""
    if key in _PARAMETERS:
        return key
    matches = [p for p in _PARAMETERS if p.rsplit(".", 1)[-1] == key]
    if len(matches) == 1:
        return matches[0]
    if matches:
        raise OverrideError(f"the vehicle parameter '{key}' is ambiguous: {' or '.join(matches)}",
                            "name it with its table, e.g. " + matches[0])
    leaves = sorted({p.rsplit(".", 1)[-1] for p in _PARAMETERS} | set(_PARAMETERS))
    close = difflib.get_close_matches(key, leaves, n=1, cutoff=0.6)
    raise OverrideError(f"unknown vehicle parameter '{key}'",
                        f"did you mean '{close[0]}'?" if close else "docs/vehicles.md lists the parameters")


def short_name(key: str) -> str:
    """`mass.test_mass_kg` -> `test_mass_kg`; `on_rollers.f0_N` stays whole (f0_N is ambiguous)."""
    leaf = key.rsplit(".", 1)[-1]
    return leaf if sum(p.rsplit(".", 1)[-1] == leaf for p in _PARAMETERS) == 1 else key


def apply(vehicle: Vehicle, overrides: dict[str, float]) -> Vehicle:
    """The vehicle with the parameters changed (keys as `resolve` returns them), validated again."""
    if not overrides:
        return vehicle
    data = vehicle.model_dump(exclude_unset=True)
    for key, value in overrides.items():
        *tables, leaf = key.split(".")
        node = data
        for t in tables:
            node = node.setdefault(t, {})
            if node is None:
                raise OverrideError(f"the vehicle '{vehicle.name}' has no [{t}] table to vary {key} in")
        node[leaf] = value
    try:
        return Vehicle.model_validate(data)
    except ValidationError as e:
        err = e.errors()[0]
        where = ".".join(str(k) for k in err.get("loc", ()))
        if err.get("type") == "missing":
            msg = f"the vehicle '{vehicle.name}' has no {where}: {key} cannot be varied without it"
        else:
            shown = ", ".join(f"{k} = {v:g}" for k, v in overrides.items())
            msg = f"{shown}: {where} {err.get('msg', 'is invalid').lower()}"
        raise OverrideError(msg, key=where) from None
