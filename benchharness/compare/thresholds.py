"""When a difference from the baseline is a regression: the gate's thresholds.

The defaults stand unless the case's ``[compare]`` table or the command line overrides
them; every value is checked where it enters (:func:`check_threshold`).
"""

from __future__ import annotations

import math
from collections.abc import Callable, Mapping
from dataclasses import dataclass, fields, replace
from typing import Any

from ..errors import InvalidCase, InvalidParameter

__all__ = ["Thresholds", "check_threshold", "thresholds_from_case"]


_RULES: dict[str, tuple[str, Callable[[float], bool]]] = {
    "err_factor": ("a number >= 1", lambda v: v >= 1),
    "err_floor": ("a number >= 0", lambda v: v >= 0),
    "iter_share": ("a number >= 0", lambda v: v >= 0),
    "iter_slack": ("a whole number >= 0", lambda v: v >= 0 and float(v).is_integer()),
    "gate_time": ("a ratio >= 1", lambda v: v >= 1),
    "time_floor": ("a number of seconds >= 0", lambda v: v >= 0),
}


def check_threshold(key: str, value: Any) -> float | int:
    """``value`` as the threshold ``key`` takes it; InvalidParameter if it is not one."""
    if key not in _RULES:
        raise InvalidParameter(
            f"unknown compare threshold {key!r}; known: {', '.join(_RULES)}"
        )
    what, ok = _RULES[key]
    number = isinstance(value, (int, float)) and not isinstance(value, bool)
    if not number or not math.isfinite(value) or not ok(value):
        raise InvalidParameter(f"compare threshold {key} must be {what}, got {value!r}")
    return int(value) if key == "iter_slack" else float(value)


#: Relative round-off of a bound formed in binary (a few tens of ulps): a value closer to
#: a bound than this is at it (:meth:`Thresholds.beyond`).
_BOUND_ROUNDOFF = 1e-14


@dataclass(frozen=True)
class Thresholds:
    """When a difference from the baseline is a regression (see :mod:`benchharness.compare`).

    ``err_floor`` keeps round-off from flagging: an error below it is never worse.
    ``iter_slack`` absorbs the iteration or two by which the first crossing of ``eps``
    moves when the last bits of the data change (a share alone would flag 3 -> 4).
    ``time_floor``: times below it count as it, since they are timer and scheduler noise.
    """

    err_factor: float = 10.0
    err_floor: float = 1e-10
    iter_share: float = 0.10
    iter_slack: int = 2
    gate_time: float | None = None
    time_floor: float = 0.05

    def __post_init__(self) -> None:
        for f in fields(self):
            value = getattr(self, f.name)
            if not (f.name == "gate_time" and value is None):
                check_threshold(f.name, value)

    @staticmethod
    def beyond(value: float, limit: float) -> bool:
        """Whether ``value`` is above ``limit`` by more than the round-off of forming the
        limit: a value at a bound as the docs write it passes (100 + 15 % + 11 is 126,
        while ``100 * 1.15 + 11`` is 125.99999999999999 in binary)."""
        return value > limit and not math.isclose(value, limit, rel_tol=_BOUND_ROUNDOFF,
                                                  abs_tol=0.0)

    def err_limit(self, baseline: float) -> float:
        return max(self.err_factor * baseline, self.err_floor)

    def iter_limit(self, baseline: float) -> float:
        return baseline * (1.0 + self.iter_share) + self.iter_slack

    def time_limit(self, baseline: float) -> float | None:
        if self.gate_time is None:
            return None
        return self.gate_time * max(baseline, self.time_floor)

    def with_overrides(self, overrides: Mapping[str, Any]) -> Thresholds:
        """A copy with the given (non-None) values; each is checked."""
        changes: dict[str, Any] = {k: check_threshold(k, v) for k, v in overrides.items()
                                   if v is not None}
        return replace(self, **changes)


def thresholds_from_case(table: Mapping[str, Any], *, source: str = "case") -> Thresholds:
    """Defaults updated by a case's ``[compare]`` table; InvalidCase names a bad entry."""
    if not isinstance(table, Mapping):
        raise InvalidCase(f"{source}: [compare] must be a table, got {table!r}")
    try:
        return Thresholds().with_overrides(dict(table))
    except InvalidParameter as exc:
        raise InvalidCase(f"{source}: [compare]: {exc}") from None
