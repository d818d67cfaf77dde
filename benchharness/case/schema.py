"""The raw schema of a case file (pydantic) and the one-line messages its errors become.

Every value check is a pydantic validator whose ``ValueError`` text is the message;
:func:`validation_message` turns pydantic's errors into ``key: what is wrong``, and
:class:`BadKey` carries a problem found later (while the grid is built) to the same form.
"""

from __future__ import annotations

import json
import math
from collections.abc import Mapping, Sequence
from functools import partial
from typing import Annotated, Any

from pydantic import BaseModel, BeforeValidator, ConfigDict, Field, ValidationError

from ..algorithms import DEFAULT_MAX_ITER, DEFAULT_TOL
from ..metrics import SOLVED_THRESHOLD, SUPPORT_THRESHOLD
from ..truth.settings import DEFAULT_TIME_LIMIT

__all__ = ["CaseModel", "TruthModel", "InstanceModel", "AlgorithmModel", "BadKey",
           "validation_message", "key_path", "like_default"]


# -- value checks (pydantic validators: a ValueError's text is the message) ---------------------
def _is_number(v: Any) -> bool:
    return isinstance(v, (int, float)) and not isinstance(v, bool)


def _number_grid(value: Any, *, what: str, positive: bool) -> tuple[float, ...] | None:
    """A number or a non-empty list of numbers -> a tuple of distinct floats, in order."""
    if value is None:  # not given: the case-level grid applies
        return None
    values = value if isinstance(value, list) else [value]
    if not values:
        raise ValueError(f"empty grid: give at least one {what}")
    out: list[float] = []
    for v in values:
        if not _is_number(v) or not math.isfinite(v):
            raise ValueError(f"each {what} must be a finite number, got {v!r}")
        if positive and v <= 0:
            raise ValueError(f"each {what} must be > 0, got {v!r}")
        if not positive and v < 0:
            raise ValueError(f"each {what} must be >= 0, got {v!r}")
        if float(v) in out:
            raise ValueError(f"{what} {v!r} is listed twice")
        out.append(float(v))
    return tuple(out)


def _seed_list(value: Any) -> tuple[int, ...] | None:
    """``seeds = 3`` means seeds 0, 1, 2; ``seeds = [4, 7]`` those seeds."""
    if value is None:  # not given: the case-level seeds apply
        return None
    if isinstance(value, int) and not isinstance(value, bool):
        if value < 1:
            raise ValueError(f"a seed count must be >= 1, got {value}")
        return tuple(range(value))
    if not isinstance(value, list):
        raise ValueError(f"must be a count or a list of seeds, got {value!r}")
    if not value:
        raise ValueError("empty grid: give a seed count or at least one seed")
    for s in value:
        if isinstance(s, bool) or not isinstance(s, int) or s < 0:
            raise ValueError(f"each seed must be an integer >= 0, got {s!r}")
    if len(set(value)) != len(value):
        raise ValueError(f"seeds are listed twice: {value}")
    return tuple(value)


def _threshold_value(value: Any) -> Any:
    """A ``[compare]`` threshold as written (the compare package judges its range)."""
    if not isinstance(value, (int, float, bool)):
        raise ValueError(f"must be a number or true/false, got {value!r}")
    return value


Seeds = Annotated[tuple[int, ...] | None, BeforeValidator(_seed_list)]
Betas = Annotated[tuple[float, ...] | None,
                  BeforeValidator(partial(_number_grid, what="beta (noise level)",
                                          positive=False))]
Alphas = Annotated[tuple[float, ...], BeforeValidator(partial(_number_grid, what="alpha",
                                                              positive=True))]
Sigmas = Annotated[tuple[float, ...] | None,
                   BeforeValidator(partial(_number_grid, what="sigma (BPDN bound, in units of "
                                           "the noise's expected norm)", positive=True))]
Threshold = Annotated[bool | int | float, BeforeValidator(_threshold_value)]


# -- the raw schema (pydantic) ---------------------------------------------------------------
_STRICT = ConfigDict(strict=True, extra="forbid")
_OPEN = ConfigDict(strict=True, extra="allow")


class TruthModel(BaseModel):
    model_config = _STRICT
    time_limit: float = Field(default=DEFAULT_TIME_LIMIT, gt=0, allow_inf_nan=False)
    cache: str | None = None


class InstanceModel(BaseModel):
    model_config = _OPEN  # the extra keys are family parameters, checked against the family
    family: str
    seeds: Seeds = None
    beta: Betas = None
    sigma: Sigmas = None
    noise_norm: float | None = Field(default=None, gt=0, allow_inf_nan=False)
    sweep: dict[str, list[Any]] = Field(default_factory=dict)
    algorithms: list[str] | None = Field(default=None, min_length=1)


class AlgorithmModel(BaseModel):
    model_config = _OPEN  # the extra keys are settings of the algorithm's function
    alpha: Alphas
    function: str | None = None
    max_iter: int | None = Field(default=None, gt=0)
    tol: float | None = Field(default=None, ge=0, allow_inf_nan=False)


class CaseModel(BaseModel):
    model_config = _STRICT
    description: str = ""
    seeds: Seeds = (0,)
    beta: Betas = (0.0,)
    sigma: Sigmas = None
    max_iter: int = Field(default=DEFAULT_MAX_ITER, gt=0)
    tol: float = Field(default=DEFAULT_TOL, ge=0, allow_inf_nan=False)
    support_threshold: float = Field(default=SUPPORT_THRESHOLD, gt=0, lt=1)
    solved_threshold: float = Field(default=SOLVED_THRESHOLD, gt=0, allow_inf_nan=False)
    truth: TruthModel = Field(default_factory=TruthModel)
    instances: list[InstanceModel] = Field(min_length=1)
    algorithms: dict[str, AlgorithmModel] = Field(min_length=1)
    compare: dict[str, Threshold] = Field(default_factory=dict)


_TYPE_WORDS = {
    "int_type": "must be an integer",
    "int_from_float": "must be an integer",
    "float_type": "must be a number",
    "string_type": "must be a string",
    "bool_type": "must be true or false",
    "list_type": "must be a list",
    "dict_type": "must be a table",
    "model_type": "must be a table",
    "greater_than": "must be > {gt}",
    "greater_than_equal": "must be >= {ge}",
    "less_than": "must be < {lt}",
    "finite_number": "must be a finite number",
    "too_short": "must not be empty",
    "missing": "is required",
    "extra_forbidden": "unknown key",
}

#: The keys of each closed table, for the message about an unknown key.
_KNOWN_KEYS: dict[tuple[str, ...], type[BaseModel]] = {(): CaseModel, ("truth",): TruthModel}


def key_path(parts: Sequence[Any]) -> str:
    """``["algorithms", "gelma"] -> algorithms.gelma``; list positions as ``[i]``."""
    out = ""
    for p in parts:
        if isinstance(p, int):
            out += f"[{p}]"
        else:
            key = str(p)
            if not key.replace("_", "").isalnum():
                key = json.dumps(key)
            out += f".{key}" if out else key
    return out or "(top level)"


def _explain(error: Mapping[str, Any]) -> str:
    kind = str(error["type"])
    ctx = error.get("ctx") or {}
    if kind == "value_error":
        return str(ctx.get("error", error["msg"]))
    words = _TYPE_WORDS.get(kind)
    if words is None:
        words = str(error["msg"]).lower()
    else:
        words = words.format(**ctx)
    if kind == "extra_forbidden":
        model = _KNOWN_KEYS.get(tuple(error["loc"][:-1]))
        if model is not None:
            words += f" (known keys: {', '.join(model.model_fields)})"
    elif kind not in ("missing", "too_short"):
        words += f", got {error.get('input')!r}"
    return words


def validation_message(exc: ValidationError) -> str:
    errors = exc.errors()
    # A union tries each member; report the first error per key only.
    seen: dict[str, str] = {}
    for err in errors:
        seen.setdefault(key_path(err["loc"]), _explain(err))
    loc, what = next(iter(seen.items()))
    more = f" (and {len(seen) - 1} more problem(s))" if len(seen) > 1 else ""
    return f"{loc}: {what}{more}"


class BadKey(Exception):
    """A value problem at a location; turned into InvalidCase with the file's name."""

    def __init__(self, loc: str, what: str):
        super().__init__(f"{loc}: {what}")


def like_default(loc: str, value: Any, default: Any) -> Any:
    """``value`` checked against the type of a parameter's default (None: anything)."""
    if isinstance(default, bool):
        ok, want = isinstance(value, bool), "true or false"
    elif isinstance(default, int):
        ok, want = isinstance(value, int) and not isinstance(value, bool), "an integer"
    elif isinstance(default, float):
        ok, want = _is_number(value), "a number"
        if ok:
            value = float(value)
    elif isinstance(default, str):
        ok, want = isinstance(value, str), "a string"
    elif isinstance(default, (list, tuple)):
        ok, want = isinstance(value, list), "a list"
    else:
        return value
    if not ok:
        raise BadKey(loc, f"must be {want}, got {value!r}")
    return value
